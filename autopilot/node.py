"""The autopilot's node on the vehicle link, whichever link it is (a :class:`protocol.packet.
LinkAdapter`). Pure: no I/O, no clock.

It owns the sensed state handed to :class:`autopilot.Autopilot`: the latest valid message of
each sensor kind of :mod:`protocol.kinds` (sample and hold; a value never received is NaN,
which the controllers hold against), when each kind last came (in ticks and sim time for
lockstep, in the caller's clock for real time) and how many of its frames failed their checks;
the latest actuator feedback (FIN_/THR_Feedback as ``measured`` [X_prop K_prop delta_s delta_r],
NaN where none came: what :meth:`autopilot.Autopilot.step_values` takes for its anti-windup);
the tick events; and the commands and status it sends. E2E
statuses are counted by the adapter; a repeated counter is ignored (a stale duplicate), a
counter jump is used (frames were lost before it). A second talker is counted (issue 14): a
valid frame of an id this node sends (AP_FinCmd, AP_ThrusterCmd, AP_Status: another commanding
node on the bus) in ``foreign_own``; a tick marker whose time went back without the restart
handshake (a restarted plant starts again with tick 0 at sim time 0) in ``forged_ticks``; an end
marker (``end_tick``, set by the owner) that does not follow tick ``end_tick - 1`` in
``forged_ends``: those two are dropped. What the node's owner does with a tick:
:mod:`autopilot.pilot`; the protocol: protocol/README.md ("Lockstep protocol").
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from operator import attrgetter

from protocol.errors import ProtocolError
from protocol.kinds import SENSOR_NAMES, SENSORS
from protocol.messages import (
    PROTOCOL_VERSION,
    USABLE,
    ApErrorFlags,
    ApMode,
    ApStatus,
    DecodeStatus,
    FailsafeCause,
    FinCommand,
    FinFeedback,
    ThrusterCommand,
    ThrusterFeedback,
    Tick,
    tick_echo_of,
)
from protocol.mixer import mix, unmix_angles
from protocol.packet import LinkAdapter, Packet

__all__ = ["AutopilotNode", "SensorCache", "TickEvent"]

NAN = math.nan
_OK, _JUMP, _REPEATED = USABLE + (DecodeStatus.REPEATED_COUNTER,)
_SENSOR_OF_COMPONENT = {k.component: k.name for k in SENSORS}


@dataclass(frozen=True, slots=True)
class TickEvent:
    """A tick marker: tick ``tick`` at ``sim_time_s``; ``restarted``: its time went back."""
    tick: int
    sim_time_s: float
    restarted: bool


class SensorCache:
    """The sensed state and the age of every sensor kind (sample and hold)."""

    def __init__(self) -> None:
        self.x = [NAN] * 12
        self.last_tick = dict.fromkeys(SENSOR_NAMES, -1)  # tick count when last received
        self.last_time = dict.fromkeys(SENSOR_NAMES, -math.inf)  # caller's clock
        self.last_sim = dict.fromkeys(SENSOR_NAMES, -math.inf)  # sim time of its tick
        self.ticks_seen = 0
        #: per message type: its kind name, its state indices and a getter of its fields
        self.slots = {k.message_type: (k.name, k.state, attrgetter(*k.fields))
                      for k in SENSORS}
        self._state = {k.name: k.state for k in SENSORS}

    def update(self, m: object, now_s: float) -> bool:
        """Take sensor message ``m`` (False: ``m`` is not a sensor message)."""
        slot = self.slots.get(type(m))
        if slot is None:
            return False
        name, idx, get = slot
        x, vals = self.x, get(m)
        if len(idx) == 1:
            x[idx[0]] = vals
        else:
            for i, v in zip(idx, vals):
                x[i] = v
        self.last_tick[name] = self.ticks_seen
        self.last_time[name] = now_s
        return True

    def on_tick(self, sim_time_s: float) -> None:
        """A tick marker: the kinds that came since the previous one belong to this tick."""
        seen = self.ticks_seen
        for k, t in self.last_tick.items():
            if t == seen:
                self.last_sim[k] = sim_time_s
        self.ticks_seen = seen + 1

    def restart(self) -> None:
        """The plant restarted with the latest tick: what an earlier run left is forgotten
        (values NaN, never received); kinds that came with the latest tick are kept."""
        for k in SENSOR_NAMES:
            if self.last_tick[k] != self.ticks_seen - 1:
                for i in self._state[k]:
                    self.x[i] = NAN
                self.last_tick[k] = -1
                self.last_time[k] = -math.inf
                self.last_sim[k] = -math.inf

    def stale_kinds(self, now_s: float, max_age_s: float, clock: str = "sim",
                    periods_s: dict[str, float] | None = None) -> list[str]:
        """Kinds older than ``max_age_s`` plus their own cycle time, in sim time (lockstep:
        the sim time of the tick each was last received with) or in the caller's clock."""
        last = self.last_sim if clock == "sim" else self.last_time
        per = periods_s or {}
        return [k for k, t in last.items() if now_s - t > max_age_s + per.get(k, 0.0) + 1e-9]


