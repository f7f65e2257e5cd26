"""Runs never fail by the harness (issue 12 item 1): the orchestrator stops a run only when its
sim time stops advancing (``--stall-timeout-s``), says "timed out after N s waiting for ...",
and exits with its own code (8); every default run gets a new folder with ``runs/latest``
linked to it; an existing default folder is refused unless ``--overwrite``. Item 2: one
run-start epoch (``TORK_RUN_EPOCH``) for the hub's ``bus.log`` and the plant's ``link.tlog``.
"""

from __future__ import annotations

import os
import struct
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import pytest

import hil.orchestrate
import hil.run
import hil.runfolder
from hil.capture_time import ENV as EPOCH_ENV
from hil.orchestration.supervision import TimedOut, watch
from hil.processes.exitcodes import EXIT_TIMED_OUT
from hil.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SMOKE = str(ROOT / "hil" / "scenarios" / "smoke_10s.toml")


def _short(seconds: float):
    sc = load_scenario(SMOKE)
    seg = replace(sc.schedule.segments[0], t1_s=seconds)
    return replace(sc, duration_s=seconds, schedule=replace(sc.schedule, segments=(seg,)))


def _child(script: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE)


def _watch(script: str, stall_s: float):
    p = _child(script)
    try:
        t0 = time.monotonic()
        verdict = watch({"plant-server": p}, p.stdout, _short(3.0), "lockstep", False, None,
                        stall_s=stall_s)
        return verdict, time.monotonic() - t0
    finally:
        p.kill()
        p.wait()
        p.stdout.close()


@pytest.mark.serial  # wall-clock stall times of 0.3-0.5 s: after the parallel pass
def test_no_first_tick_times_out_with_its_own_message():
    verdict, took = _watch("import time; time.sleep(60)", stall_s=0.3)
    assert isinstance(verdict, TimedOut) and verdict
    assert str(verdict).startswith("timed out after ")
    assert "waiting for the plant's first tick" in verdict
    assert 0.85 <= took < 10.0  # three stall times for the start-up


@pytest.mark.serial  # wall-clock stall times of 0.3-0.5 s: after the parallel pass
def test_a_run_that_stops_advancing_times_out_after_the_stall_time():
    script = ("import sys, time\nprint('progress 0.5', flush=True)\ntime.sleep(0.2)\n"
              "print('progress 1.25', flush=True)\n"
              "for _ in range(200):\n    print('progress 1.25', flush=True); time.sleep(0.05)\n")
    verdict, took = _watch(script, stall_s=0.5)
    assert isinstance(verdict, TimedOut)
    assert "waiting for the plant's sim time to advance past 1.2 s of 3 s" in verdict
    assert took < 8.0  # repeated lines at the same sim time are no progress


@pytest.mark.serial  # wall-clock stall times of 0.3-0.5 s: after the parallel pass
def test_a_slow_run_that_advances_is_not_stopped():
    # progress every 0.1 s against a 1 s stall time (10x: the child's start and exit on a busy
    # machine fit in it; 0.15 s against 0.4 s failed once at load ~10), 3.2 s in all, longer
    # than the start allowance of 3 stall times
    script = ("import time\nfor i in range(1, 33):\n"
              "    print(f'progress {i * 0.09:.2f}', flush=True); time.sleep(0.1)\n")
    verdict, took = _watch(script, stall_s=1.0)
    assert verdict is False
    assert took > 3.0


def test_hil_run_exits_8_and_says_timed_out(tmp_path, capsys):
    rc = hil.run.run_command(SMOKE, "can-server", out=str(tmp_path / "run"), plots=False,
                             progress=False, stall_timeout_s=0.05)
    err = capsys.readouterr().err
    assert rc == EXIT_TIMED_OUT == 8
    assert "hil run: timed out after " in err and "waiting for the plant's first tick" in err
    summary = (tmp_path / "run" / "summary.json").read_text()
    assert "timed out after" in summary


def test_bad_stall_timeout_is_a_usage_error(tmp_path, capsys):
    assert hil.run.run_command(SMOKE, "inproc", out=str(tmp_path / "r"), plots=False,
                               stall_timeout_s=0) == 2
    assert "--stall-timeout-s" in capsys.readouterr().err


def test_each_default_run_gets_a_new_folder_and_runs_latest(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert hil.run.run_command(SMOKE, "inproc", plots=False, progress=False) == 0
    made = [p for p in (tmp_path / "runs").iterdir() if p.name != "latest"]
    assert len(made) == 1
    name = made[0].name
    assert name.startswith("smoke_10s-inproc-py-") and name.endswith("Z")
    latest = tmp_path / "runs" / "latest"
    assert latest.is_symlink() and os.readlink(latest) == name
    assert (latest / "summary.json").is_file()
    # the same default name again (a run in the same second): refused, then --overwrite
    monkeypatch.setattr(hil.runfolder, "default_folder", lambda *a: Path("runs") / name)
    capsys.readouterr()
    assert hil.run.run_command(SMOKE, "inproc", plots=False, progress=False) == 2
    err = capsys.readouterr().err
    assert "exists already" in err and "--overwrite" in err
    assert hil.run.run_command(SMOKE, "inproc", plots=False, progress=False,
                               overwrite=True) == 0
    # --out is used as given and leaves runs/latest alone
    assert hil.run.run_command(SMOKE, "inproc", out="mine", plots=False, progress=False) == 0
    assert (tmp_path / "mine" / "summary.json").is_file()
    assert os.readlink(latest) == name


def _first_candump_s(path: Path) -> float:
    line = path.read_text().splitlines()[0]
    return float(line.split(")")[0].lstrip("("))


def _first_tlog_s(path: Path) -> float:
    return struct.unpack(">Q", path.read_bytes()[:8])[0] / 1e6


@pytest.mark.parametrize("transport,capture,first", [
    ("can-server", "bus.log", _first_candump_s), ("mavlink", "link.tlog", _first_tlog_s)])
def test_captures_start_on_the_run_start_epoch(tmp_path, monkeypatch, transport, capture,
                                               first):
    seen = []

    def epoch():
        seen.append(int(time.time()))
        return seen[-1]

    monkeypatch.delenv(EPOCH_ENV, raising=False)
    monkeypatch.setattr(hil.orchestrate, "run_epoch", epoch)
    t0 = time.time()
    no_rerun = ["--no-rerun"]  # no .rrd timelines: the capture is what is read here
    _, _, crashed = hil.orchestrate.run_processes(_short(2.0), transport, "lockstep", tmp_path,
                                                  progress=False, extra_plant=no_rerun,
                                                  extra_autopilot=no_rerun)
    assert not crashed
    assert EPOCH_ENV not in os.environ  # restored after the run
    assert len(seen) == 1 and int(t0) <= seen[0] <= t0 + 1
    # the first frame (sim time 0, the first tick) carries the orchestrator's epoch itself
    assert abs(first(tmp_path / capture) - seen[0]) < 1.0
