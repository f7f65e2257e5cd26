"""The vehicle CAN bus through python-can: one class for every backend.

``CanTransport(interface, channel, **options)`` opens ``can.Bus`` with python-can's own
configuration rules (arguments first, then CAN_INTERFACE / CAN_CHANNEL and can.rc), sends a
tick's frames in one go and receives (id, data) pairs. Backends used here: ``socketcan``
(vcan0, where the kernel has CAN), ``torkhub`` (the CAN bus server on 127.0.0.1 of
:mod:`hil.transports.canhub`), ``remote`` (python-can-remote), ``udp_multicast`` (netns only: a
private network namespace; see :mod:`hil.transports.netns`), ``virtual`` (one process).

System calls per tick are the cost that matters (a lockstep tick is ten frames each way, and
a system call in a user-mode Linux guest costs 16-80 us), so the three backends the processes
fly on get a direct path under python-can's bus (:mod:`hil.transports.fastpath`): the hub's
records in one ``send`` and one ``recv``; socketcan and udp_multicast on the bus's own socket,
a tick's frames in one ``sendmmsg`` and everything queued in one ``recvmmsg``. The others go
through python-can's ``send`` / ``recv`` per frame. :meth:`CanTransport.recv_batch` hands over
everything that is pending at once (waiting in one ``ppoll`` when nothing is; on socketcan
the wait is the ``recvmmsg`` itself, blocking until the first frame: one call a wait).

python-can's ``udp_multicast`` (in the netns) delivers a node its own frames and does not
isolate groups that share a port, so every node drops the ids it sends itself (the bus nodes
know them) and every virtual bus gets its own group and port.
"""

from __future__ import annotations

import contextlib
import os
import time
from typing import Any

import can

from hil.transports.base import Transport, TransportError
from hil.transports.fastpath import fast_path
from hil.transports.mmsg import Waiter
from hil.transports.probe import AnswerProbe
from protocol.packet import Link, Packet

_CAN, _new = Link.CAN, tuple.__new__

MULTICAST_GROUP = "239.74.163.2"  # administratively scoped IPv4 group (with hop_limit = 0)

__all__ = ["CanTransport", "TransportError", "multicast_allowed", "parse_can_options"]


def parse_can_options(items: list[str]) -> dict[str, Any]:
    """``--can-option KEY=VALUE`` arguments into python-can bus arguments (digits: int)."""
    out: dict[str, Any] = {}
    for it in items:
        k, sep, v = it.partition("=")
        if not sep or not k:
            raise ValueError(f"--can-option {it!r}: expected KEY=VALUE")
        out[k] = int(v) if v.isdigit() else v
    return out


def multicast_allowed() -> bool:
    """udp_multicast is allowed only in a private network namespace (set up by netns.py)."""
    return os.environ.get("TORK_PRIVATE_NETNS") == "1"


