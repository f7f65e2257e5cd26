"""The time base of the bus captures (``bus.log``, ``link.tlog``): the wall-clock epoch of the
run start plus the sim time, so that can-utils ``log2asc``, ``cantools`` and pymavlink's
``mavlogdump.py`` show real dates (a capture on sim time alone starts in 1970).

The epoch is a whole second (UTC), so a capture's timestamp minus :func:`run_epoch` is the
sim time to the microsecond, and the first frame of a run (tick 0, sim time 0) carries the epoch
itself. The records (the hub's wire records, the npz files, the rerun timelines) keep the sim
time; only the capture writers add the epoch. ``TORK_RUN_EPOCH`` (integer seconds) fixes it
for every process of a run (an orchestrator exports it); without it each writer takes the
current second when it opens.
"""

from __future__ import annotations

import os
import time

ENV = "TORK_RUN_EPOCH"


def run_epoch() -> int:
    """The run's epoch in whole seconds: ``$TORK_RUN_EPOCH`` or now."""
    v = os.environ.get(ENV, "").strip()
    if v:
        try:
            e = int(v)
        except ValueError:
            raise ValueError(f"{ENV}={v!r}: want whole seconds since 1970") from None
        if e < 0:
            raise ValueError(f"{ENV}={v!r}: want whole seconds since 1970")
        return e
    return int(time.time())
