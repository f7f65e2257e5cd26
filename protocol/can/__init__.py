"""The TORK CAN bus: its DBC (``tork.dbc``), the codec (binding table, load-time checks,
reference path, generated fast path), E2E protection and counters, golden frames, bus load
and the link adapter. See protocol/README.md section 1."""

from protocol.can.codec import TorkCanCodec, default_codec, quantize
from protocol.can.counters import E2EReceiver, E2ESender
from protocol.can.dbc import DBC_PATH, FrameInfo
from protocol.can.link import CanLink

__all__ = ["DBC_PATH", "CanLink", "E2EReceiver", "E2ESender", "FrameInfo", "TorkCanCodec",
           "default_codec", "quantize"]
