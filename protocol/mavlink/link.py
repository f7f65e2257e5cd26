"""The MAVLink link adapter: a node's messages (the CAN vocabulary of :mod:`protocol.messages`)
<-> MAVLink datagrams, grouped and translated by the kind table, so that both links decode to
the same messages (signed when the link has a key: :mod:`protocol.mavlink.signing`). One
datagram per group, in this order:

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
from protocol.kinds import KINDS, SENSOR_NAMES, Kind, Role, components_of_mavlink, kind
from protocol.mavlink.assembler import SampleAssembler
from protocol.mavlink.decoder import MavlinkDecoder
from protocol.mavlink.encoder import MavlinkEncoder
from protocol.mavlink.framing import HEADER_LEN, MAGIC_V2, message_id, message_ids
from protocol.messages import (
    USABLE,
    ApStatus,
    Decoded,
    DecodeStatus,
    FinCommand,
    HilActuatorFeedback,
    HilCommand,
    HilNav,
    HilState,
    ThrusterCommand,
    Tick,
    tick_echo_of,
)
from protocol.mixer import mix, mix_angles, unmix_angles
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
_GROUP_OF = {name: group for group, names in DATAGRAMS for name in names}
_NAME_OF = {k.message_type: k.name for k in KINDS if k.mavlink}
_REMEMBERED_TICKS = 256
_new, _MAV = tuple.__new__, Link.MAVLINK
_OK, _JUMP = USABLE
_INF = float("inf")


class MavlinkLink:
    """The MAVLink face of one endpoint (see :class:`protocol.packet.LinkAdapter`)."""

    link = Link.MAVLINK

    def __init__(self, ids: tuple[int, int], *, fast: bool = True, signing=None) -> None:
        self.encoder = MavlinkEncoder(*ids, fast=fast)
        self.decoder = MavlinkDecoder(fast=fast, signing=signing)
        self.signing = signing  # protocol.mavlink.signing.Signing: sent signed, taken signed
        self.assembler = SampleAssembler()
        self._published: dict[int, int] = {}  # time_usec -> tick of the samples sent
        self._plans: dict[tuple[type, ...], tuple] = {}  # message types -> _plan

    @property
    def counts(self):
        return self.decoder.counts

    def carries(self, message_type: type) -> bool:
        return message_type in _CARRIED

    def cycle_ms(self, k: Kind) -> float | None:
        """How often the link carries kind ``k``, ms: the sample (sensors and tick) and the
        answer with every tick (0), the feedback and the AP status on the DBC cycle of their
        CAN frames; None for a kind the link does not carry (the other nodes' status)."""
        if k.message_type not in _CARRIED:
            return None
        if k.role in (Role.SENSOR, Role.TICK, Role.COMMAND):
            return 0.0
        return float(k.info.cycle_time_ms)

    def units(self, messages: Sequence[object]) -> list[list[object]]:
        """``messages`` grouped into the datagrams they travel in (:data:`DATAGRAMS` order);
        a message the link does not carry is a unit of its own (it cannot be encoded)."""
        groups: dict[str, list[object]] = {}
        alone: list[list[object]] = []
        for m in messages:
            if type(m) not in _CARRIED:
                alone.append([m])
            else:
                groups.setdefault(_GROUP_OF[kind(type(m)).name], []).append(m)
        return [groups[g] for g, _ in DATAGRAMS if g in groups] + alone

    @staticmethod
    def packet(datagram: bytes | bytearray) -> Packet:
        """A received datagram as a :class:`Packet` (id: its first message id, -1 if none)."""
        data = bytes(datagram)
        ok = len(data) >= HEADER_LEN and data[0] == MAGIC_V2
        return _new(Packet, (_MAV, message_id(data) if ok else -1, data))

    def encode(self, messages: Sequence[object], *, tick: Tick | None = None,
               lockstep: bool = True) -> list[Packet]:
        """One datagram per group present in ``messages``, all or none (ProtocolError for a
        message the link does not carry, an incomplete group, or feedback or a command
        without a ``tick``). How a list of these message types is grouped is worked out once
        per list of types (:func:`_plan`) and kept."""
        key = tuple(map(type, messages))
        plan = self._plans.get(key)
        if plan is None:
            plan = _plan(key)  # raises for what cannot be encoded
            if len(self._plans) < _PLANS_KEPT:
                self._plans[key] = plan
        datagrams, tick_at = plan
        if tick_at is not None:
            tick = messages[tick_at]  # the messages' own tick names the tick
        mav = self.encoder._mav
        seq = mav.seq
        out = []
        try:
            for build, at in datagrams:  # (a loop, not a comprehension: one call less a tick)
                out.append(build(self, messages, at, tick, lockstep))
        except Exception:
            mav.seq = seq  # all or none: no sequence number spent
            raise
        return self._packets(out)

    def _packets(self, out: list[bytes]) -> list[Packet]:
        """The datagrams ``out`` as packets, signed when the link has a key."""
        if self.signing is not None:
            out = [self.signing.sign(d) for d in out]
        if len(out) == 1:
            d = out[0]
            return [_new(Packet, (_MAV, message_id(d), d))]
        return [_new(Packet, (_MAV, message_id(d), d)) for d in out]

    def encode_answer(self, x_prop_n: float, k_prop_nm: float, delta_s_rad: float,
                      delta_r_rad: float, tick_echo: int, *, tick: Tick | None = None,
                      lockstep: bool = True) -> list[Packet]:
        """``encode([mix(delta_r, delta_s), ThrusterCommand(x_prop, k_prop, tick_echo)])``:
        the same datagram and the same errors, without making the fin command that
        HIL_ACTUATOR_CONTROLS unmixes again (floats only: anything else goes the general
        way)."""
        if (type(delta_s_rad) is not float or type(delta_r_rad) is not float
                or not isinstance(tick, Tick)):
            return self.encode([mix(delta_r_rad, delta_s_rad),
                                ThrusterCommand(x_prop_n, k_prop_nm, tick_echo)],
                               tick=tick, lockstep=lockstep)
        if not (-_INF < delta_s_rad < _INF and -_INF < delta_r_rad < _INF):
            mix(delta_r_rad, delta_s_rad)  # raises ProtocolError, as encode's mix would
        # what _command makes of the mixed fins: the same values (finite, below 2**1023)
        dr, ds = unmix_angles(delta_r_rad, delta_r_rad, delta_s_rad, delta_s_rad)
        mav = self.encoder._mav
        seq = mav.seq
        try:
            d = self.encoder.command(HilCommand(tick.sim_time_s, x_prop_n, k_prop_nm, ds, dr,
                                                lockstep))
        except Exception:
            mav.seq = seq
            raise
        return self._packets([d])

    def _sample(self, m: Sequence, at: tuple[int, ...], tick, lockstep: bool) -> bytes:
        t = m[at[0]]
        data = self.encoder.sample_of(t, m[at[1]], m[at[2]], m[at[3]], m[at[4]], m[at[5]])
        published = self._published
        published[round_half_away(t.sim_time_s * 1e6)] = t.tick
        if len(published) > _REMEMBERED_TICKS:
            del published[next(iter(published))]
        return data

    def _status(self, m: Sequence, at: tuple[int, ...], tick, lockstep: bool) -> bytes:
        return self.encoder.ap_status(m[at[0]])

    def _feedback(self, m: Sequence, at: tuple[int, ...], tick, lockstep: bool) -> bytes:
        if not isinstance(tick, Tick):
            raise ProtocolError("MAVLink feedback datagram: needs the tick it belongs to")
        return self.encoder.actuator_feedback(HilActuatorFeedback(
            tick.tick, tick.sim_time_s, m[at[0]], m[at[1]]))

    def _command(self, m: Sequence, at: tuple[int, ...], tick, lockstep: bool) -> bytes:
        if not isinstance(tick, Tick):
            raise ProtocolError("MAVLink command datagram: needs the tick it belongs to")
        f, thr = m[at[0]], m[at[1]]
        # the encoder refuses what is not finite: the mixer's arithmetic needs no check here
        dr, ds = unmix_angles(f.upper_rudder_rad, f.lower_rudder_rad, f.port_stern_rad,
                              f.stbd_stern_rad)
        return self.encoder.command(HilCommand(tick.sim_time_s, thr.x_prop_n, thr.k_prop_nm,
                                               ds, dr, lockstep))

    def decode(self, packet: Packet) -> list[Decoded]:
        """The datagram's messages in the CAN vocabulary: a complete sample as the five sensor
        messages then its Tick (HilState and HilNav alone give nothing; a mismatch is counted
        in ``assembler.mismatches``); feedback as FinFeedback and ThrusterFeedback; a command
        as FinCommand and ThrusterCommand; packets without a message as they are."""
        ds = self.decoder.feed(packet[2])
        if len(ds) == 3:  # the sample datagram, usable, joined here as the assembler would
            a, b, c = ds
            st, tick = c[0], c[1]
            state, nav = a[1], b[1]
            if (type(state) is HilState and type(nav) is HilNav and type(tick) is Tick
                    and (st is _OK or st is _JUMP) and (a[0] is _OK or a[0] is _JUMP)
                    and (b[0] is _OK or b[0] is _JUMP)):
                if not self.assembler.join(state, nav, tick):
                    return []
                cn = c[2]
                return [_new(Decoded, (st, state.attitude, cn)),
                        _new(Decoded, (st, state.rates, cn)),
                        _new(Decoded, (st, nav.velocity, cn)),
                        _new(Decoded, (st, nav.depth, cn)),
                        _new(Decoded, (st, nav.position, cn)), c]
        out: list[Decoded] = []
        push = self.assembler.push
        for d in ds:
            t = type(d.message)
            if t is HilState or t is HilNav:
                push(d)
            elif t is Tick:
                s = push(d)
                if s is not None:
                    st, c = d.status, d.counter
                    out += [Decoded(st, s.attitude, c), Decoded(st, s.rates, c),
                            Decoded(st, s.velocity, c), Decoded(st, s.depth, c),
                            Decoded(st, s.position, c), Decoded(st, s.tick, c)]
                elif d.status is DecodeStatus.REPEATED_COUNTER:
                    out.append(d)
            elif t is HilActuatorFeedback:
                m, st, c = d.message, d.status, d.counter
                out += [_new(Decoded, (st, m.fins, c)), _new(Decoded, (st, m.thruster, c))]
            elif t is HilCommand:
                out += self._decoded_command(d, d.message)
            elif t is ApStatus or d.message is None:  # the status; a packet without a message
                out.append(d)
        return out

    def _decoded_command(self, d: Decoded, m: HilCommand) -> list[Decoded]:
        echo = 0
        if m.lockstep:
            k = self._published.get(round_half_away(m.sim_time_s * 1e6))
            if k is None:
                return [Decoded(DecodeStatus.OUT_OF_RANGE, None, d.counter)]
            echo = tick_echo_of(k)
        st, c = d[0], d[2]
        fins = FinCommand(*mix_angles(m.delta_r_rad, m.delta_s_rad))
        return [_new(Decoded, (st, fins, c)),
                _new(Decoded, (st, ThrusterCommand(m.x_prop_n, m.k_prop_nm, echo), c))]

    def components(self, packet: Packet) -> tuple[str, ...]:
        """The fault components the datagram's messages carry (kind table)."""
        return components_of_mavlink(message_ids(packet.data))


_BUILD = {"feedback": MavlinkLink._feedback, "sample": MavlinkLink._sample,
          "command": MavlinkLink._command, "status": MavlinkLink._status}
_PLANS_KEPT = 64


def _plan(types: tuple[type, ...]) -> tuple[tuple, int | None]:
    """How :meth:`MavlinkLink.encode` turns messages of ``types`` into datagrams: per group
    present, in :data:`DATAGRAMS` order, its builder and the positions of its messages; and the
    position of the Tick (None: none). ProtocolError for what cannot be encoded."""
    at: dict[str, int] = {}
    for i, t in enumerate(types):
        name = _NAME_OF.get(t)
        if name is None:
            raise ProtocolError(f"not carried by the MAVLink link: a {t.__name__}")
        if name in at:
            raise ProtocolError(f"two {name} messages in one encode")
        at[name] = i
    plan = []
    for group, names in DATAGRAMS:
        if not at.keys() & set(names):
            continue
        missing = [n for n in names if n not in at]
        if missing:
            raise ProtocolError(f"MAVLink {group} datagram: missing {missing}")
        order = ("tick", *SENSOR_NAMES) if group == "sample" else names
        plan.append((_BUILD[group], tuple(at[n] for n in order)))
    return tuple(plan), at.get("tick")
