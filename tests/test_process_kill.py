"""Process faults end cleanly and name their cause (issue 14 item 3).

A 120 s lockstep mission across processes is started with ``hil run`` and one process is killed
with SIGKILL mid-mission: the autopilot (the summary's error names it, not the "stopped by
signal 15" the plant then wrote; with ``--restart-on-crash`` the supervisor starts it again and
the mission goes on), ``hil`` itself (the plant, whose stdout was the pipe to
``hil``, ends without a BrokenPipeError traceback) and the CAN hub (both sides and the summary
name the hub). No log holds a traceback; no process of the run outlives it.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HIL = [sys.executable, "-m", "hil.cli"]


def _scenario(tmp_path: Path) -> Path:
    text = (ROOT / "hil" / "scenarios" / "smoke_10s.toml").read_text()
    text = text.replace("duration_s = 10.0", "duration_s = 120.0").replace(
        'name = "smoke_10s"', 'name = "smoke_120s"')
    path = tmp_path / "long.toml"
    path.write_text(text)
    return path


def _children(pid: int) -> dict[int, str]:
    """pid -> command line of the processes whose parent is ``pid``."""
    out = {}
    for e in os.listdir("/proc"):
        if not e.isdigit():
            continue
        try:
            stat = Path(f"/proc/{e}/stat").read_bytes()
            cmd = Path(f"/proc/{e}/cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        fields = stat[stat.rfind(b")") + 2:].split()
        if int(fields[1]) == pid and fields[0] not in (b"Z", b"X"):
            out[int(e)] = cmd
    return out


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_bytes()
    except OSError:
        return False
    return stat[stat.rfind(b")") + 2:].split()[0] not in (b"Z", b"X")


def _size(path: Path) -> int:
    try:
        return path.stat().st_size
    except OSError:
        return 0


def _start(tmp_path: Path, transport: str, extra: tuple[str, ...] | list[str] = ()
           ) -> tuple[subprocess.Popen, Path]:
    """``hil run`` of the 120 s mission, 1 s into its flight: over MAVLink once the plant's
    ``link.tlog`` has its first packets (the plant is in its loop: under load the autopilot's
    ready file alone may come before the plant has even started), else once the autopilot is
    ready. ``--no-rerun``: no test here reads the processes' .rrd timelines, and loading rerun
    is a second or two of CPU in each process (``supervisor.rrd``, hil's own, is written)."""
    out = tmp_path / "run"
    p = subprocess.Popen([*HIL, "run", str(_scenario(tmp_path)), "--transport", transport,
                          "--mode", "lockstep", "--out", str(out), "--no-plots",
                          "--no-progress", "--no-rerun", *extra], cwd=ROOT,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    tlog = out / "link.tlog"
    deadline = time.monotonic() + 60
    while not (out / "autopilot.ready").exists() or (transport == "mavlink"
                                                     and not _size(tlog)):
        assert p.poll() is None, p.communicate()
        assert time.monotonic() < deadline, "the run never came up"
        time.sleep(0.05)
    time.sleep(1.0)  # mid-mission
    return p, out


def _kill_child(p: subprocess.Popen, needle: str) -> int:
    kids = {pid: cmd for pid, cmd in _children(p.pid).items() if needle in cmd}
    assert len(kids) == 1, _children(p.pid)
    (pid,) = kids
    os.kill(pid, signal.SIGKILL)
    return pid


def _no_traceback(out: Path) -> None:
    for log in out.glob("*.log"):
        text = log.read_text(errors="replace")
        assert "Traceback" not in text and "BrokenPipeError" not in text, (log.name, text)


def test_kill9_of_the_autopilot_is_the_cause_the_summary_names(tmp_path):
    p, out = _start(tmp_path, "mavlink")
    _kill_child(p, "hil.processes.autopilot")
    _, err = p.communicate(timeout=60)
    assert p.returncode == 3, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["error"].startswith("autopilot killed by SIGKILL"), summary["error"]
    assert summary["acceptance"]["passed"] is False
    _no_traceback(out)
    assert "Traceback" not in err


def test_killing_hil_leaves_no_broken_pipe_traceback_in_the_plant_log(tmp_path):
    p, out = _start(tmp_path, "mavlink")
    kids = _children(p.pid)
    assert len(kids) == 2, kids
    p.kill()
    p.communicate(timeout=30)
    deadline = time.monotonic() + 30  # PR_SET_PDEATHSIG: SIGTERM; they write their records
    while any(_alive(k) for k in kids) and time.monotonic() < deadline:
        time.sleep(0.05)
    left = [k for k in kids if _alive(k)]
    for k in left:
        os.killpg(k, signal.SIGKILL)
    assert not left, "children outlived hil"
    log = (out / "plant-server.stderr.log").read_text()
    assert "stopped by signal 15" in log, log
    _no_traceback(out)
    assert json.loads((out / "plant.json").read_text())["exit_code"] == 130


@pytest.mark.parametrize("transport", ["can-server"])
def test_a_hub_death_is_the_cause_on_both_sides(tmp_path, transport):
    p, out = _start(tmp_path, transport)
    _kill_child(p, "hil.transports.canhub")
    _, err = p.communicate(timeout=60)
    assert p.returncode == 3, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["error"].startswith("canhub killed by SIGKILL"), summary["error"]
    for side in ("plant", "autopilot"):
        info = json.loads((out / f"{side}.json").read_text())
        assert "CAN hub" in (info["error"] or ""), (side, info["error"])
    _no_traceback(out)


def test_restart_on_crash_resumes_the_mission_after_a_kill9_of_the_autopilot(tmp_path):
    """hil run --restart-on-crash: the supervisor starts a killed autopilot again; the fresh one
    answers the tick the plant re-asks and flies the rest of the mission (its integrators
    reset); the restart is in the summary with its cause and on the timeline."""
    p, out = _start(tmp_path, "mavlink", ["--restart-on-crash"])
    _kill_child(p, "hil.processes.autopilot")
    _, err = p.communicate(timeout=120)
    summary = json.loads((out / "summary.json").read_text())
    (r,) = summary["supervisor_restarts"]
    assert r["cause"] == "autopilot killed by SIGKILL" and 0 < r["plant_sim_s"] < 120, r
    assert p.returncode == 0, (err, summary.get("error"), summary["acceptance"])
    info = json.loads((out / "autopilot.json").read_text())  # the fresh autopilot's record
    assert 0 < info["ticks"] < 12000 and info["exit_code"] == 0, info
    plant = json.loads((out / "plant.json").read_text())
    assert plant["ticks"] == 12000 and plant["exit_code"] == 0
    assert (out / "supervisor.rrd").stat().st_size > 0
    assert (out / "autopilot.restart1.stderr.log").exists()
    _no_traceback(out)


def test_restart_on_crash_is_refused_where_it_cannot_act(tmp_path, capsys):
    """The command line's own entry (``hil.cli.main``, what ``hil run`` calls), in this
    process: a refusal starts nothing, so a process of its own would only add its start-up."""
    from hil.cli import main

    for transport in ("inproc", "udp-multicast"):
        rc = main(["run", str(_scenario(tmp_path)), "--transport", transport,
                   "--out", str(tmp_path / transport), "--restart-on-crash"])
        err = capsys.readouterr().err
        assert rc == 2, (transport, err)
        lines = err.strip().splitlines()
        assert len(lines) == 1 and "--restart-on-crash" in lines[0], (transport, lines)


@pytest.mark.parametrize("needle,causes", [
    ("hil.processes.plant", ("SENSOR_TIMEOUT", "SENSOR_INVALID")),
    ("hil.processes.autopilot", ("OVERRUN", "SENSOR_TIMEOUT", "SENSOR_INVALID")),
])
def test_after_sigstop_and_sigcont_in_real_time_the_failsafe_has_taken_over(tmp_path, needle,
                                                                              causes):
    """Real time over MAVLink, one side stopped for 2 s mid-mission (SIGSTOP, then SIGCONT):
    the autopilot's failsafe takes over (the plant's silence: a sensor time-out; its own stop:
    an overrun), and the summary says so, in summary.json, summary.md and on the console."""
    text = (ROOT / "hil" / "scenarios" / "smoke_10s.toml").read_text()
    sc = tmp_path / "rt.toml"
    sc.write_text(text.replace("duration_s = 10.0", "duration_s = 6.0"))
    out = tmp_path / "run"
    p = subprocess.Popen([*HIL, "run", str(sc), "--transport", "mavlink", "--mode", "realtime",
                          "--out", str(out), "--no-plots", "--no-progress", "--no-rerun"],
                         cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not (out / "autopilot.ready").exists():
        assert p.poll() is None and time.monotonic() < deadline, p.communicate()
        time.sleep(0.05)
    time.sleep(1.5)
    kids = {pid: cmd for pid, cmd in _children(p.pid).items() if needle in cmd}
    assert len(kids) == 1, _children(p.pid)
    (pid,) = kids
    os.kill(pid, signal.SIGSTOP)
    try:
        time.sleep(2.0)
    finally:
        os.kill(pid, signal.SIGCONT)
    stdout, err = p.communicate(timeout=90)
    summary = json.loads((out / "summary.json").read_text())
    fs = summary.get("failsafe")
    assert fs is not None, summary.get("autopilot_final")
    assert fs["cause"] in causes and fs["t_s"] > 0.5, fs
    assert "failsafe took over" in stdout, stdout
    assert "Failsafe: the autopilot's failsafe took over" in (out / "summary.md").read_text()
    _no_traceback(out)
