"""Run folders (issue 14 item 5): two runs into one folder, stale results of an earlier run.

A second ``hil run`` into a folder another run holds is refused with one line (exit 2) and
touches nothing there; a run that starts removes the previous run's results first, so an
interrupted re-run cannot leave a passing ``summary.json`` beside its partial records; a
killed holder leaves the folder free.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest

import hil.run
from hil.runfolder import LOCK_NAME, RunFolderBusy, claim

SMOKE = str(Path(__file__).resolve().parents[1] / "hil" / "scenarios" / "smoke_10s.toml")
HOLD = ("import fcntl, sys, time; fh = open(sys.argv[1], 'a+'); "
        "fcntl.flock(fh.fileno(), fcntl.LOCK_EX); fh.write('4242\\n'); fh.flush(); "
        "print('locked', flush=True); time.sleep(60)")


def _holder(folder: Path) -> subprocess.Popen:
    folder.mkdir(parents=True, exist_ok=True)
    p = subprocess.Popen([sys.executable, "-c", HOLD, str(folder / LOCK_NAME)],
                         stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "locked"
    return p


def test_second_run_into_a_held_folder_is_refused_with_one_line(tmp_path, capsys):
    out = tmp_path / "run"
    p = _holder(out)
    try:
        (out / "summary.json").write_text('{"first": "run"}\n')
        rc = hil.run.run_command(SMOKE, "inproc", out=str(out), plots=False)
        err = capsys.readouterr().err.strip().splitlines()
        assert rc == 2
        assert len(err) == 1 and "another hil run" in err[0] and "pid 4242" in err[0], err
        # the first run's files are left as they were
        assert json.loads((out / "summary.json").read_text()) == {"first": "run"}
        assert not (out / "trajectory.npz").exists()
    finally:
        p.send_signal(signal.SIGKILL)
        p.wait()
    with claim(out):  # the killed holder's lock went with it
        pass


def test_claim_conflicts_within_one_process_too(tmp_path):
    with claim(tmp_path / "d"):
        with pytest.raises(RunFolderBusy):
            with claim(tmp_path / "d"):
                pass
    with claim(tmp_path / "d"):  # released on leaving
        pass


def test_interrupted_rerun_leaves_no_stale_passing_summary(tmp_path, monkeypatch):
    out = tmp_path / "run"
    out.mkdir()
    stale = {"summary.json": '{"acceptance": {"passed": true}}', "summary.md": "passed",
             "trajectory.npz": "x", "plant.npz": "x", "autopilot.json": "{}",
             "fig_7_2_speed.png": "x", "bus.log": "x"}
    for name, text in stale.items():
        (out / name).write_text(text)
    (out / "notes.txt").write_text("mine")  # not a name a run writes: kept

    def interrupted(*a, **k):
        raise KeyboardInterrupt("stopped mid-run")

    monkeypatch.setattr(hil.run, "run_inproc", interrupted)
    with pytest.raises(KeyboardInterrupt):
        hil.run.run_command(SMOKE, "inproc", out=str(out), plots=False)
    left = sorted(p.name for p in out.iterdir())
    assert left == sorted(["notes.txt", LOCK_NAME]), left
    with claim(out):  # the interrupted run released the folder
        pass


def test_a_finished_run_writes_its_own_summary(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "summary.json").write_text('{"stale": true}')
    rc = hil.run.run_command(SMOKE, "inproc", out=str(out), plots=False)
    assert rc == 0
    summary = json.loads((out / "summary.json").read_text())
    assert "stale" not in summary and summary["acceptance"]["passed"] is True


def test_the_disk_estimate_matches_what_a_run_writes(tmp_path):
    """The bytes-per-tick table against a real run over MAVLink (smoke_10s, 1000 ticks): the
    records, recordings and capture within -40 %..+50 % of the estimate (fixed headers
    weigh more in a short run)."""
    from hil.runfolder import disk_estimate_bytes

    out = tmp_path / "run"
    rc = hil.run.run_command(SMOKE, "mavlink", out=str(out), plots=False, progress=False)
    assert rc == 0
    written = sum((out / n).stat().st_size for n in (
        "plant.npz", "autopilot.npz", "trajectory.npz", "plant.rrd", "autopilot.rrd",
        "link.tlog"))
    est = disk_estimate_bytes("mavlink", 10.0, 100.0)["total"]
    assert 0.6 * est < written < 1.5 * est, (written, est)


def test_a_long_run_gets_the_estimate_and_a_warning_when_it_does_not_fit(tmp_path,
                                                                         monkeypatch):
    import shutil as sh

    from hil import runfolder

    assert runfolder.disk_note(tmp_path, "mavlink", 600.0, 100.0) is None
    line = runfolder.disk_note(tmp_path, "can-server", 36000.0, 100.0)
    assert line.startswith("hil run: a 10 h mission writes about 6.1 GB"), line
    assert "free" not in line or "only" in line
    monkeypatch.setattr(sh, "disk_usage", lambda p: sh._ntuple_diskusage(10**10, 10**10 - 10**8,
                                                                         10**8))
    assert runfolder.disk_note(tmp_path, "mavlink", 36000.0, 100.0).endswith(
        "; only 100 MB free there")
