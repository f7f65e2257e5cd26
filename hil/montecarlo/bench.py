"""The ``montecarlo`` section of `hil bench` (`make bench`): campaign throughput on one core.

One run of a campaign as a worker flies it (hil.montecarlo.mission.run_one: the draw, the
drawn scenario through its TOML, the mission, the summary, the row and the series) on Table
7.2 under hil/uncertainty/remus_default.toml, base controllers only, per engine: missions per
second per core from the process CPU time (the machine may be shared; the wall time includes
waiting for the core), and the time 1000 runs would take on this machine's cores at that rate
(without Dask's overhead; `hil montecarlo` measures the whole).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

Row = tuple[str, float, str, str]


def bench_montecarlo(quick: bool = False) -> list[Row]:
    from hil.montecarlo.mission import CampaignSpec, run_one
    from hil.montecarlo.uncertainty import load_uncertainty
    from hil.scenario import load_scenario

    root = Path(__file__).resolve().parents[1]
    sc = load_scenario(root / "scenarios" / "table_7_2.toml")
    unc = load_uncertainty(root / "uncertainty" / "remus_default.toml")
    cores = os.cpu_count() or 1
    rows: list[Row] = []
    for label, controllers, engine, n in (("py, python", "py", "python", 2),
                                          ("c-double, python", "c-double", "python", 2),
                                          ("c-double, sil", "c-double", "sil", 40)):
        spec = CampaignSpec(sc, unc, controllers, engine)
        run_one(spec, 0)  # builds and designs once
        n = max(1, n // 4) if quick else n
        c0, w0 = time.process_time(), time.perf_counter()
        for i in range(1, n + 1):
            run_one(spec, i)
        cpu, wall = (time.process_time() - c0) / n, (time.perf_counter() - w0) / n
        rows += [(f"campaign run ({label}): missions/s per core", 1.0 / cpu, "/s",
                  ">= 8.3/s (1000 in 2 min, 2 cores)" if engine == "sil" else ""),
                 (f"campaign run ({label}): wall per mission", wall * 1e3, "ms", ""),
                 (f"campaign run ({label}): 1000 runs on {cores} cores (CPU)",
                  1000 * cpu / cores, "s", "<= 120 s" if engine == "sil" else "")]
    return rows
