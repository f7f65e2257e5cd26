"""The transport interface every process-facing transport implements, and the decorators on it.

A :class:`Transport` moves :class:`protocol.packet.Packet` s between this process and the
others: ``send(packets, timestamp, tick)`` in order, ``recv_batch(timeout)`` everything pending
(waiting at most about ``timeout`` for the first), ``recv(timeout)`` one at a time, ``close()``,
``stats()`` (a JSON-able dict), and the counters ``sent`` / ``received``. A failure of the bus
or link is a :class:`TransportError`. Implementations: :class:`hil.transports.can_link.
CanTransport` (python-can, any backend), :class:`hil.transports.mavlink_udp.UdpTransport`.

Below CanTransport, the direct paths under python-can's bus (:mod:`hil.transports.fastpath`,
one per backend, the hub client :class:`hil.transports.canhub_client.CanHubBus` behind one)
implement :class:`FramePath`.

A :class:`TransportDecorator` is a transport around another: :class:`TappedTransport` hands
every packet sent or received to a capture writer; :class:`hil.faults.FaultyTransport` applies
the bus faults to what is sent.
"""

from __future__ import annotations

import abc
import collections
from typing import Any, Protocol

from protocol.packet import Packet

__all__ = ["FramePath", "Tap", "TappedTransport", "Transport", "TransportDecorator",
           "TransportError"]


class TransportError(RuntimeError):
    """The bus or link failed (could not be opened, lost, or refused a frame)."""


class Transport(abc.ABC):
    """Packets in, packets out, counted (see the module docstring). ``kind``: the link
    (``can``, ``mavlink``)."""

    kind = "?"
    sent = 0
    received = 0

    def __init__(self) -> None:
        self._pending: collections.deque[Packet] = collections.deque()

    @abc.abstractmethod
    def send(self, packets: list[Packet], timestamp: float = 0.0, tick: int = 0) -> None:
        """Send ``packets`` in order (``timestamp``: their sim time, s; ``tick``: the control
        tick they belong to, for a decorator that keys on it; a plain transport ignores it)."""

    @abc.abstractmethod
    def recv_batch(self, timeout: float | None) -> list[Packet]:
        """Every packet pending, waiting at most about ``timeout`` (None: for ever) for the
        first; [] when none came."""

    def recv(self, timeout: float | None) -> Packet | None:
        """The next packet, or None after ``timeout``."""
        if not self._pending:
            self._pending.extend(self.recv_batch(timeout))
        return self._pending.popleft() if self._pending else None

    def _take_pending(self) -> list[Packet]:
        """What :meth:`recv` read ahead and has not handed out (a batch's first)."""
        out = list(self._pending)
        self._pending.clear()
        return out

    @abc.abstractmethod
    def close(self) -> None:
        """Release the socket or bus (idempotent)."""

    @abc.abstractmethod
    def stats(self) -> dict:
        """Counters, JSON-able."""

    def __enter__(self) -> Transport:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class FramePath(abc.ABC):
    """A direct path under a python-can bus: ``fileno()`` to wait on, ``drain()`` (no waiting)
    -> (frames as (id, data), whether more may be queued), ``send(packets, timestamp)``,
    ``stats()``; ``echoes``: the bus hands a node its own frames back."""

    echoes = False

    @abc.abstractmethod
    def fileno(self) -> int: ...

    @abc.abstractmethod
    def drain(self) -> tuple[list[tuple[int, bytes]], bool]: ...

    @abc.abstractmethod
    def send(self, frames: Any, timestamp: float) -> None: ...

    def stats(self) -> dict:
        return {}


class TransportDecorator(Transport):
    """A transport around ``inner``: everything not overridden goes to it."""

    def __init__(self, inner: Transport) -> None:
        super().__init__()
        self.inner = inner
        self.kind = inner.kind

    sent = property(lambda self: self.inner.sent)
    received = property(lambda self: self.inner.received)

    def send(self, packets: list[Packet], timestamp: float = 0.0, tick: int = 0) -> None:
        self.inner.send(packets, timestamp, tick)

    def recv_batch(self, timeout: float | None) -> list[Packet]:
        return self.inner.recv_batch(timeout)

    def close(self) -> None:
        self.inner.close()

    def stats(self) -> dict:
        return self.inner.stats()

    def __getattr__(self, name: str) -> Any:  # the inner transport's own attributes
        if name == "inner":
            raise AttributeError(name)
        return getattr(self.inner, name)


class Tap(Protocol):
    """What a capture writer offers (:class:`hil.recording.CandumpWriter`, ``TlogWriter``)."""

    def packets(self, t_s: float, packets: list[Packet]) -> None: ...


class TappedTransport(TransportDecorator):
    """Hands every packet sent (with its timestamp) and received (with :attr:`rx_time`, the
    sim time the owner says it is now; default the last send's) to ``tap``."""

    def __init__(self, inner: Transport, tap: Tap) -> None:
        super().__init__(inner)
        self.tap = tap
        self.rx_time = 0.0

    def send(self, packets: list[Packet], timestamp: float = 0.0, tick: int = 0) -> None:
        self.inner.send(packets, timestamp, tick)
        self.rx_time = timestamp
        self.tap.packets(timestamp, packets)

    def recv_batch(self, timeout: float | None) -> list[Packet]:
        pkts = self.inner.recv_batch(timeout)
        if pkts:
            self.tap.packets(self.rx_time, pkts)
        return pkts
