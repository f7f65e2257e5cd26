"""The CAN hub's server loop: :class:`HubServer` (one thread, ``epoll``, non-blocking
sockets) forwards every record from one client to all others, with the bounds and the fairness
rules the package docstring of :mod:`hil.transports.canhub` describes: per-client output
queues tagged by sender, pausing the main filler of a congested reader, dropping flooders,
stalled and silent clients, a connection limit. Its command line is ``canhub.main``.
"""

from __future__ import annotations

import contextlib
import logging
import os
import select
import socket
import time
from collections import deque

from hil.transports.candump_log import CandumpLog
from hil.transports.canhub_queues import (
    DRAIN_WINDOW_S,
    FLOOD_PAUSES,
    HIGH_WATER,
    MAX_CLIENT_BUFFER,
    FairQueues,
    _Client,
)
from hil.transports.canhub_wire import HOST, RECORD_SIZE, unix_name

__all__ = ["FLOOD_PAUSES", "HIGH_WATER", "MAX_CAPTURE_HOLD", "MAX_CLIENTS",
           "MAX_CLIENT_BUFFER", "SILENT_TIMEOUT_S", "STALL_TIMEOUT_S", "HubServer"]

#: connections beyond this many are closed at once
MAX_CLIENTS = 32
#: a client that sent nothing for this long (s) is dropped
SILENT_TIMEOUT_S = 30.0
#: a client whose socket took nothing of its backlog for this long (s) is dropped
STALL_TIMEOUT_S = 10.0
#: the capture held in memory at most (bytes; ``--capture-hold-mb`` asks up to this)
MAX_CAPTURE_HOLD = 16 << 20
SCAN_S = 0.25

log = logging.getLogger("hil.transports.canhub")  # the name the hub has always logged under


class HubServer(FairQueues):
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
