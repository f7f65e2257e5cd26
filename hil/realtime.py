"""Scheduling for the loops: real time (plant server and autopilot) and lockstep (plant
server, autopilot and the CAN hub).

A lockstep tick is a chain of wake-ups (plant -> hub -> autopilot -> hub -> plant), each
process waiting in one ``ppoll`` while another works. On a busy machine every wake-up also
waits for a time slice of the ordinary (CFS/EEVDF) class, and the chain crawls: measured
here with two busy loops beside a can-server run, 10-14x real time in the ordinary class,
25x with the processes in SCHED_FIFO, as on an idle machine. So the lockstep processes run in
SCHED_FIFO at the lowest real-time priority (:data:`LOCKSTEP_PRIORITY`) while they loop, where
the machine allows it (root, no container limit), and drop back to the ordinary class before
they write their records (threads started then, rerun's, stay ordinary). That is safe because
they never poll: a process with nothing to do sleeps in the kernel, and the kernel's
real-time throttling (95 % of each second by default) bounds even a runaway one. Polling
(``--spin-us``) and SCHED_FIFO are never combined (the measurements of both:
:data:`hil.orchestrate.SPIN_US`).
"""

from __future__ import annotations

import contextlib
import gc
import os

REALTIME_PRIORITY = 10  # real-time mode
#: the GIL's switch interval in the two processes: the main thread waiting for its frames
#: hands the GIL to a helper thread (rerun's import at start-up, 0.4 s) and must get it back
#: at once when they come, not after Python's default 5 ms
GIL_SWITCH_INTERVAL_S = 1e-4
LOCKSTEP_PRIORITY = 1  # lockstep: the lowest SCHED_FIFO priority (any beats the ordinary class)


def realtime_setup() -> dict:
    """No garbage-collector pauses in the loop, and the SCHED_FIFO class when the machine
    allows it (root, no container limit); both best effort. Returns what was applied."""
    gc.collect()
    gc.freeze()
    gc.disable()
    info = {"gc": "disabled", "sched": "other"}
    if set_fifo(REALTIME_PRIORITY):
        info["sched"] = "fifo"
    return info


def set_fifo(priority: int) -> bool:
    """SCHED_FIFO at ``priority`` for the calling thread (and the threads it starts from now
    on); False where the machine does not allow it. ``priority`` 0: nothing."""
    if priority <= 0:
        return False
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(int(priority)))
    except (AttributeError, OSError, PermissionError, ValueError):
        return False
    return True


def quick_gil_handoff() -> None:
    """:data:`GIL_SWITCH_INTERVAL_S` for this process (its loop runs in the main thread)."""
    import sys

    sys.setswitchinterval(GIL_SWITCH_INTERVAL_S)


def set_ordinary() -> None:
    """Back to the ordinary class (SCHED_OTHER), best effort."""
    with contextlib.suppress(AttributeError, OSError, PermissionError):
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
