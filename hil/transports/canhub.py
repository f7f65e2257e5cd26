"""A CAN bus server on 127.0.0.1 and its python-can backend ``torkhub``.

The server (``python -m hil.transports.canhub --port N``) is a hub: every frame a client sends
goes to every other client, in order, like a CAN bus without arbitration delays. One thread,
``epoll``, binary records, TCP_NODELAY: fast enough for lockstep runs far above real time
(python-can-remote, which serves a ``virtual`` bus over websockets, reaches ~2,300 round trips
per second here; this hub is what the 50x target needs). It binds 127.0.0.1 only.

Besides 127.0.0.1:PORT the hub listens on a local (Linux abstract) socket named after the port
(:func:`unix_name`), and the client takes that one when it is there: the same records, at a
third of loopback TCP's cost per send and receive. Nothing changes for the channel string.

The hub never blocks on a client: its sockets are non-blocking, what a client's socket does not
take at once waits in that client's output buffer (sent when the socket is writable again, in
order), and a client whose buffer grows past ``max_client_buffer`` (1 MiB) has stopped reading:
the hub drops it (logged, counted in ``HubServer.dropped_clients``) and serves the others.

Wire record (little endian, 24 bytes): float64 timestamp, uint32 arbitration id with bit 31 =
extended and bit 30 = remote, uint8 dlc, 3 pad bytes, 8 data bytes.

The hub writes the bus capture (``--capture``, candump -L as python-can's ``CanutilsLogWriter``
writes it) itself, formatted from the records in bulk after each forward: the hub is the bus's
natural monitor, and a lockstep tick then costs it three system calls per forward
(``epoll_wait``, ``recv``, ``send``).

The client, python-can's ``torkhub`` interface, is ``CanHubBus`` in
:mod:`hil.transports.canhub_client` (also reachable here, as the entry point names it); the
server itself does not import python-can (a tenth of a second less at every run's start).
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import select
import signal
import socket
import struct
import sys
import time
from typing import Any

RECORD = struct.Struct("<dIB3x8s")
RECORD_SIZE = RECORD.size
EXT_FLAG = 1 << 31
RTR_FLAG = 1 << 30
ID_MASK = 0x1FFFFFFF
HOST = "127.0.0.1"
RECV_SIZE = 1 << 16
#: a client with more than this queued (bytes) has stopped reading: the hub drops it
MAX_CLIENT_BUFFER = 1 << 20

log = logging.getLogger(__name__)


def unix_name(port: int) -> str:
    """The hub's local socket beside 127.0.0.1:``port``: a Linux abstract-namespace name (no
    file; gone with the hub; seen only in this network namespace). A stream over it costs a
    third of what loopback TCP costs per send and receive; clients try it first."""
    return f"\0tork-canhub-{int(port)}"


def pack(msg: Any) -> bytes:
    """The wire record of a ``can.Message``."""
    aid = msg.arbitration_id & ID_MASK
    if msg.is_extended_id:
        aid |= EXT_FLAG
    if msg.is_remote_frame:
        aid |= RTR_FLAG
    data = bytes(msg.data)
    return RECORD.pack(float(msg.timestamp or 0.0), aid, len(data), data.ljust(8, b"\0"))


def unpack(rec: bytes | memoryview) -> Any:
    """The ``can.Message`` of a wire record."""
    import can

    ts, aid, dlc, data = RECORD.unpack(rec)
    dlc = min(dlc, 8)
    return can.Message(timestamp=ts, arbitration_id=aid & ID_MASK,
                       is_extended_id=bool(aid & EXT_FLAG), is_remote_frame=bool(aid & RTR_FLAG),
                       dlc=dlc, data=data[:dlc])


class CandumpLog:
    """A candump -L log of hub records, line for line what python-can's ``CanutilsLogWriter``
    writes for them (channel ``can0``, received ``R``; a timestamp below the first one is
    written as the first), but formatted in bulk from the records: ~1 us a frame."""

    def __init__(self, path: str, channel: str = "can0", hold_bytes: int = 0,
                 epoch_s: float = 0.0) -> None:
        """``epoch_s``: added to every timestamp written (the records keep theirs: sim time;
        see :mod:`hil.capture_time`). ``hold_bytes``: keep up to this many bytes of records
        in memory and format them in one go (at ``close`` or when the limit is passed):
        lockstep, where every microsecond after a forward is on the next hop's path; 0 formats
        each write at once (real time, where the hub has milliseconds to spare)."""
        self.fh = open(path, "w", buffering=1 << 16)
        self.channel = channel
        self.epoch_s = float(epoch_s)
        self.first: float | None = None
        self.hold_bytes = int(hold_bytes)
        self._held: list[bytes] = []
        self._held_size = 0

    def write(self, records: bytes) -> None:
        if self.hold_bytes:
            self._held.append(records)
            self._held_size += len(records)
            if self._held_size > self.hold_bytes:
                self.flush()
            return
        self._format(records)

    def flush(self) -> None:
        """Format what is held and hand it to the file."""
        held, self._held, self._held_size = self._held, [], 0
        for records in held:
            self._format(records)
        self.fh.flush()

    def _format(self, records: bytes) -> None:
        if self.first is None and records:
            self.first = RECORD.unpack_from(records)[0] or 0.0
        first, ch, epoch = self.first, self.channel, self.epoch_s
        special = EXT_FLAG | RTR_FLAG
        lines = []
        add = lines.append
        for ts, aid, dlc, data in RECORD.iter_unpack(records):
            if not aid & special and dlc == 8 and ts >= first:  # the TORK bus's frames
                add(f"({ts + epoch:f}) {ch} {aid:03X}#{data.hex().upper()} R\n")
                continue
            if ts < first:
                ts = first
            fid = aid & ID_MASK
            ts += epoch
            head = f"({ts:f}) {ch} {fid:08X}#" if aid & EXT_FLAG else f"({ts:f}) {ch} {fid:03X}#"
            if aid & RTR_FLAG:
                add(head + "R R\n")
            else:
                add(head + data[:min(dlc, 8)].hex().upper() + " R\n")
        self.fh.write("".join(lines))

    def close(self) -> None:
        self.flush()
        self.fh.close()


# --- server ----------------------------------------------------------------------------------


class _Client:
    """A client's partial input record and its output not yet taken by its socket."""

    __slots__ = ("name", "rx", "tx")

    def __init__(self, name: str) -> None:
        self.name = name
        self.rx = bytearray()
        self.tx = bytearray()


