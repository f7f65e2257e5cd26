"""The layout table of the HIL link's six MAVLink messages: for each, the dialect class (its
struct format, field order, array lengths and CRC_EXTRA, checked at import against the wire
order the code is written for), the dataclass it carries, and how an unpacked payload becomes
that dataclass (:data:`LAYOUT`); plus the same conversion from a pymavlink message, the
reference path (:func:`from_mavlink`). Decoding raises ValueError for invalid content."""

from __future__ import annotations

import math
import struct
from collections.abc import Callable
from dataclasses import dataclass

from protocol.errors import DefinitionError
from protocol.generated import mavlink_tork as mavlink
from protocol.geometry import quaternion_to_euler
from protocol.messages import (
    ApMode,
    ApStatus,
    Attitude,
    BodyVelocity,
    Depth,
    FailsafeCause,
    FinFeedback,
    HilActuatorFeedback,
    HilCommand,
    HilNav,
    HilState,
    Position,
    Rates,
    ThrusterFeedback,
    Tick,
)

__all__ = ["CONTROL_SCALE", "DECODERS", "HIL_MODE", "LAYOUT", "LOCKSTEP", "W_AP_STATUS",
           "W_CONTROLS",
           "W_FEEDBACK", "W_NAV", "W_STATE", "W_TICK", "Wire", "from_mavlink", "wire"]

LOCKSTEP = mavlink.HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP
HIL_MODE = mavlink.MAV_MODE_FLAG_HIL_ENABLED | mavlink.MAV_MODE_FLAG_SAFETY_ARMED
QUAT_NORM_TOL = 1e-3
#: HIL_ACTUATOR_CONTROLS controls[0..3] are normalized to -1..1 (the MAVLink spec): X_prop,
#: K_prop, delta_s, delta_r over these full scales, the CAN wire's ranges (tork.dbc XProp
#: +-64 N, KProp +-6.5 N m, the fins +-40 deg; SERVO_OUTPUT_RAW's full scale too), so that any
#: command the CAN link carries fits. protocol/README.md, "MAVLink".
CONTROL_SCALE = (64.0, 6.5, math.radians(40.0), math.radians(40.0))
_SX, _SK, _SS, _SR = CONTROL_SCALE


@dataclass(frozen=True)
class Wire:
    """One message of the link as the dialect defines it."""
    msg_id: int
    crc_extra: bytes  # the CRC_EXTRA byte, as bytes for the CRC
    struct: struct.Struct
    header_id: tuple[int, int]  # (msg_id & 0xFFFF, msg_id >> 16), as the header packs it


def wire(cls: type, layout: tuple[tuple[str, int], ...]) -> Wire:
    """The :class:`Wire` of dialect class ``cls``, whose wire order of (field, array length)
    must be ``layout`` (the order the pack and unpack code of this package is written in)."""
    got = tuple(zip(cls.ordered_fieldnames, cls.lengths, strict=True))
    if got != layout:
        raise DefinitionError(f"{cls.msgname}: wire layout {got} != {layout} of mavlink_codec")
    if (not cls.unpacker.format.startswith("<")
            or len(cls.unpacker.unpack(bytes(cls.unpacker.size))) != sum(n for _, n in layout)):
        raise DefinitionError(f"{cls.msgname}: unexpected struct {cls.unpacker.format}")
    return Wire(cls.id, bytes([cls.crc_extra]), cls.unpacker, (cls.id & 0xFFFF, cls.id >> 16))


W_STATE = wire(mavlink.MAVLink_hil_state_quaternion_message, (
    ("time_usec", 1), ("attitude_quaternion", 4), ("rollspeed", 1), ("pitchspeed", 1),
    ("yawspeed", 1), ("lat", 1), ("lon", 1), ("alt", 1), ("vx", 1), ("vy", 1), ("vz", 1),
    ("ind_airspeed", 1), ("true_airspeed", 1), ("xacc", 1), ("yacc", 1), ("zacc", 1)))
