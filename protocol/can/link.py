"""The CAN link adapter: a node's messages <-> CAN :class:`Packet` s, with the node's E2E
counters, frames found through the kind table; a received SIM_Tick's time restored from the
wire's low 16 bits of ms and the node's tick period (:mod:`protocol.can.ticktime`)."""

from __future__ import annotations

from collections.abc import Sequence

from protocol.can.codec import TorkCanCodec, default_codec
from protocol.can.counters import E2EReceiver, E2ESender
from protocol.can.ticktime import DEFAULT_PERIOD_NS, period_ns_of, restore
from protocol.kinds import Kind, kind
from protocol.messages import Decoded, Tick
from protocol.packet import Link, Packet

__all__ = ["CanLink"]

_new, _CAN = tuple.__new__, Link.CAN


class CanLink:
    """The CAN face of one node (see :class:`protocol.packet.LinkAdapter`).

    Every message is one frame; ``tick`` and ``lockstep`` are not needed (SIM_Tick and the
    TickEcho of AP_ThrusterCmd are messages of their own). A decoded Tick carries its absolute
    sim time, restored with ``tick_period_ns`` (the DBC's nominal 10 ms unless
    :meth:`set_tick_rate` was given the plant's rate; AutopilotNode does so)."""

    link = Link.CAN

    def __init__(self, codec: TorkCanCodec | None = None) -> None:
        self.codec = codec if codec is not None else default_codec()
        self.sender = E2ESender(self.codec)
        self.receiver = E2EReceiver(self.codec)
        self._component = {f.frame_id: kind(f.name).component for f in self.codec.frames}
        self.tick_period_ns = DEFAULT_PERIOD_NS

    def set_tick_rate(self, rate_hz: float) -> None:
        """The plant's tick rate, for restoring SIM_Tick's time (ValueError if unusable)."""
        self.tick_period_ns = period_ns_of(rate_hz)

    @property
    def counts(self):
        return self.receiver.counts

    def carries(self, message_type: type) -> bool:
        try:
            self.codec.info(message_type)
        except ValueError:
            return False
        return True

    def cycle_ms(self, k: Kind) -> float | None:
        """The frame's ``GenMsgCycleTime`` in the DBC, ms (every kind is a frame of its own)."""
        return float(self.codec.info(k.frame).cycle_time_ms)

    def units(self, messages: Sequence[object]) -> list[list[object]]:
        """Every message is a unit of its own (one frame each)."""
        return [[m] for m in messages]

    def encode(self, messages: Sequence[object], *, tick: Tick | None = None,
               lockstep: bool = True) -> list[Packet]:
        """One frame per message, in order; the counters advance only if all encode."""
        return [_new(Packet, (_CAN, i, d)) for i, d in self.sender.encode_all(messages)]

    def decode(self, packet: Packet) -> list[Decoded]:
        """The frame with its E2E status (counted in :attr:`counts`); a Tick with its absolute
        time."""
        d = self.receiver.receive(packet[1], packet[2])
        m = d[1]
        if m.__class__ is Tick:
            return [_new(Decoded, (d[0], restore(m, self.tick_period_ns), d[2]))]
        return [d]

    def components(self, packet: Packet) -> tuple[str, ...]:
        c = self._component.get(packet.id)
        return (c,) if c is not None else ()

    def reset(self) -> None:
        """Forget the counters (a restart)."""
        self.sender.reset()
        self.receiver.reset()
