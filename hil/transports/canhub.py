"""A CAN bus server on 127.0.0.1 and its python-can backend ``torkhub``.

The server (``python -m hil.transports.canhub --port N``) is a hub: every frame a client sends
goes to every other client, in order, like a CAN bus without arbitration delays. One thread,
``epoll``, binary records, TCP_NODELAY: fast enough for lockstep runs far above real time
(python-can-remote, which serves a ``virtual`` bus over websockets, reaches ~2,300 round trips
per second here; this hub is what the 50x target needs). It binds 127.0.0.1 only.

Besides 127.0.0.1:PORT the hub listens on a local (Linux abstract) socket named after the port
(:func:`unix_name`), and the client takes that one when it is there: the same records, at a
third of loopback TCP's cost per send and receive. Nothing changes for the channel string.

The hub never blocks on a client and its memory is bounded whatever the clients do (issue 14):
its sockets are non-blocking; what a client's socket does not take at once waits in that
client's output queue (sent when the socket is writable again, in order), each piece tagged
with its sender. At most ``max_clients`` (32) are connected (more are closed at once), each
queue holds at most ``max_client_buffer`` (256 KiB) and the capture held in memory at most
16 MiB: a few tens of MB in all. Fair queuing: when a reader that reads has more than 64 KiB
waiting, the sender that filled most of it is paused (the hub stops reading it, so TCP makes
it wait) until the queue drains; a sender paused ``flood_pauses`` (4) times is dropped as a
flooder, and a reader is never dropped for another's flood. A reader whose queue passes the
bound, or whose socket took nothing for ``stall_timeout_s`` (10 s), has stopped reading; a
client that sent nothing for ``silent_timeout_s`` (30 s) is idle: each is dropped (logged,
counted in ``HubServer.dropped_clients``, ``dropped_silent``, ``dropped_flooders``,
``refused_clients``) and the hub serves the others.

Wire record (little endian, 24 bytes): float64 timestamp, uint32 arbitration id with bit 31 =
extended and bit 30 = remote, uint8 dlc, 3 pad bytes, 8 data bytes.

The hub writes the bus capture (``--capture``, candump -L as python-can's ``CanutilsLogWriter``
writes it) itself, formatted from the records in bulk after each forward: the hub is the bus's
natural monitor, and a lockstep tick then costs it three system calls per forward
(``epoll_wait``, ``recv``, ``send``).

The client, python-can's ``torkhub`` interface, is ``CanHubBus`` in
:mod:`hil.transports.canhub_client` (also reachable here, as the entry point names it); the
server itself does not import python-can (a tenth of a second less at every run's start).

    canhub.py         this overview, the command line (``main``), the names re-exported
    canhub_wire.py    the record, pack/unpack, the addresses (shared with the client)
    canhub_server.py  HubServer: the forwarding loop, its bounds and time-outs
    canhub_queues.py  the per-client output queues and their fairness rules
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
from typing import Any

from hil.transports.candump_log import CandumpLog
from hil.transports.canhub_server import (
    MAX_CLIENT_BUFFER,
    MAX_CLIENTS,
    SILENT_TIMEOUT_S,
    HubServer,
    _Client,  # noqa: F401  (tests/test_canhub_limits.py reads it here)
)
from hil.transports.canhub_wire import (
    EXT_FLAG,
    HOST,
    ID_MASK,
    RECORD,
    RECORD_SIZE,
    RECV_SIZE,
    RTR_FLAG,
    pack,
    unix_name,
    unpack,
)

__all__ = ["EXT_FLAG", "HOST", "ID_MASK", "RECORD", "RECORD_SIZE", "RECV_SIZE", "RTR_FLAG",
           "CandumpLog", "HubServer", "main", "pack", "unpack", "unix_name"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hil.transports.canhub",
                                 description="CAN bus server (hub) on 127.0.0.1")
    ap.add_argument("--port", type=int, default=0, help="TCP port (0: any free port)")
    ap.add_argument("--port-file", help="write the bound port to this file")
    ap.add_argument("--idle-exit-s", type=float, default=None,
                    help="exit after this long without clients (after the first)")
    ap.add_argument("--spin-us", type=float, default=0.0,
                    help="poll this long after forwarding before sleeping (lockstep)")
    ap.add_argument("--capture", help="write every frame to this candump -L log")
    ap.add_argument("--rt-priority", type=int, default=0,
                    help="forward in SCHED_FIFO at this priority where allowed (0: the "
                         "ordinary class; see hil/realtime.py)")
    ap.add_argument("--capture-hold-mb", type=float, default=0.0,
                    help="format the capture in one go at the end (or per this many MB of "
                         "records): lockstep; 0 (default) formats after each forward")
    ap.add_argument("--max-client-buffer", type=int, default=MAX_CLIENT_BUFFER,
                    help="drop a client with more than this many bytes queued for it "
                         "(it stopped reading; default 256 KiB)")
    ap.add_argument("--max-clients", type=int, default=MAX_CLIENTS,
                    help=f"close connections beyond this many (default {MAX_CLIENTS})")
    ap.add_argument("--silent-timeout-s", type=float, default=SILENT_TIMEOUT_S,
                    help="drop a client that sent nothing for this long (0: never; default "
                         f"{SILENT_TIMEOUT_S:g} s)")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(message)s", stream=sys.stderr)
    srv = HubServer(args.port, capture=args.capture, max_client_buffer=args.max_client_buffer,
                    capture_hold_bytes=int(args.capture_hold_mb * (1 << 20)),
                    max_clients=args.max_clients,
                    silent_timeout_s=args.silent_timeout_s or None)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    if args.port_file:
        tmp = args.port_file + ".tmp"
        with open(tmp, "w") as fh:
            fh.write(str(srv.port))
        os.replace(tmp, args.port_file)
    print(f"canhub listening on {HOST}:{srv.port}", flush=True)
    from hil.realtime import set_fifo, set_ordinary

    if not args.spin_us:
        set_fifo(args.rt_priority)
    try:
        srv.serve(args.idle_exit_s, args.spin_us)
    except KeyboardInterrupt:
        pass
    finally:
        set_ordinary()  # the capture is written in the ordinary class
        srv.close()
    return 0


def __getattr__(name: str) -> Any:
    """``CanHubBus`` (the python-can entry point names it here), loaded on first use."""
    if name == "CanHubBus":
        from hil.transports.canhub_client import CanHubBus

        return CanHubBus
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


if __name__ == "__main__":
    sys.exit(main())
