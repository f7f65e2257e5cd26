"""The ground-station endpoint: MAVLink 2 over UDP for QGroundControl, MAVProxy and scripts
(issue 9). The protocol is :mod:`autopilot.gcs` (pure); this package owns the sockets.

The names below load their module on first use (PEP 562), so that ``hil.gcs.args`` (the
flags) costs a process nothing when it flies without a ground station."""

import importlib

_HOMES = {
    "DEFAULT_URL": "args", "add_gcs_arguments": "args",
    "GcsEndpoint": "endpoint", "attach": "endpoint", "attach_saved": "endpoint",
    "gcs_urls": "endpoint", "open_gcs": "endpoint", "parse_url": "endpoint", "seed": "endpoint",
    "Polled": "runs", "inproc_autopilot": "runs", "process_args": "runs",
}

__all__ = ["DEFAULT_URL", "GcsEndpoint", "Polled", "add_gcs_arguments", "attach",
           "attach_saved", "gcs_urls", "inproc_autopilot", "open_gcs", "parse_url",
           "process_args", "seed"]


def __getattr__(name: str):
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{home}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
