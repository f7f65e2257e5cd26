"""The E2E alive-counter state of one CAN node: :class:`E2ESender` (+1 per frame sent, per
frame type) and :class:`E2EReceiver` (AUTOSAR P01 counter check per CAN id, with counts)."""

from __future__ import annotations

from collections import Counter

from protocol.can import e2e
from protocol.can.codec import TorkCanCodec, default_codec
from protocol.messages import CanMessage, Decoded, DecodeStatus

__all__ = ["E2EReceiver", "E2ESender"]


class E2ESender:
    """Alive counters of one sending node: +1 per frame sent, per frame type, wrapping 15 -> 0."""

    def __init__(self, codec: TorkCanCodec | None = None) -> None:
        self.codec = codec if codec is not None else default_codec()
        self._next: dict[type, int] = {}

    def encode(self, msg: CanMessage) -> tuple[int, bytes]:
        """Encode ``msg`` with its frame's next counter; the counter advances only on success."""
        key = type(msg)
        counter = self._next.get(key, 0)
        out = self.codec.encode(msg, counter)
        self._next[key] = (counter + 1) % e2e.COUNTER_MODULO
        return out

    def encode_all(self, msgs: list[CanMessage]) -> list[tuple[int, bytes]]:
        """Encode ``msgs`` in order; the counters advance only if every one encodes."""
        nxt = dict(self._next)
        out = []
        for msg in msgs:
            key = type(msg)
            counter = nxt.get(key, 0)
            out.append(self.codec.encode(msg, counter))
            nxt[key] = (counter + 1) % e2e.COUNTER_MODULO
        self._next = nxt
        return out

    def next_counter(self, message_type: type) -> int:
        return self._next.get(message_type, 0)

    def reset(self) -> None:
        self._next.clear()


class E2EReceiver:
    """Counter check of one receiving node, AUTOSAR P01 style, per CAN id.

    The first good frame of an id is OK. Then, with delta = (counter - last) mod 16:
    1 -> OK; 0 -> REPEATED_COUNTER (last unchanged); else -> COUNTER_JUMP (frames lost; the
    receiver resynchronises to the new counter, so the next in-sequence frame is OK again).
    Frames that fail length, id, CRC, bits or range do not touch the counter state.
    ``counts`` counts every status seen; the caller owns timeouts (this object has no clock)."""

    def __init__(self, codec: TorkCanCodec | None = None) -> None:
        self.codec = codec if codec is not None else default_codec()
        self._last: dict[int, int] = {}
        self.counts: Counter[DecodeStatus] = Counter()

    def receive(self, arbitration_id: int, data: bytes | bytearray | memoryview,
                is_extended_id: bool = False) -> Decoded:
        d = self.codec.decode(arbitration_id, data, is_extended_id)
        if d.status is DecodeStatus.OK:
            counter = d.counter
            assert counter is not None
            last = self._last.get(arbitration_id)
            if last is not None:
                delta = e2e.counter_delta(last, counter)
                if delta == 0:  # state kept
                    d = Decoded(DecodeStatus.REPEATED_COUNTER, d.message, counter)
                    self.counts[d.status] += 1
                    return d
                if delta != 1:
                    d = Decoded(DecodeStatus.COUNTER_JUMP, d.message, counter)
            self._last[arbitration_id] = counter
        self.counts[d.status] += 1
        return d

    def reset(self) -> None:
        self._last.clear()
        self.counts.clear()