class CanTransport(Transport):
    """The vehicle CAN bus through python-can (:class:`hil.transports.base.Transport`):
    ``interface`` and ``channel`` as python-can takes them (None: its configuration),
    ``options`` more bus arguments; ``spin_s``: in :meth:`recv_batch`, poll this long before
    sleeping in ``ppoll`` (lockstep on an idle machine; 0: sleep at once). ``ignore_ids``: the
    ids this node sends itself, dropped when the bus echoes them (counted in ``echoes``)."""

    kind = "can"

    def __init__(self, interface: str | None = None, channel: str | None = None,
                 spin_s: float = 0.0, **options: Any) -> None:
        super().__init__()
        cfg = can.util.load_config(config={k: v for k, v in
                                           (("interface", interface), ("channel", channel))
                                           if v is not None})
        iface = cfg.get("interface")
        if iface == "udp_multicast":  # only in a private netns, and with hop_limit = 0
            if options.get("hop_limit", 0) != 0:
                raise TransportError(f"udp_multicast hop_limit={options['hop_limit']!r}: only 0 "
                                     "(never routed off this host)")
            if not multicast_allowed():
                raise TransportError("udp_multicast outside a private netns would leave the "
                                     "host: run it through hil.transports.netns")
            options["hop_limit"] = 0
            options.setdefault("fd", False)
        try:
            self.bus = can.Bus(interface=iface, channel=cfg.get("channel"), **options)
        except (can.CanError, OSError, ValueError, ImportError) as exc:
            raise TransportError(f"cannot open CAN bus {iface}:{cfg.get('channel')}: "
                                 f"{exc}") from exc
        self.interface, self.channel = iface, cfg.get("channel")
        self.spin_s = max(0.0, float(spin_s))
        self.sent = 0
        self.received = 0
        self.echoes = 0
        self.ignore_ids: set[int] = set()  # our own frames, when the bus echoes them
        self._fast = fast_path(self.bus, iface)
        if self._fast is not None and options.get("receive_own_messages"):
            self._fast.echoes = True
        self._more = False  # the last read may have left frames queued
        self._waiter: Waiter | None = None
        #: lockstep: spin to the answer's due time and look once (hil.transports.probe)
        self.probe: AnswerProbe | None = None

    # --- sending --------------------------------------------------------------------------
    def send(self, frames: list[Packet], timestamp: float = 0.0, tick: int = 0) -> None:
        """Send frames (CAN :class:`Packet` s) in order; a bus error (the hub or the interface
        lost) is a :class:`TransportError`."""
        try:
            if self._fast is not None:
                self._fast.send(frames, timestamp)
                # a bus that echoes has our frames queued for us already: the next read
                # takes them before it waits (one wake-up per tick fewer)
                self._more = self._more or self._fast.echoes
                if self.probe is not None:
                    self.probe.sent()
            else:
                for _, fid, data in frames:
                    self.bus.send(can.Message(arbitration_id=fid, data=data,
                                              is_extended_id=False, timestamp=timestamp))
        except can.CanError as exc:
            raise TransportError(f"CAN send failed: {exc}") from exc
        except OSError as exc:
            raise TransportError(f"CAN send failed: {exc}") from exc
        self.sent += len(frames)

    # --- receiving ------------------------------------------------------------------------
    def recv_batch(self, timeout: float | None) -> list[Packet]:
        """Every frame from other nodes that is pending, waiting at most about ``timeout``
        (None: for ever) for the first; [] when none came. A bus error is a
        :class:`TransportError`."""
        if self._pending:
            return self._take_pending()
        try:
            if self._fast is None:
                return self._recv_generic(timeout)
            return self._recv_fast(timeout)
        except can.CanError as exc:
            raise TransportError(f"CAN receive failed: {exc}") from exc
        except OSError as exc:
            raise TransportError(f"CAN receive failed: {exc}") from exc

    def _keep(self, frames: list[tuple[int, bytes]]) -> list[Packet]:
        """The frames of other nodes, as packets (counted)."""
        ignore = self.ignore_ids
        n = len(frames)
        out = [_new(Packet, (_CAN, i, d)) for i, d in frames if i not in ignore]
        self.echoes += n - len(out)
        self.received += len(out)
        return out

    def _recv_fast(self, timeout: float | None) -> list[Packet]:
        fast = self._fast
        if self._more:  # frames may be queued already: no wait before the read
            frames, self._more = fast.drain()
            out = self._keep(frames)
            if out or timeout == 0.0:
                return out
        elif timeout == 0.0:
            frames, self._more = fast.drain()
            return self._keep(frames)
        probe = self.probe
        if probe is not None and probe.spin(timeout):
            frames, self._more = fast.drain()
            out = self._keep(frames)
            probe.result(bool(out))
            if out:
                return out
        if self.spin_s > 0.0:
            end = time.perf_counter() + (self.spin_s if timeout is None
                                         else min(self.spin_s, timeout))
            while True:
                frames, self._more = fast.drain()
                out = self._keep(frames)
                if out:
                    return out
                if time.perf_counter() >= end:
                    break
        if self._waiter is None:
            self._waiter = Waiter(fast.fileno())
        # socketcan: the wait and the read in one blocking recvmmsg (one system call a tick
        # fewer; each costs 16-80 us in the user-mode Linux guest)
        wait_drain = getattr(fast, "wait_drain", None)
        deadline = None
        wait = timeout
        while True:
            if wait_drain is not None:
                frames, self._more, woken = wait_drain(wait)
                if not woken:
                    if timeout is None:  # a signal ended the wait: wait on
                        continue
                    return []
            elif not self._waiter.wait(wait):
                if timeout is None:  # a signal ended the wait: wait on
                    continue
                return []
            else:
                frames, self._more = fast.drain()
            out = self._keep(frames)
            if out:
                if probe is not None:
                    probe.woken()
                return out
            if timeout == 0.0:
                return out
            # only our own echoes, error or foreign frames: wait on, against one deadline
            # (taken now, so the whole call lasts at most about twice ``timeout``)
            if timeout is not None:
                if deadline is None:
                    deadline = time.monotonic() + timeout
                wait = deadline - time.monotonic()
                if wait <= 0.0:
                    return []

    def _recv_generic(self, timeout: float | None) -> list[Packet]:
        """python-can's ``recv`` per frame: the first with ``timeout``, then what is queued."""
        out: list[Packet] = []
        deadline = None if timeout is None else time.monotonic() + timeout
        wait = timeout
        while True:
            msg = self.bus.recv(wait)
            if msg is None:
                if out:
                    return out
                if deadline is not None:
                    wait = deadline - time.monotonic()
                    if wait <= 0.0:
                        return out
                continue
            if msg.arbitration_id in self.ignore_ids:
                self.echoes += 1
            elif not (msg.is_error_frame or msg.is_remote_frame):
                self.received += 1
                out.append(Packet(_CAN, msg.arbitration_id, bytes(msg.data)))
            if out:
                wait = 0.0
            elif deadline is not None:
                wait = max(0.0, deadline - time.monotonic())

    def close(self) -> None:
        """Shut the python-can bus down (errors while closing are passed over)."""
        with contextlib.suppress(Exception):
            self.bus.shutdown()

    def stats(self) -> dict:
        """Frames sent, received and echoed, and the fast path's own counters."""
        out = {"interface": self.interface, "channel": str(self.channel),
               "frames_sent": self.sent, "frames_received": self.received,
               "own_frames_echoed": self.echoes}
        if self._fast is not None:
            out.update(self._fast.stats())
        if self.probe is not None:
            out.update(self.probe.stats())
        return out
