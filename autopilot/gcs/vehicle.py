"""The autopilot as a ground station commands it: armed or not, its flight mode, the mission
clock, manual input, the surfacing action, and parameter sets applied at a tick boundary.

:class:`Vehicle` wraps an autopilot (:class:`autopilot.Autopilot` or a C build) with the same
surface (``step_values``, ``mode``, ``failsafe_cause``, ``enter_failsafe``, ``reset``, ...), so
the process shell and :class:`autopilot.pilot.Pilot` drive it unchanged. What it flies:

* disarmed: the safe setting (thrust and roll moment zero, fins neutral); the autopilot is not
  stepped;
* AUTO: the autopilot on its schedule at mission time ``t - t_start`` (``t_start`` = 0 when
  armed at the first tick, as every run without a ground station: bit for bit the same);
  MISSION_START, or arming in AUTO before the mission ran, starts the mission clock at the
  next tick; a waypoint mission (:mod:`autopilot.gcs.waypoints`) sets the schedule each tick
  from the line-of-sight guidance, its legs being the "segments";
* ALT_HOLD: the autopilot on a one-segment schedule holding the depth and heading of mode
  entry at the current speed reference;
* MANUAL: x (-1000..1000) * MAN_THR_MAX thrust, r * MAN_FIN_MAX rudder, z (0..1000, 500
  neutral) stern plane, roll moment zero;
* SURFACE (abort, GCS or pilot-input loss, and the autopilot's own failsafe on stale or
  invalid sensors, which shows as SURFACE): FS_SURF_THR thrust, FS_SURF_PITCH stern plane,
  roll moment and rudder zero; the defaults (0 N, 0 deg) are the autopilot's safe setting.

Waypoints and ALT_HOLD need an autopilot that takes a set point per tick
(:attr:`Vehicle.takes_set_points`): the Python controllers (their schedule is replaced), the C
builds (``ap_set_reference``) and the PIL target (its SET_REFERENCE frame).

Events (``events``: arming, modes, missions, parameter sets, mission items reached, failsafe
texts) carry the tick and sim time of the run's timeline: a command at the tick of the first
step it acts on (a command between steps k - 1 and k: tick k; :meth:`Vehicle.at_tick` names
it, else the next step does), a report (an item reached) at the tick of the step that it
reports on; the autopilot's failsafe at the tick of the first step that flew it (entered in a
step: that step; between steps, as the pilot's sensor timeout: the next). A command after the
last step is at the tick after it, ``"flown": False``.

A parameter set is applied at the start of the next step: with the same controllers, their
gains are re-designed from the new specs and their states kept (the Python controllers); a
structural change (controller choice, design model; only disarmed) builds the autopilot anew.
In a burst of sets the re-designs are at least ``APPLY_INTERVAL_S`` (0.2 s) of sim time apart
and the last set wins: a heading SIMS re-design takes ~6 ms, and a flood of them must not
stall a 10 ms loop.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

from autopilot import registry
from autopilot.config import AutopilotConfig
from autopilot.core import SAFE_GAMMA, Autopilot, Mode
from autopilot.gcs.mission import MissionError, home_item, items_from_schedule, segment_items
from autopilot.gcs.modes import FlightMode
from autopilot.gcs.settings import GcsConfig
from autopilot.gcs.waypoints import WaypointFlight, WaypointMission
from autopilot.reference import Schedule, Segment

__all__ = ["Vehicle", "redesign"]

APPLY_INTERVAL_S = 0.2  # sim time between re-designs in a burst of sets (module docstring)
_STATE_KEPT = ("mode", "failsafe_cause", "ticks", "restarts", "telemetry", "_t_prev", "_u_ref",
               "_last_command")


def redesign(ap: Autopilot, cfg: AutopilotConfig) -> Autopilot:
    """A Python autopilot flying ``cfg`` that continues ``ap``: the gains of every unit whose
    spec changed re-designed (the others' kept), each unit's state kept where the unit is the
    same, the reference ramp and mode carried over. A heading SIMS re-design (its exact
    rational pole placement) takes ~6 ms, the others well under 1 ms."""
    same_model = (cfg.design_model, cfg.design_speed_m_s) == (ap.config.design_model,
                                                              ap.config.design_speed_m_s)
    model = ap.model if same_model else None
    designed = None
    if same_model:  # only the units whose spec changed are designed again
        designed = {}
        for axis, c in registry.selected(cfg).items():
            old, spec = ap.units[axis], cfg.spec_for(c.spec)
            designed[c.unit] = old.params if old.name == c.unit and \
                spec == ap.config.spec_for(c.spec) else c.design(ap.model, spec)
    new = Autopilot(cfg, ap.schedule, model, designed)
    for axis, u in new.units.items():
        old = ap.units[axis]
        if old.name == u.name:
            new.units[axis] = replace(u, state=old.state)
    new._calls = tuple((u.step, u.params, u.state) for u in
                       (new.units[a] for a in registry.AXES))
    for name in _STATE_KEPT:
        setattr(new, name, getattr(ap, name))
    return new


class Vehicle:
    """The commanded vehicle (module docstring). ``rebuild(cfg, schedule)``: a new autopilot of the
    same implementation (structural sets, and every set of a C build, disarmed)."""

    def __init__(self, ap, gcs: GcsConfig | None = None,
                 rebuild: Callable[[AutopilotConfig, Schedule], object] | None = None,
                 events: list | None = None) -> None:
        self.ap = ap
        self.gcs = gcs or GcsConfig()
        self.rebuild = rebuild
        self.events = events if events is not None else []
        self.armed = self.gcs.arm_at_start
        self.flight_mode = FlightMode.AUTO
        self.mission_t0 = 0.0
        self.mission_started = self.armed
        self._start_pending = False
        self.surface_reason = ""
        self.manual = (0.0, 0.0, 0.0)  # x, r, z of the last MANUAL_CONTROL, scaled -1..1
        self.pending: AutopilotConfig | None = None
        self._applied_t: float | None = None  # sim time of the last re-design
        self.last_t: float | None = None
        self.last_state: list[float] | None = None
        self.last_gamma = SAFE_GAMMA
        self.steps = 0
        self._mission = ap.schedule  # the mission while ALT_HOLD flies its own schedule
        g = self.gcs
        self.home = home_item(g.home_lat_deg, g.home_lon_deg, g.home_alt_m)
        try:
            self.mission_items, self.segment_seq = items_from_schedule(ap.schedule, self.home)
        except MissionError:  # a schedule not starting at 0: flown, not downloadable
            self.mission_items, self.segment_seq = [self.home], []
        self.has_mission = True
        self.waypoints: WaypointFlight | None = None
        self.last_tick: int | None = None  # the timeline tick of the last step
        self._next: tuple[int, float] | None = None  # (tick, t_s) of the next step
        self._unplaced: list[dict] = []  # command events waiting for the next step's tick
        self.failsafe_stepped = False  # the last step ended in the autopilot's failsafe

    # --- the autopilot's surface -----------------------------------------------------------
    def __getattr__(self, name: str):  # telemetry, config, schedule, nan_count, rate_hz, ...
        return getattr(self.__dict__["ap"], name)

    @property
    def mode(self) -> Mode:
        return self.ap.mode

    @property
    def failsafe_cause(self):
        return self.ap.failsafe_cause

    def enter_failsafe(self, cause) -> None:
        self.ap.enter_failsafe(cause)

    def clear_failsafe(self) -> None:
        self.ap.clear_failsafe()

    def reset(self) -> None:
        self.ap.reset()

    @property
    def python(self) -> bool:
        return isinstance(self.ap, Autopilot)

    @property
    def takes_set_points(self) -> bool:
        """The autopilot flies a one-segment schedule set per tick (module docstring)."""
        return self.python or bool(getattr(type(self.ap), "takes_set_points", False))

    @property
    def shown_mode(self) -> FlightMode:
        """The mode a ground station is shown: SURFACE in the autopilot's failsafe."""
        return FlightMode.SURFACE if self.ap.mode == Mode.FAILSAFE else self.flight_mode

    def mission_time(self, t_s: float | None = None) -> float:
        t = self.last_t if t_s is None else t_s
        return 0.0 if t is None else t - self.mission_t0

    # --- commands (the session checks and answers them) ------------------------------------
    def at_tick(self, tick: int, t_s: float) -> None:
        """The next step is ``tick`` at ``t_s`` (the run's timeline; module docstring)."""
        self._next = (int(tick), float(t_s))

    def _event(self, event: str, report: bool = False, **kw) -> None:
        """An event on the run's timeline (module docstring); ``report``: of the last step."""
        ev = {"tick": None, "t_s": None, "event": event, **kw}
        if report:
            ev["tick"], ev["t_s"] = self.last_tick or 0, self.last_t or 0.0
        elif self._next is not None:
            ev["tick"], ev["t_s"] = self._next
        else:
            self._unplaced.append(ev)
        self.events.append(ev)

    def report(self, event: str, of_last_step: bool = True, **kw) -> None:
        """An event of the session (an item reached, a failsafe text) on the timeline: of the
        last step, or (``of_last_step`` False) acting on the next."""
        self._event(event, report=of_last_step, **kw)

    def _place(self, t_s: float) -> int:
        """This step's tick (the caller's, or from the rate); the waiting events placed."""
        nxt = self._next
        if nxt is not None and nxt[1] == t_s:
            tick = nxt[0]
        else:
            tick = int(round(t_s * self.ap.rate_hz))
        self._next = (tick, t_s)  # during the step (step_values clears it)
        for ev in self._unplaced:
            ev["tick"], ev["t_s"] = tick, t_s
        self._unplaced = []
        self.last_tick = tick
        return tick

    def close_events(self) -> list[dict]:
        """The events, those no step acted on at the tick after the last (``flown`` False)."""
        tick = 0 if self.last_tick is None else self.last_tick + 1
        t = 0.0 if self.last_t is None else self.last_t + 1.0 / self.ap.rate_hz
        for ev in self._unplaced:
            ev.update(tick=tick, t_s=t, flown=False)
        self._unplaced = []
        return self.events

    def arm(self, armed: bool) -> None:
        if armed and not self.armed and self.flight_mode is FlightMode.AUTO \
                and not self.mission_started:
            self._start_pending = True
        self.armed = armed
        self._event("armed" if armed else "disarmed")

    def start_mission(self) -> None:
        self.flight_mode = FlightMode.AUTO
        self._start_pending = True
        self._event("mission start")

    def set_mode(self, mode: FlightMode, reason: str = "") -> None:
        if mode is FlightMode.ALT_HOLD and self.takes_set_points:
            self._hold_here()
        elif self.flight_mode is FlightMode.ALT_HOLD and self.takes_set_points:
            self.ap.schedule = self._mission
        if mode is FlightMode.SURFACE:
            self.surface_reason = reason
        if mode is FlightMode.MANUAL:
            self.manual = (0.0, 0.0, 0.0)
        self.flight_mode = mode
        self._event("mode", mode=mode.name, reason=reason)

    def _hold_here(self) -> None:
        st = self.last_state
        tm = self.ap.telemetry
        depth = st[2] if st and math.isfinite(st[2]) else tm.depth_ref
        psi = st[5] if st and math.isfinite(st[5]) else tm.psi_ref
        u = min(max(self._mission.at(self.mission_time()).u_d, 0.0), 3.0)
        depth = min(max(depth, -1.0), 100.0)
        self.ap.schedule = Schedule((Segment(-1e9, 1e9, u, depth, psi),))

    def change_speed(self, u_m_s: float) -> None:
        """DO_CHANGE_SPEED: every segment of the mission at ``u_m_s`` (Python controllers; a
        C build or the PIL target in a waypoint mission: its set point's speed)."""
        self._mission = Schedule(tuple(replace(s, u_m_s=u_m_s) for s in self._mission.segments))
        if self.waypoints is not None:
            self.waypoints.set_speed(u_m_s)
        if self.flight_mode is FlightMode.ALT_HOLD:
            self._hold_here()
        else:
            self.ap.schedule = self._mission
        self._event("speed", u_m_s=u_m_s)

    def set_mission(self, schedule: Schedule, items: list) -> None:
        """An uploaded mission: flown from the next tick (AUTO: at the current mission time)."""
        self._mission = schedule
        self.mission_items, self.segment_seq = list(items), segment_items(items)
        self.has_mission = True
        self.waypoints = None
        if not self.python:
            hold = self.ap.schedule
            self._rebuilt(self.ap.config, schedule)
            if self.flight_mode is FlightMode.ALT_HOLD and self.takes_set_points:
                self.ap.schedule = hold  # the hold goes on over the new build
        elif self.flight_mode is not FlightMode.ALT_HOLD:
            self.ap.schedule = schedule
        self._event("mission uploaded", segments=len(schedule.segments))

    def set_waypoints(self, mission: WaypointMission, items: list) -> None:
        """An uploaded waypoint mission (a set point per tick): flown from the next tick in AUTO,
        the first leg from where the vehicle is when it starts."""
        flight = WaypointFlight(mission, self.gcs)
        st = self.last_state
        psi = st[5] if st and math.isfinite(st[5]) else self.ap.telemetry.psi_ref
        self.waypoints = flight
        self._mission = flight.hold(psi)
        self.mission_items, self.segment_seq = list(items), list(mission.seqs)
        self.has_mission = True
        if self.flight_mode is not FlightMode.ALT_HOLD:
            self.ap.schedule = self._mission
        self._event("mission uploaded", waypoints=len(mission.points))

    def clear_mission(self) -> None:
        self.mission_items, self.segment_seq = [self.home], []
        self.has_mission = False
        self.waypoints = None
        self._event("mission cleared")

    def segment(self) -> int:
        """The index of the segment the mission clock is in (of a waypoint mission: the leg)."""
        if self.waypoints is not None:
            return self.waypoints.leg
        return self._mission.index(self.mission_time())

    def jump(self, segment: int) -> None:
        """MISSION_SET_CURRENT: the mission clock to the start of ``segment``."""
        if self.waypoints is not None:
            st = self.last_state
            x, y = (st[0], st[1]) if st else (0.0, 0.0)
            self.waypoints.jump(segment, x, y)
            self._event("mission current", segment=segment)
            return
        t = self.last_t or 0.0
        self.mission_t0 = t - self._mission.segments[segment].t0_s
        self._event("mission current", segment=segment)

    def set_manual(self, x: float, r: float, z: float) -> None:
        self.manual = (x, r, z)

    def configure(self, cfg: AutopilotConfig, gcs: GcsConfig | None = None) -> None:
        """Apply ``cfg`` at the next tick boundary (``gcs`` at once: no controller state)."""
        self.pending = cfg
        if gcs is not None:
            self.gcs = gcs

    # --- one tick ----------------------------------------------------------------------------
    def _rebuilt(self, cfg: AutopilotConfig, schedule: Schedule) -> None:
        """A new autopilot of the same implementation; the old one closed if it holds a
        resource (the PIL target's QEMU)."""
        old, self.ap = self.ap, self.rebuild(cfg, schedule)
        close = getattr(old, "close", None)
        if callable(close):
            close()

    def _apply_pending(self) -> None:
        cfg, self.pending = self.pending, None
        old = self.ap.config
        structural = ("design_model", "design_speed_m_s", "surge", "roll", "depth", "heading")
        if self.python and all(getattr(cfg, f) == getattr(old, f) for f in structural):
            self.ap = redesign(self.ap, cfg)
        elif self.rebuild is not None:
            hold = self.ap.schedule
            self._rebuilt(cfg, self._mission)
            if self.takes_set_points:
                self.ap.schedule = hold
        self._event("parameters applied")

    def step_values(self, t_s: float, st: list[float], measured=None):
        self._place(t_s)  # the step's tick first: "parameters applied" is at it
        if self.pending is not None and (self._applied_t is None or t_s < self._applied_t or
                                         t_s - self._applied_t >= APPLY_INTERVAL_S - 1e-9):
            self._applied_t = t_s
            self._apply_pending()
        if self._start_pending:
            self._start_pending = False
            self.mission_t0 = t_s
            self.mission_started = True
        self.last_t, self.last_state = t_s, st
        self.steps += 1
        ap, fm = self.ap, self.flight_mode
        if ap.mode == Mode.FAILSAFE:  # the autopilot's own: its safe setting, then surfacing
            ap.step_values(t_s - self.mission_t0, st, measured)
            out = self._surfacing()
        elif not self.armed:
            out = SAFE_GAMMA
        elif fm is FlightMode.AUTO or fm is FlightMode.ALT_HOLD:
            if fm is FlightMode.AUTO and self.waypoints is not None and self.mission_started:
                self._mission = ap.schedule = self.waypoints.step(st[0], st[1], ap.dt)
            out = ap.step_values(t_s - self.mission_t0, st, measured)
        elif fm is FlightMode.MANUAL:
            g = self.gcs
            x, r, z = self.manual
            fin = math.radians(g.manual_fin_max_deg)
            out = (x * g.manual_thrust_max_n, 0.0, z * fin, r * fin)
        else:  # SURFACE
            out = self._surfacing()
        self.last_gamma = out
        self.failsafe_stepped = self.ap.mode == Mode.FAILSAFE
        self._next = None  # a command after this step acts on the next one
        return out

    def _surfacing(self) -> tuple[float, float, float, float]:
        """FS_SURF_THR thrust, FS_SURF_PITCH stern plane, roll moment and rudder zero (the
        defaults: the autopilot's safe setting, bit for bit)."""
        g = self.gcs
        return (g.surface_thrust_n, 0.0, math.radians(g.surface_pitch_deg), 0.0)
