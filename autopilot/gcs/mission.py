"""The MAVLink mission protocol (upload, download, clear, current, reached) and what a mission
is here: the scenario's reference schedule, item for item.

A mission is a list of MISSION_ITEM_INT (ArduPilot's convention: item 0 is the home
position, a MAV_CMD_NAV_WAYPOINT in MAV_FRAME_GLOBAL). Each schedule segment
[t0, t1) with speed u, depth z and heading psi is, after the items that change what it holds:

* MAV_CMD_DO_CHANGE_SPEED (param1 0 = speed through the water, param2 = u m/s), when u changes;
* MAV_CMD_CONDITION_YAW (param1 = psi in degrees, signed as in the scenario; param4 0 =
  absolute), when psi changes;
* MAV_CMD_NAV_LOITER_TIME (param1 = t1 - t0 in s; MAV_FRAME_LOCAL_NED, z = the depth, down
  positive): hold depth and heading for that long — the "heading/depth setpoint segment" and
  "loiter at depth" items of an AUV are the same item.

The first segment starts at t = 0 (the mission clock). Numbers are float32 on the wire and read
back as the shortest decimal float32 rounds to, so a schedule written by hand (Table 7.2)
uploads and downloads bit for bit: the schedule flown from an uploaded mission is the
scenario's. A mission with NAV_WAYPOINT items after the home is a waypoint mission instead
(:mod:`autopilot.gcs.waypoints`: line-of-sight guidance; the C builds take its set point per
tick through ``ap_set_reference``, the PIL target through its SET_REFERENCE frame, an
autopilot without ``takes_set_points`` refuses it with a STATUSTEXT). Other items
(return-to-launch, ...) are refused with MAV_MISSION_UNSUPPORTED.

Transfers (:class:`MissionServer`): an upload (MISSION_COUNT, then MISSION_REQUEST_INT for each
item, MISSION_ACK at the end) is accepted only as a whole: an item out of sequence is asked for
again, an item that does not map onto a schedule ends it with its MAV_MISSION_RESULT, a
partner silent for ``timeout_s`` is asked again up to ``retries`` times, then the transfer is
dropped. A download answers MISSION_REQUEST_LIST with MISSION_COUNT and every
MISSION_REQUEST(_INT) with its item.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.gcs.paramproto import decimal32
from autopilot.gcs.waypoints import is_waypoint_mission, waypoints_from_items
from autopilot.reference import Schedule, ScheduleError, Segment
from protocol.generated import mavlink_tork as M

__all__ = ["Item", "MissionError", "MissionServer", "items_from_schedule", "qgc_wpl",
           "schedule_from_items", "segment_items"]


@dataclass(frozen=True)
class Item:
    """One mission item as MISSION_ITEM_INT carries it (x, y int32; the rest float32)."""
    command: int
    frame: int
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: int = 0
    y: int = 0
    z: float = 0.0


class MissionError(ValueError):
    """An item that does not map onto a schedule; ``result`` is its MAV_MISSION_RESULT."""

    def __init__(self, text: str, result: int = M.MAV_MISSION_UNSUPPORTED) -> None:
        super().__init__(text)
        self.result = result


def home_item(lat_deg: float, lon_deg: float, alt_m: float) -> Item:
    return Item(M.MAV_CMD_NAV_WAYPOINT, M.MAV_FRAME_GLOBAL, x=round(lat_deg * 1e7),
                y=round(lon_deg * 1e7), z=alt_m)


def items_from_schedule(schedule: Schedule, home: Item) -> tuple[list[Item], list[int]]:
    """The mission of ``schedule`` and, per segment, the index of its NAV_LOITER_TIME item."""
    segs = schedule.segments
    if segs[0].t0_s != 0.0:
        raise MissionError("a mission starts at t = 0", M.MAV_MISSION_ERROR)
    items, index = [home], []
    u = psi = None
    for s in segs:
        if s.u_m_s != u:
            items.append(Item(M.MAV_CMD_DO_CHANGE_SPEED, M.MAV_FRAME_MISSION, 0.0, s.u_m_s, -1.0))
            u = s.u_m_s
        if s.heading_rad != psi:
            items.append(Item(M.MAV_CMD_CONDITION_YAW, M.MAV_FRAME_MISSION,
                              decimal32(math.degrees(s.heading_rad))))
            psi = s.heading_rad
        index.append(len(items))
        items.append(Item(M.MAV_CMD_NAV_LOITER_TIME, M.MAV_FRAME_LOCAL_NED, s.t1_s - s.t0_s,
                          z=s.depth_m))
    return items, index


def qgc_wpl(items: list[Item]) -> str:
    """The mission as a QGC WPL 110 file (MAVProxy's ``wp load``, QGroundControl's plain
    format): x, y in degrees for a global frame."""
    lines = ["QGC WPL 110"]
    for i, it in enumerate(items):
        glob = it.frame in (M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_INT,
                            M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
        x, y = (it.x / 1e7, it.y / 1e7) if glob else (it.x / 1e4, it.y / 1e4)
        lines.append("\t".join(str(v) for v in (i, int(i == 0), it.frame, it.command, it.param1,
                                                it.param2, it.param3, it.param4, x, y, it.z,
                                                1)))
    return "\n".join(lines) + "\n"


def segment_items(items: list[Item]) -> list[int]:
    """Per segment, the index of its NAV_LOITER_TIME item."""
    return [i for i, it in enumerate(items) if it.command == M.MAV_CMD_NAV_LOITER_TIME]


def schedule_from_items(items: list[Item]) -> Schedule:
    """The schedule of a mission (module docstring); MissionError names the first bad item."""
    segs = []
    u = psi = None
    t = 0.0
    for i, it in enumerate(items):
        vals = (it.param1, it.param2, it.param3, it.param4, it.z)
        if not all(map(math.isfinite, vals)):
            raise MissionError(f"item {i}: non-finite value", M.MAV_MISSION_ERROR)
        if i == 0 and it.command == M.MAV_CMD_NAV_WAYPOINT:
            continue  # the home position
        if it.command == M.MAV_CMD_DO_CHANGE_SPEED:
            u = decimal32(it.param2)
        elif it.command == M.MAV_CMD_CONDITION_YAW:
            if it.param4 != 0:
                raise MissionError(f"item {i}: CONDITION_YAW must be absolute (param4 0)")
            psi = math.radians(decimal32(it.param1))
        elif it.command == M.MAV_CMD_NAV_LOITER_TIME:
            if it.frame != M.MAV_FRAME_LOCAL_NED:
                raise MissionError(f"item {i}: LOITER_TIME takes MAV_FRAME_LOCAL_NED",
                                   M.MAV_MISSION_UNSUPPORTED_FRAME)
            if u is None or psi is None:
                raise MissionError(f"item {i}: speed and heading first", M.MAV_MISSION_ERROR)
            dur = decimal32(it.param1)
            if dur <= 0.0:
                raise MissionError(f"item {i}: a segment lasts > 0 s", M.MAV_MISSION_INVALID_PARAM1)
            segs.append(Segment(t, t + dur, u, decimal32(it.z), psi))
            t += dur
        else:
            raise MissionError(f"item {i}: command {it.command} not flown")
    if not segs:
        raise MissionError("no LOITER_TIME segment", M.MAV_MISSION_ERROR)
    try:
        return Schedule(tuple(segs))
    except ScheduleError as exc:
        raise MissionError(str(exc), M.MAV_MISSION_ERROR) from None


def item_message(seq: int, it: Item, current: int, target: tuple[int, int]):
    return M.MAVLink_mission_item_int_message(target[0], target[1], seq, it.frame, it.command,
                                              int(seq == current), 1, it.param1, it.param2,
                                              it.param3, it.param4, it.x, it.y, it.z, 0)


def item_of(msg) -> Item:
    """The Item of a MISSION_ITEM_INT (or a MISSION_ITEM: x, y as floats, scaled as
    MISSION_ITEM_INT's: degrees * 1e7 in a global frame, m * 1e4 in a local one)."""
    x, y = msg.x, msg.y
    if msg.get_type() == "MISSION_ITEM":
        scale = 1e4 if msg.frame == M.MAV_FRAME_LOCAL_NED else 1e7
        x, y = round(x * scale), round(y * scale)
    return Item(int(msg.command), int(msg.frame), float(msg.param1), float(msg.param2),
                float(msg.param3), float(msg.param4), int(x), int(y), float(msg.z))


class MissionServer:
    """Upload and download of one vehicle's mission (module docstring)."""

    def __init__(self, timeout_s: float = 1.5, retries: int = 5) -> None:
        self.timeout_s, self.retries = timeout_s, retries
        self.upload: dict | None = None  # partner, count, items, last_s, tries
        self.counts = {"uploads": 0, "refused": 0, "dropped": 0}
        self._seg: int | None = None

    def begin_upload(self, partner: tuple[int, int], count: int, now_s: float) -> list:
        if not 0 < count <= 1000:
            self.counts["refused"] += 1
            return [M.MAVLink_mission_ack_message(*partner, M.MAV_MISSION_NO_SPACE
                                                  if count > 0 else M.MAV_MISSION_ERROR, 0)]
        self.upload = {"partner": partner, "count": count, "items": [], "last_s": now_s,
                       "tries": 0}
        return [M.MAVLink_mission_request_int_message(*partner, 0, 0)]

    def item(self, msg, now_s: float) -> tuple[list, list[Item] | None]:
        """An item of the upload: (replies, the whole mission when it is complete)."""
        up = self.upload
        if up is None:
            return [], None
        partner = up["partner"]
        seq = len(up["items"])
        if msg.seq != seq:  # out of sequence: ask again for the one expected
            return [M.MAVLink_mission_request_int_message(*partner, seq, 0)], None
        up["items"].append(item_of(msg))
        up["last_s"], up["tries"] = now_s, 0
        if len(up["items"]) < up["count"]:
            return [M.MAVLink_mission_request_int_message(*partner, seq + 1, 0)], None
        self.upload = None
        return [], up["items"]

    def ack(self, partner: tuple[int, int], result: int):
        self.counts["uploads" if result == M.MAV_MISSION_ACCEPTED else "refused"] += 1
        return M.MAVLink_mission_ack_message(*partner, result, 0)

    def handle(self, kind: str, msg, now_s: float, v) -> list[tuple[bool, object]]:
        """A MISSION_* message for vehicle ``v`` (:class:`autopilot.gcs.Vehicle`): the
        answers, (to the sender only?, message)."""
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        if getattr(msg, "mission_type", 0) != M.MAV_MISSION_TYPE_MISSION:
            return [(True, self.ack(partner, M.MAV_MISSION_UNSUPPORTED))]
        if kind == "MISSION_COUNT":
            if v.armed and not v.python:
                return [(True, self.ack(partner, M.MAV_MISSION_DENIED))]
            return [(True, m) for m in self.begin_upload(partner, msg.count, now_s)]
        if kind in ("MISSION_ITEM_INT", "MISSION_ITEM"):
            replies, items = self.item(msg, now_s)
            out = [(True, m) for m in replies]
            if items is not None:
                try:
                    if not is_waypoint_mission(items):
                        v.set_mission(schedule_from_items(items), items)
                    elif not v.takes_set_points:
                        raise MissionError("waypoints: no set point input")
                    else:
                        v.set_waypoints(waypoints_from_items(items, v.gcs), items)
                except MissionError as exc:
                    text = M.MAVLink_statustext_message(M.MAV_SEVERITY_WARNING,
                                                        f"Mission: {exc}"[:50].encode(), 0, 0)
                    return out + [(True, self.ack(partner, exc.result)), (True, text)]
                out.append((True, self.ack(partner, M.MAV_MISSION_ACCEPTED)))
            return out
        if kind == "MISSION_REQUEST_LIST":
            return [(True, M.MAVLink_mission_count_message(*partner, len(v.mission_items), 0))]
        if kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            if not 0 <= msg.seq < len(v.mission_items):
                return [(True, self.ack(partner, M.MAV_MISSION_INVALID_SEQUENCE))]
            seg = v.segment()
            current = v.segment_seq[seg] if seg < len(v.segment_seq) else 0
            return [(True, item_message(msg.seq, v.mission_items[msg.seq], current, partner))]
        if kind == "MISSION_CLEAR_ALL":
            if v.armed:
                return [(True, self.ack(partner, M.MAV_MISSION_DENIED))]
            v.clear_mission()
            return [(True, self.ack(partner, M.MAV_MISSION_ACCEPTED))]
        if kind == "MISSION_SET_CURRENT":
            return self.set_current(msg.seq, v)
        return []  # MISSION_ACK of a download, MISSION_CURRENT, ...

    def set_current(self, seq: int, v) -> list:
        """Jump to the segment of item ``seq`` (its LOITER_TIME, or the next one's)."""
        later = [i for i, s in enumerate(v.segment_seq) if s >= seq]
        if not later or seq < 0:
            return []
        v.jump(later[0])
        n = len(v.mission_items)
        return [(False, M.MAVLink_mission_current_message(v.segment_seq[later[0]], n, 0, 0))]

    def reached(self, v) -> list:
        """MISSION_ITEM_REACHED for each segment the mission clock has left since the last
        call (the last one when the mission time passes its end)."""
        if not v.mission_started or not v.segment_seq or not v.has_mission:
            self._seg = None
            return []
        seg = v.segment()
        done = seg + 1 if v.mission_time() >= v._mission.t_end_s else seg
        prev = self._seg
        self._seg = done
        if prev is None or done <= prev:
            return []
        return [M.MAVLink_mission_item_reached_message(v.segment_seq[i])
                for i in range(prev, min(done, len(v.segment_seq)))]

    def poll(self, now_s: float) -> list:
        """Ask a silent partner again; give up after ``retries``."""
        up = self.upload
        if up is None or now_s - up["last_s"] < self.timeout_s:
            return []
        if up["tries"] >= self.retries:
            self.upload = None
            self.counts["dropped"] += 1
            return []
        up["tries"] += 1
        up["last_s"] = now_s
        return [M.MAVLink_mission_request_int_message(*up["partner"], len(up["items"]), 0)]
