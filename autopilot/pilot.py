"""The autopilot's lockstep and failsafe policy, as pure code with time passed in: what it does
with a tick marker (protocol/README.md, "Lockstep protocol", steps 2, 4, 5 and 7).

* **Answer cache**: a tick already answered (the plant asks again) is answered from the cache,
  without a second control step.
* **Decline once**: when a sensor frame due with tick k did not come (its period and the tick
  count tell), tick k is not answered once, so that the plant publishes it again and a lost
  frame costs time, not determinism; a kind still missing then is flown stale.
* **Staleness -> failsafe**: a sensor kind older than the sensor timeout (plus its period; sim
  time in lockstep, the caller's clock in real time) puts the autopilot in FAILSAFE, cause
  SENSOR_INVALID when frames of it came but failed their checks since it was last valid, else
  SENSOR_TIMEOUT. The failsafe latches until the plant restarts.
* **Restart**: a tick whose time went back: the controllers are reset, the failsafe cleared,
  what the old run left forgotten.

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
from protocol.messages import ApMode, FailsafeCause
from protocol.packet import Packet

__all__ = ["STATUS_PERIOD_S", "Action", "Answer", "Pilot"]

STATUS_PERIOD_S = 0.1  # AP_Status / TORK_AP_STATUS every 100 ms of sim time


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
                 sensor_timeout_s: float = 0.25) -> None:
        self.ap = autopilot
        self.node = node
        self.n_ticks = n_ticks
        self.sensor_timeout_s = sensor_timeout_s
        self.cached: Answer | None = None
        self.waited: set[str] = set()  # kinds a tick was declined for, until they come back
        self.repeats = 0
        self.declined = 0
        self.restarts = 0
        self.overruns = 0  # counted by the real-time loop, reported in the status
        self.events: list[dict] = []
        self._invalid_at_valid = dict.fromkeys(SENSOR_NAMES, 0)
        self._last_status_t = -math.inf

    # --- lockstep ---------------------------------------------------------------------------
    def on_tick(self, ev: TickEvent) -> Action:
        """The decision for lockstep tick marker ``ev`` (a restart is handled first)."""
        if ev.restarted:
            self.restart(ev.tick, ev.sim_time_s)
        elif ev.tick >= self.n_ticks:
            return Action.END
        if self.cached is not None and ev.tick == self.cached.tick:
            self.repeats += 1
            return Action.REPEAT
        missing = self.node.missing(ev.tick)
        self.waited &= missing  # kinds that came back may be waited for again
        if missing - self.waited:
            self.waited |= missing
            self.declined += 1
            return Action.DECLINE
        self.check_sensors(ev.tick, ev.sim_time_s)
        return Action.STEP

    def repeat(self) -> list[Packet]:
        """The cached answer again (fresh counters, the same values)."""
        a = self.cached
        return self.node.commands(a.gamma, a.tick, a.t_s, True)

    # --- both modes -------------------------------------------------------------------------
    def check_sensors(self, k: int, t_s: float, now_s: float | None = None) -> dict | None:
        """Fail safe on stale sensors: at sim time ``t_s`` (lockstep) or, given ``now_s``, on
        the caller's clock (real time). Returns the failsafe event, or None."""
        ap, node = self.ap, self.node
        if ap.mode == ApMode.FAILSAFE:
            return None
        if now_s is None:
            stale = node.stale(t_s, self.sensor_timeout_s, "sim")
        else:
            stale = node.stale(now_s, self.sensor_timeout_s, "wall")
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

    def compute(self, t_s: float) -> tuple[list[float], tuple[float, float, float, float]]:
        """One control step at sim time ``t_s`` on the sensed state: (state, gamma)."""
        state = self.node.state()
        return state, self.ap.step_values(t_s, state)

    def answer(self, k: int, t_s: float, gamma: tuple[float, float, float, float],
               lockstep: bool = True) -> tuple[list[Packet], bool]:
        """The packets answering tick ``k`` with ``gamma`` (cached for a repeat), and the
        status when it is due (every :data:`STATUS_PERIOD_S` of sim time); the flag says
        whether it was."""
        self.cached = Answer(k, t_s, gamma)
        pkts = self.node.commands(gamma, k, t_s, lockstep)
        due = t_s - self._last_status_t >= STATUS_PERIOD_S - 1e-9
        if due:
            self._last_status_t = t_s
            pkts = pkts + self.node.status(int(self.ap.mode), int(self.ap.failsafe_cause), 0,
                                           self.overruns)
        return pkts, due

    def restart(self, k: int, t_s: float) -> None:
        """The plant started again (its sim time went back): everything of the old run goes."""
        self.restarts += 1
        self.ap.clear_failsafe()  # first: after a reset the mode no longer says FAILSAFE
        self.ap.reset()
        self.cached = None
        self.waited.clear()
        self._last_status_t = -math.inf
        self._invalid_at_valid = {n: self.node.invalid.get(n, 0) for n in SENSOR_NAMES}
        self.node.cache.restart()
        self.events.append({"tick": k, "t_s": t_s, "event": "plant restarted"})
