"""The CAN hub's wire: the 24-byte record (little endian: float64 timestamp, uint32
arbitration id with bit 31 = extended and bit 30 = remote, uint8 dlc, 3 pad bytes, 8 data
bytes), ``can.Message`` <-> record, and the hub's addresses (127.0.0.1:PORT and the local
socket :func:`unix_name`). Shared by the server (:mod:`hil.transports.canhub_server`) and the
client (:mod:`hil.transports.canhub_client`); imports python-can only to build a message.
"""

from __future__ import annotations

from typing import Any

from hil.transports.candump_log import EXT_FLAG, ID_MASK, RECORD, RTR_FLAG

__all__ = ["EXT_FLAG", "HOST", "ID_MASK", "RECORD", "RECORD_SIZE", "RECV_SIZE", "RTR_FLAG",
           "pack", "unix_name", "unpack"]

RECORD_SIZE = RECORD.size
HOST = "127.0.0.1"
RECV_SIZE = 1 << 16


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
