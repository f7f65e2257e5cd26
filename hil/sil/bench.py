"""The ``sil`` section of `hil bench` (`make bench`): Table 7.2 (180 s at 100 Hz) in one C call
(hil.sil.fly) against the Python path (run_inproc) in the same run.

Per path: the wall time of one mission (median), its real-time factor, and missions per second
per core from the process CPU time (one process, one core; on a loaded machine the CPU time is
the fairer figure, the wall time includes waiting for the core). The SIL figures include the
set-up per mission (filling the C params, the arrays), not the one-off gain design and build.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

Row = tuple[str, float, str, str]


def _timed(fn, reps: int) -> tuple[float, float]:
    """(median wall, median CPU) seconds per call over ``reps`` calls."""
    walls, cpus = [], []
    for _ in range(reps):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    return statistics.median(walls), statistics.median(cpus)


def bench_sil(quick: bool = False) -> list[Row]:
    from hil.inproc import run_inproc
    from hil.scenario import load_scenario
    from hil.sil import fly

    sc = load_scenario(Path(__file__).resolve().parents[1] / "scenarios" / "table_7_2.toml")
    span = sc.duration_s
    fly(sc, "c-double")  # build (cached) and design once
    sil_w, sil_c = _timed(lambda: fly(sc, "c-double"), 5 if quick else 30)
    _, fix_c = _timed(lambda: fly(sc, "c-fixed"), 3 if quick else 10)
    py_w, py_c = _timed(lambda: run_inproc(sc, controllers="py"), 1 if quick else 3)
    _, cd_c = _timed(lambda: run_inproc(sc, controllers="c-double"), 1 if quick else 2)
    return [
        ("Table 7.2 SIL c-double: wall per mission", sil_w * 1e3, "ms", "<= 36 ms"),
        ("Table 7.2 SIL c-double: real-time factor (wall)", span / sil_w, "x", ">= 5000x"),
        ("Table 7.2 SIL c-double: real-time factor (CPU)", span / sil_c, "x", ">= 5000x"),
        ("Table 7.2 SIL c-double: missions/s per core", 1.0 / sil_c, "/s", ""),
        ("Table 7.2 SIL c-fixed: missions/s per core", 1.0 / fix_c, "/s", ""),
        ("Table 7.2 py path (run_inproc): real-time factor (wall)", span / py_w, "x", ""),
        ("Table 7.2 py path (run_inproc): missions/s per core", 1.0 / py_c,
         "/s", ""),
        ("Table 7.2 run_inproc c-double: missions/s per core", 1.0 / cd_c, "/s", ""),
        ("SIL c-double against the py path (wall)", py_w / sil_w, "x", ""),
        ("SIL c-double against the py path (CPU)", py_c / sil_c, "x", ""),
    ]
