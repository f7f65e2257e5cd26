"""The kind table: one row per thing the links carry (the five sensor kinds, the tick, the
commands, the actuator feedback and the heartbeats), naming its CAN frame, its MAVLink
messages, the entries of the 12-state or of the 4 inputs it carries, its fields and its fault
component. Nodes, the fault injector and the C header generator read this one table.

    from protocol import kinds
    k = kinds.kind("depth")            # by name, DBC frame name, fault component or type
    k.frame, k.frame_id, k.component   # "NAV_Depth", 0x103, "nav_depth"
    k.message_type, k.fields, k.state  # Depth, ("depth_m",), (2,)
    k.mavlink, k.mavlink_ids           # ("TORK_HIL_NAV",), (47801,)
    k.from_state(x), k.write_state(x, msg)
    kinds.SENSORS, kinds.COMPONENTS, kinds.sensor_messages(x), kinds.components_of_mavlink(ids)

Names, frames and message types are declared here; ids, cycle times and senders are read
from the DBC (``k.info``) and the MAVLink dialect when asked, so they are not copied.
"""

from __future__ import annotations

import enum
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, fields

from protocol.geometry import wrap_pi
from protocol.messages import (
    ApStatus,
    Attitude,
    BodyVelocity,
    Depth,
    FinCommand,
    FinFeedback,
    FinStatus,
    NavStatus,
    Position,
    Rates,
    SimStatus,
    ThrusterCommand,
    ThrusterFeedback,
    ThrusterStatus,
    Tick,
)

__all__ = ["COMPONENTS", "INPUT_NAMES", "KINDS", "SENSORS", "SENSOR_NAMES", "STATE_NAMES", "Kind",
           "Role", "components_of_mavlink", "kind", "sensor_messages"]

#: the plant's state vector (plant_server.model's order): NED position, Euler ZYX, body
#: velocities, body rates; SI units and radians
STATE_NAMES = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
#: the input vector gamma of (3.72): thrust N, roll moment N m, stern plane and rudder rad
INPUT_NAMES = ("x_prop", "k_prop", "delta_s", "delta_r")


class Role(enum.Enum):
    """What a kind is for in the loop."""
    SENSOR = "sensor"      # plant -> autopilot, a part of the state
    TICK = "tick"          # plant -> autopilot, closes a tick (lockstep)
    COMMAND = "command"    # autopilot -> plant
    FEEDBACK = "feedback"  # plant -> autopilot, measured actuators
    STATUS = "status"      # heartbeats of every node


@dataclass(frozen=True)
class Kind:
    """One row of the table.

    ``state``: the indices into :data:`STATE_NAMES` of the message's fields, in field order
    (sensor kinds only). ``inputs``: the indices into :data:`INPUT_NAMES` the frame carries
    (commands and feedback; the four fins carry delta_s and delta_r through the mixer).
    ``wrap``: fields wrapped to [-pi, pi) when the message is built from the state.
    ``mavlink``: the MAVLink messages of the HIL link that carry it (empty: CAN only)."""
    name: str
    role: Role
    frame: str
    message_type: type
    mavlink: tuple[str, ...] = ()
    state: tuple[int, ...] = ()
    inputs: tuple[int, ...] = ()
    wrap: tuple[str, ...] = ()

    @property
    def fields(self) -> tuple[str, ...]:
        """The message dataclass's fields, in order."""
        return tuple(f.name for f in fields(self.message_type))

    @property
    def component(self) -> str:
        """The fault component (``hil.faults``): the DBC frame name in lower case."""
        return self.frame.lower()

    @property
    def info(self):
        """The DBC's :class:`protocol.can.dbc.FrameInfo` of the frame (loads the DBC once)."""
        from protocol.can.codec import default_codec

        return default_codec().info(self.frame)

    @property
    def frame_id(self) -> int:
        return self.info.frame_id

    @property
    def side(self) -> str:
        """``"autopilot"`` for the frames the AP node sends, else ``"plant"`` (in HIL the
        plant plays NAV, FIN, THR and SIM)."""
        return "autopilot" if self.info.sender == "AP" else "plant"

    @property
    def mavlink_ids(self) -> tuple[int, ...]:
        """The message ids of :attr:`mavlink` in the generated dialect."""
        from protocol.generated import mavlink_tork

        return tuple(getattr(mavlink_tork, f"MAVLINK_MSG_ID_{n}") for n in self.mavlink)

    def values(self, msg: object) -> tuple:
        """The field values of ``msg``, in field order."""
        return tuple(getattr(msg, f) for f in self.fields)

    def from_state(self, x: Sequence[float]) -> object:
        """The sensor message of state ``x`` (12 values): the fields at :attr:`state`."""
        if not self.state:
            raise ValueError(f"{self.name} carries no state entries")
        vals = [x[i] for i in self.state]
        for f in self.wrap:
            i = self.fields.index(f)
            vals[i] = wrap_pi(vals[i])
        return self.message_type(*vals)

    def write_state(self, x: list[float], msg: object) -> None:
        """Put the fields of sensor message ``msg`` into ``x`` at :attr:`state`."""
        for i, f in zip(self.state, self.fields, strict=True):
            x[i] = getattr(msg, f)


