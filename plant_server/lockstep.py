"""The plant's side of lockstep v1 (protocol/README.md, "Lockstep protocol", steps 1, 3, 4 and
6), as pure code: publish tick k, wait for the complete answer, publish tick k again when it
does not come in time, give up after the retries, advance, and after the last tick publish the
end marker. The I/O and the clock are passed in (:class:`PlantIO`), so the policy is tested
with fake packets and times; :mod:`hil.processes.plant` gives it the transport.

Before the first answer the autopilot may still be starting: tick 0 is published again every
``start_retry_s`` until ``start_timeout_s``. A later tick is asked for again ``retry_s`` after
it went out (3 ms: an answer takes a fraction of a millisecond, so a lost frame costs a few
milliseconds of wall time, not the old 0.5 s), at once when the frame that closes the answer
came without the rest (``PlantIO.closed``: the rest was lost), then after twice as long each
time, up to
``timeout_s`` between asks, ``retries`` times; a re-ask that was not needed costs nothing but
time (the autopilot answers it from its cache).
The timer is the wait's own timeout: the clock is read only when packets came that did not
complete the answer (and, for the records, on every ``WAIT_TIMED_EVERY``-th tick).
"""

from __future__ import annotations

import math
from typing import Protocol

__all__ = ["PROGRESS_EVERY", "RETRY_S", "START_RETRY_S", "WAIT_TIMED_EVERY", "AnswerWait",
           "PlantIO", "PlantLockstep"]

START_RETRY_S = 0.2  # tick 0 again while the autopilot starts
RETRY_S = 0.003  # the first re-ask of a tick; doubled each time up to the timeout
WAIT_TIMED_EVERY = 10  # the wait for the answer is timed on these ticks (nan between)
PROGRESS_EVERY = 32  # ticks between looks at the clock for the progress line


class PlantIO(Protocol):
    """What the lockstep loop needs of its process."""

    def clock(self) -> float:
        """A monotonic clock, seconds."""

    def publish(self, k: int) -> None:
        """Sense and publish tick ``k`` (the end marker for k = n), and write the rows of the
        tick before it."""

    def republish(self, k: int) -> None:
        """Publish tick ``k`` again: the same values with fresh counters."""

    def receive(self, timeout_s: float) -> bool:
        """Hand the node what arrives within ``timeout_s``; False when nothing came."""

    def ready(self, k: int) -> bool:
        """The complete answer to tick ``k`` is in."""

    def closed(self, k: int) -> bool:
        """(Optional) the frame that closes the answer to ``k`` came, the answer incomplete."""

    def advance(self, k: int, wait_s: float) -> None:
        """Apply the answer and integrate [t_k, t_k+1] (``wait_s``: how long the answer took,
        nan when not timed)."""

    def timed_out(self, k: int) -> None:
        """Tick ``k`` (k > 0) went unanswered for one timeout."""

    def progress(self, t_s: float) -> None:
        """The sim time reached (about twice a second)."""


class AnswerWait:
    """The timer of one tick's answer: ``timeout`` is how long the next wait may last.

    ``heard(now)``: packets came that did not complete the answer; the interval runs from the
    first of them, True while some of it is left. ``expired()``: the interval passed without
    the answer; True to publish again, False once ``limit`` retransmissions ran out. With
    ``max_s`` the interval doubles after each expiry, up to ``max_s``."""

    def __init__(self, interval_s: float, limit: int, max_s: float | None = None) -> None:
        self.interval_s = interval_s
        self.max_s = interval_s if max_s is None else max(interval_s, max_s)
        self.limit = limit
        self.retries = 0
        self.timeout = interval_s
        self._deadline: float | None = None

    def heard(self, now: float) -> bool:
        if self._deadline is None:
            self._deadline = now + self.interval_s
        self.timeout = self._deadline - now
        return self.timeout > 0.0

    def expired(self) -> bool:
        self.retries += 1
        self._deadline = None
        self.interval_s = min(self.max_s, 2.0 * self.interval_s)
        self.timeout = self.interval_s
        return self.retries <= self.limit


class PlantLockstep:
    """The loop of ``n_ticks`` lockstep ticks and the end marker (see the module docstring);
    ``error`` says why :meth:`run` returned False."""

    def __init__(self, n_ticks: int, dt_s: float, timeout_s: float = 0.5, retries: int = 20,
                 start_timeout_s: float = 20.0, start_retry_s: float = START_RETRY_S,
                 retry_s: float = RETRY_S) -> None:
        for name, v in (("timeout_s", timeout_s), ("start_timeout_s", start_timeout_s),
                        ("start_retry_s", start_retry_s), ("retry_s", retry_s)):
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"{name} must be > 0, got {v}")
        if retries < 0:
            raise ValueError(f"retries must be >= 0, got {retries}")
        self.n_ticks, self.dt_s = n_ticks, dt_s
        self.timeout_s, self.retries = timeout_s, retries
        self.start_timeout_s, self.start_retry_s = start_timeout_s, start_retry_s
        self.retry_s = min(retry_s, timeout_s)
        self.error: str | None = None

    def wait_for(self, k: int) -> AnswerWait:
        """The answer timer of tick ``k`` (tick 0: the start-up's)."""
        if k == 0:
            return AnswerWait(self.start_retry_s, int(self.start_timeout_s / self.start_retry_s))
        return AnswerWait(self.retry_s, self.retries, self.timeout_s)

    def run(self, io: PlantIO) -> bool:
        """Every tick, then the end marker (tick n, which needs no answer); False when the
        answer to a tick did not come after the retries (``error`` says which)."""
        clock, dt = io.clock, self.dt_s
        last_progress = clock()
        for k in range(self.n_ticks):
            io.publish(k)
            timed = k % WAIT_TIMED_EVERY == 0
            t_wait = clock() if timed else 0.0
            if not self.await_answer(k, io):
                return False
            io.advance(k, clock() - t_wait if timed else math.nan)
            if k % PROGRESS_EVERY == 0:
                now = clock()
                if now - last_progress > 0.5:
                    io.progress(k * dt + dt)
                    last_progress = now
        io.publish(self.n_ticks)
        return True

    def await_answer(self, k: int, io: PlantIO) -> bool:
        """Wait for the complete answer to tick ``k``, publishing it again on each timeout."""
        w = self.wait_for(k)
        while True:
            if io.receive(w.timeout):
                if io.ready(k):
                    return True
                closed = getattr(io, "closed", None)  # the closing frame alone: ask at once
                if not (k > 0 and closed is not None and closed(k)) and w.heard(io.clock()):
                    continue
            more = w.expired()
            if k > 0:
                io.timed_out(k)
            if not more:
                self.error = (f"lockstep lost at tick {k}: no answer after {w.retries - 1} "
                              f"retransmissions")
                return False
            io.republish(k)
