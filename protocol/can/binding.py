"""The binding table of the CAN codec: for each message dataclass, which DBC signal carries each
of its fields and how the value converts (SI as is, rad <-> deg, rad <-> deg wrapped, int, enum,
bool). Which frame carries which dataclass is the kind table's (:mod:`protocol.kinds`)."""

from __future__ import annotations

import enum
from dataclasses import dataclass

from protocol import messages as m

__all__ = ["BINDINGS", "Bind", "Conversion"]


class Conversion(enum.Enum):
    """How a dataclass field becomes its signal's physical value."""
    SI = "si"            # python value == DBC physical value (units s, N, N.m, m, m/s)
    DEG = "deg"          # python rad <-> DBC deg
    DEG_WRAP = "wrap"    # python rad <-> DBC deg, raw wrapped into [min, max] (a full turn)
    SI_WRAP = "si_wrap"  # SI, raw wrapped into [min, max]: only the low bits travel (SimTime)
    INT = "int"          # python int == raw
    ENUM = "enum"        # python IntEnum == raw
    BOOL = "bool"        # python bool == raw 0/1


@dataclass(frozen=True)
class Bind:
    """Field ``field`` of the dataclass is DBC signal ``signal``, converted by ``conversion``."""
    field: str
    signal: str
    conversion: Conversion
    enum_type: type[enum.IntEnum] | None = None


_S, _D, _W, _I, _B = (Conversion.SI, Conversion.DEG, Conversion.DEG_WRAP, Conversion.INT,
                      Conversion.BOOL)
_SW = Conversion.SI_WRAP


def _E(field: str, signal: str, enum_type: type[enum.IntEnum]) -> Bind:
    return Bind(field, signal, Conversion.ENUM, enum_type)


_FINS = (
    Bind("upper_rudder_rad", "UpperRudder", _D),
    Bind("lower_rudder_rad", "LowerRudder", _D),
    Bind("port_stern_rad", "PortStern", _D),
    Bind("stbd_stern_rad", "StbdStern", _D),
)
_ACTUATOR_STATUS = (
    _E("state", "State", m.ActuatorState),
    Bind("rejected_e2e_count", "RejectedE2ECount", _I),
    Bind("rejected_range_count", "RejectedRangeCount", _I),
)

#: the binds of every CAN message type, in the dataclass's field order (checked at load)
BINDINGS: dict[type, tuple[Bind, ...]] = {
    m.Tick: (
        Bind("tick", "TickCounter", _I),
        Bind("sim_time_s", "SimTime", _SW),  # low 16 bits of ms: protocol.can.ticktime
        Bind("version", "ProtocolVersion", _I),
    ),
    m.FinCommand: _FINS,
    m.ThrusterCommand: (
        Bind("x_prop_n", "XProp", _S),
        Bind("k_prop_nm", "KProp", _S),
        Bind("tick_echo", "TickEcho", _I),
    ),
    m.Attitude: (
        Bind("phi_rad", "Phi", _W),
        Bind("theta_rad", "Theta", _D),
        Bind("psi_rad", "Psi", _W),
    ),
    m.Rates: (Bind("p_rad_s", "P", _D), Bind("q_rad_s", "Q", _D), Bind("r_rad_s", "R", _D)),
    m.BodyVelocity: (Bind("u_m_s", "U", _S), Bind("v_m_s", "V", _S), Bind("w_m_s", "W", _S)),
    m.Depth: (Bind("depth_m", "Depth", _S),),
    m.Position: (Bind("x_m", "X", _S), Bind("y_m", "Y", _S)),
    m.FinFeedback: _FINS,
    m.ThrusterFeedback: (Bind("x_prop_n", "XProp", _S), Bind("k_prop_nm", "KProp", _S)),
    m.ApStatus: (
        _E("mode", "Mode", m.ApMode),
        _E("failsafe_cause", "FailsafeCause", m.FailsafeCause),
        Bind("error_flags", "ErrorFlags", _I),
        Bind("overrun_count", "OverrunCount", _I),
    ),
    m.FinStatus: _ACTUATOR_STATUS,
    m.ThrusterStatus: _ACTUATOR_STATUS,
    m.NavStatus: (
        _E("state", "State", m.NavState),
        Bind("attitude_valid", "AttitudeValid", _B),
        Bind("rates_valid", "RatesValid", _B),
        Bind("velocity_valid", "VelocityValid", _B),
        Bind("depth_valid", "DepthValid", _B),
        Bind("position_valid", "PositionValid", _B),
    ),
    m.SimStatus: (
        _E("state", "State", m.PlantState),
        Bind("lockstep_timeouts", "LockstepTimeouts", _I),
    ),
}
