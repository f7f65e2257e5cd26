"""`hil montecarlo`: a campaign of runs on Dask, resumable, written to one output folder.

    run_campaign(spec, runs=1000, out=Path("runs/mc"), scheduler=None)  # -> pyarrow.Table

Runs are cut into batches of ``batch_size`` consecutive run indices, one Dask task each (not
one task per run). Where the tasks run: ``scheduler`` (any Dask scheduler, ``tcp://...``) or,
by default, a ``distributed.LocalCluster`` of one single-threaded worker process per core,
bound to 127.0.0.1 (its HTTP endpoint, and the dashboard where bokeh is installed, on a
free 127.0.0.1 port). A worker that dies loses only the batch it was
running: the scheduler hands that batch to another worker (up to
``distributed.scheduler.allowed-failures`` times); an exception in a batch is retried twice.

Output folder: ``campaign.json`` (what the campaign is: scenario, uncertainty text,
controllers, engine, variants, batch size), ``batches/runs_AAAAAA-BBBBBB.parquet`` (written
atomically as each batch arrives, its series beside it as ``.npy``), then ``results.parquet``
(a row per run and variant, sorted) and ``series.npy``. A second invocation with the same
folder and the same campaign skips the batches already there (resume); a folder of another
campaign is refused.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
import uuid
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from hil.montecarlo.mission import SERIES, CampaignSpec, check_roundtrip, run_batch
from hil.scenario import dump_scenario


class CampaignError(ValueError):
    """A campaign that cannot start (another campaign in the folder, bad arguments)."""


def fingerprint(spec: CampaignSpec) -> dict[str, Any]:
    """What makes two campaigns the same (the run count aside)."""
    return {"scenario": dump_scenario(spec.scenario), "scenario_path": spec.scenario.path,
            "uncertainty": spec.uncertainty.text, "uncertainty_path": spec.uncertainty.path,
            "seed": spec.uncertainty.seed, "controllers": spec.controllers,
            "engine": spec.engine, "variants": [[lab, [list(c) for c in ch]]
                                                for lab, ch in spec.variants],
            "series_dt_s": spec.series_dt_s}


def batches(runs: int, batch_size: int) -> list[tuple[int, int]]:
    return [(a, min(a + batch_size, runs)) for a in range(0, runs, batch_size)]


def batch_path(out: Path, a: int, b: int) -> Path:
    return out / "batches" / f"runs_{a:06d}-{b:06d}.parquet"


def _prepare(out: Path, spec: CampaignSpec, batch_size: int | None) -> int:
    """Write or check campaign.json; the batch size to use."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "batches").mkdir(exist_ok=True)
    meta_path = out / "campaign.json"
    fp = fingerprint(spec)
    if meta_path.exists():
        old = json.loads(meta_path.read_text(encoding="utf-8"))
        diff = [k for k in fp if old.get("campaign", {}).get(k) != fp[k]]
        if diff:
            raise CampaignError(f"{out} holds another campaign (differs in {', '.join(diff)}): "
                                "use another --out")
        stored = int(old["batch_size"])
        if batch_size is not None and batch_size != stored:
            raise CampaignError(f"{out}: batch size {stored} (resume keeps it), not "
                                f"{batch_size}")
        return stored
    size = batch_size or 10
    if size < 1:
        raise CampaignError(f"batch size must be >= 1, got {size}")
    tmp = meta_path.with_suffix(".tmp")
    tmp.write_text(json.dumps({"batch_size": size, "campaign": fp}, indent=1) + "\n",
                   encoding="utf-8")
    os.replace(tmp, meta_path)
    return size


