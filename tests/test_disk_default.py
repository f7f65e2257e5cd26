"""The records' default by mission length (issue 14 item 2: a 10 h mission under 2 GB on disk).

A mission of more than ``hil.runfolder.COMPACT_FROM_S`` gets compact records: deflated
``plant.npz`` / ``autopilot.npz``, the bus capture through gzip (``link.tlog.gz``,
``bus.log.gz``) and its ``.rrd`` timelines at ``COMPACT_RECORD_RATE_HZ``; a shorter one is
written as before; ``--record-rate`` still sets the timelines' rate. Checked here: the
long-run default's estimate is under 2 GB per 10 h over MAVLink and over can-server; a short
run forced to compact records (``TORK_RECORD_COMPACT=1``) writes what the estimate says
(within the tolerance stated below) and the same ``trajectory_sha256`` as the in-process run
with its link's quantization, and its files open with their usual readers (np.load;
pymavlink on the gunzipped tlog; python-can's LogReader and ``zcat | cantools decode`` on
bus.log.gz).
"""

from __future__ import annotations

import gzip
import json
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from hil import runfolder
from hil.recordstream import COMPACT_ENV
from hil.runfolder import disk_estimate_bytes, record_plan

ROOT = Path(__file__).resolve().parents[1]
RATE = 100.0  # Hz, the control rate of the scenarios


def test_a_long_mission_defaults_to_compact_records_under_2_gb_per_10_h(monkeypatch):
    monkeypatch.delenv(COMPACT_ENV, raising=False)
    every, compact = record_plan(36_000.0, RATE, None)
    assert compact and every == round(RATE / runfolder.COMPACT_RECORD_RATE_HZ)
    for transport in ("mavlink", "can-server"):
        est = disk_estimate_bytes(transport, 36_000.0, RATE, every, compact)
        assert est["total"] < 2e9, (transport, est)
        full = disk_estimate_bytes(transport, 36_000.0, RATE)
        assert full["total"] > 5e9  # what the same mission wrote before (575 MB/h)
    # short runs are written as before; --record-rate still sets the timelines' rate
    assert record_plan(180.0, RATE, None) == (1, False)
    assert record_plan(runfolder.COMPACT_FROM_S, RATE, None) == (1, False)
    assert record_plan(36_000.0, RATE, 100.0) == (1, True)
    assert record_plan(36_000.0, RATE, 10.0) == (10, True)
    with pytest.raises(ValueError):
        record_plan(36_000.0, RATE, 0.0)
    monkeypatch.setenv(COMPACT_ENV, "0")  # full records whatever the length
    assert record_plan(36_000.0, RATE, None) == (1, False)
    monkeypatch.setenv(COMPACT_ENV, "1")
    assert record_plan(10.0, RATE, None)[1] is True
    note = runfolder.disk_note(Path("."), "mavlink", 36_000.0, RATE, every, compact)
    assert note.startswith("hil run: a 10 h mission writes about 1.") and "compact" in note


def _scenario(tmp_path: Path, seconds: float):
    from hil.scenario import load_scenario
    from hil.soak import scenario_text

    p = tmp_path / "mission.toml"
    p.write_text(scenario_text(seconds))
    return load_scenario(p)


def _hil_run(tmp_path: Path, transport: str, out: Path, rerun: bool = True) -> dict:
    """``hil run mission.toml --transport T --out OUT --no-plots`` (lockstep; ``rerun=False``:
    ``--no-rerun``, for a test that weighs no ``.rrd``); its summary."""
    import hil.run

    rc = hil.run.run_command(str(tmp_path / "mission.toml"), transport, out=str(out),
                             plots=False, progress=False, rerun=rerun)
    s = json.loads((out / "summary.json").read_text())
    assert rc == 0 and s["acceptance"]["passed"], s.get("error")
    return s


def _reference_sha(sc, kind: str) -> str:
    from hil.inproc import run_inproc
    from hil.links import make_quantizing_link
    from hil.summary import build_summary

    return build_summary(run_inproc(sc, make_quantizing_link(kind, sc)), sc,
                         "inproc")["trajectory_sha256"]


def _deflated(npz: Path) -> bool:
    with zipfile.ZipFile(npz) as zf:
        return all(i.compress_type == zipfile.ZIP_DEFLATED for i in zf.infolist())


#: a short run against the estimate: within -15 % .. +15 % (a run's fixed headers and the
#: rrd's per-chunk overhead weigh more in 2 min than in an hour)
TOLERANCE = 0.15


