"""Direct paths under python-can's bus for the backends the processes fly on.

python-can moves one ``can.Message`` per call and waits in a ``select`` per frame (socketcan:
``select`` + ``recvmsg`` to receive, ``select`` + ``send`` to send; udp_multicast: ``select`` +
``recvfrom`` + ``ioctl``); a lockstep tick is ten frames each way. These paths keep python-can
for opening, configuring (filters, own-message echo, FD) and closing the bus, and move a
tick's frames on the bus's own socket in as few system calls as the backend allows:

* ``torkhub``: the hub's records, a tick in one ``send`` and one ``recv``
  (:meth:`hil.transports.canhub.CanHubBus.drain_raw`);
* ``socketcan``: ``struct can_frame`` on the raw CAN socket, one ``sendmmsg`` per tick, one
  ``recvmmsg`` for everything queued (:mod:`hil.transports.mmsg`);
* ``udp_multicast`` (IPv4): python-can's datagrams (a msgpack map per frame, byte for byte
  what ``can.interfaces.udp_multicast`` sends), one ``sendmmsg`` / ``recvmmsg``.

Each path is a :class:`hil.transports.base.FramePath`: ``fileno()`` (to wait on), ``drain() ->
(frames, more)`` (no waiting; frames as (id, data) pairs; ``more``: the read was full, read
again before waiting), ``send(packets, timestamp)`` (:class:`protocol.packet.Packet` s),
``stats()`` and ``echoes`` (the bus hands a node its own frames back).
Error, remote and extended frames are counted and passed over (the TORK bus is standard-id
data frames); a datagram that is not a frame is counted, never raised.
"""

from __future__ import annotations

import contextlib
import select
import socket
import struct
import time
from collections.abc import Sequence
from typing import Any

import can

from hil.transports.base import FramePath, TransportError
from hil.transports.mmsg import MultiSocket
from protocol.packet import Packet

__all__ = ["TransportError", "fast_path"]

CAN_EFF_FLAG, CAN_RTR_FLAG, CAN_ERR_FLAG = 0x80000000, 0x40000000, 0x20000000
CAN_SFF_MASK = 0x7FF
CAN_FRAME = struct.Struct("=IB3x8s")  # struct can_frame: id, len, pad, res0, len8_dlc, data
CAN_HEAD = struct.Struct("=IB")
TX_TIMEOUT_S = 1.0  # longest wait for a transmit queue that stays full
#: socketcan: the receive queue asked for (SO_RCVBUFFORCE where allowed, else SO_RCVBUF up to
#: rmem_max). The default 212992 bytes hold ~300 frames; a node that answers every frame
#: (tests/test_socketcan.py's jammer, in SCHED_FIFO beside plant and autopilot on the guest's
#: one CPU) can burst more than that while the loop waits its turn: the likely cause of the
#: 3 frames that run lost once under load 13 (counter jumps; candump, with a 16 MB queue,
#: had them). Memory is taken only for frames queued.
RCVBUF_BYTES = 4 << 20
SO_RCVBUFFORCE = getattr(socket, "SO_RCVBUFFORCE", 33)


def fast_path(bus: can.BusABC, interface: str | None) -> Any | None:
    """The direct path for ``bus``, or None (then python-can's per-frame calls serve)."""
    if interface == "torkhub" and hasattr(bus, "drain_raw"):
        return _HubPath(bus)
    if interface == "socketcan" and getattr(bus, "channel", "") and hasattr(bus, "socket"):
        if not bus.filters or getattr(bus, "_is_filtered", False):  # kernel filters only
            return _SocketcanPath(bus)
    if interface == "udp_multicast" and not bus.filters:
        mc = getattr(bus, "_multicast", None)
        if mc is not None and getattr(mc, "ip_version", 0) == 4:
            return _MulticastPath(bus)
    return None


class _HubPath(FramePath):
    echoes = False  # the hub never sends a client its own frames

    def __init__(self, bus) -> None:
        self.bus = bus
        self.fileno = bus.fileno  # bound once: no call through the methods below per tick
        self.drain = bus.drain_raw

    def fileno(self) -> int:
        return self.bus.fileno()

    def drain(self) -> tuple[list[tuple[int, bytes]], bool]:
        return self.bus.drain_raw()

    def send(self, frames: Sequence[Packet], timestamp: float) -> None:
        self.bus.send_raw(frames, timestamp)

    def stats(self) -> dict:
        return {}


class _DatagramPath(FramePath):
    """Shared by socketcan and udp_multicast: sends that wait (``select``) only while the
    socket's queue is full, at most ``TX_TIMEOUT_S``."""

    ms: MultiSocket

    def fileno(self) -> int:
        return self.ms.fd

    def _send_all(self, datagrams: list[bytes]) -> None:
        sent = self.ms.send_all(datagrams)
        deadline = None
        while sent < len(datagrams):
            now = time.monotonic()
            deadline = deadline or now + TX_TIMEOUT_S
            if now >= deadline or not select.select((), (self.ms.fd,), (), deadline - now)[1]:
                raise can.CanOperationError(f"Transmit buffer full ({len(datagrams) - sent} "
                                            f"frames not sent within {TX_TIMEOUT_S:g} s)")
            sent += self.ms.send_all(datagrams[sent:])


