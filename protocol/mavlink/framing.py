"""MAVLink 2 framing, written once: the ends of the HIL link, the header, the X.25 CRC
(CRC-16/MCRF4XX, then CRC_EXTRA), packing one packet as pymavlink does, the one packet
walker (how long a packet claims to be, its message id, the packets of a buffer) and the
datagram framer (:func:`tile`: the packets a datagram holds, or None).

Framing is per datagram. A MAVLink UDP datagram is a whole number of packets back to back
(pymavlink, MAVProxy, QGroundControl and our encoder all send them so); a datagram that is not
(garbage, a truncated packet, a length byte that re-frames the packets behind it, a signed
packet on a link without a key) is refused whole, and nothing of it is kept for the
next one. :func:`tile` reads one header per packet, at most :data:`MAX_PACKETS` of them, so
the work a datagram costs is bounded whatever its bytes (a 64 KB datagram of start markers:
one header read)."""

from __future__ import annotations

import struct
from collections.abc import Iterator

from protocol.generated import mavlink_tork as mavlink

__all__ = ["AUTOPILOT_ID", "CRC", "CRC_LEN", "HEADER_LEN", "MAGIC_V2", "MAX_PACKETS", "PLANT_ID",
           "SIGNATURE_LEN", "SIGNED", "claimed_length", "message_id", "message_ids", "pack_packet",
           "tile", "walk", "x25"]

# (system id, component id) of the two ends of the HIL link
AUTOPILOT_ID = (1, mavlink.MAV_COMP_ID_AUTOPILOT1)
PLANT_ID = (1, mavlink.MAV_COMP_ID_USER1)

MAGIC_V2 = mavlink.PROTOCOL_MARKER_V2
HEADER_LEN = 10
CRC_LEN = 2
SIGNATURE_LEN = 13
SIGNED = mavlink.MAVLINK_IFLAG_SIGNED
#: packets one datagram may hold (the link sends at most three; a GCS one)
MAX_PACKETS = 32
HEADER = struct.Struct("<BBBBBBBHB")  # MAVLink_header.pack, protocol 2
CRC = struct.Struct("<H")


def _make_x25_table() -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = (crc >> 1) ^ 0x8408 if crc & 1 else crc >> 1
        table.append(crc)
    return tuple(table)


_X25_TABLE = _make_x25_table()


def x25_py(data: bytes | bytearray, crc: int = 0xFFFF) -> int:
    """CRC-16/MCRF4XX (MAVLink's X.25) of ``data`` from ``crc``, table-driven in Python."""
    table = _X25_TABLE
    for byte in data:
        crc = (crc >> 8) ^ table[(crc ^ byte) & 0xFF]
    return crc


# x25(data, crc=0xFFFF): fastcrc's (C) where pymavlink found it, as its x25crc does
x25 = mavlink.mcrf4xx if mavlink.mcrf4xx is not None else x25_py


def pack_packet(seq: int, ids: tuple[int, int], header_id: tuple[int, int], crc_extra: bytes,
                payload: bytes) -> bytes:
    """One unsigned MAVLink 2 packet, as pymavlink's ``MAVLink_message._pack``: trailing zero
    bytes of the payload stripped (at least one kept), header, payload, X.25 with CRC_EXTRA."""
    payload = payload.rstrip(b"\0") or payload[:1]
    lo, hi = header_id
    pkt = HEADER.pack(MAGIC_V2, len(payload), 0, 0, seq, *ids, lo, hi) + payload
    return pkt + CRC.pack(x25(crc_extra, x25(pkt[1:])))


def claimed_length(buf: bytes | bytearray, i: int = 0) -> int:
    """Bytes the packet whose start marker is ``buf[i]`` claims (needs 3 bytes from ``i``)."""
    signed = SIGNATURE_LEN if buf[i + 2] & SIGNED else 0
    return HEADER_LEN + buf[i + 1] + CRC_LEN + signed


def message_id(buf: bytes | bytearray, i: int = 0) -> int:
    """The 24-bit message id in the header starting at ``buf[i]`` (needs 10 bytes from ``i``)."""
    return buf[i + 7] | buf[i + 8] << 8 | buf[i + 9] << 16


def walk(buf: bytes | bytearray) -> Iterator[tuple[int, int, int]]:
    """``(offset, claimed length, message id)`` of the packets of ``buf`` back to back from 0,
    read from the headers only (no CRC check); stops at the first byte that does not start a
    packet or a header that does not fit."""
    i, n = 0, len(buf)
    while i + HEADER_LEN <= n and buf[i] == MAGIC_V2:
        total = claimed_length(buf, i)
        yield i, total, message_id(buf, i)
        i += total


def message_ids(datagram: bytes | bytearray) -> list[int]:
    """The message ids of the MAVLink 2 packets a datagram holds (:func:`walk`; for
    addressing faults by message on our own datagrams)."""
    return [mid for _, _, mid in walk(datagram)]


def tile(datagram: bytes | bytearray, signed: bool = False) -> list[tuple[int, int]] | None:
    """``(offset, length)`` of the unsigned MAVLink 2 packets that make up ``datagram`` back to
    back, from its first byte to its last, read from the headers only (no CRC check); None if
    the datagram is not such a tiling (empty, a byte that does not start a packet where one
    must start, incompat flags set, a last packet longer than what is left, or more than
    :data:`MAX_PACKETS` packets). ``signed`` (a link with a key): a packet may also be signed
    (incompat flags exactly :data:`SIGNED`, 13 bytes of signature after the CRC; whether its
    signature holds is :mod:`protocol.mavlink.signing`'s to say). At most one header read per
    packet, so at most :data:`MAX_PACKETS` + 1 steps whatever the datagram's size."""
    n, i, out = len(datagram), 0, []
    while i < n:
        if (len(out) == MAX_PACKETS or i + HEADER_LEN + CRC_LEN > n
                or datagram[i] != MAGIC_V2):
            return None
        flags = datagram[i + 2]
        if flags and not (signed and flags == SIGNED):
            return None
        total = HEADER_LEN + datagram[i + 1] + CRC_LEN + (SIGNATURE_LEN if flags else 0)
        out.append((i, total))
        i += total
    return out if i == n and out else None
