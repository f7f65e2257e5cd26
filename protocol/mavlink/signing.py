"""MAVLink 2 signing of the HIL link (the spec's "Message signing"), as pure code with the
clock passed in: signing a datagram's packets, checking a received datagram's signatures,
the per-stream timestamps that refuse a replay, and the counts of what was refused.

A signed packet has incompat flag 0x01 (:data:`~protocol.mavlink.framing.SIGNED`), its CRC
over the header with that flag, then 13 bytes: link id (1), timestamp (6, little endian, in
10 us units since 2015-01-01 00:00 UTC) and the first 6 bytes of
SHA-256(key + header + payload + CRC + link id + timestamp). An end's timestamps rise by at
least one per packet it sends (never repeat, never go back, whatever its clock does); a
receiver takes a packet of a stream (link id, system id, component id) only with a timestamp
above the last one it took from that stream, and a new stream only if it is at most one
minute behind the newest timestamp seen (as pymavlink does). Whoever holds the key: the
ground-station link's key file form (:func:`hil.gcs.endpoint.load_key`)."""

from __future__ import annotations

import hashlib
import struct
from collections.abc import Callable

from protocol.generated import mavlink_tork as mavlink
from protocol.mavlink.framing import CRC, SIGNATURE_LEN, SIGNED, tile, x25

__all__ = ["EPOCH_2015_S", "Signing", "timestamp_of"]

#: 2015-01-01 00:00:00 UTC, seconds since the Unix epoch (the signing timestamp's origin)
EPOCH_2015_S = 1420070400
_NEW_STREAM_WINDOW = 6_000_000  # one minute in 10 us units
_TS = struct.Struct("<BQ")  # link id, timestamp (the first 6 bytes of its 8 are sent)


def timestamp_of(unix_s: float) -> int:
    """The signing timestamp of ``unix_s`` (seconds since 1970): 10 us units since 2015."""
    return max(0, int((unix_s - EPOCH_2015_S) * 100_000))


class Signing:
    """Signing state of one end of the HIL link: ``key`` (32 bytes), ``link_id`` (0..255),
    ``clock`` (seconds since the Unix epoch, e.g. ``time.time``).

    :meth:`sign` turns a datagram of unsigned packets into the same packets signed;
    :meth:`check` says whether a received datagram may be decoded (every packet signed with
    the key, none replayed). Refusals are counted (:meth:`stats`): ``refused_unsigned``,
    ``refused_bad_signature``, ``refused_replay`` (datagrams); ``signed`` and ``accepted``
    count packets."""

    def __init__(self, key: bytes, clock: Callable[[], float], link_id: int = 0) -> None:
        if len(key) != 32:
            raise ValueError(f"a MAVLink 2 signing key is 32 bytes, got {len(key)}")
        if not 0 <= link_id <= 255:
            raise ValueError(f"link id {link_id} outside 0..255")
        self.key = bytes(key)
        self.clock = clock
        self.link_id = link_id
        self.timestamp = 0  # the last one sent or the newest seen, whichever is higher
        self._streams: dict[tuple[int, int, int], int] = {}
        self.signed = 0
        self.accepted = 0
        self.refused_unsigned = 0
        self.refused_bad_signature = 0
        self.refused_replay = 0

    def _next_timestamp(self) -> int:
        self.timestamp = max(self.timestamp + 1, timestamp_of(self.clock()))
        return self.timestamp

    def sign(self, datagram: bytes) -> bytes:
        """``datagram`` (whole unsigned packets, :func:`~protocol.mavlink.framing.tile`) with
        every packet signed (ValueError if it is not such a datagram)."""
        spans = tile(datagram)
        if spans is None:
            raise ValueError("sign: not a datagram of whole unsigned MAVLink 2 packets")
        out = bytearray()
        key, sha, extra_of = self.key, hashlib.sha256, _crc_extra
        for i, total in spans:
            head = bytearray(datagram[i:i + total - 2])
            head[2] = SIGNED
            mid = head[7] | head[8] << 8 | head[9] << 16
            head += CRC.pack(x25(extra_of(mid), x25(head[1:])))
            head += _TS.pack(self.link_id, self._next_timestamp())[:7]
            out += head
            out += sha(key + head).digest()[:6]
            self.signed += 1
        return bytes(out)

    def check(self, datagram: bytes, spans: list[tuple[int, int]]) -> bool:
        """Whether every packet of ``datagram`` (at ``spans``, from
        :func:`~protocol.mavlink.framing.tile` with ``signed=True``) is signed with the key
        and newer than its stream's last; if so the streams move on, else nothing changes and
        the refusal is counted."""
        seen: dict[tuple[int, int, int], int] = {}
        newest = self.timestamp
        for i, total in spans:
            if datagram[i + 2] != SIGNED:
                self.refused_unsigned += 1
                return False
            end = i + total
            link_id = datagram[end - SIGNATURE_LEN]
            ts = int.from_bytes(datagram[end - 12:end - 6], "little")
            stream = (link_id, datagram[i + 5], datagram[i + 6])
            last = seen.get(stream, self._streams.get(stream))
            if (ts <= last) if last is not None else ts + _NEW_STREAM_WINDOW < newest:
                self.refused_replay += 1
                return False
            digest = hashlib.sha256(self.key + datagram[i:end - 6]).digest()
            if digest[:6] != datagram[end - 6:end]:
                self.refused_bad_signature += 1
                return False
            seen[stream] = ts
            newest = max(newest, ts)
        self._streams.update(seen)
        self.timestamp = newest
        self.accepted += len(spans)
        return True

    def stats(self) -> dict:
        """The counts (see the class) and the last timestamp."""
        return {"signed": self.signed, "accepted": self.accepted,
                "refused_unsigned": self.refused_unsigned,
                "refused_bad_signature": self.refused_bad_signature,
                "refused_replay": self.refused_replay, "timestamp": self.timestamp}


def _crc_extra(msgid: int) -> bytes:
    cls = mavlink.mavlink_map.get(msgid)
    if cls is None:
        raise ValueError(f"sign: message id {msgid} is not in the dialect")
    return bytes((cls.crc_extra,))

