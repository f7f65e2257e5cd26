"""Compatibility face of the MAVLink side, as it was before protocol/ was split by job:
re-exports only (from :mod:`protocol.mavlink`, :mod:`protocol.messages`,
:mod:`protocol.geometry`). New code imports from those modules."""

from protocol.errors import ProtocolError
from protocol.generated import mavlink_tork as mavlink
from protocol.geometry import body_to_ned, euler_to_quaternion, quaternion_to_euler
from protocol.mavlink.assembler import (
    SampleAssembler,
    quantize,
    quantize_command,
    quantize_sample,
)
from protocol.mavlink.decoder import MavlinkDecoder
from protocol.mavlink.encoder import MavlinkEncoder
from protocol.mavlink.framing import AUTOPILOT_ID, PLANT_ID, message_ids
from protocol.mavlink.gcs import (
    FIN_PWM_FULL_SCALE_RAD,
    G_M_S2,
    P_ATM_PA,
    RHO_WATER_KG_M3,
    THRUSTER_PWM_FULL_SCALE_N,
    fin_pwm_us,
    pressure_pa,
    thruster_pwm_us,
)
from protocol.messages import (
    USABLE,
    DecodeStatus,
    HilActuatorFeedback,
    HilCommand,
    HilNav,
    HilState,
    PlantSample,
)
from protocol.numbers import round_half_away

__all__ = [
    "AUTOPILOT_ID", "FIN_PWM_FULL_SCALE_RAD", "G_M_S2", "P_ATM_PA", "PLANT_ID",
    "RHO_WATER_KG_M3", "THRUSTER_PWM_FULL_SCALE_N", "USABLE", "DecodeStatus",
    "HilActuatorFeedback", "HilCommand", "HilNav", "HilState", "MavlinkDecoder",
    "MavlinkEncoder", "PlantSample", "ProtocolError", "SampleAssembler", "body_to_ned",
    "euler_to_quaternion", "fin_pwm_us", "mavlink", "message_ids", "pressure_pa", "quantize",
    "quantize_command", "quantize_sample", "quaternion_to_euler", "round_half_away",
    "thruster_pwm_us",
]
