"""The message vocabulary of both links: the enums of the DBC's value tables, one frozen SI
dataclass per CAN frame, the MAVLink HIL link's own messages, and what a receiver makes of a
frame (:class:`DecodeStatus`, :class:`Decoded`). Pure data, no codec."""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import NamedTuple

__all__ = [
    "PROTOCOL_VERSION",
    "USABLE",
    "ActuatorState",
    "ApErrorFlags",
    "ApMode",
    "ApStatus",
    "Attitude",
    "BodyVelocity",
    "CanMessage",
    "DecodeStatus",
    "Decoded",
    "Depth",
    "FailsafeCause",
    "FinCommand",
    "FinFeedback",
    "FinStatus",
    "HilActuatorFeedback",
    "HilCommand",
    "HilNav",
    "HilState",
    "NavState",
    "NavStatus",
    "PlantSample",
    "PlantState",
    "Position",
    "Rates",
    "SimStatus",
    "ThrusterCommand",
    "ThrusterFeedback",
    "ThrusterStatus",
    "Tick",
    "tick_echo_of",
]

PROTOCOL_VERSION = 2  # the DBC's "ProtocolVersion" attribute and TORK_HIL_TICK.version


# --- enums: the DBC's VAL_ tables (checked against the DBC at load) -------------------------

class ApMode(enum.IntEnum):
    """AP_Status.Mode."""
    INIT = 0
    RUNNING = 1
    FAILSAFE = 2
    STOPPED = 3


class FailsafeCause(enum.IntEnum):
    """AP_Status.FailsafeCause."""
    NONE = 0
    SENSOR_TIMEOUT = 1
    SENSOR_INVALID = 2
    LOCKSTEP_LOST = 3
    NONFINITE = 4
    OVERRUN = 5
    DEPTH_LIMIT = 6         # envelope: sensed depth beyond FS_DEPTH_MAX
    PITCH_LIMIT = 7         # envelope: sensed |pitch| beyond FS_PITCH_MAX
    SPEED_LOW = 8           # envelope: surge below FS_SPEED_MIN while submerged
    SENSOR_IMPLAUSIBLE = 9  # a sensed value jumped faster than the vehicle can move
    DUPLICATE_SOURCE = 10   # a second talker: interleaved alive counters, forged ticks or ends


class ApErrorFlags(enum.IntFlag):
    """AP_Status.ErrorFlags bits (the DBC comment of the signal); bit 5 and bits 7..15 are
    reserved."""
    NONE = 0
    E2E_REJECT = 1 << 0
    NAV_STALE = 1 << 1
    FIN_MISMATCH = 1 << 2
    THR_MISMATCH = 1 << 3
    CMD_SATURATED = 1 << 4
    # 1 << 5 reserved (was PARAM_ERROR: no in-flight parameter check sets it)
    SENSOR_IMPLAUSIBLE = 1 << 6  # a sensed value jumped beyond the vehicle's physics


class ActuatorState(enum.IntEnum):
    """FIN_Status.State and THR_Status.State."""
    OK = 0
    TIMEOUT_NEUTRAL = 1  # commands stopped: fins to neutral, thrust to zero
    FAULT = 2


class NavState(enum.IntEnum):
    """NAV_Status.State."""
    OK = 0
    # 1 reserved (was INITIALIZING: the simulated navigation has no start-up phase)
    DEGRADED = 2  # some sensor kind could not be sent
    FAULT = 3  # none could


class PlantState(enum.IntEnum):
    """SIM_Status.State."""
    RUNNING = 0
    WAITING_LOCKSTEP = 1  # an answer timed out: the tick went out again
    # 2 reserved (was PAUSED: the plant does not pause)
    FAULT = 3  # the plant's state went non-finite


# --- the CAN frames, SI units and radians ------------------------------------------------------

_frozen = dataclass(frozen=True, slots=True)


@_frozen
class Tick:
    """SIM_Tick: lockstep tick ``tick`` (0..2^32-1) at ``sim_time_s`` (1 ms on the wire; the
    CAN frame carries the time's low 16 bits of ms, which :class:`protocol.can.CanLink` restores
    to the absolute time: :mod:`protocol.can.ticktime`)."""
    tick: int
    sim_time_s: float
    version: int = PROTOCOL_VERSION


@_frozen
class FinCommand:
    """AP_FinCmd: four fin angles, rad, each positive as its paired deflection (see mixer)."""
    upper_rudder_rad: float
    lower_rudder_rad: float
    port_stern_rad: float
    stbd_stern_rad: float


@_frozen
class FinFeedback:
    """FIN_Feedback: the four measured fin angles, rad, same signs as :class:`FinCommand`."""
    upper_rudder_rad: float
    lower_rudder_rad: float
    port_stern_rad: float
    stbd_stern_rad: float


@_frozen
class ThrusterCommand:
    """AP_ThrusterCmd: thrust N, torque N m, and the tick it answers (low 16 bits; 0 in RT)."""
    x_prop_n: float
    k_prop_nm: float
    tick_echo: int = 0


@_frozen
class ThrusterFeedback:
    """THR_Feedback: measured thrust N and torque N m."""
    x_prop_n: float
    k_prop_nm: float


