"""The plant's node on the vehicle link, whichever link it is (a :class:`protocol.packet.
LinkAdapter`: the TORK CAN bus or the MAVLink HIL link). Pure: no I/O, no clock.

It owns what the plant publishes for a tick (the kinds of :mod:`protocol.kinds` the link
carries, each on the link's schedule: sensors, actuator feedback, the FIN, THR, NAV and SIM
status, the tick last) and what it makes of the commands it receives, checked like the real
FIN and THR nodes: E2E and wire range by the link adapter, mechanical limits here (fins within
+-fin_max, thrust and roll moment within the actuator limits). A command that fails is counted
and ignored; the previous one stays in force. ``command_ready(k)``: the answer to tick k is
complete (lockstep); ``command_at(now)``: the latest commands with the command timeout (real
time). The protocol it serves: protocol/README.md ("Lockstep protocol").

A second commanding node (issue 14) shows in the counter discipline of the CAN command frames:
of the last :data:`DISCIPLINE_WINDOW` command frames, :data:`DISCIPLINE_LIMIT` or more with an
alive counter repeated or moved by more than :data:`MAX_LOST` + 1 (two interleaved sequences;
loss alone skips 3 frames in a row once in 8,000 frames at 5 %, once in 600 at 20 %) latch
``duplicate_tick``: from then on the FIN and THR nodes are at neutral, whatever comes
(status FAULT), and the answers only pace the lockstep.
"""

from __future__ import annotations

import math
from collections import Counter, deque
from dataclasses import dataclass, field
from operator import itemgetter

from plant_server.actuators import ActuatorCommand
from plant_server.params import VehicleParams
from protocol.errors import ProtocolError
from protocol.geometry import wrap_pi
from protocol.kinds import SENSORS, Kind, kind
from protocol.messages import (
    USABLE,
    ActuatorState,
    DecodeStatus,
    FinCommand,
    FinFeedback,
    FinStatus,
    NavState,
    NavStatus,
    PlantState,
    SimStatus,
    ThrusterCommand,
    ThrusterFeedback,
    ThrusterStatus,
    Tick,
    tick_echo_of,
)
from protocol.packet import Link, LinkAdapter, Packet

__all__ = ["DISCIPLINE_LIMIT", "DISCIPLINE_WINDOW", "FIN_TOLERANCE_RAD", "MAX_LOST", "CommandState",
           "PlantNode"]

DISCIPLINE_WINDOW = 16  # command frames looked at
DISCIPLINE_LIMIT = 4  # of them with a repeated or far-jumped alive counter: a second source
MAX_LOST = 2  # frames lost in a row that a counter jump may stand for

FIN_TOLERANCE_RAD = 1e-4  # half a wire LSB (0.01 deg) above the limit is still the limit
_REPEATED, _OUT_OF_RANGE = DecodeStatus.REPEATED_COUNTER, DecodeStatus.OUT_OF_RANGE
_OK, _JUMP = DecodeStatus.OK, DecodeStatus.COUNTER_JUMP
#: the actuator node each command kind's fault component addresses
_NODE_OF_COMPONENT = {kind("fin_command").component: "fin",
                      kind("thruster_command").component: "thr"}


@dataclass
class CommandState:
    """The latest accepted commands and when they came (tick published before, caller's clock)."""

    fins: FinCommand | None = None
    thrust: ThrusterCommand | None = None
    fins_tick: int = -1  # the tick that was current when the fin command arrived
    thrust_tick: int = -1
    fins_time: float = -math.inf
    thrust_time: float = -math.inf
    fin_state: ActuatorState = ActuatorState.OK
    thr_state: ActuatorState = ActuatorState.OK
    rejected_e2e: Counter = field(default_factory=Counter)  # per node: "fin", "thr"
    rejected_range: Counter = field(default_factory=Counter)
    #: per node: its latest command failed its checks (E2E or range) and no valid one came
    #: since; its status says FAULT (unless it went neutral: TIMEOUT_NEUTRAL says more)
    faulted: dict = field(default_factory=lambda: {"fin": False, "thr": False})
    duplicate: bool = False  # a second commanding node seen: neutral from then on
    #: command frames received so far, and the count when the fins / thrust last came: an
    #: answer pairs a thruster command with the fin command right before it (a late repeat's
    #: fin command is no part of the next tick's answer)
    n_cmds: int = 0
    fins_n: int = -1
    thrust_n: int = -1

    def reported(self, node: str) -> ActuatorState:
        """The state node ``node`` ("fin", "thr") reports in its status."""
        st = self.fin_state if node == "fin" else self.thr_state
        if st is ActuatorState.OK and (self.faulted[node] or self.duplicate):
            return ActuatorState.FAULT
        return st


