"""The bus captures of a short lockstep run read by the tools people already use: can-utils
``log2asc``, ``cantools decode``, python-can's log reader, pymavlink's ``mavlogdump.py
--dialect tork`` and ``mavloss.py --dialect tork`` (the dialect installed by ``make setup``,
hil/dialect.py). Timestamps are the run's epoch plus the sim time (hil/capture_time.py)."""

from __future__ import annotations

import datetime as dt
import os
import re
import shutil
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
DBC = ROOT / "protocol" / "can" / "tork.dbc"
SCENARIO = ROOT / "hil" / "scenarios" / "smoke_10s.toml"
DT = 0.01  # smoke_10s: 100 Hz
#: one xdist worker: the two runs of ``runs`` are flown once for the module
pytestmark = pytest.mark.xdist_group("capture-tools")


def _run(out: Path, transport: str, epoch: int) -> None:
    env = {**os.environ, "TORK_RUN_EPOCH": str(epoch)}
    r = subprocess.run([sys.executable, "-m", "hil.cli", "run", str(SCENARIO), "--transport",
                        transport, "--mode", "lockstep", "--out", str(out), "--no-plots",
                        "--no-progress", "--no-rerun"],  # the captures are read, no .rrd
                       cwd=ROOT, env=env, capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("captures")
    epoch = int(time.time()) - 3600  # an hour ago: not "now" by accident
    _run(base / "can", "can-server", epoch)
    _run(base / "mav", "mavlink", epoch)
    return base, epoch


def test_candump_timestamps_are_epoch_plus_sim_time(runs):
    import can

    base, epoch = runs
    stamps = [m.timestamp for m in can.LogReader(str(base / "can" / "bus.log"))]
    assert len(stamps) > 1000
    assert stamps[0] == pytest.approx(epoch, abs=1e-6)  # tick 0 at sim time 0
    sim = [t - epoch for t in stamps]
    assert 9.9 <= max(sim) <= 10.0 + 1e-6
    # every frame sits on a tick (lockstep): sim time a multiple of dt to the microsecond
    assert all(abs(s / DT - round(s / DT)) < 1e-3 for s in sim)


def test_log2asc_one_date_header_with_the_run_date(runs, tmp_path):
    if shutil.which("log2asc") is None:
        pytest.skip("log2asc absent (apt-get install can-utils)")
    base, epoch = runs
    asc = tmp_path / "bus.asc"
    subprocess.run(["log2asc", "-I", str(base / "can" / "bus.log"), "-O", str(asc), "can0"],
                   check=True, timeout=300)
    text = asc.read_text()
    dates = [ln for ln in text.splitlines() if ln.startswith("date ")]
    assert len(dates) == 1, dates[:3]
    assert str(dt.datetime.fromtimestamp(epoch).year) in dates[0]
    frames = [ln for ln in text.splitlines() if re.match(r"\s*\d+\.\d{6} 1 ", ln)]
    n_log = sum(1 for _ in open(base / "can" / "bus.log"))
    assert len(frames) == n_log
    assert float(frames[0].split()[0]) == 0.0  # relative to the run start
    assert 9.9 <= float(frames[-1].split()[0]) <= 10.0


def test_cantools_decode_reads_the_capture(runs):
    base, epoch = runs
    log = (base / "can" / "bus.log").read_text().splitlines()[:400]
    r = subprocess.run([sys.executable, "-m", "cantools", "decode", str(DBC)],
                       input="\n".join(log) + "\n", capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "NAV_Attitude(" in r.stdout
    first = re.match(r"\((\d+\.\d+)\)", r.stdout).group(1)
    assert float(first) == pytest.approx(epoch, abs=1e-6)


def _tlog_stamps(path: Path) -> list[int]:
    data, out, i = path.read_bytes(), [], 0
    while i + 9 < len(data):
        out.append(struct.unpack_from(">Q", data, i)[0])
        stx = data[i + 8]
        i += 8 + (12 + data[i + 9] + (13 if data[i + 10] & 1 else 0) if stx == 0xFD
                  else 8 + data[i + 9])
    return out


def test_tlog_timestamps_are_epoch_plus_sim_time(runs):
    base, epoch = runs
    st = _tlog_stamps(base / "mav" / "link.tlog")
    assert st[0] == epoch * 1_000_000
    assert 9.9e6 <= st[-1] - epoch * 1_000_000 <= 10.0e6


def test_mavlogdump_names_the_tork_messages_with_the_run_date(runs):
    base, epoch = runs
    r = subprocess.run([sys.executable, str(BIN / "mavlogdump.py"), "--dialect", "tork",
                        str(base / "mav" / "link.tlog")], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    lines = r.stdout.splitlines()
    assert "UNKNOWN" not in r.stdout
    for name in ("TORK_HIL_TICK", "TORK_HIL_NAV", "TORK_HIL_ACTUATOR_FEEDBACK"):
        assert any(f": {name} {{" in ln for ln in lines), name
    day = dt.datetime.fromtimestamp(epoch).strftime("%Y-%m-%d")
    assert lines[0].startswith(day), lines[0]


def test_mavloss_counts_the_link_without_loss(runs):
    base, _ = runs
    env = {k: v for k, v in os.environ.items() if k != "MAVLINK20"}  # the v10 import path
    r = subprocess.run([sys.executable, str(BIN / "mavloss.py"), "--dialect", "tork",
                        str(base / "mav" / "link.tlog")], capture_output=True, text=True,
                       timeout=300, env=env)
    assert r.returncode == 0, r.stderr[-2000:]
    m = re.search(r"Total: (\d+) packets, (\d+) lost", r.stdout)
    assert m, r.stdout[-500:]
    assert int(m.group(1)) > 1000 and int(m.group(2)) == 0


def test_dialect_installed_and_current():
    from hil import dialect

    assert dialect.stale() == [], "run: python -m hil.dialect (make setup does)"
    from pymavlink.dialects.v20 import tork

    assert tork.MAVLINK_MSG_ID_TORK_HIL_TICK >= 47800


def test_export_of_the_lockstep_run_reads_back(runs, tmp_path):
    """`hil export` on the run folder: MATLAB and MCAP read back equal to trajectory.npz."""
    import json

    import numpy as np
    from mcap.reader import make_reader
    from scipy.io import loadmat

    from hil.export import export_run

    base, epoch = runs
    run = base / "mav"
    d = np.load(run / "trajectory.npz")
    (mat,) = export_run(run, "mat", tmp_path)
    m = loadmat(mat, simplify_cells=True)
    np.testing.assert_array_equal(m["plant_state"]["z_m"], d["state"][:, 2])
    np.testing.assert_array_equal(m["autopilot_cmd"]["delta_s_rad"], d["cmd"][:, 2])
    (mc,) = export_run(run, "mcap", tmp_path)
    with open(mc, "rb") as fh:
        msgs = list(make_reader(fh).iter_messages(topics=["/autopilot/cmd"]))
    assert len(msgs) == len(d["cmd"])
    assert msgs[0][2].log_time == epoch * 10**9  # the capture's epoch
    np.testing.assert_array_equal([json.loads(x[2].data)["X_prop_N"] for x in msgs],
                                  d["cmd"][:, 0])
