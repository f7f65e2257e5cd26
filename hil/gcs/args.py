"""The ground-station flags of ``autopilot`` and ``hil run`` (``--gcs``, ``--gcs-port``,
``--gcs-key``, ``--gcs-params``), apart from the endpoint (:mod:`hil.gcs.endpoint`) so that a
process builds its parser without loading pymavlink and the MAVLink dialect."""

from __future__ import annotations

import argparse

__all__ = ["DEFAULT_URL", "add_gcs_arguments", "udp_port"]

DEFAULT_URL = "udpout:127.0.0.1:14550"


def udp_port(text: str) -> int:
    """argparse type: a UDP port number 1..65535 (:func:`hil.transports.mavlink_udp.udp_port`,
    imported when a port is given: that module loads the MAVLink dialect)."""
    from hil.transports.mavlink_udp import udp_port as parse

    return parse(text)


def add_gcs_arguments(ap: argparse.ArgumentParser) -> None:
    """``--gcs URL`` (repeatable), ``--gcs-port`` (= udpout:127.0.0.1:PORT), ``--gcs-params``."""
    ap.add_argument("--gcs", action="append", default=[], metavar="URL",
                    help="ground-station link (MAVLink 2, ArduSub modes), repeatable: "
                         f"udpout:HOST:PORT or udpin:HOST:PORT (e.g. {DEFAULT_URL}); HOST "
                         "is the one place to widen it beyond 127.0.0.1 (hil/gcs/endpoint.py)")
    ap.add_argument("--gcs-port", type=udp_port, help="the same as --gcs "
                    "udpout:127.0.0.1:PORT (QGroundControl and MAVProxy: 14550)")
    ap.add_argument("--gcs-key", metavar="FILE", help="MAVLink 2 signing on the GCS link: "
                    "the key (64 hex digits) is read from FILE when it exists, and "
                    "SETUP_SIGNING writes it there")
    ap.add_argument("--gcs-params", metavar="TOML", help="parameters set by a ground station "
                    "are saved here and loaded from here at the start (default: "
                    "OUT/gcs_params.toml, saved only)")
