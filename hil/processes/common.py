"""What both process shells share: the link flags (MAVLink signing among them), opening the
link's adapter and transport, the loop's scheduling flags and their checks, the start-up
handshake file, and the lines to the orchestrator on stdout (:func:`say`: silent once the
orchestrator is gone)."""

from __future__ import annotations

import argparse
import logging
import math
import os
import sys
import time
from pathlib import Path

from hil.logsetup import setup_logging
from hil.realtime import LOCKSTEP_PRIORITY, quick_gil_handoff, set_ordinary
from hil.stopping import install_stop_handlers
from hil.transports.probe import AnswerProbe, fast_clock
from protocol import kinds

# The link's modules are imported by open_link, for the link asked for only: python-can (with
# asyncio, about 0.15 s of CPU) on CAN, the MAVLink dialect (25 000 lines) on MAVLink.

#: lockstep over MAVLink: the longest spin of the answer probe, us (Table 7.2's answer comes
#: 100-300 us after the tick on this machine's kind; MAVLink loop 26.5x with vs 22.6x
#: without at load 14-23, 19.7x vs 19.6x at load 22-27 beside a SCHED_FIFO soak)
PROBE_US = 300.0

__all__ = ["PROBE_US", "add_link_args", "add_loop_args", "answer_probe", "check_loop_args",
           "exit_now", "hil_signing", "open_link", "say", "start_process", "wait_for"]


def udp_port(text: str) -> int:
    """argparse type: a UDP port number 1..65535 (:func:`hil.transports.mavlink_udp.udp_port`,
    imported when a port is given)."""
    from hil.transports.mavlink_udp import udp_port as parse

    return parse(text)


def add_link_args(ap: argparse.ArgumentParser, peer: str) -> None:
    """--link and the CAN / MAVLink transport flags (``peer``: who is at the other end); also
    ``--version`` and ``-v``/``-q`` (both processes take these; :mod:`hil.logsetup`)."""
    from hil.logsetup import add_common

    add_common(ap, ap.prog)
    ap.add_argument("--link", choices=("can", "mavlink"), default="can",
                    help="the bus to the peer: can (a python-can bus, default) or mavlink "
                         "(UDP on 127.0.0.1)")
    ap.add_argument("--can-interface", help="python-can interface (default: python-can config)")
    ap.add_argument("--can-channel", help="python-can channel")
    ap.add_argument("--can-option", action="append", default=[], metavar="KEY=VALUE",
                    help="extra python-can bus argument (repeatable)")
    ap.add_argument("--mavlink-port", type=udp_port, help="local UDP port on 127.0.0.1")
    ap.add_argument("--mavlink-peer-port", type=udp_port, help=f"the {peer}'s UDP port")
    ap.add_argument("--hil-signing-key", metavar="FILE",
                    help="--link mavlink: MAVLink 2 signing with the key in FILE (64 hex "
                         "digits, as --gcs-key): sent signed, unsigned or replayed refused")


def add_loop_args(ap: argparse.ArgumentParser) -> None:
    """--mode, --spin-us, --probe-us and --rt-priority."""
    ap.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep")
    ap.add_argument("--spin-us", type=float, default=0.0,
                    help="poll this long for a frame before sleeping (lockstep speed)")
    ap.add_argument("--probe-us", type=float, default=None,
                    help="lockstep: spin at most this long on the clock to the time the "
                         "peer's answer is due, then look once, before sleeping "
                         f"(hil/transports/probe.py; default {PROBE_US:g} on MAVLink, 0 on "
                         "CAN; 0: off; off with --spin-us)")
    ap.add_argument("--rt-priority", type=int, default=LOCKSTEP_PRIORITY,
                    help="lockstep: loop in SCHED_FIFO at this priority where allowed (0: the "
                         "ordinary class; never with --spin-us; see hil/realtime.py)")


def check_loop_args(args: argparse.Namespace, error: type[Exception] = ValueError) -> None:
    """--spin-us and --probe-us >= 0 and --rt-priority in 0..99, else ``error``."""
    for name in ("spin_us", "probe_us"):
        v = getattr(args, name)
        if v is not None and not (math.isfinite(v) and v >= 0.0):
            raise error(f"--{name.replace('_', '-')} must be >= 0, got {v}")
    if not 0 <= args.rt_priority <= 99:
        raise error(f"--rt-priority must be in 0..99, got {args.rt_priority}")


def open_link(args: argparse.Namespace, side: str):
    """The ``side``'s (``plant`` or ``autopilot``) link adapter and transport for ``args``;
    on CAN the transport drops the frames the side sends itself (a bus that echoes them; not on
    the hub, which echoes nothing: a frame of our ids from it is a second node's)."""
    spin_s = args.spin_us * 1e-6
    if args.link == "can":
        from hil.transports.can_link import CanTransport, parse_can_options
        from protocol.can import CanLink

        if not args.can_interface:
            check_can_config()
        opts = parse_can_options(args.can_option)
        tr = CanTransport(args.can_interface, args.can_channel, spin_s=spin_s, **opts)
        if args.can_interface != "torkhub":  # the hub never echoes: our ids from it are
            tr.ignore_ids = {k.frame_id for k in kinds.KINDS if k.side == side}  # a 2nd node
        # on CAN only when asked for: through the hub the hub needs a CPU of the two between
        # the sides' turns, which a spinning side takes (can-server loop 21x without, 16-19x
        # with a probe on the plant, the autopilot or both, load 25), and udp_multicast's
        # seven datagrams a tick are often caught in part (loop 18.0x without, 13.7x with,
        # load 22-27; 18.8x vs 18.3x at load 14-23)
        tr.probe = answer_probe(args, 0.0)
        return CanLink(), tr
    if not args.mavlink_port or not args.mavlink_peer_port:
        raise ValueError("--link mavlink needs --mavlink-port and --mavlink-peer-port")
    from hil.transports.mavlink_udp import UdpTransport
    from protocol.mavlink import AUTOPILOT_ID, PLANT_ID, MavlinkLink

    signing = hil_signing(args.hil_signing_key) if args.hil_signing_key else None
    link = MavlinkLink(PLANT_ID if side == "plant" else AUTOPILOT_ID, signing=signing)
    tr = UdpTransport(args.mavlink_port, args.mavlink_peer_port, spin_s)
    tr.signing = signing  # its counts in the transport's stats
    tr.probe = answer_probe(args, PROBE_US)
    return link, tr


