"""The MAVLink link adapter: a node's messages (the CAN vocabulary of :mod:`protocol.messages`)
<-> MAVLink datagrams, grouped and translated by the kind table, so that both links decode to
the same messages. One datagram per group, in this order:

    feedback  FinFeedback + ThrusterFeedback  -> TORK_HIL_ACTUATOR_FEEDBACK
    sample    the five sensor kinds + Tick     -> HIL_STATE_QUATERNION, TORK_HIL_NAV, TORK_HIL_TICK
    command   FinCommand + ThrusterCommand     -> HIL_ACTUATOR_CONTROLS (delta_s, delta_r unmixed)
    status    ApStatus                         -> TORK_AP_STATUS

The link names the tick a command answers by its time, not by a TickEcho: ``encode`` takes
the answered ``tick`` and ``lockstep``; ``decode`` gives the ThrusterCommand the TickEcho of
the tick this end published at that time (0 for a real-time command), and a lockstep command
naming a time this end never published (among its last 256 ticks) is OUT_OF_RANGE.
"""

from __future__ import annotations

from collections.abc import Sequence

from protocol.errors import ProtocolError
from protocol.kinds import KINDS, SENSOR_NAMES, components_of_mavlink, kind
from protocol.mavlink.assembler import SampleAssembler
from protocol.mavlink.decoder import MavlinkDecoder
from protocol.mavlink.encoder import MavlinkEncoder
from protocol.mavlink.framing import message_id, message_ids
from protocol.messages import (
    ApStatus,
    Decoded,
    DecodeStatus,
    HilActuatorFeedback,
    HilCommand,
    HilNav,
    HilState,
    PlantSample,
    ThrusterCommand,
    Tick,
    tick_echo_of,
)
from protocol.mixer import mix, unmix
from protocol.numbers import round_half_away
from protocol.packet import Link, Packet

__all__ = ["DATAGRAMS", "MavlinkLink"]

#: the datagrams of the link, in the order ``encode`` sends them: kind names of each group
DATAGRAMS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("feedback", ("fin_feedback", "thruster_feedback")),
    ("sample", (*SENSOR_NAMES, "tick")),
    ("command", ("fin_command", "thruster_command")),
    ("status", ("ap_status",)),
)
_CARRIED = {k.message_type for k in KINDS if k.mavlink}
_REMEMBERED_TICKS = 256


class MavlinkLink:
    """The MAVLink face of one endpoint (see :class:`protocol.packet.LinkAdapter`)."""

    link = Link.MAVLINK

    def __init__(self, ids: tuple[int, int], *, fast: bool = True) -> None:
        self.encoder = MavlinkEncoder(*ids, fast=fast)
        self.decoder = MavlinkDecoder(fast=fast)
        self.assembler = SampleAssembler()
        self._published: dict[int, int] = {}  # time_usec -> tick of the samples sent

    @property
    def counts(self):
        return self.decoder.counts

    def carries(self, message_type: type) -> bool:
        return message_type in _CARRIED

    @staticmethod
    def packet(datagram: bytes | bytearray) -> Packet:
        """A received datagram as a :class:`Packet` (id: its first message id, -1 if none)."""
        data = bytes(datagram)
        ids = message_ids(data)
        return Packet(Link.MAVLINK, ids[0] if ids else -1, data)

    def encode(self, messages: Sequence[object], *, tick: Tick | None = None,
               lockstep: bool = True) -> list[Packet]:
        """One datagram per group present in ``messages``, all or none (ProtocolError for a
        message the link does not carry, an incomplete group, or feedback or a command
        without a ``tick``)."""
        by_name: dict[str, object] = {}
        for m in messages:
            if type(m) not in _CARRIED:
                raise ProtocolError(f"not carried by the MAVLink link: {m!r}")
            name = kind(type(m)).name
            if name in by_name:
                raise ProtocolError(f"two {name} messages in one encode")
            by_name[name] = m
        mav = self.encoder._mav
        seq = mav.seq
        try:
            out = [self._datagram(group, names, by_name, tick, lockstep)
                   for group, names in DATAGRAMS if by_name.keys() & set(names)]
        except Exception:
            mav.seq = seq  # all or none: no sequence number spent
            raise
        return [Packet(Link.MAVLINK, message_id(d), d) for d in out]

    def _datagram(self, group: str, names: tuple[str, ...], m: dict[str, object],
                  tick: Tick | None, lockstep: bool) -> bytes:
        missing = [n for n in names if n not in m]
        if missing:
            raise ProtocolError(f"MAVLink {group} datagram: missing {missing}")
        t = m.get("tick", tick)
        if group == "sample":
            s = PlantSample(*(m[n] for n in ("tick", *SENSOR_NAMES)))
            data = self.encoder.sample(s)
            published = self._published
            published[round_half_away(s.tick.sim_time_s * 1e6)] = s.tick.tick
            if len(published) > _REMEMBERED_TICKS:
                del published[next(iter(published))]
            return data
        if group == "status":
            return self.encoder.ap_status(m["ap_status"])
        if not isinstance(t, Tick):
            raise ProtocolError(f"MAVLink {group} datagram: needs the tick it belongs to")
        if group == "feedback":
            return self.encoder.actuator_feedback(HilActuatorFeedback(
                t.tick, t.sim_time_s, m["fin_feedback"], m["thruster_feedback"]))
        d, thr = unmix(m["fin_command"]), m["thruster_command"]
        return self.encoder.command(HilCommand(t.sim_time_s, thr.x_prop_n, thr.k_prop_nm,
                                               d.delta_s_rad, d.delta_r_rad, lockstep))

    def decode(self, packet: Packet) -> list[Decoded]:
        """The datagram's messages in the CAN vocabulary: a complete sample as the five sensor
        messages then its Tick (HilState and HilNav alone give nothing; a mismatch is counted
        in ``assembler.mismatches``); feedback as FinFeedback and ThrusterFeedback; a command
        as FinCommand and ThrusterCommand; packets without a message as they are."""
        out: list[Decoded] = []
        for d in self.decoder.feed(packet.data):
            m = d.message
            if m is None or isinstance(m, ApStatus):
                out.append(d)
            elif isinstance(m, (HilState, HilNav)):
                self.assembler.push(d)
            elif isinstance(m, Tick):
                s = self.assembler.push(d)
                if s is not None:
                    out += [Decoded(d.status, x, d.counter) for x in
                            (s.attitude, s.rates, s.velocity, s.depth, s.position, s.tick)]
                elif d.status is DecodeStatus.REPEATED_COUNTER:
                    out.append(d)
            elif isinstance(m, HilActuatorFeedback):
                out += [Decoded(d.status, m.fins, d.counter),
                        Decoded(d.status, m.thruster, d.counter)]
            elif isinstance(m, HilCommand):
                out += self._command(d, m)
        return out

    def _command(self, d: Decoded, m: HilCommand) -> list[Decoded]:
        echo = 0
        if m.lockstep:
            k = self._published.get(round_half_away(m.sim_time_s * 1e6))
            if k is None:
                return [Decoded(DecodeStatus.OUT_OF_RANGE, None, d.counter)]
            echo = tick_echo_of(k)
        return [Decoded(d.status, mix(m.delta_r_rad, m.delta_s_rad), d.counter),
                Decoded(d.status, ThrusterCommand(m.x_prop_n, m.k_prop_nm, echo), d.counter)]

    def components(self, packet: Packet) -> tuple[str, ...]:
        """The fault components the datagram's messages carry (kind table)."""
        return components_of_mavlink(message_ids(packet.data))