def test_a_compact_mavlink_run_writes_the_estimate_and_the_same_trajectory(tmp_path,
                                                                           monkeypatch):
    """120 s of the soak's mission (hil.soak) over MAVLink with compact records forced."""
    sc = _scenario(tmp_path, 120.0)
    monkeypatch.setenv(COMPACT_ENV, "1")
    out = tmp_path / "run"
    s = _hil_run(tmp_path, "mavlink", out)
    assert s["trajectory_sha256"] == _reference_sha(sc, "mavlink")
    assert not (out / "link.tlog").exists()
    for name in ("plant.npz", "autopilot.npz", "trajectory.npz"):
        assert _deflated(out / name), name
    with np.load(out / "plant.npz") as z:
        assert z["state"].shape == (12_001, 12)
    with np.load(out / "autopilot.npz") as z:
        assert z["tick"].shape == (12_000,) and (np.diff(z["tick"]) == 1).all()
    every, compact = record_plan(120.0, RATE, None)
    est = disk_estimate_bytes("mavlink", 120.0, RATE, every, compact)
    written = sum((out / n).stat().st_size for n in (
        "plant.npz", "autopilot.npz", "trajectory.npz", "plant.rrd", "autopilot.rrd",
        "link.tlog.gz"))
    assert abs(written / est["total"] - 1.0) < TOLERANCE, (written, est)
    # mavlogdump's reader (pymavlink) on the gunzipped capture: every tick's packets
    from pymavlink import mavutil

    plain = tmp_path / "link.tlog"
    with gzip.open(out / "link.tlog.gz", "rb") as src, open(plain, "wb") as dst:
        shutil.copyfileobj(src, dst)
    log = mavutil.mavlink_connection(str(plain), dialect="common")
    n = 0
    while log.recv_match(type="HIL_ACTUATOR_CONTROLS") is not None:
        n += 1
    assert n >= 12_000


def test_a_compact_can_server_run_keeps_its_capture_readable(tmp_path, monkeypatch):
    """10 s over can-server with compact records forced: bus.log.gz read by python-can's
    LogReader and by ``zcat bus.log.gz | python -m cantools decode protocol/can/tork.dbc``."""
    import can

    from hil.orchestrate import transport_reason

    if transport_reason("can-server"):
        pytest.skip(transport_reason("can-server"))
    sc = _scenario(tmp_path, 10.0)
    monkeypatch.setenv(COMPACT_ENV, "1")
    out = tmp_path / "run"
    s = _hil_run(tmp_path, "can-server", out, rerun=False)  # its capture is the claim
    assert s["trajectory_sha256"] == _reference_sha(sc, "can")
    assert not (out / "bus.log").exists()
    frames = sum(1 for _ in can.LogReader(str(out / "bus.log.gz")))
    assert frames == s["bus"]["frames_sent"] > 5_000
    text = gzip.open(out / "bus.log.gz", "rt").read()
    dec = subprocess.run([sys.executable, "-m", "cantools", "decode",
                          str(ROOT / "protocol" / "can" / "tork.dbc")], input=text[:20_000],
                         capture_output=True, text=True, timeout=60)
    assert dec.returncode == 0 and "SIM_Tick(" in dec.stdout, dec.stderr[-500:]


@pytest.mark.parametrize("finishing", [True, False])
def test_the_end_packing_of_a_long_run_is_not_a_stall(finishing):
    """The plant says ``finishing`` before it packs its records (minutes for a 10 h mission on
    a loaded machine: the first 10 h soak was stopped there as a stall, 60 s after its last
    progress line); from then on the watch allows ``FINISH_S_PER_SIM_S`` per simulated second
    more. A fake plant: progress, then 8 s of silence with a 3 s stall limit (a 300 s
    mission: 18 s allowed once it says ``finishing``)."""
    from types import SimpleNamespace

    from hil.orchestration.supervision import TimedOut, watch

    say = "print('finishing 300.0', flush=True); " if finishing else ""
    p = subprocess.Popen([sys.executable, "-c", "import time; print('progress 300.0', "
                          f"flush=True); {say}time.sleep(8.0)"], stdout=subprocess.PIPE)
    try:
        got = watch({"plant-server": p}, p.stdout, SimpleNamespace(duration_s=300.0, name="x"),
                    "lockstep", False, None, stall_s=3.0)
    finally:
        p.kill()
        p.wait()
        p.stdout.close()
    if finishing:
        assert got is False
    else:
        assert isinstance(got, TimedOut) and "300.0 s of 300 s" in str(got)