W_NAV = wire(mavlink.MAVLink_tork_hil_nav_message, (
    ("time_usec", 1), ("tick", 1), ("u", 1), ("v", 1), ("w", 1), ("depth", 1), ("x", 1),
    ("y", 1)))
W_TICK = wire(mavlink.MAVLink_tork_hil_tick_message, (
    ("time_usec", 1), ("tick", 1), ("version", 1)))
W_FEEDBACK = wire(mavlink.MAVLink_tork_hil_actuator_feedback_message, (
    ("time_usec", 1), ("tick", 1), ("fin_angles", 4), ("x_prop", 1), ("k_prop", 1)))
W_CONTROLS = wire(mavlink.MAVLink_hil_actuator_controls_message, (
    ("time_usec", 1), ("flags", 1), ("controls", 16), ("mode", 1)))
W_AP_STATUS = wire(mavlink.MAVLink_tork_ap_status_message, (
    ("error_flags", 1), ("overrun_count", 1), ("mode", 1), ("failsafe_cause", 1)))


# --- unpacked payload (fields in wire order) -> dataclass, exactly as from_mavlink -------------

def _nonfinite() -> ValueError:
    return ValueError("non-finite field")


def _dec_state(t: tuple) -> HilState:
    _, w, x, y, z, p, q, r = t[:8]
    if (w - w) + (x - x) + (y - y) + (z - z) + (p - p) + (q - q) + (r - r) != 0.0:
        raise _nonfinite()  # (v - v) is 0.0 for every finite float, NaN otherwise
    if abs(math.sqrt(w * w + x * x + y * y + z * z) - 1.0) > QUAT_NORM_TOL:
        raise ValueError("quaternion is not of unit norm")
    phi, theta, psi = quaternion_to_euler((w, x, y, z))
    return HilState(t[0] / 1e6, Attitude(phi, theta, psi), Rates(p, q, r))


def _dec_nav(t: tuple) -> HilNav:
    time_usec, tick, u, v, w, depth, x, y = t
    if (u - u) + (v - v) + (w - w) + (depth - depth) + (x - x) + (y - y) != 0.0:
        raise _nonfinite()
    return HilNav(tick, time_usec / 1e6, BodyVelocity(u, v, w), Depth(depth), Position(x, y))


def _dec_tick(t: tuple) -> Tick:
    time_usec, tick, version = t
    return Tick(tick, time_usec / 1e6, version)


def _dec_feedback(t: tuple) -> HilActuatorFeedback:
    time_usec, tick, f0, f1, f2, f3, x, k = t
    if (f0 - f0) + (f1 - f1) + (f2 - f2) + (f3 - f3) + (x - x) + (k - k) != 0.0:
        raise _nonfinite()
    return HilActuatorFeedback(tick, time_usec / 1e6, FinFeedback(f0, f1, f2, f3),
                               ThrusterFeedback(x, k))


def _dec_controls(t: tuple) -> HilCommand:
    c = t[2:18]
    for v in c:
        if v - v != 0.0:
            raise _nonfinite()
    flags = t[1]
    if any(c[4:]) or flags & ~LOCKSTEP:
        raise ValueError("unused controls or flags set")
    x, k, s, r = c[:4]
    if not (-1.0 <= x <= 1.0 and -1.0 <= k <= 1.0 and -1.0 <= s <= 1.0 and -1.0 <= r <= 1.0):
        raise ValueError("controls beyond -1..1")
    return HilCommand(t[0] / 1e6, x * _SX, k * _SK, s * _SS, r * _SR,
                      lockstep=bool(flags & LOCKSTEP))


def _dec_ap_status(t: tuple) -> ApStatus:
    error_flags, overrun_count, mode, failsafe_cause = t
    return ApStatus(ApMode(mode), FailsafeCause(failsafe_cause), error_flags, overrun_count)


