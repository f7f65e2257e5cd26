"""The MAVLink stream decoder of one receiving endpoint: frames the byte stream with the packet
walker of :mod:`protocol.mavlink.framing` (resynchronising one byte after a false start
marker), checks and unpacks the HIL link's messages from the layout table, hands every other
id to pymavlink (the reference path), and tracks sequence numbers per sender. Never raises
for wire content."""

from __future__ import annotations

from collections import Counter

from protocol.errors import ProtocolError
from protocol.generated import mavlink_tork as mavlink
from protocol.mavlink.framing import HEADER_LEN, MAGIC_V2, claimed_length, message_id, x25
from protocol.mavlink.layout import DECODERS, from_mavlink
from protocol.messages import Decoded, DecodeStatus

__all__ = ["MavlinkDecoder"]

_BAD_CRC_UNVERIFIED = (Decoded(DecodeStatus.BAD_CRC, None, None), False)


class MavlinkDecoder:
    """Stream decoder of one receiving endpoint. ``feed(bytes) -> list[Decoded]``; never raises.

    Statuses: OK; UNKNOWN_ID (a valid packet that is not part of the HIL link, e.g. a GCS
    HEARTBEAT; or a candidate with an id the dialect lacks, whose CRC cannot be checked
    without its CRC_EXTRA, so the decoder resynchronises inside it); BAD_CRC (a candidate
    packet that failed pymavlink's CRC/length checks, or carries incompat flags, e.g.
    signing, which this link never sends);
    OUT_OF_RANGE (non-finite floats, a non-unit quaternion, unused controls set);
    REPEATED_COUNTER / COUNTER_JUMP (sequence number per sender: same as last / not last+1;
    the message is still given). ``counts`` counts statuses; ``garbage_bytes`` counts bytes
    skipped while hunting for a start marker.

    The HIL link's six messages are checked and unpacked by the fast path, exactly as
    pymavlink's ``decode`` checks and unpacks them (CRC with CRC_EXTRA, zero-padded
    truncated payloads); other ids go to pymavlink. ``fast=False``: pymavlink decodes every
    candidate (the reference the fast path is tested against)."""

    def __init__(self, *, fast: bool = True) -> None:
        self.fast = bool(fast)
        self._mav = mavlink.MAVLink(None)
        self._buf = bytearray()
        self._last_seq: dict[tuple[int, int], int] = {}
        self.counts: Counter[DecodeStatus] = Counter()
        self.garbage_bytes = 0

    def feed(self, data: bytes | bytearray | memoryview) -> list[Decoded]:
        if not isinstance(data, (bytes, bytearray, memoryview)):
            raise ProtocolError(f"feed() takes bytes, got {type(data).__name__}")
        self._buf += data
        out: list[Decoded] = []
        buf = self._buf
        while True:
            start = buf.find(MAGIC_V2)
            if start < 0:
                self.garbage_bytes += len(buf)
                buf.clear()
                break
            if start:
                self.garbage_bytes += start
                del buf[:start]
            if len(buf) < 3:
                break
            total = claimed_length(buf, 0)
            if len(buf) < total:
                # A false start marker can claim up to 280 bytes and hold back the packets
                # behind it (in lockstep, forever). If a complete packet with a valid CRC
                # starts at a later marker, the candidate was garbage: skip to that one.
                later = self._later_valid_packet(buf)
                if later is None:
                    break
                self.counts[DecodeStatus.BAD_CRC] += 1
                out.append(Decoded(DecodeStatus.BAD_CRC, None, None))
                self.garbage_bytes += later
                del buf[:later]
                continue
            fast = self._decode_fast(buf, total) if self.fast else None
            decoded, verified = (fast if fast is not None
                                 else self._decode_packet(bytearray(buf[:total])))
            # a candidate that is not a packet (CRC, length, flags), or whose CRC cannot be
            # checked (an id the dialect lacks): resynchronise one byte after its marker
            del buf[:total if verified else 1]
            self.counts[decoded.status] += 1
            out.append(decoded)
        return out

    def _later_valid_packet(self, buf: bytearray) -> int | None:
        i = buf.find(MAGIC_V2, 1)
        while i >= 0 and i + 3 <= len(buf):
            total = claimed_length(buf, i)
            if i + total <= len(buf) and buf[i + 2] == 0:
                try:
                    m = self._mav.decode(bytearray(buf[i:i + total]))
                except Exception:
                    m = None
                if m is not None and not isinstance(m, mavlink.MAVLink_unknown):
                    return i
            i = buf.find(MAGIC_V2, i + 1)
        return None

    def _decode_fast(self, buf: bytearray, total: int) -> tuple[Decoded, bool] | None:
        """:meth:`_decode_packet` of ``buf[:total]`` for the link's messages; None for others."""
        if buf[2] != 0:
            return None
        entry = DECODERS.get(message_id(buf))
        if entry is None:
            return None
        wire, to_message = entry
        crc = buf[total - 2] | buf[total - 1] << 8
        if (x25(wire.crc_extra, x25(buf[1:total - 2])) != crc
                and not mavlink.MAVLINK_IGNORE_CRC):
            return _BAD_CRC_UNVERIFIED
        mlen, size = buf[1], wire.struct.size
        if mlen >= size:  # longer than the dialect's payload: pymavlink ignores the rest
            fields = wire.struct.unpack_from(buf, HEADER_LEN)
        else:  # trailing zeros stripped by the sender
            fields = wire.struct.unpack(buf[HEADER_LEN:HEADER_LEN + mlen] + bytes(size - mlen))
        seq = buf[4]
        try:
            message = to_message(fields)
        except (ValueError, TypeError, OverflowError):
            return Decoded(DecodeStatus.OUT_OF_RANGE, None, seq), True
        return self._sequenced(message, seq, (buf[5], buf[6])), True

    def _sequenced(self, message: object, seq: int, key: tuple[int, int]) -> Decoded:
        """``message`` with its sequence status; updates the sender's last sequence number."""
        last = self._last_seq.get(key)
        delta = 1 if last is None else (seq - last) % 256
        if delta == 0:
            return Decoded(DecodeStatus.REPEATED_COUNTER, message, seq)
        self._last_seq[key] = seq
        status = DecodeStatus.OK if delta == 1 else DecodeStatus.COUNTER_JUMP
        return Decoded(status, message, seq)

    def _decode_packet(self, packet: bytearray) -> tuple[Decoded, bool]:
        """The decoded packet, and whether its CRC was verified."""
        if packet[2] != 0:  # incompat flags: we never sign
            return Decoded(DecodeStatus.BAD_CRC, None, None), False
        try:
            m = self._mav.decode(packet)
        except Exception:  # pymavlink raises MAVError, and struct/type errors on odd input
            return Decoded(DecodeStatus.BAD_CRC, None, None), False
        if isinstance(m, mavlink.MAVLink_unknown):
            return Decoded(DecodeStatus.UNKNOWN_ID, None, None), False
        seq = int(m.get_seq())
        try:
            message = from_mavlink(m)
        except (ValueError, TypeError, OverflowError):
            return Decoded(DecodeStatus.OUT_OF_RANGE, None, seq), True
        if message is None:
            return Decoded(DecodeStatus.UNKNOWN_ID, None, seq), True
        key = (int(m.get_srcSystem()), int(m.get_srcComponent()))
        return self._sequenced(message, seq, key), True