def _one(i: int):
    """A getter of the 1-tuple of entry ``i`` (itemgetter of one index gives the bare value)."""
    return lambda x: (x[i],)


def _period(link: LinkAdapter, k: Kind, dt_ms: float) -> int | None:
    """Kind ``k``'s period on ``link`` in ticks of ``dt_ms`` (None: not carried)."""
    cycle = link.cycle_ms(k)
    return None if cycle is None else max(1, round(cycle / dt_ms))


class PlantNode:
    """The plant's NAV, FIN, THR and SIM nodes on one link (see the module docstring).

    ``link``: the node's own adapter (its E2E counters or MAVLink sequence); ``params``: the
    vehicle, for the actuator limits; ``timeout_s``: the real-time command timeout."""

    def __init__(self, link: LinkAdapter, params: VehicleParams, rate_hz: float,
                 timeout_s: float = 0.2) -> None:
        self.link = link
        self.params = params
        self.cmd = CommandState()
        self.timeout_s = timeout_s
        self.tick = -1
        self.tx_errors: Counter = Counter()  # messages that could not be encoded, per type
        self.sim_state = PlantState.RUNNING
        self.lockstep_timeouts = 0
        dt_ms = 1000.0 / rate_hz
        #: per sensor kind the link carries: type, period, a getter of its state entries, the
        #: index of its wrapped field
        self._sensors = []
        for k in SENSORS:
            p = _period(link, k, dt_ms)
            if p is not None:
                wrap = k.fields.index(k.wrap[0]) if k.wrap else None
                get = itemgetter(*k.state) if len(k.state) > 1 else _one(k.state[0])
                self._sensors.append((k.message_type, p, get, wrap))
        self._nav_names = [k.message_type.__name__ for k in SENSORS]
        self._period = {name: _period(link, kind(name), dt_ms) for name in (
            "fin_feedback", "thruster_feedback", "fin_status", "thruster_status", "nav_status",
            "sim_status")}
        self._fb_periods = (self._period["fin_feedback"], self._period["thruster_feedback"])
        #: the status kinds the link carries
        self._statuses = any(self._period[n] for n in (
            "fin_status", "thruster_status", "nav_status", "sim_status"))
        self._fin_limit = params.fin_max_rad + FIN_TOLERANCE_RAD
        self._discipline: deque = deque(maxlen=DISCIPLINE_WINDOW)  # 1: counter repeated/jumped
        self.duplicate_tick: int | None = None  # the tick a second source was seen at
        self._last_counter: dict[str, int] = {}  # per command component (CAN)

    def _due(self, name: str, k: int) -> bool:
        p = self._period[name]
        return p is not None and k % p == 0

    # --- out --------------------------------------------------------------------------------
    def publish(self, k: int, t_s: float, sensed: list[float], actuators) -> list[Packet]:
        """The packets of tick ``k`` at sim time ``t_s``: the sensed state ``sensed`` (12
        values), the actuator outputs ``actuators`` (fin angles, thrust, roll moment), the
        status heartbeats, and the tick, which closes it. A message that cannot be encoded
        (its unit of the link) is counted in ``tx_errors`` and left out."""
        self.tick = k
        msgs: list[object] = []
        for typ, period, get, wrap in self._sensors:
            if k % period == 0:
                vals = get(sensed)
                if wrap is not None:
                    vals = list(vals)
                    vals[wrap] = wrap_pi(vals[wrap])
                msgs.append(typ(*vals))
        a = actuators
        fin_p, thr_p = self._fb_periods
        if fin_p is not None and k % fin_p == 0:
            msgs.append(FinFeedback(a.upper_rudder_rad, a.lower_rudder_rad, a.port_stern_rad,
                                    a.stbd_stern_rad))
        if thr_p is not None and k % thr_p == 0:
            msgs.append(ThrusterFeedback(a.x_prop_n, a.k_prop_nm))
        if self._statuses:
            msgs += self._status(k)
        tick = Tick(k, t_s)
        msgs.append(tick)
        link = self.link
        try:
            return link.encode(msgs, tick=tick)
        except ProtocolError:
            pass
        out: list[Packet] = []
        for unit in link.units(msgs):
            try:
                out += link.encode(unit, tick=tick)
            except ProtocolError:
                for m in unit:
                    self.tx_errors[type(m).__name__] += 1
        return out

    def _status(self, k: int) -> list[object]:
        c, out, cap = self.cmd, [], 65535
        if self._due("fin_status", k):
            out.append(FinStatus(c.reported("fin"), min(cap, c.rejected_e2e["fin"]),
                                 min(cap, c.rejected_range["fin"])))
        if self._due("thruster_status", k):
            out.append(ThrusterStatus(c.reported("thr"), min(cap, c.rejected_e2e["thr"]),
                                      min(cap, c.rejected_range["thr"])))
        if self._due("nav_status", k):
            err = self.tx_errors  # kinds that could not be sent: some DEGRADED, all FAULT
            ok = [not err.get(n) for n in self._nav_names]
            state = NavState.OK if all(ok) else NavState.DEGRADED if any(ok) else NavState.FAULT
            out.append(NavStatus(state, *ok))
        if self._due("sim_status", k):
            out.append(SimStatus(self.sim_state, min(cap, self.lockstep_timeouts)))
        return out

    # --- in ---------------------------------------------------------------------------------
    def receive(self, packet: Packet, now_s: float = 0.0) -> None:
        """One packet from the link (``now_s``: the caller's clock, for the real-time command
        timeout). Commands that pass the checks replace the previous ones; a packet that fails
        E2E or range is counted against the node(s) whose commands it carries."""
        for d in self.link.decode(packet):
            status = d.status
            if d.counter is not None and packet.link is Link.CAN and (
                    status is _OK or status is _JUMP or status is _REPEATED):
                self._discipline_of(packet, d.counter)
            if status in USABLE:
                m = d.message
                t = type(m)
                c = self.cmd
                if t is FinCommand or t is ThrusterCommand:
                    c.n_cmds += 1
                if t is FinCommand:
                    c.fins_n = c.n_cmds
                    if self.fins_ok(m):
                        c.fins, c.fins_tick, c.fins_time = m, self.tick, now_s
                        c.faulted["fin"] = False
                    else:
                        c.rejected_range["fin"] += 1
                        c.faulted["fin"] = True
                elif t is ThrusterCommand:
                    c.thrust_n = c.n_cmds
                    if self.thrust_ok(m):
                        c.thrust, c.thrust_tick, c.thrust_time = m, self.tick, now_s
                        c.faulted["thr"] = False
                    else:
                        c.rejected_range["thr"] += 1
                        c.faulted["thr"] = True
            elif status is not _REPEATED:
                counts = (self.cmd.rejected_range if status is _OUT_OF_RANGE
                          else self.cmd.rejected_e2e)
                for comp in self.link.components(packet):
                    node = _NODE_OF_COMPONENT.get(comp)
                    if node is not None:
                        counts[node] += 1
                        self.cmd.faulted[node] = True

    def _discipline_of(self, packet: Packet, counter: int) -> None:
        """One CAN frame's alive counter: for a command frame, its verdict into the window."""
        comps = self.link.components(packet)
        comp = comps[0] if len(comps) == 1 else ""
        if comp not in _NODE_OF_COMPONENT:
            return
        last = self._last_counter.get(comp)
        self._last_counter[comp] = counter
        if last is None:
            return
        step = (counter - last) % 16
        bad = int(step == 0 or step > MAX_LOST + 1)
        w = self._discipline
        w.append(bad)
        if bad and self.duplicate_tick is None and sum(w) >= DISCIPLINE_LIMIT:
            self.duplicate_tick = self.tick
            self.cmd.duplicate = True

    def fins_ok(self, f: FinCommand) -> bool:
        """Every fin within the mechanical limit (plus half a wire LSB)."""
        lim = self._fin_limit  # (no generator per command: this runs every tick)
        return (abs(f.upper_rudder_rad) <= lim and abs(f.lower_rudder_rad) <= lim
                and abs(f.port_stern_rad) <= lim and abs(f.stbd_stern_rad) <= lim)

    def thrust_ok(self, t: ThrusterCommand) -> bool:
        """Thrust and roll moment within the thruster's limits (plus half a wire LSB)."""
        p = self.params
        return (p.x_prop_min_n - 1e-3 <= t.x_prop_n <= p.x_prop_max_n + 1e-3
                and abs(t.k_prop_nm) <= p.k_prop_max_nm + 1e-4)

    def command_ready(self, k: int) -> bool:
        """The complete answer to tick ``k``: a fin and a thruster command, both received
        since tick k was published, the fin command right before the thruster command, which
        echoes k."""
        c = self.cmd
        return (c.fins is not None and c.thrust is not None and c.fins_tick == k
                and c.thrust_tick == k and c.thrust.tick_echo == tick_echo_of(k)
                and c.fins_n == c.thrust_n - 1)

    def command_closed(self, k: int) -> bool:
        """The thruster command echoing ``k`` (it closes the answer) came since tick k was
        published, but the answer is not complete (its fin command was lost)."""
        c = self.cmd
        return (c.thrust is not None and c.thrust_tick == k
                and c.thrust.tick_echo == tick_echo_of(k) and not self.command_ready(k))

    def command_now(self) -> ActuatorCommand:
        """The latest accepted commands (neutral where none came yet, and everywhere once a
        second commanding node was seen)."""
        on = not self.cmd.duplicate
        return _actuator_command(self.cmd, on, on)

    def command_at(self, now_s: float) -> ActuatorCommand:
        """Real time: the latest commands, each node at neutral after ``timeout_s`` without
        one (and its status says TIMEOUT_NEUTRAL)."""
        c = self.cmd
        fins_on = now_s - c.fins_time <= self.timeout_s
        thr_on = now_s - c.thrust_time <= self.timeout_s
        c.fin_state = ActuatorState.OK if fins_on else ActuatorState.TIMEOUT_NEUTRAL
        c.thr_state = ActuatorState.OK if thr_on else ActuatorState.TIMEOUT_NEUTRAL
        return _actuator_command(c, fins_on and not c.duplicate, thr_on and not c.duplicate)

    def go_neutral(self) -> None:
        """The safe state of the FIN and THR nodes: no command in force (fins neutral, no
        thrust), each reporting TIMEOUT_NEUTRAL."""
        c = self.cmd
        c.fins = c.thrust = None
        c.fins_time = c.thrust_time = -math.inf
        c.fin_state = c.thr_state = ActuatorState.TIMEOUT_NEUTRAL

    def lockstep_timed_out(self) -> None:
        """An answer did not come in time: counted, and SIM_Status says WAITING_LOCKSTEP
        until :meth:`lockstep_answered`."""
        self.lockstep_timeouts += 1
        self.sim_state = PlantState.WAITING_LOCKSTEP

    def lockstep_answered(self) -> None:
        """The awaited answer came: SIM_Status says RUNNING again."""
        self.sim_state = PlantState.RUNNING

    def fault_status(self) -> list[Packet]:
        """The simulation failed (its state is not finite): SIM_Status FAULT, alone (no tick
        follows). [] when the link carries no SIM_Status."""
        self.sim_state = PlantState.FAULT
        if not self._period["sim_status"]:
            return []
        try:
            return self.link.encode([SimStatus(PlantState.FAULT,
                                               min(65535, self.lockstep_timeouts))])
        except ProtocolError:
            return []

    def stats(self) -> dict:
        c = self.cmd
        return {"rx": {s.value: n for s, n in self.link.counts.items()},
                "rejected_e2e": dict(c.rejected_e2e), "rejected_range": dict(c.rejected_range),
                "tx_errors": dict(self.tx_errors), "lockstep_timeouts": self.lockstep_timeouts,
                "duplicate_source_tick": self.duplicate_tick}


def _actuator_command(c: CommandState, fins_on: bool, thrust_on: bool) -> ActuatorCommand:
    f = c.fins if fins_on else None
    t = c.thrust if thrust_on else None
    return ActuatorCommand(
        f.upper_rudder_rad if f else 0.0, f.lower_rudder_rad if f else 0.0,
        f.port_stern_rad if f else 0.0, f.stbd_stern_rad if f else 0.0,
        t.x_prop_n if t else 0.0, t.k_prop_nm if t else 0.0)