#: message name -> (wire, dataclass, unpacked payload -> dataclass); the one table of the link
LAYOUT: dict[str, tuple[Wire, type, Callable[[tuple], object]]] = {
    "HIL_STATE_QUATERNION": (W_STATE, HilState, _dec_state),
    "TORK_HIL_NAV": (W_NAV, HilNav, _dec_nav),
    "TORK_HIL_TICK": (W_TICK, Tick, _dec_tick),
    "TORK_HIL_ACTUATOR_FEEDBACK": (W_FEEDBACK, HilActuatorFeedback, _dec_feedback),
    "HIL_ACTUATOR_CONTROLS": (W_CONTROLS, HilCommand, _dec_controls),
    "TORK_AP_STATUS": (W_AP_STATUS, ApStatus, _dec_ap_status),
}
#: message id -> (wire, unpacked payload -> dataclass): the decoder's fast path
DECODERS = {w.msg_id: (w, fn) for w, _, fn in LAYOUT.values()}


# --- the reference path: a pymavlink message -> dataclass --------------------------------------

def _check_finite(*values: float) -> None:
    if not all(math.isfinite(v) for v in values):
        raise ValueError("non-finite field")


def from_mavlink(m: mavlink.MAVLink_message) -> object | None:
    """The dataclass of a received HIL-link message; ValueError for invalid content."""
    mid = m.get_msgId()
    if mid == mavlink.MAVLINK_MSG_ID_HIL_STATE_QUATERNION:
        q = tuple(float(v) for v in m.attitude_quaternion)
        _check_finite(*q, m.rollspeed, m.pitchspeed, m.yawspeed)
        if abs(math.sqrt(sum(v * v for v in q)) - 1.0) > QUAT_NORM_TOL:
            raise ValueError("quaternion is not of unit norm")
        phi, theta, psi = quaternion_to_euler(q)  # type: ignore[arg-type]
        return HilState(m.time_usec / 1e6, Attitude(phi, theta, psi),
                        Rates(float(m.rollspeed), float(m.pitchspeed), float(m.yawspeed)))
    if mid == mavlink.MAVLINK_MSG_ID_TORK_HIL_NAV:
        _check_finite(m.u, m.v, m.w, m.depth, m.x, m.y)
        return HilNav(int(m.tick), m.time_usec / 1e6,
                      BodyVelocity(float(m.u), float(m.v), float(m.w)), Depth(float(m.depth)),
                      Position(float(m.x), float(m.y)))
    if mid == mavlink.MAVLINK_MSG_ID_TORK_HIL_TICK:
        return Tick(int(m.tick), m.time_usec / 1e6, int(m.version))
    if mid == mavlink.MAVLINK_MSG_ID_HIL_ACTUATOR_CONTROLS:
        c = [float(v) for v in m.controls]
        _check_finite(*c)
        if any(c[4:]) or m.flags & ~LOCKSTEP:
            raise ValueError("unused controls or flags set")
        if not all(-1.0 <= v <= 1.0 for v in c[:4]):
            raise ValueError("controls beyond -1..1")
        return HilCommand(m.time_usec / 1e6, *(v * s for v, s in zip(c, CONTROL_SCALE)),
                          lockstep=bool(m.flags & LOCKSTEP))
    if mid == mavlink.MAVLINK_MSG_ID_TORK_HIL_ACTUATOR_FEEDBACK:
        f = [float(v) for v in m.fin_angles]
        _check_finite(*f, m.x_prop, m.k_prop)
        return HilActuatorFeedback(int(m.tick), m.time_usec / 1e6, FinFeedback(*f),
                                   ThrusterFeedback(float(m.x_prop), float(m.k_prop)))
    if mid == mavlink.MAVLINK_MSG_ID_TORK_AP_STATUS:
        return ApStatus(ApMode(m.mode), FailsafeCause(m.failsafe_cause), int(m.error_flags),
                        int(m.overrun_count))
    return None
