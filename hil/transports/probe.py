"""The lockstep answer probe: wait for an answer that is due within microseconds by watching
the clock, then look once, instead of sleeping in ``ppoll`` and being woken.

A lockstep tick is a chain of hand-overs (plant -> autopilot -> plant, through the hub on
can-server); each wake-up from ``ppoll`` costs tens of microseconds on a virtual machine whose
CPU went idle, more than a tick's own work on either side. :class:`AnswerProbe` learns when,
after this side's send, the peer's frames are there (``target``, seconds after the send) and
before the first wait after a send spins on the clock (``perf_counter``: no system call where
the clock is a vDSO call) up to that time, then reads once without waiting. A hit replaces
``ppoll`` + read by the read alone (one system call fewer); a miss costs one read more, and
the caller sleeps as before. ``target`` moves 2 us earlier after a hit and 8 us later after a
miss, so it settles where about one probe in five misses; an answer that came sooner while
the caller slept pulls it in. It never spins longer than ``cap_s`` (an answer due later, on a
loaded machine, is slept for) nor past the caller's timeout, and it is off where reading the
clock is itself a system call (a user-mode Linux guest: :func:`fast_clock`).

``hits``, ``misses`` and ``skipped`` (first waits that slept: nothing due within ``cap_s``)
go into the transport's stats.
"""

from __future__ import annotations

import math
import time

__all__ = ["DOWN_S", "UP_S", "AnswerProbe", "fast_clock"]

DOWN_S = 2e-6  # after a hit: probe this much earlier next time
UP_S = 8e-6  # after a miss: this much later (misses settle at DOWN_S / (DOWN_S + UP_S))
_CLOCK_COST_S = 2e-6  # a clock read dearer than this is a system call


def fast_clock(reads: int = 50) -> bool:
    """Reading ``perf_counter`` costs no system call here (a vDSO; 0.05 us on the host,
    16-80 us in a user-mode Linux guest)."""
    clock = time.perf_counter
    t0 = clock()
    for _ in range(reads):
        clock()
    return (clock() - t0) / reads < _CLOCK_COST_S


class AnswerProbe:
    """Spin-then-look for the first wait after each send (see the module docstring);
    ``cap_s``: the longest spin."""

    def __init__(self, cap_s: float) -> None:
        self.cap_s = float(cap_s)
        self.target = math.inf  # seconds after the send; unknown until an answer came
        self.sent_at = -math.inf
        self.armed = False  # a send since the last first wait
        self._slept = False  # that first wait slept without a probe
        self.hits = self.misses = self.skipped = 0
        self._clock = time.perf_counter

    def sent(self) -> None:
        """This side sent: the next wait is the first for the peer's answer."""
        self.sent_at = self._clock()
        self.armed = True

    def spin(self, timeout: float | None) -> bool:
        """Before the first wait after a send: spin until the answer is due and True (the
        caller reads once, then calls :meth:`result`); False: sleep at once (not the first
        wait, or nothing due within ``cap_s`` and ``timeout``)."""
        if not self.armed:
            return False
        self.armed = False
        clock = self._clock
        due = self.sent_at + self.target
        now = clock()
        ahead = due - now
        if ahead > self.cap_s or (timeout is not None and ahead >= timeout):
            self.skipped += 1
            self._slept = True
            return False
        while now < due:
            now = clock()
        self._slept = False
        return True

    def result(self, hit: bool) -> None:
        """What the read after :meth:`spin` found."""
        if hit:
            self.hits += 1
            self.target = max(0.0, self.target - DOWN_S)
        else:
            self.misses += 1
            self.target += UP_S

    def woken(self) -> None:
        """The first wait after a send slept (skipped) and frames came: an answer sooner
        than ``target`` brings it in (and one within ``cap_s`` turns the probe on)."""
        if self._slept:
            self._slept = False
            seen = self._clock() - self.sent_at
            if seen < self.target and seen <= self.cap_s:
                self.target = seen

    def stats(self) -> dict:
        return {"probe_hits": self.hits, "probe_misses": self.misses,
                "probe_skipped": self.skipped,
                "probe_target_us": (round(self.target * 1e6, 1) if math.isfinite(self.target)
                                    else None)}