def _write_batch(out: Path, result: dict[str, Any]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = batch_path(out, result["first"], result["stop"])
    table = pa.Table.from_pylist(result["rows"])
    tmp = path.with_name(path.name + ".tmp")
    pq.write_table(table, tmp)
    npy = path.with_suffix(".npy")
    with open(npy.with_name(npy.name + ".tmp"), "wb") as f:
        np.save(f, result["series"])
    os.replace(npy.with_name(npy.name + ".tmp"), npy)
    os.replace(tmp, path)  # the parquet last: its presence means the batch is complete


class Progress:
    """Runs done, pass rate so far (base variant), ETA: a rich bar on a terminal, else a line
    every 10 % or 15 s (so a log shows it too)."""

    def __init__(self, total: int, done: int, enabled: bool = True) -> None:
        self.total, self.done, self.start_done = total, done, done
        self.passed = 0
        self.base_seen = 0
        self.t0 = time.monotonic()
        self.enabled = enabled
        self._last_t, self._last_frac = 0.0, -1.0
        self._rich = None
        if enabled and sys.stderr.isatty():
            from rich import progress as rp

            self._rich = rp.Progress(
                rp.TextColumn("montecarlo"), rp.BarColumn(), rp.MofNCompleteColumn(),
                rp.TextColumn("runs, pass {task.fields[rate]}"), rp.TimeRemainingColumn())
            self._task = self._rich.add_task("runs", total=total, completed=done, rate="-")
            self._rich.start()

    def add(self, n_runs: int, n_passed: int, n_base: int) -> None:
        self.done += n_runs
        self.passed += n_passed
        self.base_seen += n_base
        if not self.enabled:
            return
        rate = f"{100.0 * self.passed / self.base_seen:.1f} %" if self.base_seen else "-"
        if self._rich is not None:
            self._rich.update(self._task, completed=self.done, rate=rate)
            return
        now = time.monotonic() - self.t0
        frac = self.done / self.total if self.total else 1.0
        if frac - self._last_frac >= 0.1 or now - self._last_t >= 15.0 or frac >= 1.0:
            self._last_t, self._last_frac = now, frac
            speed = (self.done - self.start_done) / now if now > 0 else 0.0
            eta = (self.total - self.done) / speed if speed > 0 else math.inf
            print(f"montecarlo: {self.done}/{self.total} runs, pass {rate} so far, "
                  f"{speed:.1f} runs/s, ETA {eta:.0f} s", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self._rich is not None:
            self._rich.stop()


def _client(scheduler: str | None, workers: int | None):
    """(client, cluster or None): the given scheduler, or a LocalCluster on 127.0.0.1."""
    from distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler, timeout="30s"), None
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address="127.0.0.1:0", silence_logs=40,
                           memory_limit=0)
    return Client(cluster), cluster


def prebuild(spec: CampaignSpec) -> None:
    """Build the C extension the runs load once, here, before the workers race to build it."""
    from hil.montecarlo.mission import drawn_scenario, fly

    sc, _ = drawn_scenario(spec, 0)
    if spec.engine == "sil" or spec.controllers != "py":
        fly(replace(sc, duration_s=1.0), spec.controllers, spec.engine)


def run_campaign(spec: CampaignSpec, runs: int, out: Path, scheduler: str | None = None,
                 workers: int | None = None, batch_size: int | None = None,
                 progress: bool = True, client: Any = None):
    """Run (or resume) the campaign; return the results as a pyarrow Table (also written to
    ``out/results.parquet``)."""
    if runs < 1:
        raise CampaignError(f"--runs must be >= 1, got {runs}")
    size = _prepare(out, spec, batch_size)
    check_roundtrip(spec)
    plan = batches(runs, size)
    todo = [(a, b) for a, b in plan if not batch_path(out, a, b).exists()]
    prog = Progress(runs, runs - sum(b - a for a, b in todo), progress)
    if todo:
        prebuild(spec)
        own = client is None
        cluster = None
        if own:
            client, cluster = _client(scheduler, workers)
        try:
            from distributed import as_completed

            tag = uuid.uuid4().hex[:8]
            futs = [client.submit(run_batch, spec, a, b, key=f"mc-batch-{a}-{b}-{tag}",
                                  retries=2, pure=False) for a, b in todo]
            for fut in as_completed(futs):
                try:
                    res = fut.result()
                except Exception as exc:  # a batch that failed on every try, or lost workers
                    for f in futs:
                        f.cancel()
                    raise CampaignError(
                        f"batch {fut.key} failed: {type(exc).__name__}: {exc}; the batches "
                        f"done are kept in {out}/batches: run again with the same --out to "
                        "resume") from exc
                _write_batch(out, res)
                base = [r for r in res["rows"] if r["variant"] == "base"]
                prog.add(res["stop"] - res["first"], sum(r["passed"] for r in base),
                         len(base))
                fut.release()
        finally:
            prog.close()
            if own:
                client.close()
                if cluster is not None:
                    cluster.close()
    return collect(out, plan)


def collect(out: Path, plan: list[tuple[int, int]]):
    """results.parquet and series.npy from the plan's batch files (sorted by run, variant)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    tables, series = [], []
    for a, b in plan:
        p = batch_path(out, a, b)
        tables.append(pq.read_table(p))
        series.append(np.load(p.with_suffix(".npy")))
    table = pa.concat_tables(tables, promote_options="default")
    order = np.lexsort((np.asarray(table.column("variant").to_pylist()),
                        np.asarray(table.column("run"))))
    table = table.take(pa.array(order))
    pq.write_table(table, out / "results.parquet")
    np.save(out / "series.npy", np.concatenate(series)[order])
    (out / "series_channels.json").write_text(json.dumps(
        {"channels": list(SERIES), "dt_s": json.loads(
            (out / "campaign.json").read_text())["campaign"]["series_dt_s"]}) + "\n")
    return table