@_frozen
class Attitude:
    """NAV_Attitude: Euler ZYX, rad; phi and psi are wrapped to [-pi, pi) on the wire."""
    phi_rad: float
    theta_rad: float
    psi_rad: float


@_frozen
class Rates:
    """NAV_Rates: body rates p, q, r, rad/s."""
    p_rad_s: float
    q_rad_s: float
    r_rad_s: float


@_frozen
class BodyVelocity:
    """NAV_Velocity: DVL body velocities u, v, w, m/s."""
    u_m_s: float
    v_m_s: float
    w_m_s: float


@_frozen
class Depth:
    """NAV_Depth: depth z, m, NED down positive."""
    depth_m: float


@_frozen
class Position:
    """NAV_Position: local NED north x and east y, m."""
    x_m: float
    y_m: float


@_frozen
class ApStatus:
    """AP_Status heartbeat. Counts saturate at 65535 at the sender (the codec does not clip)."""
    mode: ApMode
    failsafe_cause: FailsafeCause
    error_flags: int
    overrun_count: int


@_frozen
class FinStatus:
    """FIN_Status heartbeat."""
    state: ActuatorState
    rejected_e2e_count: int
    rejected_range_count: int


@_frozen
class ThrusterStatus:
    """THR_Status heartbeat."""
    state: ActuatorState
    rejected_e2e_count: int
    rejected_range_count: int


@_frozen
class NavStatus:
    """NAV_Status heartbeat with per-sensor validity."""
    state: NavState
    attitude_valid: bool
    rates_valid: bool
    velocity_valid: bool
    depth_valid: bool
    position_valid: bool


@_frozen
class SimStatus:
    """SIM_Status heartbeat of the plant."""
    state: PlantState
    lockstep_timeouts: int


CanMessage = (
    Tick | FinCommand | FinFeedback | ThrusterCommand | ThrusterFeedback | Attitude | Rates
    | BodyVelocity | Depth | Position | ApStatus | FinStatus | ThrusterStatus | NavStatus
    | SimStatus
)


def tick_echo_of(tick: int) -> int:
    """The ``TickEcho`` that answers tick ``tick``: its low 16 bits."""
    return tick & 0xFFFF


# --- the MAVLink HIL link's own messages ----------------------------------------------------------

@_frozen
class PlantSample:
    """Everything the plant publishes for one lockstep tick."""
    tick: Tick
    attitude: Attitude
    rates: Rates
    velocity: BodyVelocity
    depth: Depth
    position: Position


@_frozen
class HilState:
    """HIL_STATE_QUATERNION as received: attitude and body rates at ``sim_time_s``."""
    sim_time_s: float
    attitude: Attitude
    rates: Rates


@_frozen
class HilNav:
    """TORK_HIL_NAV as received."""
    tick: int
    sim_time_s: float
    velocity: BodyVelocity
    depth: Depth
    position: Position


@_frozen
class HilCommand:
    """HIL_ACTUATOR_CONTROLS: the answer to the tick at ``sim_time_s``, SI units."""
    sim_time_s: float
    x_prop_n: float
    k_prop_nm: float
    delta_s_rad: float
    delta_r_rad: float
    lockstep: bool = True


@_frozen
class HilActuatorFeedback:
    """TORK_HIL_ACTUATOR_FEEDBACK: measured fins and thruster at tick ``tick``."""
    tick: int
    sim_time_s: float
    fins: FinFeedback
    thruster: ThrusterFeedback


# --- decode results (both links) ---------------------------------------------------------------

class DecodeStatus(enum.Enum):
    """What a receiver made of one frame. Only OK means "use it and count it as fresh"."""
    OK = "ok"
    WRONG_LENGTH = "wrong_length"          # DLC is not 8
    BAD_CRC = "bad_crc"                    # E2E CRC mismatch (corruption or wrong data ID)
    REPEATED_COUNTER = "repeated_counter"  # same alive counter as the last good frame
    COUNTER_JUMP = "counter_jump"          # frames lost (delta not 1); receiver resynchronises
    UNKNOWN_ID = "unknown_id"              # not a TORK frame (or an extended id)
    OUT_OF_RANGE = "out_of_range"          # a raw value outside the DBC min/max or enum table
    UNDEFINED_BITS = "undefined_bits"      # a bit no signal defines is set

    # members are singletons and compare by identity: hash them so too (Enum's own __hash__
    # hashes the name in Python, a measurable cost for the receivers' per-frame counts)
    __hash__ = object.__hash__


class Decoded(NamedTuple):
    """One decoded frame or packet. ``message`` is None unless the payload passed CRC and range
    checks; ``counter`` is the alive counter (CAN) or sequence number (MAVLink) whenever the
    CRC passed. (A named tuple, not a dataclass: receivers make one per frame, and a tuple is
    made in half the time.)"""
    status: DecodeStatus
    message: object | None
    counter: int | None

    @property
    def ok(self) -> bool:
        return self.status is DecodeStatus.OK


#: statuses whose message is good to use: OK, and COUNTER_JUMP (frames were lost before it)
USABLE = (DecodeStatus.OK, DecodeStatus.COUNTER_JUMP)
