"""The autopilot process's timeline while the run goes (``hil run --view``).

:class:`LiveFeed` streams the autopilot's series (references, commands, the depth law's mode
and switching surface sigma, compute and jitter times, bus counters) and its events
(failsafes, lost sensors, restarts, the ground station's) to the viewer while the run goes:
the timeline's gRPC sink (``$TORK_RERUN_URL``, beside the file sink, the plant's recording
id). The loop calls :meth:`LiveFeed.step` after each control step, once the step's commands
are sent; it costs a counter increment on most steps and a clock read every
:data:`CHECK_EVERY`. Every :data:`EVERY_S` of wall time it hands the rows not sent yet to the
timeline (``send``: the process's own flush, so a row goes out once whether live or at the end)
and then the events the pilot added since. Measured here (a rerun gRPC server, load about 8):
2.9 ms median for 50 rows of 14 series (real time at 100 Hz: one step every 0.5 s ends 3 ms
later, inside its 10 ms period) and 3.4 ms for 1000 rows (lockstep at about 2000 ticks/s:
0.7 % of the wall time); Table 7.2 over can-server in lockstep at load 17-19 flew 1955-2219
ticks/s with ``--view`` against 2043-2361 without (three runs each: within the noise).

:func:`start` sends the layout and every series' colours before the loop (building the
blueprint takes 50-100 ms: never inside the loop), so the live viewer opens on the thesis
layout, not on rerun's default one.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable

from hil.recording import COLOURS, Timeline

__all__ = ["CHECK_EVERY", "EVERY_S", "LiveFeed", "start"]

#: wall time between sends, s
EVERY_S = 0.5
#: control steps between looks at the clock
CHECK_EVERY = 16


def start(timeline: Timeline) -> None:
    """Before the loop of a live run: the layout and every series' colours to the viewer."""
    if timeline.enabled and timeline.live_url:
        timeline.styles(COLOURS)
        timeline.send_blueprint()


class LiveFeed:
    """The autopilot's rows and events to the live viewer every ``every_s`` (module
    docstring). ``send``: sends the rows not sent yet; ``events``: the list the pilot appends
    its events to (read, never changed). ``enabled`` only with a live URL."""

    def __init__(self, timeline: Timeline, send: Callable[[], None], events: list,
                 every_s: float = EVERY_S, check_every: int = CHECK_EVERY,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.timeline = timeline
        self.enabled = bool(timeline.enabled and timeline.live_url)
        self._send, self._events = send, events
        self.every_s, self.check_every, self._clock = every_s, check_every, clock
        self._count = 0
        self._last = clock()
        #: events of ``events`` on the timeline already (the rest go at the end)
        self.events_sent = 0
        #: sends made (rounds)
        self.rounds = 0

    def step(self) -> None:
        """After a control step: every ``check_every`` steps a look at the clock, and when
        ``every_s`` passed since the last send, a send."""
        self._count += 1
        if self._count < self.check_every:
            return
        self._count = 0
        now = self._clock()
        if now - self._last < self.every_s:
            return
        self._last = now
        self.rounds += 1
        self._send()
        self.send_events()

    def send_events(self) -> None:
        """The events added since the last call, as the timeline's text log (at their tick)."""
        evs = self._events
        for ev in evs[self.events_sent:]:
            self.timeline.event("/autopilot/events", int(ev.get("tick", 0)),
                                float(ev.get("t_s", 0.0)), json.dumps(ev), "WARN")
        self.events_sent = len(evs)
