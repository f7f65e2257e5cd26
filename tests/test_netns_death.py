"""The private network namespace of udp_multicast dies mid-run (issue 14 item 3): its holder
(``hil.transports.netns``, the process ``unshare -n`` started) is killed with SIGKILL during a
lockstep mission. The run must end on its own, soon, with exit code 3 and the netns named as
the cause in the summary, and no process of the run left (the plant and the autopilot inside
the namespace get SIGTERM from PR_SET_PDEATHSIG and the supervisor's group signal); a side that
writes its record names the dead namespace (hil/stopping.py)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from test_process_kill import _alive  # a pid that runs (not a zombie)

from hil.orchestration.transport_args import transport_reason

ROOT = Path(__file__).resolve().parents[1]


def _holder(pid: int) -> int:
    """The netns holder among the children of ``pid``."""
    for e in os.listdir("/proc"):
        if not e.isdigit():
            continue
        try:
            stat = Path(f"/proc/{e}/stat").read_bytes()
            cmd = Path(f"/proc/{e}/cmdline").read_bytes()
        except OSError:
            continue
        if int(stat[stat.rfind(b")") + 2:].split()[1]) == pid and b"hil.transports.netns" in cmd:
            return int(e)
    raise AssertionError("no netns holder under hil run")


def test_a_dead_netns_ends_the_run_with_its_cause_and_leaves_nothing(tmp_path):
    reason = transport_reason("udp-multicast")
    if reason:
        pytest.skip(f"udp-multicast unavailable here: {reason}")
    text = (ROOT / "hil" / "scenarios" / "smoke_10s.toml").read_text()
    scenario = tmp_path / "long.toml"
    scenario.write_text(text.replace("duration_s = 10.0", "duration_s = 600.0"))
    out = tmp_path / "run"  # --no-rerun: nothing here reads the .rrd timelines
    p = subprocess.Popen([sys.executable, "-m", "hil.cli", "run", str(scenario), "--transport",
                          "udp-multicast", "--mode", "lockstep", "--out", str(out),
                          "--no-plots", "--no-progress", "--no-rerun"], cwd=ROOT,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 90
        while not (out / "autopilot.ready").exists() or not (out / "netns.pids").exists():
            assert p.poll() is None, p.communicate()
            assert time.monotonic() < deadline, "the autopilot never came up"
            time.sleep(0.05)
        time.sleep(1.0)  # mid-mission
        inside = json.loads((out / "netns.pids").read_text())
        os.kill(_holder(p.pid), signal.SIGKILL)
        t_kill = time.monotonic()
        _, err = p.communicate(timeout=120)  # it ends on its own: no hang
        ended_s = time.monotonic() - t_kill
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()
    assert p.returncode == 3, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["error"].startswith("netns killed by SIGKILL"), summary["error"]
    assert summary["acceptance"]["passed"] is False
    print(f"run ended {ended_s:.1f} s after the kill")
    assert ended_s < 60.0, ended_s  # the 5 s grace, then SIGKILL (22 s seen at load 30)
    left = [pid for pid in inside if _alive(pid)]
    assert not left, f"processes of the namespace outlived the run: {left}"
    assert "Traceback" not in err
    # a side that wrote its record names the namespace, not "stopped by signal 15" alone
    # (hil/stopping.py); under load the plant may be cut short by the supervisor's SIGKILL
    # before it writes plant.json (it is then absent, and the summary's cause stands)
    for side in ("plant", "autopilot"):
        f = out / f"{side}.json"
        if f.exists():
            error = json.loads(f.read_text())["error"] or ""
            print(side, error)
            assert "private network namespace's holder" in error, (side, error)
