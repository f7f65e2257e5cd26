"""The one packet type of both links, and the interface of a link adapter.

A :class:`Packet` is what a transport carries: a CAN frame (``id`` = arbitration id, ``data``
= the 8 bytes) or a MAVLink datagram (``id`` = the message id of its first MAVLink packet,
``data`` = the datagram, one or more packets back to back). A link adapter
(:class:`protocol.can.link.CanLink`, :class:`protocol.mavlink.link.MavlinkLink`) is what a node
calls to turn messages into packets and packets into decoded messages."""

from __future__ import annotations

import enum
from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple, Protocol

from protocol.messages import Decoded, DecodeStatus, Tick

if TYPE_CHECKING:
    from protocol.kinds import Kind

__all__ = ["Link", "LinkAdapter", "Packet"]


class Link(enum.Enum):
    """The two links of the project."""
    CAN = "can"
    MAVLINK = "mavlink"


class Packet(NamedTuple):
    """One frame (CAN) or datagram (MAVLink) as a transport carries it."""
    link: Link
    id: int
    data: bytes

    @classmethod
    def can(cls, arbitration_id: int, data: bytes) -> Packet:
        """A received CAN frame (a MAVLink datagram: ``MavlinkLink.packet``)."""
        return cls(Link.CAN, arbitration_id, bytes(data))


class LinkAdapter(Protocol):
    """What both adapters offer (table-driven by :mod:`protocol.kinds`).

    ``encode(messages, tick=None, lockstep=True)``: the packets of ``messages`` (the vocabulary
    of :mod:`protocol.messages`), all or none (raises ProtocolError, nothing is counted);
    ``tick`` is the tick the messages belong to or answer (a link that names it otherwise than
    the messages do, MAVLink, needs it). ``decode(packet)``: a list of :class:`Decoded` whose
    messages are in the same vocabulary on both links. ``components(packet)``: the fault
    components (``hil.faults``) the packet carries. ``counts``: statuses seen.
    ``cycle_ms(kind)``: how often the link carries a :class:`protocol.kinds.Kind` (0: with
    every tick; None: not at all), the schedule a node publishes on. ``units(messages)``:
    ``messages`` grouped into what one packet carries (CAN: each alone; MAVLink: a datagram's
    group), so a node that cannot encode one unit still sends the others. Optional:
    ``encode_answer(x_prop, k_prop, delta_s, delta_r, tick_echo, tick=, lockstep=)``, the
    packets of ``encode([mix(delta_r, delta_s), ThrusterCommand(x_prop, k_prop, tick_echo)])``
    made the link's own shorter way (MAVLink carries the deflections unmixed)."""
    link: Link
    counts: dict[DecodeStatus, int]

    def carries(self, message_type: type) -> bool: ...

    def cycle_ms(self, kind: Kind) -> float | None: ...

    def units(self, messages: Sequence[object]) -> list[list[object]]: ...

    def encode(self, messages: Sequence[object], *, tick: Tick | None = None,
               lockstep: bool = True) -> list[Packet]: ...

    def decode(self, packet: Packet) -> list[Decoded]: ...

    def components(self, packet: Packet) -> tuple[str, ...]: ...
