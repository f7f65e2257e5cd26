"""Scale-out tested for real (issue 11): a `dask scheduler` and two `dask worker` processes on
127.0.0.1 (separate processes, as on a cluster, no dashboard), a small campaign through
``--scheduler`` equal row for row to the LocalCluster run of the same seed, and a worker
killed mid-campaign: the campaign still completes with every run present exactly once.
Runs are smoke_10s missions (10 s simulated); every process is stopped at the end."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from hil.montecarlo.campaign import batch_path, run_campaign
from hil.montecarlo.mission import CampaignSpec, run_batch
from hil.montecarlo.uncertainty import load_uncertainty
from hil.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
DASK = Path(sys.executable).with_name("dask")
pytestmark = pytest.mark.skipif(not DASK.exists(), reason="dask CLI missing: "
                                ".venv/bin/pip install -c constraints.txt 'dask[distributed]'")


def _rows(table):
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in table.to_pylist()]


def _wait_for(pred, timeout_s: float, what: str) -> None:
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        if pred():
            return
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


class DaskProcesses:
    """A scheduler and workers as separate processes on 127.0.0.1; stopped by close()."""

    def __init__(self, tmp: Path, n_workers: int) -> None:
        self.procs: list[subprocess.Popen] = []
        self.file = tmp / "scheduler.json"
        env = {**os.environ, "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
        common = {"cwd": ROOT, "env": env, "stdout": subprocess.DEVNULL,
                  "stderr": open(tmp / "dask.log", "ab")}
        self.log = common["stderr"]
        self.scheduler = subprocess.Popen(
            [str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--dashboard-address", "127.0.0.1:0", "--scheduler-file", str(self.file)],
            **common)
        self.procs.append(self.scheduler)
        try:  # a start that fails (e.g. times out) stops what it started
            self._start_workers(common, n_workers)
        except BaseException:
            self.close()
            raise

    def _start_workers(self, common: dict, n_workers: int) -> None:
        _wait_for(self.file.exists, 60, "the scheduler file")
        time.sleep(0.2)
        self.address = json.loads(self.file.read_text())["address"]
        assert self.address.startswith("tcp://127.0.0.1:")
        self.workers = [subprocess.Popen(
            [str(DASK), "worker", "--scheduler-file", str(self.file), "--host", "127.0.0.1",
             "--no-dashboard", "--dashboard-address", "127.0.0.1:0", "--no-nanny",
             "--nthreads", "1", "--memory-limit", "0", "--name", f"w{i}"], **common)
            for i in range(n_workers)]
        self.procs += self.workers
        from distributed import Client

        with Client(self.address, timeout="60s") as c:
            c.wait_for_workers(n_workers, timeout=120)

    def close(self) -> None:
        for p in reversed(self.procs):  # workers first, then the scheduler
            if p.poll() is None:
                p.terminate()
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=10)
        self.log.close()


@pytest.fixture
def dask_procs(tmp_path):
    d = DaskProcesses(tmp_path, 2)
    try:
        yield d
    finally:
        d.close()
    assert all(p.poll() is not None for p in d.procs)


@pytest.fixture(scope="module")
def smoke():
    return load_scenario(ROOT / "hil/scenarios/smoke_10s.toml")


def test_scheduler_campaign_equals_local_cluster_and_survives_a_killed_worker(
        tmp_path, dask_procs, smoke):
    unc = load_uncertainty(ROOT / "hil/uncertainty/remus_default.toml")
    spec = CampaignSpec(smoke, unc, "c-double", "sil")
    # the default: a LocalCluster of worker processes on 127.0.0.1
    local = run_campaign(spec, 6, tmp_path / "local", batch_size=2, progress=False, workers=2)
    # the same campaign through the external scheduler (another batch size: same rows)
    remote = run_campaign(spec, 6, tmp_path / "remote", scheduler=dask_procs.address,
                          batch_size=3, progress=False)
    assert _rows(remote) == _rows(local)
    assert [r["run"] for r in _rows(remote)] == list(range(6))

    # kill the worker that is running a batch: the Python loop makes batches slow enough
    slow = CampaignSpec(smoke, unc, "c-double", "python")
    out = tmp_path / "killed"
    result: dict = {}

    def go() -> None:
        try:
            result["table"] = run_campaign(slow, 6, out, scheduler=dask_procs.address,
                                           batch_size=2, progress=False)
        except BaseException as exc:
            result["error"] = exc

    from distributed import Client

    th = threading.Thread(target=go)
    th.start()
    with Client(dask_procs.address, timeout="30s") as c:
        busy: list[str] = []

        def running() -> bool:
            busy[:] = [a for a, keys in c.processing().items()
                       if any(str(k).startswith("mc-batch-") for k in keys)]
            return bool(busy)

        _wait_for(running, 240, "a batch in flight")
        name = c.scheduler_info()["workers"][busy[0]]["name"]
    victim = dask_procs.workers[int(str(name)[1:])]
    victim.send_signal(signal.SIGKILL)
    victim.wait(timeout=10)
    th.join(timeout=600)
    assert not th.is_alive(), "the campaign did not finish after a worker was killed"
    assert "error" not in result, result.get("error")
    table = result["table"]
    assert sorted(table.column("run").to_pylist()) == list(range(6))  # every run, once
    assert all(batch_path(out, a, a + 2).exists() for a in range(0, 6, 2))
    # and the runs are the runs: equal to flying them here
    rows = _rows(table)
    for i in (0, 5):
        here = run_batch(slow, i, i + 1)["rows"][0]
        assert rows[i] == {k: v for k, v in here.items() if k != "wall_s"}


def test_the_default_local_cluster_binds_loopback_only():
    import psutil

    from hil.montecarlo.campaign import _client

    client, cluster = _client(None, 1)
    try:
        assert client.scheduler.address.startswith("tcp://127.0.0.1:")
        pids = {os.getpid()} | {p.pid for p in psutil.Process().children(recursive=True)}
        listening = [c.laddr for c in psutil.net_connections("inet")
                     if c.status == psutil.CONN_LISTEN and c.pid in pids]
        assert listening, "the cluster listens nowhere?"
        assert all(a.ip == "127.0.0.1" for a in listening), listening
    finally:
        client.close()
        cluster.close()
