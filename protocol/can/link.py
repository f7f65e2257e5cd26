"""The CAN link adapter: a node's messages <-> CAN :class:`Packet` s, with the node's E2E
counters, frames found through the kind table."""

from __future__ import annotations

from collections.abc import Sequence

from protocol.can.codec import TorkCanCodec, default_codec
from protocol.can.counters import E2EReceiver, E2ESender
from protocol.kinds import kind
from protocol.messages import Decoded, Tick
from protocol.packet import Link, Packet

__all__ = ["CanLink"]


class CanLink:
    """The CAN face of one node (see :class:`protocol.packet.LinkAdapter`).

    Every message is one frame; ``tick`` and ``lockstep`` are not needed (SIM_Tick and the
    TickEcho of AP_ThrusterCmd are messages of their own)."""

    link = Link.CAN

    def __init__(self, codec: TorkCanCodec | None = None) -> None:
        self.codec = codec if codec is not None else default_codec()
        self.sender = E2ESender(self.codec)
        self.receiver = E2EReceiver(self.codec)
        self._component = {f.frame_id: kind(f.name).component for f in self.codec.frames}

    @property
    def counts(self):
        return self.receiver.counts

    def carries(self, message_type: type) -> bool:
        try:
            self.codec.info(message_type)
        except ValueError:
            return False
        return True

    def encode(self, messages: Sequence[object], *, tick: Tick | None = None,
               lockstep: bool = True) -> list[Packet]:
        """One frame per message, in order; the counters advance only if all encode."""
        return [Packet(Link.CAN, i, d) for i, d in self.sender.encode_all(list(messages))]

    def decode(self, packet: Packet) -> list[Decoded]:
        """The frame with its E2E status (counted in :attr:`counts`)."""
        return [self.receiver.receive(packet.id, packet.data)]

    def components(self, packet: Packet) -> tuple[str, ...]:
        c = self._component.get(packet.id)
        return (c,) if c is not None else ()

    def reset(self) -> None:
        """Forget the counters (a restart)."""
        self.sender.reset()
        self.receiver.reset()