class _SocketcanPath(_DatagramPath):
    def __init__(self, bus) -> None:
        self.echoes = False  # True with receive_own_messages (set by CanTransport)
        fd = getattr(bus, "protocol", None) is can.CanProtocol.CAN_FD
        for opt in (SO_RCVBUFFORCE, socket.SO_RCVBUF):  # the first that the kernel allows
            with contextlib.suppress(OSError):
                bus.socket.setsockopt(socket.SOL_SOCKET, opt, RCVBUF_BYTES)
                break
        self.ms = MultiSocket(bus.socket, 72 if fd else CAN_FRAME.size, 64)
        self.error_frames = 0
        self.other_frames = 0  # remote or extended-id frames

    def drain(self) -> tuple[list[tuple[int, bytes]], bool]:
        datagrams, more = self.ms.recv_all()
        return self._frames(datagrams), more

    def wait_drain(self, timeout: float | None) -> tuple[list[tuple[int, bytes]], bool, bool]:
        """The wait and the read in one blocking ``recvmmsg`` (:meth:`MultiSocket.recv_wait`):
        (frames, more, woken); one system call a wait fewer than ``ppoll`` + :meth:`drain`."""
        datagrams, more, woken = self.ms.recv_wait(timeout)
        return self._frames(datagrams), more, woken

    def _frames(self, datagrams: list[bytes]) -> list[tuple[int, bytes]]:
        out = []
        head = CAN_HEAD.unpack_from
        for d in datagrams:
            can_id, n = head(d)
            if can_id & (CAN_ERR_FLAG | CAN_RTR_FLAG | CAN_EFF_FLAG):
                if can_id & CAN_ERR_FLAG:
                    self.error_frames += 1
                else:
                    self.other_frames += 1
                continue
            out.append((can_id & CAN_SFF_MASK, d[8:8 + n]))
        return out

    def send(self, frames: Sequence[Packet], timestamp: float) -> None:
        pack = CAN_FRAME.pack
        for _, fid, data in frames:
            if len(data) > 8 or not 0 <= fid <= CAN_SFF_MASK:
                raise can.CanOperationError(f"not a classic standard-id frame: {fid:#x} "
                                            f"with {len(data)} bytes")
        self._send_all([pack(fid, len(data), data) for _, fid, data in frames])

    def stats(self) -> dict:
        return {"error_frames": self.error_frames, "other_frames": self.other_frames,
                "truncated": self.ms.truncated}


class _MulticastPath(_DatagramPath):
    echoes = True  # multicast loopback: every node hears its own datagrams

    def __init__(self, bus) -> None:
        import msgpack

        mc = bus._multicast
        self.msgpack = msgpack
        self.ms = MultiSocket(mc._socket, mc.max_buffer, 64, (mc.group, mc.port))
        self.fd = getattr(bus, "protocol", None) is can.CanProtocol.CAN_FD
        self.pack = msgpack.Packer(use_bin_type=True).pack
        self.bad_datagrams = 0
        self.other_frames = 0  # error, remote, extended or (on a classic bus) FD frames

    def drain(self) -> tuple[list[tuple[int, bytes]], bool]:
        datagrams, more = self.ms.recv_all()
        out = []
        unpack = self.msgpack.unpackb
        for d in datagrams:
            try:
                m = unpack(d, raw=False)
                aid, data = m["arbitration_id"], m["data"]
                if not (type(aid) is int and isinstance(data, bytes) and len(data) <= 64):
                    raise ValueError("not a frame")
                if (m.get("is_error_frame") or m.get("is_remote_frame") or m.get("is_extended_id")
                        or (m.get("is_fd") and not self.fd)):
                    self.other_frames += 1
                    continue
                if not 0 <= aid <= CAN_SFF_MASK:
                    raise ValueError("standard id out of range")
            except Exception:  # whatever the network brings: counted, never raised
                self.bad_datagrams += 1
                continue
            out.append((aid, data))
        return out, more

    def datagram(self, fid: int, data: bytes, timestamp: float) -> bytes:
        """A frame's datagram, byte for byte what python-can's ``pack_message`` makes of
        ``can.Message(arbitration_id=fid, data=data, is_extended_id=False, timestamp=...)``."""
        return self.pack({"timestamp": timestamp, "arbitration_id": fid,
                          "is_extended_id": False, "is_remote_frame": False,
                          "is_error_frame": False, "channel": None, "dlc": len(data),
                          "data": data, "is_fd": False, "bitrate_switch": False,
                          "error_state_indicator": False})

    def send(self, frames: Sequence[Packet], timestamp: float) -> None:
        """One datagram per frame, all in one ``sendmmsg``."""
        dg = self.datagram
        self._send_all([dg(fid, data, timestamp) for _, fid, data in frames])

    def stats(self) -> dict:
        return {"bad_datagrams": self.bad_datagrams, "other_frames": self.other_frames,
                "truncated": self.ms.truncated}
