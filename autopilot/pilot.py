"""The autopilot's lockstep and failsafe policy, as pure code with time passed in: what it does
with a tick marker (protocol/README.md, "Lockstep protocol", steps 2, 4, 5 and 7).

* **Answer cache**: a tick already answered (the plant asks again) is answered from the cache,
  without a second control step.
* **Decline, bounded**: when a sensor frame due with tick k did not come (its period and the
  tick count tell), tick k is not answered, so that the plant publishes it again (within a few
  milliseconds: plant_server.lockstep) and a lost frame costs time, not determinism. A tick is
  declined at most :data:`DECLINE_LIMIT` times; a kind still missing then is declared lost:
  FAILSAFE (SENSOR_TIMEOUT, or SENSOR_INVALID when its frames came but failed their checks) at
  that tick, and no tick is declined for it again until it comes back.
* **Re-asked answers**: the same answered tick asked for :data:`REASK_LIMIT` times means the
  answers do not reach the plant: FAILSAFE with LOCKSTEP_LOST (at that tick's sim time).
* **Second talker**: frames of the autopilot's own ids from another sender (more than
  :data:`FOREIGN_TOLERANCE`), a tick marker back in time without the restart handshake, or an
  end marker out of the plant's sequence (the node counts and drops those two): FAILSAFE with
  DUPLICATE_SOURCE at the next tick (:meth:`Pilot.check_sources`).
* **Start-up grace**: the staleness failsafe arms once every sensor kind has been received, or
  ``start_timeout_s`` after the first check (real time: a control step before the first
  NAV_Position must not latch SENSOR_TIMEOUT for the whole run).
* **Staleness -> failsafe**: a sensor kind older than the sensor timeout (plus its period; sim
  time in lockstep, the caller's clock in real time) puts the autopilot in FAILSAFE, cause
  SENSOR_INVALID when frames of it came but failed their checks since it was last valid, else
  SENSOR_TIMEOUT. The failsafe latches.
* **Plant restart**: the restart handshake (a tick back in time to tick 0 at 0 s) mid-run means
  the plant process started again: the world the autopilot was flying jumped back, and
  following it silently would fly a second mission from the start. What the old run left is
  forgotten (answer cache, lost kinds, feedback, the controllers' state) and the autopilot
  fails safe with LOCKSTEP_LOST ("lockstep ticks stopped or went backwards"), the event
  ``plant restarted`` (from which tick and time) recorded; a failsafe already latched holds
  with its own cause. It goes on answering the new run's ticks, in FAILSAFE.
* **The other causes**: a step whose commands are not finite fails safe with NONFINITE; a
  real-time step that ran past deadlines longer than the sensor timeout with OVERRUN; the
  plant gone silent in lockstep with LOCKSTEP_LOST (:meth:`Pilot.lockstep_lost`, with the
  last status). The mission's last lockstep answer stops the autopilot: the status sent
  with it (before the commands) says STOPPED.
* **Status**: AP_Status carries the mode, the cause and :meth:`Pilot.error_flags` (sensor
  frames rejected since the last status, a stale sensor kind, fin or thrust feedback far from
  the command the actuators were given, a unit saturated, a sensed state refused as
  implausible).

Each step flies on the actuator feedback the node holds (``measured``, NaN where none came):
the autopilot's integrators hold where the measured actuators cannot follow.

:class:`Pilot` ties an autopilot (:class:`autopilot.Autopilot` or a C build: ``step_values``,
``reset``, ``enter_failsafe``, ``clear_failsafe``, ``mode``, ``failsafe_cause``) to its
:class:`autopilot.node.AutopilotNode`; the process shell (:mod:`hil.processes.autopilot`) owns
the transport, the clock, faults and records.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from autopilot.node import AutopilotNode, TickEvent
from protocol.kinds import SENSOR_NAMES
from protocol.messages import ApErrorFlags, ApMode, FailsafeCause
from protocol.packet import Packet

__all__ = ["DECLINE_LIMIT", "FIN_MISMATCH_RAD", "FOREIGN_TOLERANCE", "REASK_LIMIT",
           "START_TIMEOUT_S", "STATUS_PERIOD_S", "THR_MISMATCH_N", "Action", "Answer", "Pilot"]

STATUS_PERIOD_S = 0.1  # AP_Status / TORK_AP_STATUS every 100 ms of sim time
#: feedback this far from the command the actuators were executing sets FIN_MISMATCH /
#: THR_MISMATCH (a status flag only: the controllers' own hold is the autopilot's
#: fin_lag_max_deg / thrust_lag_max_n). 5 deg: several ticks of servo travel; 5 N: a fifth of
#: the thruster's range, more than its lag leaves behind a ramp
FIN_MISMATCH_RAD = math.radians(5.0)
THR_MISMATCH_N = 5.0
#: a tick is declined this often at most for a missing sensor kind; then the kind is lost
#: (at 20 % frame loss a kind is lost 9 times in a row once in 2 million due ticks)
DECLINE_LIMIT = 8
#: the same answered tick asked again this often: the answers are lost (LOCKSTEP_LOST); at
#: 20 % loss of each command frame an answer is lost 12 times in a row once in 200,000 ticks
REASK_LIMIT = 12
FOREIGN_TOLERANCE = 2  # frames of our own ids from elsewhere tolerated (none are expected)
START_TIMEOUT_S = 2.0  # the staleness failsafe arms at the latest this long after the start


class Action(enum.Enum):
    """What to do with a lockstep tick marker."""
    STEP = "step"          # a new tick: one control step, then answer
    REPEAT = "repeat"      # a tick already answered: send the cached answer again
    DECLINE = "decline"    # a sensor frame of the tick is missing: no answer, once
    END = "end"            # the plant's end marker: the run is over


@dataclass(frozen=True, slots=True)
class Answer:
    """The last answer: tick, its sim time, and gamma [X_prop K_prop delta_s delta_r]."""
    tick: int
    t_s: float
    gamma: tuple[float, float, float, float]


class Pilot:
    """The policy of one autopilot on one node (see the module docstring).

    ``n_ticks``: the mission's tick count (tick ``n_ticks`` is the plant's end marker);
    ``sensor_timeout_s``: the age that fails safe (plus each kind's period)."""

    def __init__(self, autopilot, node: AutopilotNode, n_ticks: int,
                 sensor_timeout_s: float = 0.25, start_timeout_s: float = START_TIMEOUT_S
                 ) -> None:
        self.ap = autopilot
        self.node = node
        node.end_tick = n_ticks
        self.n_ticks = n_ticks
        self.sensor_timeout_s = sensor_timeout_s
        self.start_timeout_s = start_timeout_s
        self.cached: Answer | None = None
        self.lost: set[str] = set()  # kinds declared lost, until they come back
        self._declining = (-1, 0)  # (tick, declines of it so far)
        self._reasked = 0  # re-asks of the cached tick
        self._armed = False  # the staleness failsafe (start-up grace)
        self._first_check: float | None = None
        self.repeats = 0
        self.declined = 0
        self.restarts = 0
        self.overruns = 0  # counted by the real-time loop, reported in the status
        self.events: list[dict] = []
        self._invalid_at_valid = dict.fromkeys(SENSOR_NAMES, 0)
        self._last_status_t = -math.inf
        self._invalid_at_status = 0  # sensor frames rejected up to the last status
        self._implausible_at_status = 0  # states the autopilot refused, up to it
        self._stale: list[str] = []  # the kinds stale at the last check
        self.stopped = False  # the plant's end marker came: the status says STOPPED

    # --- lockstep ---------------------------------------------------------------------------
    def on_tick(self, ev: TickEvent) -> Action:
        """The decision for lockstep tick marker ``ev`` (a restart is handled first)."""
        self.check_sources(ev.tick, ev.sim_time_s)
        if ev.restarted:
            self.restart(ev.tick, ev.sim_time_s)
        elif ev.tick >= self.n_ticks:
            self.stopped = True
            return Action.END
        if self.cached is not None and ev.tick == self.cached.tick:
            self.repeats += 1
            self._reasked += 1
            if self._reasked == REASK_LIMIT:
                self.fail(ev.tick, ev.sim_time_s, FailsafeCause.LOCKSTEP_LOST,
                          reasked=self._reasked)
            return Action.REPEAT
        node = self.node
        if self.lost:  # a kind that came back may be waited for again
            self.lost = {n for n in self.lost if not node.arrived(n)}
        missing = node.missing(ev.tick) - self.lost
        if missing:
            tick, n = self._declining
            n = n + 1 if tick == ev.tick else 1
            self._declining = (ev.tick, n)
            if n <= DECLINE_LIMIT:
                self.declined += 1
                return Action.DECLINE
            self.declare_lost(ev.tick, ev.sim_time_s, missing)
        self._reasked = 0
        self.check_sensors(ev.tick, ev.sim_time_s)
        return Action.STEP

    def check_sources(self, k: int, t_s: float) -> dict | None:
        """FAILSAFE with DUPLICATE_SOURCE when the node saw a second talker (see the module
        docstring); the event, or None."""
        node = self.node
        if (node.foreign_own <= FOREIGN_TOLERANCE and not node.forged_ticks
                and not node.forged_ends):
            return None
        if self.ap.failsafe_cause == FailsafeCause.DUPLICATE_SOURCE:
            return None
        ev = {"tick": k, "t_s": t_s, "event": "duplicate source",
              "foreign_own_frames": node.foreign_own, "forged_ticks": node.forged_ticks,
              "forged_ends": node.forged_ends}
        self.events.append(ev)
        if self.ap.mode == ApMode.FAILSAFE:  # another cause came first: the safe state holds
            return ev
        return self.fail(k, t_s, FailsafeCause.DUPLICATE_SOURCE, **{
            n: v for n, v in ev.items() if n not in ("tick", "t_s", "event")})

    def declare_lost(self, k: int, t_s: float, kinds: set[str]) -> dict | None:
        """Kinds ``kinds`` still missing after :data:`DECLINE_LIMIT` declines of tick ``k``:
        lost (no tick waits for them again until they come), FAILSAFE SENSOR_INVALID when
        frames of them failed their checks since they were last valid, else SENSOR_TIMEOUT."""
        self.lost |= kinds
        invalid, base = self.node.invalid, self._invalid_at_valid
        bad = any(invalid.get(name, 0) > base[name] for name in kinds)
        cause = FailsafeCause.SENSOR_INVALID if bad else FailsafeCause.SENSOR_TIMEOUT
        names = sorted(kinds)
        self.events.append({"tick": k, "t_s": t_s, "event": "sensor lost", "kinds": names,
                            "declined": DECLINE_LIMIT})
        return self.fail(k, t_s, cause, kinds=names)

    def repeat(self) -> list[Packet]:
        """The cached answer again (fresh counters, the same values)."""
        a = self.cached
        return self.node.commands(a.gamma, a.tick, a.t_s, True)

    # --- both modes -------------------------------------------------------------------------
    def check_sensors(self, k: int, t_s: float, now_s: float | None = None) -> dict | None:
        """Fail safe on stale sensors: at sim time ``t_s`` (lockstep) or, given ``now_s``, on
        the caller's clock (real time). Returns the failsafe event, or None."""
        ap, node = self.ap, self.node
        if now_s is not None:  # real time: the second-talker check goes with each step
            self.check_sources(k, t_s)
        now = t_s if now_s is None else now_s
        if not self._armed:  # start-up grace: every kind seen, or the start time-out
            if self._first_check is None:
                self._first_check = now
            self._armed = (node.all_seen()
                           or now - self._first_check >= self.start_timeout_s)
            if not self._armed:
                return None
        if ap.mode == ApMode.FAILSAFE:
            self._stale = node.stale(t_s if now_s is None else now_s, self.sensor_timeout_s,
                                     "sim" if now_s is None else "wall")
            return None
        if now_s is None:
            stale = node.stale(t_s, self.sensor_timeout_s, "sim")
        else:
            stale = node.stale(now_s, self.sensor_timeout_s, "wall")
        self._stale = stale
        invalid, base = node.invalid, self._invalid_at_valid
        if not stale:
            if invalid:  # every kind is valid now: its invalid frames so far are forgiven
                for name in SENSOR_NAMES:
                    base[name] = invalid.get(name, 0)
            return None
        for name in SENSOR_NAMES:
            if name not in stale:
                base[name] = invalid.get(name, 0)
        bad = any(invalid.get(name, 0) > base[name] for name in stale)
        cause = FailsafeCause.SENSOR_INVALID if bad else FailsafeCause.SENSOR_TIMEOUT
        ap.enter_failsafe(cause)
        ev = {"tick": k, "t_s": t_s, "event": "failsafe", "cause": cause.name, "kinds": stale}
        self.events.append(ev)
        return ev

    def fail(self, k: int, t_s: float, cause: FailsafeCause, **why) -> dict | None:
        """Enter FAILSAFE with ``cause`` (unless already in it); the event, or None."""
        if self.ap.mode == ApMode.FAILSAFE:
            return None
        self.ap.enter_failsafe(cause)
        ev = {"tick": k, "t_s": t_s, "event": "failsafe", "cause": cause.name, **why}
        self.events.append(ev)
        return ev

    def compute(self, t_s: float, k: int = -1
                ) -> tuple[list[float], tuple[float, float, float, float]]:
        """One control step at sim time ``t_s`` (tick ``k``) on the sensed state and the
        measured actuators: (state, gamma). Commands that are not finite fail safe
        (NONFINITE)."""
        state = self.node.state()
        gamma = self.ap.step_values(t_s, state, self.node.measured())
        if not all(map(math.isfinite, gamma)):
            self.fail(k, t_s, FailsafeCause.NONFINITE, gamma=[repr(g) for g in gamma])
        return state, gamma

    def overran(self, k: int, t_s: float, skipped: int, dt_s: float) -> None:
        """Real time: a step ran past ``skipped`` deadlines (counted); past more than the
        sensor timeout the controllers did not run for longer than a sensor may be silent:
        FAILSAFE, OVERRUN."""
        self.overruns += skipped
        if skipped * dt_s > self.sensor_timeout_s:
            self.fail(k, t_s, FailsafeCause.OVERRUN, skipped=skipped)

    def lockstep_lost(self, k: int, t_s: float, idle_s: float) -> list[Packet]:
        """Lockstep: the plant fell silent for ``idle_s`` before its end marker: FAILSAFE with
        LOCKSTEP_LOST, and the status that says so (the last thing the autopilot sends)."""
        self.fail(k, t_s, FailsafeCause.LOCKSTEP_LOST, idle_s=idle_s)
        return self.status()

    def error_flags(self) -> ApErrorFlags:
        """AP_Status.ErrorFlags now (see the module docstring); E2E_REJECT counts since the
        last status sent."""
        f = ApErrorFlags.NONE
        node = self.node
        if sum(node.invalid.values()) > self._invalid_at_status:
            f |= ApErrorFlags.E2E_REJECT
        if self._stale:
            f |= ApErrorFlags.NAV_STALE
        if self.cached is not None:  # what the actuators were told last
            x_m, _, ds_m, dr_m = node.measured()
            x_c, _, ds_c, dr_c = self.cached.gamma
            if abs(ds_m - ds_c) > FIN_MISMATCH_RAD or abs(dr_m - dr_c) > FIN_MISMATCH_RAD:
                f |= ApErrorFlags.FIN_MISMATCH  # (NaN: no feedback, no mismatch)
            if abs(x_m - x_c) > THR_MISMATCH_N:
                f |= ApErrorFlags.THR_MISMATCH
        sat = getattr(getattr(self.ap, "telemetry", None), "saturated", None) or {}
        if any(sat.values()):
            f |= ApErrorFlags.CMD_SATURATED
        if getattr(self.ap, "implausible_count", 0) > self._implausible_at_status:
            f |= ApErrorFlags.SENSOR_IMPLAUSIBLE
        return f

    def status(self, flags: ApErrorFlags | None = None) -> list[Packet]:
        """The AP_Status packets now (mode STOPPED once stopped; ``flags``: the error flags,
        default :meth:`error_flags` now)."""
        if flags is None:
            flags = self.error_flags()
        self._invalid_at_status = sum(self.node.invalid.values())
        self._implausible_at_status = getattr(self.ap, "implausible_count", 0)
        mode = ApMode.STOPPED if self.stopped else self.ap.mode
        return self.node.status(int(mode), int(self.ap.failsafe_cause), int(flags),
                                self.overruns)

    def answer(self, k: int, t_s: float, gamma: tuple[float, float, float, float],
               lockstep: bool = True) -> tuple[list[Packet], bool]:
        """The packets answering tick ``k`` with ``gamma`` (cached for a repeat), and the
        status when it is due (every :data:`STATUS_PERIOD_S` of sim time, and with the last
        lockstep tick's answer, which stops the autopilot: mode STOPPED); the flag says
        whether it was."""
        last = lockstep and k == self.n_ticks - 1
        due = last or t_s - self._last_status_t >= STATUS_PERIOD_S - 1e-9
        if last:  # the mission's last command: the autopilot stops with it
            self.stopped = True
        flags = self.error_flags() if due else None  # against the previous answer
        # encoded in the order sent (a MAVLink sequence number each): the last status goes
        # before the answer it stops with, so the plant has it when the answer is complete
        # (nothing is left on the wire after the end marker); the others after it
        pkts = self.status(flags) if last else []
        self.cached = Answer(k, t_s, gamma)
        pkts = pkts + self.node.commands(gamma, k, t_s, lockstep)
        if due:
            self._last_status_t = t_s
            if not last:
                pkts = pkts + self.status(flags)
        return pkts, due

    def restart(self, k: int, t_s: float) -> None:
        """The plant started again (its sim time went back to tick 0 at 0 s): everything of the
        old run goes, and the autopilot fails safe with LOCKSTEP_LOST (module docstring)."""
        self.restarts += 1
        ap = self.ap
        held = ap.failsafe_cause if ap.mode == ApMode.FAILSAFE else None
        last = self.cached
        ap.reset()  # the controllers' state of the old run (the mode says INIT after it)
        if held is not None:
            ap.enter_failsafe(held)  # latched: it holds
        self.cached = None
        self.lost.clear()
        self._declining = (-1, 0)
        self._reasked = 0
        self._armed, self._first_check = False, None
        self._last_status_t = -math.inf
        self._invalid_at_valid = {n: self.node.invalid.get(n, 0) for n in SENSOR_NAMES}
        self.node.cache.restart()
        self.node.forget_feedback()
        self._invalid_at_status = sum(self.node.invalid.values())
        self._implausible_at_status = getattr(self.ap, "implausible_count", 0)
        self._stale = []
        self.stopped = False
        ev = {"tick": k, "t_s": t_s, "event": "plant restarted",
              "from_tick": last.tick if last is not None else None,
              "from_t_s": last.t_s if last is not None else None}
        self.events.append(ev)
        self.fail(k, t_s, FailsafeCause.LOCKSTEP_LOST, plant_restarted=True,
                  from_tick=ev["from_tick"], from_t_s=ev["from_t_s"])
