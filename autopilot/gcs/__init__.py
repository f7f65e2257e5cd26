"""The ground-station protocol of the autopilot, as pure code with time passed in (issue 9).

No socket here: :mod:`hil.gcs` owns the UDP endpoint and hands each received MAVLink message
to :class:`GcsSession`, which answers with messages and drives a :class:`Vehicle` (the
autopilot as a ground station commands it: arming, flight modes, manual control, parameter
sets at a tick boundary). Modules:

* :mod:`autopilot.gcs.modes`: the ArduSub mode numbering and the HEARTBEAT;
* :mod:`autopilot.gcs.settings`: the GCS's own parameters (``[gcs]`` scenario table);
* :mod:`autopilot.gcs.paramproto`: the parameter protocol over the parameter table;
* :mod:`autopilot.gcs.pdef`: the parameter metadata file (ArduPilot's apm.pdef.xml form);
* :mod:`autopilot.gcs.mission`: the mission protocol, a mission being the schedule;
* :mod:`autopilot.gcs.vehicle`: the commanded vehicle (modes, arming, pre-arm checks);
* :mod:`autopilot.gcs.telemetry`: the telemetry messages of one vehicle view;
* :mod:`autopilot.gcs.session`: message dispatch, commands, streams, failsafes, signing setup.
"""


import importlib

_HOMES = {"FlightMode": "modes", "heartbeat": "modes", "ParamServer": "paramproto",
          "GcsSession": "session", "GcsConfig": "settings", "parse_gcs": "settings",
          "Vehicle": "vehicle"}

__all__ = ["FlightMode", "GcsConfig", "GcsSession", "ParamServer", "Vehicle", "heartbeat",
           "parse_gcs"]


def __getattr__(name: str):
    """The names above load their module on first use (PEP 562): ``autopilot.gcs.settings``
    (the scenario's ``[gcs]`` table) is read by every run, the protocol and its MAVLink dialect
    only by a run with a ground station."""
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{home}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
