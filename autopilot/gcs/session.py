"""One vehicle's ground-station session: each received MAVLink message answered, the vehicle
commanded, the streams sent when due, the failsafes a ground station drives. Pure: every call
takes the caller's clock (``now_s``, wall time: a ground station lives in it); the endpoint
(:mod:`hil.gcs`) owns the sockets and packs what this returns.

Answers (to the sender unless said): HEARTBEAT of a GCS (its time, for the GCS-loss failsafe);
PARAM_REQUEST_LIST / READ / SET (:mod:`autopilot.gcs.paramproto`; an accepted set's
PARAM_VALUE to every GCS); COMMAND_LONG and COMMAND_INT with COMMAND_ACK (arm/disarm with
pre-arm checks, DO_SET_MODE, MISSION_START, DO_CHANGE_SPEED, REQUEST_MESSAGE,
SET_MESSAGE_INTERVAL, REQUEST_AUTOPILOT_CAPABILITIES, DO_FLIGHTTERMINATION and
NAV_RETURN_TO_LAUNCH = surface/abort; anything else MAV_RESULT_UNSUPPORTED; DO_CHANGE_SPEED on
a C build or the PIL target only in a waypoint mission, whose set point is per tick: their
schedule missions are built into the params); SET_MODE;
MANUAL_CONTROL (MANUAL only); PING and TIMESYNC; SETUP_SIGNING (the key for the endpoint).
A command or set addressed to another system is ignored (counted). A refusal is a
COMMAND_ACK with MAV_RESULT_DENIED and a STATUSTEXT naming the reason, as ArduSub does
("PreArm: ..."). MISSION_* messages go to :mod:`autopilot.gcs.mission`.

Pre-arm checks: the autopilot not in its failsafe, the sensor frames fresh (the caller says),
the parameters valid (the table re-checks the configuration in force), the mission valid (a
schedule whose end is ahead of the mission clock). Force-arm (param2 = 21196) skips them.

Failsafes driven here: the pilot-input timeout (MANUAL without MANUAL_CONTROL for
FS_PILOT_TMO: SURFACE) and the GCS loss (armed in MANUAL or ALT_HOLD with no GCS heartbeat for
FS_GCS_TIMEOUT: FS_GCS_ACTION). The autopilot's own failsafe is shown, on every link, as mode
SURFACE, MAV_STATE_CRITICAL and a STATUSTEXT with its cause; any other change of mode, arming
or the autopilot's state is a STATUSTEXT too ("AUTO armed, autopilot RUNNING").
"""

from __future__ import annotations

import math
from collections import Counter

from autopilot.config import parse_autopilot
from autopilot.gcs import telemetry
from autopilot.gcs.mission import MissionServer
from autopilot.gcs.modes import NAMES, FlightMode, heartbeat
from autopilot.gcs.paramproto import ParamServer, _nest, decimal32
from autopilot.gcs.vehicle import Vehicle
from autopilot.params import ConfigError, values
from protocol.errors import ProtocolError
from protocol.generated import mavlink_tork as mavlink
from protocol.messages import ApMode

__all__ = ["DEFAULT_INTERVALS_S", "FORCE_ARM", "GcsSession"]

FORCE_ARM = 21196  # MAV_CMD_COMPONENT_ARM_DISARM param2: skip the pre-arm checks
M = mavlink
#: stream -> default interval (s); HIL_SET = ATTITUDE, LOCAL_POSITION_NED, SCALED_PRESSURE,
#: SERVO_OUTPUT_RAW (as the HIL link's ground-station set)
DEFAULT_INTERVALS_S = {"HEARTBEAT": 1.0, "SYS_STATUS": 1.0, "GLOBAL_POSITION_INT": 0.2,
                       "VFR_HUD": 0.25, "MISSION_CURRENT": 1.0, "NAMED_VALUE_FLOAT": 0.5,
                       "HIL_SET": 0.1}
