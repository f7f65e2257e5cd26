"""The autopilot waits for a plant that starts late (lockstep): its ``--idle-timeout-s`` counts
from the plant's first frame, with ``hil.processes.autopilot.START_GRACE_S`` more before it.

Both processes start at once; on one CPU (the user-mode Linux guest of the socketcan tests)
the plant's start-up runs only once the autopilot waits, and under load it took 34 s there,
past the autopilot's 20 s idle timeout: the run failed at 0 s with LOCKSTEP_LOST. Here the
plant starts 3 s late (a wrapper in front of its interpreter) against an autopilot idle
timeout of 1 s, and the run must pass; once the plant has spoken, the idle timeout is the
flag's own (tests/test_process_kill.py kills a plant mid-flight).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from hil import orchestrate
from hil.inproc import run_inproc
from hil.links import make_quantizing_link
from hil.processes.autopilot import START_GRACE_S
from hil.scenario import load_scenario
from hil.summary import build_summary

SCEN = Path(__file__).resolve().parents[1] / "hil" / "scenarios"
LATE_S = 3.0


def test_a_late_plant_is_waited_for(tmp_path, monkeypatch):
    assert START_GRACE_S > LATE_S
    smoke = load_scenario(SCEN / "smoke_10s.toml")
    seg = replace(smoke.schedule.segments[0], t1_s=1.0)
    sc = replace(smoke, duration_s=1.0, schedule=replace(smoke.schedule, segments=(seg,)))
    wrapper = tmp_path / "py"
    wrapper.write_text(f"""#!/bin/sh
case "$*" in *hil.processes.plant*) sleep {LATE_S:g};; esac
exec {orchestrate.PY} "$@"
""")
    wrapper.chmod(0o755)
    monkeypatch.setattr(orchestrate, "PY", str(wrapper))
    quiet = ["--no-rerun"]
    _, s, crashed = orchestrate.run_processes(
        sc, "can-server", "lockstep", tmp_path / "run", progress=False,
        extra_plant=quiet, extra_autopilot=[*quiet, "--idle-timeout-s", "1"])
    assert not crashed, s.get("failure") or s
    assert all(c == 0 for c in s["exit_codes"].values()), s["exit_codes"]
    ref = build_summary(run_inproc(sc, make_quantizing_link("can", sc)), sc, "inproc")
    assert s["trajectory_sha256"] == ref["trajectory_sha256"]