class AutopilotNode:
    """The AP node on one link (see the module docstring). ``link``: the node's own adapter;
    ``rate_hz``: the plant's tick rate (the sensors' periods in ticks follow from it)."""

    def __init__(self, link: LinkAdapter, rate_hz: float = 100.0) -> None:
        self.link = link
        set_rate = getattr(link, "set_tick_rate", None)  # CAN: SIM_Tick's time needs the period
        if set_rate is not None:
            set_rate(rate_hz)
        self.cache = SensorCache()
        #: the answer's encoder: the link's own shortcut of :meth:`_encode_answer` if it has
        #: one (MAVLink: the same datagram without a fin command unmixed again)
        self._answer = getattr(link, "encode_answer", None) or self._encode_answer
        self._last_time: float | None = None
        self.last_tick: Tick | None = None  # the latest tick marker
        self.tx_errors = 0
        self.invalid: Counter = Counter()  # per sensor kind: frames that failed E2E or range
        self.not_used = 0  # messages decoded that the autopilot has no use for
        self.wrong_version = 0
        self.foreign_own = 0  # valid frames of this node's own ids from another sender
        self.forged_ticks = 0  # tick markers back in time without the restart handshake
        self.forged_ends = 0  # end markers out of the plant's sequence
        self.end_tick: int | None = None  # the mission's end marker (tick n), when known
        #: [X_prop K_prop delta_s delta_r] the actuators report (NaN: never heard), and the
        #: tick count (SensorCache.ticks_seen) when the thruster's and the fins' last came
        self._measured = [NAN] * 4
        self._fb_seen = [-1, -1]
        dt_ms = 1000.0 / rate_hz
        self.periods = {k.name: max(1, round(link.cycle_ms(k) / dt_ms)) for k in SENSORS}
        self.periods_s = {k: p * dt_ms / 1000.0 for k, p in self.periods.items()}

    def receive(self, packet: Packet, now_s: float = 0.0) -> TickEvent | None:
        """One packet from the link (``now_s``: the caller's clock, real time); the tick event
        it carries, if any."""
        event = None
        cache = self.cache
        slots = cache.slots
        for d in self.link.decode(packet):
            status = d.status
            if status is not _OK and status is not _JUMP:
                if status is not _REPEATED:
                    for comp in self.link.components(packet):
                        name = _SENSOR_OF_COMPONENT.get(comp)
                        if name is not None:
                            self.invalid[name] += 1
                continue
            m = d.message
            slot = slots.get(type(m))
            if slot is not None:  # a sensor message: sample and hold (SensorCache.update)
                name, idx, get = slot
                x, vals = cache.x, get(m)
                if len(idx) == 1:
                    x[idx[0]] = vals
                else:
                    for i, v in zip(idx, vals):
                        x[i] = v
                cache.last_tick[name] = cache.ticks_seen
                cache.last_time[name] = now_s
                continue
            t = type(m)
            if t is ThrusterFeedback:
                self._measured[0], self._measured[1] = m.x_prop_n, m.k_prop_nm
                self._fb_seen[0] = cache.ticks_seen
            elif t is FinFeedback:
                dr, ds = unmix_angles(m.upper_rudder_rad, m.lower_rudder_rad, m.port_stern_rad,
                                      m.stbd_stern_rad)
                self._measured[2], self._measured[3] = ds, dr
                self._fb_seen[1] = cache.ticks_seen
            elif t is Tick:
                if m.version != PROTOCOL_VERSION:
                    self.wrong_version += 1
                    continue
                restarted = self._last_time is not None and m.sim_time_s < self._last_time
                if restarted and not (m.tick == 0 and m.sim_time_s == 0.0):
                    self.forged_ticks += 1  # back in time, not a restart: a second talker
                    continue
                end = self.end_tick
                if (end is not None and m.tick >= end and not restarted
                        and (self.last_tick is None or self.last_tick.tick < end - 1)):
                    self.forged_ends += 1  # an end marker that does not follow tick n - 1
                    continue
                self._last_time = m.sim_time_s
                cache.on_tick(m.sim_time_s)
                self.last_tick = m
                event = TickEvent(m.tick, m.sim_time_s, restarted)
            elif t is FinCommand or t is ThrusterCommand or t is ApStatus:
                self.foreign_own += 1  # our ids from another sender
            else:
                self.not_used += 1
        return event

    def measured(self) -> list[float]:
        """The actuators as their feedback last reported them, [X_prop K_prop delta_s
        delta_r] (NaN: never heard since the start or the plant's restart)."""
        return list(self._measured)

    def forget_feedback(self) -> None:
        """The plant restarted with the latest tick: feedback from before it is forgotten
        (what came with that tick is kept)."""
        latest = self.cache.ticks_seen - 1
        if self._fb_seen[0] != latest:
            self._measured[0] = self._measured[1] = NAN
        if self._fb_seen[1] != latest:
            self._measured[2] = self._measured[3] = NAN

    def state(self) -> list[float]:
        """The sensed state [x y z phi theta psi u v w p q r] (NaN: never received)."""
        return list(self.cache.x)

    def missing(self, k: int) -> set[str]:
        """Sensor kinds due with tick ``k`` (by their period) that did not come with it."""
        c, per = self.cache, self.periods
        last = c.ticks_seen - 1
        lt = c.last_tick
        seen = lt.values()
        if min(seen) == last == max(seen):  # every kind came with it (no generator per tick)
            return set()
        return {name for name, t in lt.items() if t != last and k % per[name] == 0}

    def arrived(self, name: str) -> bool:
        """Sensor kind ``name`` came with the latest tick."""
        c = self.cache
        return c.last_tick[name] == c.ticks_seen - 1

    def all_seen(self) -> bool:
        """Every sensor kind has been received at least once (since the start or restart)."""
        return all(t >= 0 for t in self.cache.last_tick.values())

    def stale(self, now_s: float, max_age_s: float, clock: str = "sim") -> list[str]:
        """Sensor kinds older than ``max_age_s`` plus their period (see SensorCache)."""
        return self.cache.stale_kinds(now_s, max_age_s, clock, self.periods_s)

    def commands(self, gamma: tuple[float, float, float, float], k: int, t_s: float,
                 lockstep: bool = True) -> list[Packet]:
        """The fin and thruster commands of ``gamma`` [X_prop K_prop delta_s delta_r] for tick
        ``k`` at ``t_s`` (the thruster command closes the answer); both or neither: a value
        the wire cannot carry sends the neutral answer instead (counted in ``tx_errors``)."""
        x_prop, k_prop, ds, dr = gamma
        echo = tick_echo_of(k) if lockstep else 0
        tick = self.last_tick  # the tick answered, as received (or one made for it)
        if tick is None or tick.tick != k or tick.sim_time_s != t_s:
            tick = Tick(k, t_s)
        answer = self._answer
        try:
            return answer(x_prop, k_prop, ds, dr, echo, tick=tick, lockstep=lockstep)
        except ProtocolError:
            self.tx_errors += 1
            return answer(0.0, 0.0, 0.0, 0.0, echo, tick=tick, lockstep=lockstep)

    def _encode_answer(self, x_prop: float, k_prop: float, ds: float, dr: float, echo: int, *,
                       tick: Tick, lockstep: bool) -> list[Packet]:
        """The answer's messages, fin command first (the thruster command closes it)."""
        return self.link.encode([mix(dr, ds), ThrusterCommand(x_prop, k_prop, echo)],
                                tick=tick, lockstep=lockstep)

    def status(self, mode: int, cause: int, flags: int, overruns: int) -> list[Packet]:
        """The AP_Status heartbeat (TORK_AP_STATUS on MAVLink)."""
        return self.link.encode([ApStatus(ApMode(mode), FailsafeCause(cause),
                                          ApErrorFlags(flags), min(65535, overruns))])

    def stats(self) -> dict:
        return {"rx": {s.value: n for s, n in self.link.counts.items()},
                "invalid_sensor_frames": dict(self.invalid), "tx_errors": self.tx_errors,
                "not_used": self.not_used, "wrong_version": self.wrong_version,
                "foreign_own_frames": self.foreign_own, "forged_ticks": self.forged_ticks,
                "forged_ends": self.forged_ends}
