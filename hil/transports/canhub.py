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
"""

from __future__ import annotations

import argparse
import contextlib
import itertools
import logging
import math
import os
import select
import signal
import socket
import sys
import time
from collections import deque
from typing import Any

from hil.transports.candump_log import EXT_FLAG, ID_MASK, RECORD, RTR_FLAG, CandumpLog

__all__ = ["EXT_FLAG", "ID_MASK", "RECORD", "RECORD_SIZE", "RTR_FLAG", "CandumpLog",
           "HubServer", "main", "pack", "unpack", "unix_name"]

RECORD_SIZE = RECORD.size
HOST = "127.0.0.1"
RECV_SIZE = 1 << 16
#: a client with more than this queued (bytes) has stopped reading: the hub drops it
MAX_CLIENT_BUFFER = 256 << 10
#: a reader's backlog past this (bytes) makes the sender that filled most of it wait
HIGH_WATER = 64 << 10
#: connections beyond this many are closed at once
MAX_CLIENTS = 32
#: a client that sent nothing for this long (s) is dropped
SILENT_TIMEOUT_S = 30.0
#: a client whose socket took nothing of its backlog for this long (s) is dropped
STALL_TIMEOUT_S = 10.0
#: a sender paused this many times for filling a reader's queue is dropped as a flooder
FLOOD_PAUSES = 4
#: a reader that took bytes within this window (s) reads (a fuller queue is a sender's doing);
#: the kernel's socket buffers (MBs on loopback) drain before the hub's queue does
DRAIN_WINDOW_S = 1.0
#: the capture held in memory at most (bytes; ``--capture-hold-mb`` asks up to this)
MAX_CAPTURE_HOLD = 16 << 20
SCAN_S = 0.25
IOV_MAX = 512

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


# --- server ----------------------------------------------------------------------------------


class _Client:
    """One client: its partial input record, its output not yet taken by its socket (pieces
    tagged with the client they came from, so the hub knows who fills a queue), and what the
    fairness and time-out rules keep of it."""

    __slots__ = ("name", "rx", "tx", "tx_len", "tx_by_src", "backlog_since", "drained_at",
                 "paused_by", "pauses", "frames_in", "heard", "heard_at")

    def __init__(self, name: str, now: float) -> None:
        self.name = name
        self.rx = bytearray()
        self.tx: deque[tuple[_Client, bytes | memoryview]] = deque()
        self.tx_len = 0
        self.tx_by_src: dict[_Client, int] = {}
        self.backlog_since = now  # when its backlog began
        self.drained_at = -math.inf  # when its socket last took bytes of a backlog
        self.paused_by: set[_Client] = set()  # congested readers this sender floods
        self.pauses = 0  # times it was paused as the main filler of a queue
        self.frames_in = 0  # records received from it
        self.heard, self.heard_at = 0, now  # frames_in at the last time-out scan, and when


class HubServer:
    """Forward every record from one client to all others. Single-threaded, never blocks on a
    client, bounded in memory (see the module's docstring)."""

    def __init__(self, port: int = 0, host: str = HOST, capture: str | None = None,
                 max_client_buffer: int = MAX_CLIENT_BUFFER, unix: bool = True,
                 capture_hold_bytes: int = 0, max_clients: int = MAX_CLIENTS,
                 silent_timeout_s: float | None = SILENT_TIMEOUT_S,
                 stall_timeout_s: float = STALL_TIMEOUT_S,
                 flood_pauses: int = FLOOD_PAUSES) -> None:
        """``capture``: write every frame to this candump -L log (python-can's writer),
        after forwarding it: the hub is the bus's natural monitor and has time to spare.
        ``max_client_buffer``: drop a client with more than this many bytes queued.
        ``unix``: also listen on the local socket :func:`unix_name` of the port.
        ``capture_hold_bytes``: see :class:`CandumpLog` (at most :data:`MAX_CAPTURE_HOLD`).
        ``max_clients``: connections beyond it are closed at once. ``silent_timeout_s``:
        drop a client that sent nothing for this long (None: never). ``stall_timeout_s``:
        drop a client whose socket took nothing of its backlog for this long.
        ``flood_pauses``: drop a sender paused this many times for filling a reader's
        queue."""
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
        self._conn_of: dict[_Client, socket.socket] = {}
        self.max_client_buffer = int(max_client_buffer)
        self.high_water = min(HIGH_WATER, self.max_client_buffer // 2)
        self.max_clients = int(max_clients)
        self.silent_timeout_s = silent_timeout_s
        self.stall_timeout_s = float(stall_timeout_s)
        self.flood_pauses = int(flood_pauses)
        self.frames = 0
        self.dropped_clients = 0  # dropped because they stopped reading
        self.dropped_flooders = 0  # dropped because they kept filling others' queues
        self.dropped_silent = 0  # dropped because they sent nothing for silent_timeout_s
        self.refused_clients = 0  # closed at once: max_clients were connected
        self._next_scan = time.monotonic() + SCAN_S
        if capture:
            from hil.capture_time import run_epoch

            self.writer = CandumpLog(capture, hold_bytes=min(capture_hold_bytes,
                                                             MAX_CAPTURE_HOLD),
                                     epoch_s=run_epoch())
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
            if len(self.clients) >= self.max_clients:
                self.refused_clients += 1
                if self.refused_clients & (self.refused_clients - 1) == 0:  # 1, 2, 4, ...
                    log.warning("canhub: refused a connection: %d clients connected (the "
                                "limit; %d refused so far)", len(self.clients),
                                self.refused_clients)
                conn.close()
                continue
            conn.setblocking(False)
            if ls.family == socket.AF_UNIX:
                name = f"local:{conn.fileno()}"
            else:
                conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                name = f"{addr[0]}:{addr[1]}"
            c = _Client(name, time.monotonic())
            self.clients[conn] = c
            self._conn_of[c] = conn
            self._by_fd[conn.fileno()] = conn
            self.poller.register(conn.fileno(), select.EPOLLIN)

    def _drop(self, conn: socket.socket) -> None:
        c = self.clients.pop(conn, None)
        if c is not None:
            fd = conn.fileno()
            self._by_fd.pop(fd, None)
            self._conn_of.pop(c, None)
            with contextlib.suppress(OSError, ValueError):
                self.poller.unregister(fd)
            for other in self.clients.values():  # its frames waiting for others go too,
                if c in other.tx_by_src:  # but the head piece, which may be half sent
                    head = other.tx[0]
                    kept = deque(p for p in other.tx if p[0] is not c or p is head)
                    other.tx, other.tx_len = kept, sum(len(p[1]) for p in kept)
                    left = sum(len(p[1]) for p in kept if p[0] is c)
                    if left:
                        other.tx_by_src[c] = left
                    else:
                        del other.tx_by_src[c]
                self._unpause(other, c)
            for src in list(self.clients.values()):
                self._unpause(src, c)
        conn.close()
        if not self.clients and self.writer is not None:  # the run is over: write it now,
            self.writer.flush()  # while the processes write their own records

    def _watch(self, conn: socket.socket) -> None:
        """epoll interest of ``conn``: input unless paused, output while a backlog waits."""
        c = self.clients[conn]
        mask = (0 if c.paused_by else select.EPOLLIN) | (select.EPOLLOUT if c.tx else 0)
        with contextlib.suppress(OSError, ValueError):
            self.poller.modify(conn.fileno(), mask)

    def _unpause(self, src: _Client, reader: _Client) -> None:
        if reader in src.paused_by:
            src.paused_by.discard(reader)
            conn = self._conn_of.get(src)
            if not src.paused_by and conn is not None:
                self._watch(conn)

    def _queue(self, dst: socket.socket, out: bytes, src: _Client) -> None:
        """Send ``out`` to ``dst`` without blocking; keep what its socket does not take, and
        apply the fairness rules when the backlog passes the high-water mark."""
        c = self.clients[dst]
        if not c.tx:
            try:
                n = dst.send(out)
            except BlockingIOError:
                n = 0
            except OSError:
                self._drop(dst)
                return
            if n == len(out):
                return
            c.backlog_since = time.monotonic()
            out = memoryview(out)[n:]
            self._add(c, src, out)
            self._watch(dst)
        else:  # output is waiting already: keep the order
            self._add(c, src, out)
        if c.tx_len > self.high_water:
            self._congested(dst, c)

    @staticmethod
    def _add(c: _Client, src: _Client, out: bytes | memoryview) -> None:
        c.tx.append((src, out))
        c.tx_len += len(out)
        c.tx_by_src[src] = c.tx_by_src.get(src, 0) + len(out)

    def _congested(self, dst: socket.socket, c: _Client) -> None:
        """``c``'s backlog passed the high-water mark. Past the hard bound, or with a socket
        that took nothing for a while, ``c`` stopped reading: drop it. Otherwise it reads but
        more comes than it takes: pause the sender that filled most of its queue (fair
        queuing: the flooder waits, not the others), and drop a sender paused too often."""
        if c.tx_len > self.max_client_buffer:
            self._drop_reader(dst, c, "it stopped reading")
            return
        if time.monotonic() - max(c.drained_at, c.backlog_since) > DRAIN_WINDOW_S:
            return  # it does not read: nobody is paused for it (the bound or the time-out)
        top = max(c.tx_by_src, key=c.tx_by_src.__getitem__)
        if c in top.paused_by or top not in self._conn_of:  # (a dropped sender's last piece)
            return
        if not top.paused_by:
            top.pauses += 1
        top.paused_by.add(c)
        conn = self._conn_of[top]
        if top.pauses >= self.flood_pauses:
            self.dropped_flooders += 1
            log.warning("canhub: dropped client %s: it flooded the bus (paused %d times for "
                        "filling %s's queue; %d flooders dropped so far)", top.name,
                        top.pauses, c.name, self.dropped_flooders)
            self._drop(conn)
        else:
            self._watch(conn)

    def _drop_reader(self, dst: socket.socket, c: _Client, why: str) -> None:
        self.dropped_clients += 1
        log.warning("canhub: dropped client %s: %s (%d bytes queued, limit %d; %d dropped so "
                    "far)", c.name, why, c.tx_len, self.max_client_buffer, self.dropped_clients)
        self._drop(dst)

    def _flush(self, conn: socket.socket) -> None:
        """Send what waits for ``conn`` (its socket is writable)."""
        c = self.clients[conn]
        pieces = [p for _, p in itertools.islice(c.tx, IOV_MAX)]
        try:
            n = conn.sendmsg(pieces)
        except BlockingIOError:
            return
        except OSError:
            self._drop(conn)
            return
        if n:
            c.drained_at = time.monotonic()
        c.tx_len -= n
        by_src = c.tx_by_src
        while n:
            src, piece = c.tx[0]
            k = min(n, len(piece))
            n -= k
            left = by_src[src] - k
            if left:
                by_src[src] = left
            else:
                del by_src[src]
            if k == len(piece):
                c.tx.popleft()
            else:
                c.tx[0] = (src, memoryview(piece)[k:])
        if c.tx_len <= self.high_water // 4:  # drained: the senders it paused go on
            for src in list(self.clients.values()):
                self._unpause(src, c)
        if not c.tx:
            self._watch(conn)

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
        me = self.clients[src]
        buf = me.rx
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
        k = n // RECORD_SIZE
        self.frames += k
        me.frames_in += k
        for dst in list(self.clients):
            if dst is not src and dst in self.clients:
                self._queue(dst, chunk, me)
        if self.writer is not None:
            self.writer.write(chunk)

    def _scan(self, now: float) -> None:
        """The time-outs: a client whose socket took nothing of its backlog for
        ``stall_timeout_s``, or that sent nothing for ``silent_timeout_s``, is dropped."""
        self._next_scan = now + SCAN_S
        for conn, c in list(self.clients.items()):
            if conn not in self.clients:
                continue
            if c.frames_in != c.heard:
                c.heard, c.heard_at = c.frames_in, now
            if c.tx and now - max(c.drained_at, c.backlog_since) > DRAIN_WINDOW_S:
                for src in list(self.clients.values()):  # it stopped reading: not their fault
                    if c in src.paused_by:
                        src.pauses -= 1
                        self._unpause(src, c)
            if c.tx and now - max(c.drained_at, c.backlog_since) > self.stall_timeout_s:
                self._drop_reader(conn, c, f"it took nothing for {self.stall_timeout_s:g} s")
            elif (self.silent_timeout_s is not None
                  and now - c.heard_at > self.silent_timeout_s):
                self.dropped_silent += 1
                log.warning("canhub: dropped client %s: it sent nothing for %g s (%d silent "
                            "clients dropped so far)", c.name, self.silent_timeout_s,
                            self.dropped_silent)
                self._drop(conn)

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
            now = time.monotonic()
            if now >= self._next_scan:
                self._scan(now)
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
