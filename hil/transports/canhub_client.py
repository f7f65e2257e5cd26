"""``CanHubBus``: python-can's ``torkhub`` interface, the client of the CAN hub of
:mod:`hil.transports.canhub`.

``can.Bus(interface="torkhub", channel="127.0.0.1:PORT")`` (registered as an entry point; also
CAN_INTERFACE/CAN_CHANNEL and can.rc) connects to the hub's local socket when it has one, else
to 127.0.0.1:PORT over TCP. ``send`` queues the frame and writes immediately unless the caller
groups frames with ``with bus.batch(): ...``; :meth:`CanHubBus.write_queued` writes what is
queued, waiting at most ``tx_timeout_s`` (5 s) for a hub that does not read, and
``flush_tx_buffer()`` discards it unsent (python-can's contract for that name). Every failure of the
connection (the hub gone, reset, or not reading within that time) is a
``can.CanOperationError``, and so is every later call on that bus: a write cut off mid-record
leaves the stream unusable. ``send_raw`` / ``drain_raw`` move (id, data) pairs without
``can.Message`` objects: what :class:`hil.transports.can_link.CanTransport` uses.
"""

from __future__ import annotations

import contextlib
import errno
import select
import socket
import time
from collections.abc import Iterator
from typing import Any

import can

from hil.transports import canhub_wire as wire


def _connect(port: int, local: bool) -> socket.socket:
    """A stream to the hub on ``port``: its local socket when it has one (``local``), else
    127.0.0.1 over TCP."""
    if local:
        with contextlib.suppress(OSError, AttributeError):
            s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            try:
                s.connect(wire.unix_name(port))
                return s
            except OSError:
                s.close()
                raise
    s = socket.create_connection((wire.HOST, port), timeout=1.0)
    s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    return s


