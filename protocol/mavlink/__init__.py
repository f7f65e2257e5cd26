"""The MAVLink 2 HIL link (dialect ``tork.xml``, which includes the vendored ``common.xml``;
generated module ``protocol.generated.mavlink_tork``): framing and the packet walker, the
layout table of the link's messages, encoder and decoder (pymavlink as the reference path),
ground-station messages, sample assembly and the link adapter. See protocol/README.md section 2."""

from protocol.mavlink.assembler import (
    SampleAssembler,
    quantize,
    quantize_command,
    quantize_sample,
)
from protocol.mavlink.decoder import MavlinkDecoder
from protocol.mavlink.encoder import MavlinkEncoder
from protocol.mavlink.framing import AUTOPILOT_ID, PLANT_ID, message_ids
from protocol.mavlink.link import MavlinkLink

__all__ = ["AUTOPILOT_ID", "PLANT_ID", "MavlinkDecoder", "MavlinkEncoder", "MavlinkLink",
           "SampleAssembler", "message_ids", "quantize", "quantize_command", "quantize_sample"]