def answer_probe(args: argparse.Namespace, default_us: float) -> AnswerProbe | None:
    """The lockstep answer probe of ``--probe-us`` (``default_us`` when not given; see
    hil/transports/probe.py), or None: real time, ``--spin-us`` polling instead, 0, or a clock
    read that is a system call (a user-mode Linux guest)."""
    cap_us = default_us if args.probe_us is None else args.probe_us
    if args.mode != "lockstep" or args.spin_us or not cap_us or not fast_clock():
        return None
    return AnswerProbe(cap_us * 1e-6)


def hil_signing(path: str):
    """The HIL link's signing state (:class:`protocol.mavlink.signing.Signing`, the wall clock)
    from a key file (:func:`hil.gcs.endpoint.load_key`'s form; all zero refused: a ValueError
    naming the file)."""
    from hil.gcs.endpoint import load_key
    from protocol.mavlink.signing import Signing

    try:
        key = load_key(Path(path))
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise ValueError(f"--hil-signing-key {path}: {exc}") from None
    if key is None:
        raise ValueError(f"--hil-signing-key {path}: an all-zero key signs nothing")
    return Signing(key, time.time)


def check_can_config() -> None:
    """A ValueError naming what to pass when python-can has no interface configured (no
    ``--can-interface``, no ``~/.canrc`` / ``CAN_INTERFACE``): a usage error, not a traceback."""
    import can

    try:
        cfg = can.util.load_config()
    except (can.CanError, ValueError, ImportError):
        cfg = {}
    if not cfg.get("interface"):
        raise ValueError("no CAN interface: pass --can-interface (e.g. socketcan with "
                         "--can-channel vcan0, or torkhub with --can-channel 127.0.0.1:PORT) "
                         "or configure python-can (~/.canrc, or CAN_INTERFACE/CAN_CHANNEL)")


def start_process(args: argparse.Namespace, log: logging.Logger) -> None:
    """The start of both processes' ``main``: logging (-v/-q), the first log line, the
    scheduling class, the GIL hand-off and the stop-signal handlers."""
    setup_logging(args.verbose, args.quiet)  # -v/-q (hil.logsetup)
    log.info("%s over --link %s, scenario %s, run folder %s", args.mode, args.link,
             args.scenario, args.out)
    if args.mode == "lockstep" and (args.rt_priority == 0 or args.spin_us):
        set_ordinary()  # started in SCHED_FIFO by the orchestrator: not for this run
    quick_gil_handoff()  # rerun loads in a thread beside the loop's first ticks
    install_stop_handlers()


def exit_now(rc: int) -> None:
    """End the process with exit code ``rc`` without the interpreter's teardown: with rerun
    and numpy loaded, freeing every module and object at exit takes 0.5-1 s per process here,
    on every run, after every output is written (``hil run`` waits for it). What a normal exit
    does that matters is done first: the other non-daemon threads joined, the atexit handlers
    run (weakref finalizers, e.g. a PIL target's teardown; rerun's), logging and the standard
    streams flushed; then ``os._exit``."""
    import atexit
    import threading

    me = threading.current_thread()
    for t in threading.enumerate():
        if t is not me and not t.daemon:
            t.join()
    atexit._run_exitfuncs()
    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # closed, or the reader gone
            pass
    os._exit(rc)


def wait_for(path: Path, timeout_s: float) -> None:
    """Until ``path`` exists or ``timeout_s`` passed (then the run starts anyway, and tick 0
    is published again until the autopilot answers). Both processes start at once; the
    plant's first tick then finds the autopilot listening (nothing lost before it, no wait
    for a retransmission) and a real-time plant flies no uncommanded ticks."""
    deadline = time.monotonic() + timeout_s
    while not path.exists() and time.monotonic() < deadline:
        time.sleep(0.005)


_stdout_gone = False


def say(line: str) -> None:
    """One line to the orchestrator on stdout (``progress S``, ``done S``). Once the reader is
    gone (``hil`` killed: a broken pipe) nothing more is written and stdout points at
    /dev/null, so that neither this run nor the interpreter's flush at exit raises: the run
    ends on its own terms (a stop signal, its end) with no traceback in its log."""
    global _stdout_gone
    if _stdout_gone:
        return
    try:
        print(line, flush=True)
    except (BrokenPipeError, ValueError):  # ValueError: stdout closed
        _stdout_gone = True
        try:
            fd = os.open(os.devnull, os.O_WRONLY)
            os.dup2(fd, sys.stdout.fileno())
            os.close(fd)
        except (OSError, ValueError):
            pass