class CanHubBus(can.BusABC):
    """python-can bus on the hub: ``can.Bus(interface="torkhub", channel="127.0.0.1:PORT")``."""

    def __init__(self, channel: Any = None, connect_timeout_s: float = 5.0,
                 spin_us: float = 0.0, tx_timeout_s: float = 5.0, local: bool = True,
                 **kwargs: Any):
        host, _, port = str(channel or "").rpartition(":")
        if host not in ("127.0.0.1", "localhost") or not port.isdigit():
            raise can.CanInitializationError(
                f"torkhub channel must be 127.0.0.1:PORT, got {channel!r}")
        deadline = time.monotonic() + connect_timeout_s
        while True:
            try:
                self._sock = _connect(int(port), local)
                break
            except OSError as exc:
                if time.monotonic() > deadline or exc.errno not in (
                        errno.ECONNREFUSED, errno.ECONNRESET, None):
                    raise can.CanInitializationError(f"cannot reach the CAN hub: {exc}") from exc
                time.sleep(0.01)
        self._sock.setblocking(False)
        self._rx = bytearray()
        self.spin_s = float(spin_us) * 1e-6  # poll before sleeping in recv (lockstep)
        self._tx: list[bytes] = []
        self._batch = 0
        self.tx_timeout_s = float(tx_timeout_s)  # longest wait for a hub that does not read
        self._lost: str | None = None  # why the connection is unusable
        self.channel_info = f"torkhub {wire.HOST}:{port}"
        super().__init__(channel=channel, **kwargs)

    def fileno(self) -> int:
        return self._sock.fileno()

    @contextlib.contextmanager
    def batch(self) -> Iterator[None]:
        """Group the frames sent inside into one write (one tick's frames)."""
        self._batch += 1
        try:
            yield
        finally:
            self._batch -= 1
            if self._batch == 0:
                self.write_queued()

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        """Queue ``msg`` and, outside a batch, write it (``timeout``: at most that long
        waiting for the hub, default ``tx_timeout_s``)."""
        self._tx.append(wire.pack(msg))
        if not self._batch:
            self.write_queued(timeout)

    # --- the raw path (no can.Message objects): what CanTransport uses on this backend ------

    def send_raw(self, frames, timestamp: float = 0.0) -> None:
        """Send standard-id data frames in one write: (id, data) pairs or anything whose last
        two items are the id and the data (a :class:`protocol.packet.Packet`)."""
        rec = wire.RECORD.pack
        self._tx.extend([rec(timestamp, f[-2] & wire.ID_MASK, len(f[-1]), f[-1]) for f in frames])
        if not self._batch:
            self.write_queued()

    def recv_raw(self, timeout: float | None) -> tuple[int, bytes] | None:
        """The next standard-id data frame as (id, data), or None after ``timeout``; extended
        and remote frames are passed over."""
        while True:
            if len(self._rx) < wire.RECORD_SIZE and not self._fill(timeout):
                return None
            _, aid, dlc, data = wire.RECORD.unpack_from(self._rx)
            del self._rx[:wire.RECORD_SIZE]
            if not aid & (wire.EXT_FLAG | wire.RTR_FLAG):
                return aid, data[:min(dlc, 8)]

    def drain_raw(self) -> tuple[list[tuple[int, bytes]], bool]:
        """Every complete standard-id data frame the hub has sent so far, as (id, data),
        without waiting (one ``recv``), and whether more may be queued (the read filled its
        buffer). Extended and remote frames are passed over."""
        if self._tx:
            self.write_queued()
        elif self._lost is not None:
            raise can.CanOperationError(self._lost)
        try:
            chunk = self._sock.recv(wire.RECV_SIZE)
        except BlockingIOError:
            chunk = b"" if self._rx else None  # records left by recv_raw come first
            if chunk is None:
                return [], False
        except OSError as exc:
            raise self._fail(f"CAN hub connection lost: {exc}") from exc
        else:
            if not chunk:
                raise self._fail("CAN hub closed the connection")
        more = len(chunk) == wire.RECV_SIZE
        if self._rx:
            self._rx += chunk
            chunk = bytes(self._rx)
            self._rx.clear()
        n = len(chunk) - len(chunk) % wire.RECORD_SIZE
        if n != len(chunk):
            self._rx += chunk[n:]
            chunk = chunk[:n]
        skip = wire.EXT_FLAG | wire.RTR_FLAG
        return [(aid, data if dlc >= 8 else data[:dlc])
                for _, aid, dlc, data in wire.RECORD.iter_unpack(chunk) if not aid & skip], more

    def _fill(self, timeout: float | None) -> bool:
        """Read what the hub sent (after flushing ours), polling ``spin_s`` first; False on
        timeout or a partial record."""
        self.write_queued()
        chunk = None
        sock = self._sock
        try:
            if self.spin_s > 0.0:
                end = time.perf_counter() + (self.spin_s if timeout is None
                                             else min(self.spin_s, timeout))
                while chunk is None:
                    try:
                        chunk = sock.recv(65536)
                    except BlockingIOError:
                        if time.perf_counter() >= end:
                            break
            if chunk is None:
                # select, not a socket timeout: Python's socket timeouts wait in whole
                # milliseconds, which a real-time loop cannot afford
                if not select.select([sock], [], [], timeout)[0]:
                    return False
                chunk = sock.recv(65536)
        except BlockingIOError:
            return False
        except OSError as exc:
            raise self._fail(f"CAN hub connection lost: {exc}") from exc
        if not chunk:
            raise self._fail("CAN hub closed the connection")
        self._rx += chunk
        return len(self._rx) >= wire.RECORD_SIZE

    def _fail(self, why: str) -> can.CanOperationError:
        """Mark the connection unusable (every later call raises) and say why."""
        self._lost = why
        self._tx.clear()
        return can.CanOperationError(why)

    def flush_tx_buffer(self) -> None:
        """Discard the frames queued and not yet written (python-can's ``BusABC`` contract:
        nothing is sent)."""
        self._tx.clear()

    def write_queued(self, timeout: float | None = None) -> None:
        """Write what is queued; wait at most ``timeout`` (default ``tx_timeout_s``) while
        the hub does not take it, then raise ``can.CanOperationError``."""
        if self._lost is not None:
            raise can.CanOperationError(self._lost)
        if not self._tx:
            return
        view = memoryview(b"".join(self._tx))
        self._tx.clear()
        limit = self.tx_timeout_s if timeout is None else max(0.0, float(timeout))
        deadline = None
        try:
            while view:  # the socket is non-blocking: wait while its buffer is full
                try:
                    view = view[self._sock.send(view):]
                except BlockingIOError:
                    now = time.monotonic()
                    if deadline is None:
                        deadline = now + limit
                    if now >= deadline:
                        raise self._fail(f"CAN hub connection lost: the hub did not take "
                                         f"the frames within {limit:g} s ({len(view)} bytes "
                                         f"not sent)") from None
                    select.select([], [self._sock], [], deadline - now)
        except OSError as exc:
            raise self._fail(f"CAN hub connection lost: {exc}") from exc

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        if len(self._rx) < wire.RECORD_SIZE and not self._fill(timeout):
            return None, False
        msg = wire.unpack(memoryview(self._rx)[:wire.RECORD_SIZE])
        del self._rx[:wire.RECORD_SIZE]
        return msg, False

    def shutdown(self) -> None:
        with contextlib.suppress(OSError, can.CanError):
            self.write_queued(min(self.tx_timeout_s, 1.0))
        with contextlib.suppress(OSError):
            self._sock.close()
        super().shutdown()
