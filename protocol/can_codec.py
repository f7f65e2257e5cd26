"""Compatibility face of the CAN side, as it was before protocol/ was split by job: re-exports
only (messages from :mod:`protocol.messages`, the codec and E2E counters from
:mod:`protocol.can`). New code imports from those modules."""

from protocol.can.codec import TorkCanCodec, default_codec, quantize
from protocol.can.counters import E2EReceiver, E2ESender
from protocol.can.dbc import DBC_PATH, FrameInfo
from protocol.errors import DefinitionError, ProtocolError
from protocol.messages import (
    PROTOCOL_VERSION,
    ActuatorState,
    ApErrorFlags,
    ApMode,
    ApStatus,
    Attitude,
    BodyVelocity,
    CanMessage,
    Decoded,
    DecodeStatus,
    Depth,
    FailsafeCause,
    FinCommand,
    FinFeedback,
    FinStatus,
    NavState,
    NavStatus,
    PlantState,
    Position,
    Rates,
    SimStatus,
    ThrusterCommand,
    ThrusterFeedback,
    ThrusterStatus,
    Tick,
    tick_echo_of,
)
from protocol.numbers import round_half_away

__all__ = [
    "DBC_PATH", "PROTOCOL_VERSION", "ActuatorState", "ApErrorFlags", "ApMode", "ApStatus",
    "Attitude", "BodyVelocity", "CanMessage", "DecodeStatus", "Decoded", "DefinitionError",
    "Depth", "E2EReceiver", "E2ESender", "FailsafeCause", "FinCommand", "FinFeedback",
    "FinStatus", "FrameInfo", "NavState", "NavStatus", "PlantState", "Position",
    "ProtocolError", "Rates", "SimStatus", "ThrusterCommand", "ThrusterFeedback",
    "ThrusterStatus", "Tick", "TorkCanCodec", "default_codec", "quantize", "round_half_away",
    "tick_echo_of",
]