STREAM_OF_ID = {M.MAVLINK_MSG_ID_HEARTBEAT: "HEARTBEAT", M.MAVLINK_MSG_ID_SYS_STATUS: "SYS_STATUS",
                M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: "GLOBAL_POSITION_INT",
                M.MAVLINK_MSG_ID_VFR_HUD: "VFR_HUD",
                M.MAVLINK_MSG_ID_MISSION_CURRENT: "MISSION_CURRENT",
                M.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT: "NAMED_VALUE_FLOAT",
                M.MAVLINK_MSG_ID_ATTITUDE: "HIL_SET",
                M.MAVLINK_MSG_ID_LOCAL_POSITION_NED: "HIL_SET",
                M.MAVLINK_MSG_ID_SCALED_PRESSURE: "HIL_SET",
                M.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: "HIL_SET"}
_GCS_DRIVEN = (FlightMode.MANUAL, FlightMode.ALT_HOLD)


class GcsSession:
    """The session of one vehicle with any number of ground stations (module docstring)."""

    def __init__(self, vehicle: Vehicle, params: ParamServer, sysid: int = 1,
                 compid: int = 1) -> None:
        self.vehicle = vehicle
        self.params = params
        self.sysid = sysid
        self.mav = mavlink.MAVLink(None, sysid, compid)
        self.intervals = dict(DEFAULT_INTERVALS_S)
        self.due = dict.fromkeys(self.intervals, -math.inf)
        self.last_gcs_heartbeat: float | None = None
        self.last_manual: float | None = None
        self.counts: Counter = Counter()
        self.sensors_fresh = True
        self._shown: tuple | None = None
        self._out: list = []  # to every GCS, sent at the next poll
        self.missions = MissionServer()
        self.signing: tuple[bytes | None, int] | None = None  # (key, initial timestamp)
        self.signing_changed = False

    # --- helpers --------------------------------------------------------------------------
    def text(self, text: str, severity: int = M.MAV_SEVERITY_INFO):
        clean = "".join(c if 32 <= ord(c) < 127 else "?" for c in text)[:50]
        return self.mav.statustext_encode(severity, clean.encode("ascii"))

    def _failsafe_text(self, text: str, report: bool):
        """A CRITICAL STATUSTEXT to every GCS, on the run's timeline too (``report``: at the
        last step, which flew it; else at the next step, which will: autopilot.gcs.vehicle)."""
        self.vehicle.report("statustext", report, text=text, severity="CRITICAL")
        return self.text(text, M.MAV_SEVERITY_CRITICAL)

    def heartbeat(self, finished: bool = False):
        v = self.vehicle
        return heartbeat(v.shown_mode, v.armed and not finished,
                         v.mode == ApMode.FAILSAFE, finished)

    def _ack(self, msg, command: int, result: int, reason: str = "") -> list:
        out = [(True, self.mav.command_ack_encode(command, result, 0, 0, msg.get_srcSystem(),
                                                  msg.get_srcComponent()))]
        if reason:
            out.append((True, self.text(reason, M.MAV_SEVERITY_WARNING)))
        if result != M.MAV_RESULT_ACCEPTED:
            self.counts["refused"] += 1
        return out

    def _for_us(self, target: int) -> bool:
        if target in (0, self.sysid):
            return True
        self.counts["not_for_us"] += 1
        return False

    # --- received messages ----------------------------------------------------------------
    def handle(self, msg, now_s: float) -> list[tuple[bool, object]]:
        """The answers to ``msg``: (to the sender only?, message); never raises on content."""
        kind = msg.get_type()
        self.counts[kind] += 1
        try:
            return self._handle(kind, msg, now_s)
        except (AttributeError, TypeError, ValueError, OverflowError, UnicodeError, IndexError,
                KeyError, ProtocolError, ConfigError) as exc:
            self.counts["errors"] += 1
            return [(True, self.text(f"bad {kind}: {type(exc).__name__}",
                                     M.MAV_SEVERITY_WARNING))]

    def _handle(self, kind: str, msg, now_s: float) -> list:
        if kind == "HEARTBEAT":
            if msg.type == M.MAV_TYPE_GCS:
                self.last_gcs_heartbeat = now_s
            return []
        if kind == "PARAM_REQUEST_LIST":
            return [(True, m) for m in self.params.all()] if self._for_us(
                msg.target_system) else []
        if kind == "PARAM_REQUEST_READ":
            if not self._for_us(msg.target_system):
                return []
            return [(True, m) for m in self.params.read(_id(msg.param_id), msg.param_index)]
        if kind == "PARAM_SET":
            return self._param_set(msg) if self._for_us(msg.target_system) else []
        if kind in ("COMMAND_LONG", "COMMAND_INT"):
            if not self._for_us(msg.target_system):
                return []
            if kind == "COMMAND_LONG":
                p = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6,
                     msg.param7)
            else:
                p = (msg.param1, msg.param2, msg.param3, msg.param4, msg.x, msg.y, msg.z)
            return self._command(msg, msg.command, p, now_s)
        if kind == "SETUP_SIGNING":
            return self._setup_signing(msg) if self._for_us(msg.target_system) else []
        if kind.startswith("MISSION_"):
            if not self._for_us(getattr(msg, "target_system", self.sysid)):
                return []
            return self.missions.handle(kind, msg, now_s, self.vehicle)
        if kind == "SET_MODE":
            if not self._for_us(msg.target_system):
                return []
            ok, reason = self._set_mode(int(msg.custom_mode), now_s)
            return [] if ok else [(True, self.text(reason, M.MAV_SEVERITY_WARNING))]
        if kind == "MANUAL_CONTROL":
            if self._for_us(msg.target) and self.vehicle.flight_mode is FlightMode.MANUAL:
                self.last_manual = now_s
                self.vehicle.set_manual(_unit(msg.x / 1000.0), _unit(msg.r / 1000.0),
                                        _unit((msg.z - 500) / 500.0))
            return []
        if kind == "PING":
            if msg.target_system == 0:
                return [(True, self.mav.ping_encode(msg.time_usec, msg.seq,
                                                    msg.get_srcSystem(),
                                                    msg.get_srcComponent()))]
            return []
        if kind == "TIMESYNC":
            if msg.tc1 == 0:
                return [(True, self.mav.timesync_encode(int(now_s * 1e9), msg.ts1))]
            return []
        return []

    def _setup_signing(self, msg) -> list:
        """SETUP_SIGNING: the key (all zero: signing off) and the initial timestamp, for the
        endpoint to install (once signing is on, only a message signed with the key in force
        gets here: the parser refuses the rest)."""
        key = bytes(msg.secret_key)
        if len(key) != 32:
            raise ValueError("secret_key must be 32 bytes")
        self.signing = (None if not any(key) else key, int(msg.initial_timestamp))
        self.signing_changed = True
        return [(True, self.text("Signing " + ("on" if any(key) else "off")))]

    def _param_set(self, msg) -> list:
        res = self.params.set(_id(msg.param_id), float(msg.param_value), self.vehicle.armed)
        out = [(res.config is None, m) for m in res.replies]
        if res.config is not None:
            self.vehicle.configure(res.config, res.gcs)
        if res.text:
            sev = M.MAV_SEVERITY_WARNING if res.config is None else M.MAV_SEVERITY_INFO
            out.append((True, self.text(res.text, sev)))
        return out

    def prearm(self) -> str:
        """The first failed pre-arm check (module docstring), or ""."""
        v = self.vehicle
        if v.mode == ApMode.FAILSAFE:
            return f"PreArm: failsafe {v.failsafe_cause.name}"
        if not self.sensors_fresh:
            return "PreArm: sensors not fresh"
        try:
            parse_autopilot(_nest(values(v.config))[0])
        except ConfigError as exc:
            return f"PreArm: params {exc}"
        if not v.has_mission:
            return "PreArm: no mission"
        if v.mission_started and v.mission_time() >= v._mission.t_end_s:
            return "PreArm: mission complete"
        return ""

    def _set_mode(self, custom: int, now_s: float) -> tuple[bool, str]:
        v = self.vehicle
        try:
            mode = FlightMode(custom)
        except ValueError:
            return False, f"mode {NAMES.get(custom, custom)} not supported"
        if v.mode == ApMode.FAILSAFE and mode is not FlightMode.SURFACE:
            return False, f"failsafe {v.failsafe_cause.name}: mode locked"
        if mode is FlightMode.ALT_HOLD and not v.takes_set_points:
            return False, "ALT_HOLD: no set point input"
        if mode in _GCS_DRIVEN:
            self.last_manual = now_s
            if self.last_gcs_heartbeat is None:
                self.last_gcs_heartbeat = now_s
        if mode is not v.flight_mode:
            v.set_mode(mode, "gcs")
        return True, ""

    def _command(self, msg, cmd: int, p: tuple, now_s: float) -> list:
        v = self.vehicle
        ok, denied = M.MAV_RESULT_ACCEPTED, M.MAV_RESULT_DENIED
        if cmd == M.MAV_CMD_COMPONENT_ARM_DISARM:
            if p[0] >= 0.5:
                reason = "" if int(p[1]) == FORCE_ARM else self.prearm()
                if reason:
                    return self._ack(msg, cmd, denied, reason)
                v.arm(True)
            else:
                v.arm(False)
            return self._ack(msg, cmd, ok)
        if cmd == M.MAV_CMD_DO_SET_MODE:
            good, reason = self._set_mode(int(p[1]), now_s)
            return self._ack(msg, cmd, ok if good else denied, reason)
        if cmd == M.MAV_CMD_MISSION_START:
            if v.mode == ApMode.FAILSAFE:
                return self._ack(msg, cmd, denied, "failsafe: no mission start")
            v.start_mission()
            return self._ack(msg, cmd, ok)
        if cmd == M.MAV_CMD_DO_CHANGE_SPEED:
            if not v.python and v.waypoints is None:  # a C build's schedule is built in
                return self._ack(msg, cmd, M.MAV_RESULT_UNSUPPORTED,
                                 "speed: a waypoint mission on this build")
            if not (math.isfinite(p[1]) and 0.0 <= p[1] <= 3.0):
                return self._ack(msg, cmd, denied, "speed must be in 0..3 m/s")
            v.change_speed(decimal32(p[1]))
            return self._ack(msg, cmd, ok)
        if cmd in (M.MAV_CMD_DO_FLIGHTTERMINATION, M.MAV_CMD_NAV_RETURN_TO_LAUNCH):
            if cmd == M.MAV_CMD_DO_FLIGHTTERMINATION and p[0] < 0.5:
                return self._ack(msg, cmd, ok)
            v.set_mode(FlightMode.SURFACE, "abort")
            return self._ack(msg, cmd, ok, "abort: surfacing")
        if cmd in (M.MAV_CMD_REQUEST_MESSAGE, M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES):
            msg_id = M.MAVLINK_MSG_ID_AUTOPILOT_VERSION if \
                cmd == M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES else int(p[0])
            got = self.one(msg_id)
            if got is None:
                return self._ack(msg, cmd, M.MAV_RESULT_UNSUPPORTED)
            return self._ack(msg, cmd, ok) + [(True, m) for m in got]
        if cmd == M.MAV_CMD_DO_SET_MISSION_CURRENT:
            got = self.missions.set_current(int(p[0]), v)
            return self._ack(msg, cmd, ok if got else denied) + got
        if cmd == M.MAV_CMD_SET_MESSAGE_INTERVAL:
            name = STREAM_OF_ID.get(int(p[0]))
            if name is None or not math.isfinite(p[1]):
                return self._ack(msg, cmd, M.MAV_RESULT_UNSUPPORTED)
            us = p[1]
            self.intervals[name] = (math.inf if us < 0 else DEFAULT_INTERVALS_S[name]
                                    if us == 0 else max(us * 1e-6, 0.01))
            self.due[name] = now_s if math.isfinite(self.intervals[name]) else math.inf
            return self._ack(msg, cmd, ok)
        return self._ack(msg, cmd, M.MAV_RESULT_UNSUPPORTED)

    def one(self, msg_id: int) -> list | None:
        """REQUEST_MESSAGE: the message(s) of ``msg_id`` now, or None when not served."""
        if msg_id == M.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            return [telemetry.autopilot_version(self.sysid)]
        if msg_id == M.MAVLINK_MSG_ID_HEARTBEAT:
            return [self.heartbeat()]
        name = STREAM_OF_ID.get(msg_id)
        if name is None:
            return None
        got = telemetry.messages(name, self.mav, self.vehicle, self.sensors_fresh)
        return [m for m in got if m.get_msgId() == msg_id] if name == "HIL_SET" else got

    # --- the clock ------------------------------------------------------------------------
    def poll(self, now_s: float, sensors_fresh: bool = True) -> list:
        """What goes to every GCS now: mode and failsafe changes, the failsafes this session
        drives, and the streams that are due."""
        v = self.vehicle
        self.sensors_fresh = sensors_fresh
        out, self._out = self._out, []
        g = v.gcs
        if v.armed and v.flight_mode is FlightMode.MANUAL and self.last_manual is not None \
                and now_s - self.last_manual > g.pilot_timeout_s:
            v.set_mode(FlightMode.SURFACE, "pilot input lost")
            out.append(self._failsafe_text("Failsafe: pilot input lost", report=False))
        if g.gcs_loss_s > 0 and v.armed and v.flight_mode in _GCS_DRIVEN \
                and self.last_gcs_heartbeat is not None \
                and now_s - self.last_gcs_heartbeat > g.gcs_loss_s:
            if g.gcs_loss_action == "disarm":
                v.arm(False)
            else:
                v.set_mode(FlightMode.SURFACE, "gcs lost")
            out.append(self._failsafe_text(f"Failsafe: GCS lost, {g.gcs_loss_action}",
                                           report=False))
        reached = self.missions.reached(v)
        for m in reached:
            v.report("mission item reached", seq=int(m.seq))
        out += self.missions.poll(now_s) + reached
        self.params.flush(now_s)
        shown = (v.shown_mode, v.armed, v.failsafe_cause, v.mode)
        if shown != self._shown:
            if v.mode == ApMode.FAILSAFE and (self._shown is None or self._shown[2] !=
                                              v.failsafe_cause):
                out.append(self._failsafe_text(f"Failsafe: {v.failsafe_cause.name}",
                                               report=v.failsafe_stepped))
            elif v.mode != ApMode.INIT:
                out.append(self.text(f"{v.shown_mode.name} {'armed' if v.armed else 'disarmed'}"
                                     f", autopilot {ApMode(v.mode).name}"))
            self._shown = shown
            self.due["HEARTBEAT"] = now_s
        for name, interval in self.intervals.items():
            if now_s >= self.due[name]:
                self.due[name] = now_s + interval if self.due[name] == -math.inf or \
                    now_s - self.due[name] > interval else self.due[name] + interval
                if name == "HEARTBEAT":
                    out.append(self.heartbeat())
                else:
                    out += telemetry.messages(name, self.mav, v, sensors_fresh)
        return out

    def final(self, text: str = "Mission complete") -> list:
        """The last messages of a run: a STATUSTEXT and a HEARTBEAT in the final state (and
        the parameters set since the last save written)."""
        self.params.flush()
        return [self.text(text), self.heartbeat(finished=True)]


def _id(raw) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", "replace")
    return str(raw).split("\0", 1)[0]


def _unit(x: float) -> float:
    return min(1.0, max(-1.0, x)) if math.isfinite(x) else 0.0
