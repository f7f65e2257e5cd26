"""``hil run --no-rerun``: the processes write no ``.rrd`` (they never load rerun, about a
second of CPU each at start-up) and the run is otherwise the same: the same trajectory, the
npz records, summary and capture. ``--view`` needs the timelines: refused with it."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "hil" / "scenarios" / "smoke_10s.toml"


def _run(out: Path, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hil.cli", "run", str(SMOKE), "--transport",
                           "can-server", "--out", str(out), "--no-plots", "--no-progress",
                           *extra], cwd=ROOT, capture_output=True, text=True, timeout=300)


def test_no_rerun_writes_no_rrd_and_flies_the_same_run(tmp_path):
    with_rrd, without = tmp_path / "rrd", tmp_path / "none"
    a = _run(with_rrd)
    b = _run(without, "--no-rerun")
    assert a.returncode == 0, a.stderr[-2000:]
    assert b.returncode == 0, b.stderr[-2000:]
    assert (with_rrd / "plant.rrd").exists() and (with_rrd / "autopilot.rrd").exists()
    assert not list(without.glob("*.rrd")), sorted(p.name for p in without.iterdir())
    for name in ("plant.npz", "autopilot.npz", "trajectory.npz", "summary.json", "bus.log"):
        assert (without / name).exists(), name
    sa = json.loads((with_rrd / "summary.json").read_text())
    sb = json.loads((without / "summary.json").read_text())
    assert sb["trajectory_sha256"] == sa["trajectory_sha256"]
    assert sb["acceptance"]["passed"] == sa["acceptance"]["passed"]


def test_no_rerun_with_view_is_refused(tmp_path):
    p = _run(tmp_path / "v", "--no-rerun", "--view", "rerun+http://127.0.0.1:9/proxy")
    assert p.returncode == 2
    assert "--no-rerun" in p.stderr and "Traceback" not in p.stderr
    assert not (tmp_path / "v" / "summary.json").exists()
