"""Waypoint missions: NAV_WAYPOINT items after the home, and how the vehicle flies them.

A mission with a MAV_CMD_NAV_WAYPOINT after item 0 (the home) is a waypoint mission: its items
are NAV_WAYPOINT, MAV_CMD_NAV_LOITER_TIME and MAV_CMD_DO_CHANGE_SPEED (param2 m/s, in force
for the waypoints after it; one before the first waypoint), nothing else (a schedule's
CONDITION_YAW items are refused in it with MAV_MISSION_UNSUPPORTED). A NAV_WAYPOINT's param1
is its hold time (s, 0..3600: loitered at once reached) and param2 its acceptance radius (m,
0..100; 0: WP_RADIUS); a NAV_LOITER_TIME is a waypoint held param1 s (> 0, up to 3600) within
WP_RADIUS: loiter at its position and depth for that time. A waypoint's position, in the
plant's NED frame (x north, y east, depth down):

* MAV_FRAME_LOCAL_NED: x, y in m (MISSION_ITEM_INT carries them * 1e4, as the MAVLink spec
  says), z the depth;
* MAV_FRAME_GLOBAL(_INT): latitude, longitude (deg * 1e7) about the documented home
  (HOME_LAT, HOME_LON: :mod:`autopilot.gcs.settings`, on the same sphere as
  GLOBAL_POSITION_INT), z the altitude AMSL: depth = HOME_ALT - z;
* MAV_FRAME_GLOBAL_RELATIVE_ALT(_INT): the same with z above the home: depth = -z.

The uploaded item 0 is not the home (the home is the ``[gcs]`` parameter, as the vehicle
reports it); NAV_WAYPOINT's param3-4 (pass radius, yaw) and LOITER_TIME's param2-4 are not
flown.

Flown (:class:`WaypointFlight`, AUTO, any controllers: the C builds take the schedule as their
reference set point, ``ap_set_reference``): each tick, the LOS guidance of
:mod:`autopilot.guidance` (WP_LOOKAHEAD, WP_RADIUS) turns the position into the heading and
depth of a one-segment schedule at the speed in force; the first leg starts where the vehicle
is when the mission starts; a held waypoint is loitered at (its depth; the last heading inside
its circle, straight at it outside) for its hold time; after the last waypoint its depth and
the last heading are held. The vehicle's "segment" is the guidance leg, so MISSION_CURRENT
names the target waypoint (the held one while it is held) and MISSION_ITEM_REACHED is sent
when the vehicle is done with a waypoint: its circle of acceptance entered, or, for a held
one, its hold over (as ArduPilot's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot import guidance
from autopilot.controllers import detmath
from autopilot.gcs.paramproto import decimal32
from autopilot.gcs.settings import GcsConfig
from autopilot.reference import Schedule, Segment
from protocol.generated import mavlink_tork as M

__all__ = ["WaypointFlight", "WaypointMission", "is_waypoint_mission", "waypoints_from_items"]

EARTH_RADIUS_M = 6_378_137.0  # as autopilot.gcs.telemetry's GLOBAL_POSITION_INT
_GLOBAL_AMSL = (M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_INT)
_GLOBAL_REL = (M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
_LOCAL_SCALE = 1e4  # MISSION_ITEM_INT x, y of a local frame: m * 1e4
_FAR = 1e9
MAX_HOLD_S = 3600.0  # a waypoint's hold or a loiter's time, s
MAX_RADIUS_M = 100.0  # a waypoint's acceptance radius, m


@dataclass(frozen=True)
class WaypointMission:
    points: tuple[tuple[float, float, float], ...]  # x north, y east, depth (m)
    speeds: tuple[float, ...]  # m/s per waypoint (the speed flown towards it)
    seqs: tuple[int, ...]  # the item index of each waypoint
    holds: tuple[float, ...] = ()  # s held at each once reached (0: none; () all 0)
    radii: tuple[float, ...] = ()  # m, each one's acceptance radius (0: WP_RADIUS; () all 0)


def is_waypoint_mission(items: list) -> bool:
    return any(it.command == M.MAV_CMD_NAV_WAYPOINT for it in items[1:])


def ned_of(it, gcs: GcsConfig) -> tuple[float, float, float]:
    """The NED position (m) of a NAV_WAYPOINT item (module docstring)."""
    from autopilot.gcs.mission import MissionError  # mission imports this module
    if it.frame == M.MAV_FRAME_LOCAL_NED:
        return it.x / _LOCAL_SCALE, it.y / _LOCAL_SCALE, decimal32(it.z)
    if it.frame in _GLOBAL_AMSL or it.frame in _GLOBAL_REL:
        lat0 = math.radians(gcs.home_lat_deg)
        north = math.radians(it.x / 1e7 - gcs.home_lat_deg) * EARTH_RADIUS_M
        east = math.radians(it.y / 1e7 - gcs.home_lon_deg) * EARTH_RADIUS_M * \
            max(detmath.cos(lat0), 1e-6)  # the same bits on every CPU
        z = decimal32(it.z)
        depth = gcs.home_alt_m - z if it.frame in _GLOBAL_AMSL else -z
        return north, east, float(depth)
    raise MissionError(f"NAV_WAYPOINT frame {it.frame} not flown (LOCAL_NED or GLOBAL)",
                       M.MAV_MISSION_UNSUPPORTED_FRAME)


def waypoints_from_items(items: list, gcs: GcsConfig) -> WaypointMission:
    """The waypoint mission of ``items`` (module docstring); MissionError names the bad item."""
    from autopilot.gcs.mission import MissionError
    points, speeds, seqs, holds, radii = [], [], [], [], []
    u = None
    for i, it in enumerate(items):
        if i == 0 and it.command == M.MAV_CMD_NAV_WAYPOINT:
            continue  # the home position
        if not all(map(math.isfinite, (it.param1, it.param2, it.param3, it.param4, it.z))):
            raise MissionError(f"item {i}: non-finite value", M.MAV_MISSION_ERROR)
        if it.command == M.MAV_CMD_DO_CHANGE_SPEED:
            u = decimal32(it.param2)  # 1.54 as written, not its float32 (as a schedule's)
            if not 0.0 <= u <= 3.0:
                raise MissionError(f"item {i}: speed {u} m/s outside [0, 3]",
                                   M.MAV_MISSION_INVALID_PARAM2)
            continue
        if it.command == M.MAV_CMD_NAV_LOITER_TIME:
            hold, radius = decimal32(it.param1), 0.0
            if not 0.0 < hold <= MAX_HOLD_S:
                raise MissionError(f"item {i}: loiter time {hold} s outside (0, {MAX_HOLD_S}]",
                                   M.MAV_MISSION_INVALID_PARAM1)
        elif it.command == M.MAV_CMD_NAV_WAYPOINT:
            hold, radius = decimal32(it.param1), decimal32(it.param2)
            if not 0.0 <= hold <= MAX_HOLD_S:
                raise MissionError(f"item {i}: hold time {hold} s outside [0, {MAX_HOLD_S}]",
                                   M.MAV_MISSION_INVALID_PARAM1)
            if not 0.0 <= radius <= MAX_RADIUS_M:
                raise MissionError(f"item {i}: acceptance radius {radius} m outside "
                                   f"[0, {MAX_RADIUS_M}]", M.MAV_MISSION_INVALID_PARAM2)
        else:
            raise MissionError(f"item {i}: command {it.command} not in a waypoint mission")
        if u is None:
            raise MissionError(f"item {i}: DO_CHANGE_SPEED first", M.MAV_MISSION_ERROR)
        x, y, z = ned_of(it, gcs)
        if not (math.isfinite(x) and math.isfinite(y) and -1.0 <= z <= 100.0):
            raise MissionError(f"item {i}: depth {z:.1f} m outside [-1, 100]",
                               M.MAV_MISSION_INVALID_PARAM7)
        points.append((x, y, z))
        speeds.append(u)
        seqs.append(i)
        holds.append(hold)
        radii.append(radius)
    if not points:
        raise MissionError("no waypoint", M.MAV_MISSION_ERROR)
    if len(points) > guidance.WP_MAX:
        raise MissionError(f"more than {guidance.WP_MAX} waypoints", M.MAV_MISSION_NO_SPACE)
    return WaypointMission(tuple(points), tuple(speeds), tuple(seqs), tuple(holds),
                           tuple(radii))


class WaypointFlight:
    """The guidance unit flying one waypoint mission (module docstring)."""

    def __init__(self, mission: WaypointMission, gcs: GcsConfig) -> None:
        self.mission = mission
        self.params = guidance.params_for(gcs.wp_lookahead_m, gcs.wp_radius_m,
                                          list(mission.points), list(mission.holds) or None,
                                          list(mission.radii) or None)
        self.state = guidance.init(self.params)
        self.speeds = list(mission.speeds)
        self.last: guidance.GuidanceOutput | None = None

    @property
    def leg(self) -> int:
        return self.state.leg

    @property
    def done(self) -> bool:
        return self.state.leg >= self.params.n_wp

    def hold(self, psi_rad: float) -> Schedule:
        """The schedule before the first step: towards waypoint 0 at its depth."""
        return self._schedule(0, self.params.wp_z[0], psi_rad)

    def _schedule(self, leg: int, depth: float, psi: float) -> Schedule:
        u = self.speeds[min(leg, len(self.speeds) - 1)]
        return Schedule((Segment(-_FAR, _FAR, u, depth, psi),))

    def step(self, x_m: float, y_m: float, dt_s: float) -> Schedule:
        """The schedule of this tick from the position (guidance.step)."""
        out = guidance.step(self.params, self.state, guidance.GuidanceInput(x_m, y_m), dt_s)
        self.last = out
        return self._schedule(out.leg, out.depth_d, out.psi_d)

    def jump(self, leg: int, x_m: float, y_m: float) -> None:
        """MISSION_SET_CURRENT: fly to waypoint ``leg`` from here."""
        self.state.leg = leg
        self.state.x0, self.state.y0, self.state.started = x_m, y_m, True

    def set_speed(self, u_m_s: float) -> None:
        self.speeds = [u_m_s] * len(self.speeds)