_S, _T, _C, _F, _ST = Role.SENSOR, Role.TICK, Role.COMMAND, Role.FEEDBACK, Role.STATUS
_HSQ, _NAV = ("HIL_STATE_QUATERNION",), ("TORK_HIL_NAV",)
_FB, _CTL = ("TORK_HIL_ACTUATOR_FEEDBACK",), ("HIL_ACTUATOR_CONTROLS",)

#: every frame of the bus, one row each: sensors, tick, feedback, commands, heartbeats
KINDS: tuple[Kind, ...] = (
    Kind("attitude", _S, "NAV_Attitude", Attitude, _HSQ, state=(3, 4, 5), wrap=("psi_rad",)),
    Kind("rates", _S, "NAV_Rates", Rates, _HSQ, state=(9, 10, 11)),
    Kind("velocity", _S, "NAV_Velocity", BodyVelocity, _NAV, state=(6, 7, 8)),
    Kind("depth", _S, "NAV_Depth", Depth, _NAV, state=(2,)),
    Kind("position", _S, "NAV_Position", Position, _NAV, state=(0, 1)),
    Kind("tick", _T, "SIM_Tick", Tick, ("TORK_HIL_TICK",)),
    Kind("fin_feedback", _F, "FIN_Feedback", FinFeedback, _FB, inputs=(2, 3)),
    Kind("thruster_feedback", _F, "THR_Feedback", ThrusterFeedback, _FB, inputs=(0, 1)),
    Kind("fin_command", _C, "AP_FinCmd", FinCommand, _CTL, inputs=(2, 3)),
    Kind("thruster_command", _C, "AP_ThrusterCmd", ThrusterCommand, _CTL, inputs=(0, 1)),
    Kind("ap_status", _ST, "AP_Status", ApStatus, ("TORK_AP_STATUS",)),
    Kind("fin_status", _ST, "FIN_Status", FinStatus),
    Kind("thruster_status", _ST, "THR_Status", ThrusterStatus),
    Kind("nav_status", _ST, "NAV_Status", NavStatus),
    Kind("sim_status", _ST, "SIM_Status", SimStatus),
)

#: the five sensor kinds, in table order
SENSORS: tuple[Kind, ...] = tuple(k for k in KINDS if k.role is Role.SENSOR)
SENSOR_NAMES: tuple[str, ...] = tuple(k.name for k in SENSORS)
#: the fault components, in table order (hil.faults seeds its faults by this order)
COMPONENTS: tuple[str, ...] = tuple(k.component for k in KINDS)

_INDEX: dict[object, Kind] = {}
for _k in KINDS:
    for _key in (_k.name, _k.frame, _k.component, _k.message_type):
        if _INDEX.setdefault(_key, _k) is not _k:
            raise AssertionError(f"kind table: {_key!r} names two kinds")


def kind(key: str | type) -> Kind:
    """The row of a kind name, DBC frame name, fault component or message type."""
    try:
        return _INDEX[key]
    except (KeyError, TypeError):
        raise KeyError(f"no kind {key!r}") from None


def sensor_messages(x: Sequence[float]) -> dict[str, object]:
    """The five sensor messages of state ``x``, by kind name, in table order."""
    return {k.name: k.from_state(x) for k in SENSORS}


def components_of_mavlink(ids: Iterable[int]) -> tuple[str, ...]:
    """The fault components carried by MAVLink messages ``ids`` (e.g. a datagram's, from
    ``protocol.mavlink.framing.message_ids``), in table order."""
    wanted = set(ids)
    return tuple(k.component for k in KINDS if wanted.intersection(k.mavlink_ids))
