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

__all__ = ["DEFAULT_URL", "GcsEndpoint", "add_gcs_arguments", "attach", "attach_saved",
           "gcs_urls", "open_gcs", "parse_url", "seed"]
