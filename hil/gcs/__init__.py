"""The ground-station endpoint: MAVLink 2 over UDP for QGroundControl, MAVProxy and scripts
(issue 9). The protocol is :mod:`autopilot.gcs` (pure); this package owns the sockets."""

from hil.gcs.endpoint import (
    DEFAULT_URL,
    GcsEndpoint,
    add_gcs_arguments,
    attach,
    attach_saved,
    gcs_urls,
    open_gcs,
    parse_url,
    seed,
)
from hil.gcs.runs import Polled, inproc_autopilot, process_args

__all__ = ["DEFAULT_URL", "GcsEndpoint", "Polled", "add_gcs_arguments", "attach",
           "attach_saved", "gcs_urls", "inproc_autopilot", "open_gcs", "parse_url",
           "process_args", "seed"]
