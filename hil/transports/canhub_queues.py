"""The CAN hub's per-client output queues and their fairness rules (the package docstring of
:mod:`hil.transports.canhub`): :class:`_Client` (a client's partial input record and its
output queue, pieces tagged by sender) and :class:`FairQueues`, the part of
:class:`hil.transports.canhub_server.HubServer` that queues what a socket does not take,
sends it when the socket is writable, pauses the main filler of a congested reader and drops a
flooder or a reader that stopped reading.
"""

from __future__ import annotations

import contextlib
import itertools
import logging
import math
import select
import socket
import time
from collections import deque

__all__ = ["DRAIN_WINDOW_S", "FLOOD_PAUSES", "HIGH_WATER", "IOV_MAX", "MAX_CLIENT_BUFFER",
           "FairQueues"]

#: a client with more than this queued (bytes) has stopped reading: the hub drops it
MAX_CLIENT_BUFFER = 256 << 10
#: a reader's backlog past this (bytes) makes the sender that filled most of it wait
HIGH_WATER = 64 << 10
#: a sender paused this many times for filling a reader's queue is dropped as a flooder
FLOOD_PAUSES = 4
#: a reader that took bytes within this window (s) reads (a fuller queue is a sender's doing);
#: the kernel's socket buffers (MBs on loopback) drain before the hub's queue does
DRAIN_WINDOW_S = 1.0
IOV_MAX = 512

log = logging.getLogger("hil.transports.canhub")  # the name the hub has always logged under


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


class FairQueues:
    """The queues and fairness rules of :class:`hil.transports.canhub_server.HubServer`
    (which owns the sockets, ``clients``, ``poller``, ``_drop`` and the limits)."""

    clients: dict[socket.socket, _Client]
    _conn_of: dict[_Client, socket.socket]
    high_water: int
    max_client_buffer: int
    flood_pauses: int
    dropped_clients: int
    dropped_flooders: int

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

