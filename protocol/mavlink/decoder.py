"""The MAVLink datagram decoder of one receiving endpoint: frames each datagram on its own with
:func:`protocol.mavlink.framing.tile` (no byte stream is kept from one datagram to the next),
checks and unpacks the HIL link's messages from the layout table, hands every other id to
pymavlink (the reference path), and tracks sequence numbers per sender. Never raises for wire
content; the work one datagram costs is bounded (``steps``)."""

from __future__ import annotations

from collections import Counter

from protocol.errors import ProtocolError
from protocol.generated import mavlink_tork as mavlink
from protocol.mavlink.framing import HEADER_LEN, SIGNATURE_LEN, SIGNED, message_id, tile, x25
from protocol.mavlink.layout import DECODERS, from_mavlink
from protocol.messages import Decoded, DecodeStatus

__all__ = ["MavlinkDecoder"]

_BAD_CRC_UNVERIFIED = (Decoded(DecodeStatus.BAD_CRC, None, None), False)
_new, _OK = tuple.__new__, DecodeStatus.OK


class MavlinkDecoder:
    """Datagram decoder of one receiving endpoint. ``feed(datagram) -> list[Decoded]``; never
    raises for wire content.

    One call is one datagram, decoded whole or refused whole: a datagram that is not a whole
    number of unsigned MAVLink 2 packets back to back (:func:`~protocol.mavlink.framing.tile`)
    gives one WRONG_LENGTH; one holding a packet that fails its CRC (or pymavlink's checks)
    gives one BAD_CRC; one holding a packet whose id the dialect lacks (its CRC cannot be
    checked without its CRC_EXTRA) gives one UNKNOWN_ID. With a ``signing``
    (:class:`protocol.mavlink.signing.Signing`, a link with a key) the packets may be signed
    and must all be: an unsigned, badly signed or replayed one gives one BAD_CRC (counted by
    the signing's reason). A refused datagram's bytes count in
    ``garbage_bytes`` and nothing of it is used or kept, so a re-framing bit flip (a length
    byte) cannot make a packet out of the bytes of others, and a truncated datagram cannot
    swallow the next one.

    Statuses of the packets of an accepted datagram: OK; UNKNOWN_ID (a valid packet that is
    not part of the HIL link, e.g. a GCS HEARTBEAT); OUT_OF_RANGE (non-finite floats, a
    non-unit quaternion, unused controls set); REPEATED_COUNTER (the same packet again: the
    sender's sequence number and CRC both equal the last ones; the message is still given);
    COUNTER_JUMP (sequence number not last+1, or last+0 on a different packet: a second talker
    with the sender's ids, counted in ``seq_clashes``; usable). ``counts`` counts statuses;
    ``steps`` counts the framer's header reads and the packets checked (bounded per datagram).

    The HIL link's six messages are checked and unpacked by the fast path, exactly as
    pymavlink's ``decode`` checks and unpacks them (CRC with CRC_EXTRA, zero-padded
    truncated payloads); other ids go to pymavlink. ``fast=False``: pymavlink decodes every
    packet (the reference the fast path is tested against)."""

    def __init__(self, *, fast: bool = True, signing=None) -> None:
        self.fast = bool(fast)
        self.signing = signing  # a protocol.mavlink.signing.Signing: only signed datagrams
        self._mav = mavlink.MAVLink(None)
        self._last_seq: dict[tuple[int, int], tuple[int, int]] = {}  # sender -> (seq, crc)
        self.counts: Counter[DecodeStatus] = Counter()
        self.garbage_bytes = 0
        self.seq_clashes = 0
        self.steps = 0

    def feed(self, data: bytes | bytearray | memoryview) -> list[Decoded]:
        """The packets of one datagram (see the class)."""
        if not isinstance(data, (bytes, bytearray, memoryview)):
            raise ProtocolError(f"feed() takes bytes, got {type(data).__name__}")
        buf = data if isinstance(data, bytes) else bytes(data)
        signing = self.signing
        spans = tile(buf, signing is not None)
        if spans is None:
            self.steps += 1
            return self._refuse(DecodeStatus.WRONG_LENGTH, len(buf))
        self.steps += 2 * len(spans)
        if signing is not None and not signing.check(buf, spans):
            return self._refuse(DecodeStatus.BAD_CRC, len(buf))
        checked = []
        for i, total in spans:
            packet = buf[i:i + total] if i or total != len(buf) else buf
            if signing is not None:  # checked: the CRC ends before the signature
                total -= SIGNATURE_LEN
            fast = self._decode_fast(packet, total) if self.fast else None
            decoded, verified = fast if fast is not None else self._decode_packet(packet)
            if not verified:
                return self._refuse(decoded.status, len(buf))
            checked.append((decoded, packet))
        out = []
        for decoded, packet in checked:
            if decoded.status is DecodeStatus.OK:  # a message still to be sequenced
                decoded = self._sequenced(decoded, packet)
            self.counts[decoded.status] += 1
            out.append(decoded)
        return out

    def _refuse(self, status: DecodeStatus, n: int) -> list[Decoded]:
        self.counts[status] += 1
        self.garbage_bytes += n
        return [Decoded(status, None, None)]

    def _decode_fast(self, buf: bytes, total: int) -> tuple[Decoded, bool] | None:
        """:meth:`_decode_packet` of ``buf[:total]`` for the link's messages; None for others.
        An OK message is not sequenced yet."""
        if buf[2] & ~SIGNED:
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
        return _new(Decoded, (_OK, message, seq)), True  # (a tuple made without __new__'s call)

    def _sequenced(self, decoded: Decoded, packet: bytes) -> Decoded:
        """``decoded`` (OK, its counter the sequence number) of the verified ``packet`` with its
        sequence status: itself when in sequence (or the sender's first); updates the sender's
        last sequence number and CRC."""
        seq, key, crc = packet[4], (packet[5], packet[6]), packet[-2] | packet[-1] << 8
        last = self._last_seq.get(key)
        self._last_seq[key] = seq, crc
        if last is None or (seq - last[0]) % 256 == 1:
            return decoded
        message = decoded[1]
        if seq == last[0]:
            if crc == last[1]:
                return Decoded(DecodeStatus.REPEATED_COUNTER, message, seq)
            self.seq_clashes += 1  # same number, another packet: not a repeat
        return Decoded(DecodeStatus.COUNTER_JUMP, message, seq)

    def _decode_packet(self, packet: bytes) -> tuple[Decoded, bool]:
        """The decoded packet (an OK message not sequenced yet), and whether its CRC was
        verified."""
        if packet[2] != 0 and self.signing is None:  # signed on a link without a key
            return Decoded(DecodeStatus.BAD_CRC, None, None), False
        try:
            m = self._mav.decode(bytearray(packet))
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
        return Decoded(DecodeStatus.OK, message, seq), True