class HubServer:
    """Forward every record from one client to all others. Single-threaded, never blocks on a
    client (see the module's docstring)."""

    def __init__(self, port: int = 0, host: str = HOST, capture: str | None = None,
                 max_client_buffer: int = MAX_CLIENT_BUFFER, unix: bool = True,
                 capture_hold_bytes: int = 0) -> None:
        """``capture``: write every frame to this candump -L log (python-can's writer),
        after forwarding it: the hub is the bus's natural monitor and has time to spare.
        ``max_client_buffer``: drop a client with more than this many bytes queued.
        ``unix``: also listen on the local socket :func:`unix_name` of the port.
        ``capture_hold_bytes``: see :class:`CandumpLog`."""
        if host != HOST:
            raise ValueError("the CAN hub binds 127.0.0.1 only")
        self.lsock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        if os.name == "posix":
            self.lsock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.lsock.bind((host, port))
        self.lsock.setblocking(False)
        self.port = self.lsock.getsockname()[1]
        self.listeners = [self.lsock]
        if unix:  # the same hub on a local socket, listening before TCP: clients take it
            with contextlib.suppress(OSError, AttributeError):
                u = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
                u.bind(unix_name(self.port))
                u.listen()
                u.setblocking(False)
                self.listeners.append(u)
        self.lsock.listen()
        self.poller = select.epoll()
        for ls in self.listeners:
            self.poller.register(ls.fileno(), select.EPOLLIN)
        self.clients: dict[socket.socket, _Client] = {}
        self._by_fd: dict[int, socket.socket] = {}
        self.max_client_buffer = int(max_client_buffer)
        self.frames = 0
        self.dropped_clients = 0  # dropped because they stopped reading
        if capture:
            from hil.capture_time import run_epoch

            self.writer = CandumpLog(capture, hold_bytes=capture_hold_bytes, epoch_s=run_epoch())
        else:
            self.writer = None

    def _accept(self) -> None:
        """Accept every connection that is waiting (before any frame of this round is
        forwarded: a client whose connect() returned before a frame was sent gets it)."""
        for ls in self.listeners:
            self._accept_from(ls)

    def _accept_from(self, ls: socket.socket) -> None:
        while True:
            try:
                conn, addr = ls.accept()
            except BlockingIOError:
                return
            except ConnectionAbortedError:
                continue
            conn.setblocking(False)
            if ls.family == socket.AF_UNIX:
                name = f"local:{conn.fileno()}"
            else:
                conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                name = f"{addr[0]}:{addr[1]}"
            self.clients[conn] = _Client(name)
            self._by_fd[conn.fileno()] = conn
            self.poller.register(conn.fileno(), select.EPOLLIN)

    def _drop(self, conn: socket.socket) -> None:
        if self.clients.pop(conn, None) is not None:
            fd = conn.fileno()
            self._by_fd.pop(fd, None)
            with contextlib.suppress(OSError, ValueError):
                self.poller.unregister(fd)
        conn.close()
        if not self.clients and self.writer is not None:  # the run is over: write it now,
            self.writer.flush()  # while the processes write their own records

    def _queue(self, dst: socket.socket, out: bytes) -> None:
        """Send ``out`` to ``dst`` without blocking; keep what its socket does not take."""
        c = self.clients[dst]
        if c.tx:  # output is waiting already: keep the order
            c.tx += out
        else:
            try:
                n = dst.send(out)
            except BlockingIOError:
                n = 0
            except OSError:
                self._drop(dst)
                return
            if n == len(out):
                return
            c.tx += memoryview(out)[n:]
            self.poller.modify(dst.fileno(), select.EPOLLIN | select.EPOLLOUT)
        if len(c.tx) > self.max_client_buffer:
            self.dropped_clients += 1
            log.warning("canhub: dropped client %s: it stopped reading (%d bytes queued, "
                        "limit %d; %d dropped so far)", c.name, len(c.tx),
                        self.max_client_buffer, self.dropped_clients)
            self._drop(dst)

    def _flush(self, conn: socket.socket) -> None:
        """Send what waits for ``conn`` (its socket is writable)."""
        c = self.clients[conn]
        try:
            n = conn.send(c.tx)
        except BlockingIOError:
            return
        except OSError:
            self._drop(conn)
            return
        del c.tx[:n]
        if not c.tx:
            self.poller.modify(conn.fileno(), select.EPOLLIN)

    def _forward(self, src: socket.socket) -> None:
        try:
            chunk = src.recv(65536)
        except BlockingIOError:
            return
        except OSError:
            chunk = b""
        if not chunk:
            self._drop(src)
            return
        buf = self.clients[src].rx
        if buf:
            buf += chunk
            chunk = bytes(buf)
            buf.clear()
        n = len(chunk) - len(chunk) % RECORD_SIZE
        if n != len(chunk):  # keep the partial record for the next read
            buf += chunk[n:]
            chunk = chunk[:n]
        if n == 0:
            return
        self.frames += n // RECORD_SIZE
        for dst in list(self.clients):
            if dst is not src:
                self._queue(dst, chunk)
        if self.writer is not None:
            self.writer.write(chunk)

    def serve(self, stop_after_idle_s: float | None = None, spin_us: float = 0.0) -> None:
        """Forward until stopped. ``spin_us``: after forwarding, poll that long before
        sleeping (three processes on two CPUs: it yields the CPU between polls)."""
        last_client = time.monotonic()
        spin_s = spin_us * 1e-6
        poll = self.poller.poll
        lfds = {ls.fileno() for ls in self.listeners}
        by_fd = self._by_fd
        while True:
            events = poll(0.5 if not spin_s else 0)
            if not events and spin_s:
                busy_until = time.perf_counter() + spin_s
                while not events and time.perf_counter() < busy_until:
                    os.sched_yield()
                    events = poll(0)
                if not events:
                    events = poll(0.5)
            if any(fd in lfds for fd, _ in events):
                self._accept()  # new clients first: they get this round's frames too
            for fd, mask in events:
                conn = by_fd.get(fd)
                if conn is None:  # the listener, or dropped in this round
                    continue
                if mask & select.EPOLLOUT:
                    self._flush(conn)
                if mask & (select.EPOLLIN | select.EPOLLERR | select.EPOLLHUP) \
                        and conn in self.clients:
                    self._forward(conn)
            if stop_after_idle_s is not None:
                if self.clients:
                    last_client = time.monotonic()
                elif time.monotonic() - last_client > stop_after_idle_s:
                    return

    def close(self) -> None:
        if self.dropped_clients:
            log.warning("canhub: %d client(s) dropped because they stopped reading",
                        self.dropped_clients)
        if self.writer is not None:
            self.writer.close()
            self.writer = None
        for c in list(self.clients):
            self._drop(c)
        self.poller.close()
        for ls in self.listeners:
            ls.close()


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
                         "(it stopped reading; default 1 MiB)")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(message)s", stream=sys.stderr)
    srv = HubServer(args.port, capture=args.capture, max_client_buffer=args.max_client_buffer,
                    capture_hold_bytes=int(args.capture_hold_mb * (1 << 20)))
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
