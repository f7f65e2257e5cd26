"""MAVLink over UDP on 127.0.0.1: each end binds its own port and sends to the other's.

One datagram may carry several MAVLink packets (a tick's messages go out together); the
receiving decoder frames each datagram on its own and refuses one that is not whole packets
(:func:`protocol.mavlink.framing.tile`), so nothing is carried to the next. A tick's
datagrams go out in one ``sendmmsg`` and :meth:`UdpTransport.recv_batch` takes everything
queued in one ``recvmmsg`` (:mod:`hil.transports.mmsg`), waiting in one ``ppoll`` when nothing
is: a few system calls per tick, whatever the tick carries.
"""

from __future__ import annotations

import argparse
import socket
import time

from hil.transports.base import Transport
from hil.transports.mmsg import MultiSocket, Waiter
from hil.transports.probe import AnswerProbe
from protocol.mavlink import MavlinkLink
from protocol.packet import Packet

_packet = MavlinkLink.packet

HOST = "127.0.0.1"
MAX_DATAGRAM = 1 << 16


def udp_port(text: str) -> int:
    """argparse type: a UDP port number 1..65535."""
    try:
        port = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a port number") from None
    if not 1 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"port {port} outside 1..65535")
    return port


class UdpTransport(Transport):
    """MAVLink datagrams on 127.0.0.1 (:class:`hil.transports.base.Transport`): bound to
    ``local_port``, sending to ``peer_port``; ``spin_s``: poll this long before sleeping in
    ``recv`` / ``recv_batch`` (lockstep on an idle machine; 0: sleep at once, as in real
    time)."""

    kind = "mavlink"

    def __init__(self, local_port: int, peer_port: int, spin_s: float = 0.0) -> None:
        super().__init__()
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        self.sock.bind((HOST, local_port))
        self.sock.setblocking(False)
        self.spin_s = spin_s
        self.peer = (HOST, peer_port)
        self.ms = MultiSocket(self.sock, MAX_DATAGRAM, 16, self.peer)
        self.waiter = Waiter(self.ms.fd)
        self._spin_buf = bytearray(MAX_DATAGRAM)  # the spin's receive buffer
        self._more = False
        self.sent = 0
        self.received = 0
        self.bytes_sent = 0
        self.bytes_received = 0
        self.dropped_tx = 0  # datagrams the socket did not take (buffer full)
        self.signing = None  # the link's protocol.mavlink.signing.Signing (its counts here)
        #: lockstep: spin to the answer's due time and look once (hil.transports.probe)
        self.probe: AnswerProbe | None = None

    def send(self, datagrams: list[Packet], timestamp: float = 0.0, tick: int = 0) -> None:
        """Send the non-empty datagrams (MAVLink :class:`Packet` s) in order, in one system
        call."""
        out = [p.data for p in datagrams if p.data]
        if not out:
            return
        n = self.ms.send_all(out)
        if n < len(out):  # UDP: a full buffer loses datagrams (lockstep asks again)
            self.dropped_tx += len(out) - n
        self.sent += len(out)
        self.bytes_sent += sum(map(len, out))
        if self.probe is not None:
            self.probe.sent()

    def recv_batch(self, timeout: float | None) -> list[Packet]:
        """Every datagram queued, waiting at most ``timeout`` (None: for ever) for the first;
        [] when none came."""
        if self._pending:
            return self._take_pending()
        if self._more or timeout == 0.0:
            out, self._more = self.ms.recv_all()
            if out or timeout == 0.0:
                return self._count(out)
        probe = self.probe
        if probe is not None and probe.spin(timeout):
            out, self._more = self.ms.recv_all()
            probe.result(bool(out))
            if out:
                return self._count(out)
        if self.spin_s > 0.0:  # poll with the cheapest call, then take the rest at once
            end = time.perf_counter() + (self.spin_s if timeout is None
                                         else min(self.spin_s, timeout))
            buf, recv_into = self._spin_buf, self.sock.recv_into
            while True:
                try:
                    n = recv_into(buf)
                except (BlockingIOError, ConnectionRefusedError):
                    if time.perf_counter() >= end:
                        break
                    continue
                rest, self._more = self.ms.recv_all()
                return self._count([bytes(buf[:n]), *rest])
        while True:
            if not self.waiter.wait(timeout):
                if timeout is None:  # a signal ended the wait: wait on
                    continue
                return []
            out, self._more = self.ms.recv_all()
            if out and probe is not None:
                probe.woken()
            if out or timeout is not None:
                return self._count(out)

    def _count(self, out: list[bytes]) -> list[Packet]:
        self.received += len(out)
        self.bytes_received += sum(map(len, out))
        return [_packet(d) for d in out]

    def close(self) -> None:
        """Close the socket."""
        self.sock.close()

    def stats(self) -> dict:
        """Datagrams and bytes each way, datagrams not sent or truncated; the signing's
        counts when the link signs."""
        out = {"datagrams_sent": self.sent, "datagrams_received": self.received,
               "bytes_sent": self.bytes_sent, "bytes_received": self.bytes_received,
               "datagrams_not_sent": self.dropped_tx, "datagrams_truncated": self.ms.truncated}
        if self.signing is not None:
            out["signing"] = self.signing.stats()
        if self.probe is not None:
            out.update(self.probe.stats())
        return out


def free_udp_ports(n: int) -> list[int]:
    """n distinct free UDP ports on 127.0.0.1 (bound then released)."""
    return free_ports(n, socket.SOCK_DGRAM)


def free_ports(n: int, kind: int = socket.SOCK_STREAM) -> list[int]:
    """n distinct free ports of ``kind`` (TCP or UDP) on 127.0.0.1 (bound then released)."""
    socks, ports = [], []
    try:
        for _ in range(n):
            s = socket.socket(socket.AF_INET, kind)
            s.bind((HOST, 0))
            socks.append(s)
            ports.append(s.getsockname()[1])
    finally:
        for s in socks:
            s.close()
    return ports
