"""What both process shells share: the link flags, opening the link's adapter and transport,
the loop's scheduling flags and their checks, and the start-up handshake file."""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

from hil.realtime import LOCKSTEP_PRIORITY
from hil.transports.can_link import CanTransport, parse_can_options
from hil.transports.mavlink_udp import UdpTransport, udp_port
from protocol import kinds
from protocol.can import CanLink
from protocol.mavlink import AUTOPILOT_ID, PLANT_ID, MavlinkLink

__all__ = ["add_link_args", "add_loop_args", "check_loop_args", "open_link", "wait_for"]


def add_link_args(ap: argparse.ArgumentParser, peer: str) -> None:
    """--link and the CAN / MAVLink transport flags (``peer``: who is at the other end)."""
    ap.add_argument("--link", choices=("can", "mavlink"), default="can")
    ap.add_argument("--can-interface", help="python-can interface (default: python-can config)")
    ap.add_argument("--can-channel", help="python-can channel")
    ap.add_argument("--can-option", action="append", default=[], metavar="KEY=VALUE",
                    help="extra python-can bus argument (repeatable)")
    ap.add_argument("--mavlink-port", type=udp_port, help="local UDP port on 127.0.0.1")
    ap.add_argument("--mavlink-peer-port", type=udp_port, help=f"the {peer}'s UDP port")


def add_loop_args(ap: argparse.ArgumentParser) -> None:
    """--mode, --spin-us and --rt-priority."""
    ap.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep")
    ap.add_argument("--spin-us", type=float, default=0.0,
                    help="poll this long for a frame before sleeping (lockstep speed)")
    ap.add_argument("--rt-priority", type=int, default=LOCKSTEP_PRIORITY,
                    help="lockstep: loop in SCHED_FIFO at this priority where allowed (0: the "
                         "ordinary class; never with --spin-us; see hil/realtime.py)")


def check_loop_args(args: argparse.Namespace, error: type[Exception] = ValueError) -> None:
    """--spin-us >= 0 and --rt-priority in 0..99, else ``error``."""
    if not (math.isfinite(args.spin_us) and args.spin_us >= 0.0):
        raise error(f"--spin-us must be >= 0, got {args.spin_us}")
    if not 0 <= args.rt_priority <= 99:
        raise error(f"--rt-priority must be in 0..99, got {args.rt_priority}")


def open_link(args: argparse.Namespace, side: str):
    """The ``side``'s (``plant`` or ``autopilot``) link adapter and transport for ``args``;
    on CAN the transport drops the frames the side sends itself (a bus that echoes them)."""
    spin_s = args.spin_us * 1e-6
    if args.link == "can":
        opts = parse_can_options(args.can_option)
        tr = CanTransport(args.can_interface, args.can_channel, spin_s=spin_s, **opts)
        tr.ignore_ids = {k.frame_id for k in kinds.KINDS if k.side == side}
        return CanLink(), tr
    if not args.mavlink_port or not args.mavlink_peer_port:
        raise ValueError("--link mavlink needs --mavlink-port and --mavlink-peer-port")
    link = MavlinkLink(PLANT_ID if side == "plant" else AUTOPILOT_ID)
    return link, UdpTransport(args.mavlink_port, args.mavlink_peer_port, spin_s)


def wait_for(path: Path, timeout_s: float) -> None:
    """Until ``path`` exists or ``timeout_s`` passed (then the run starts anyway, and tick 0
    is published again until the autopilot answers). Both processes start at once; the
    plant's first tick then finds the autopilot listening (nothing lost before it, no wait
    for a retransmission) and a real-time plant flies no uncommanded ticks."""
    deadline = time.monotonic() + timeout_s
    while not path.exists() and time.monotonic() < deadline:
        time.sleep(0.005)
