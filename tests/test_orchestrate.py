"""The orchestrator's process handling: whole process groups stopped, cleanup that a second
signal cannot cut short, no file left open, children that die with their parent."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hil import orchestrate
from hil.orchestrate import ChildGroup
from hil.scenario import load_scenario
from hil.transports.netns import unshare_available

ROOT = Path(__file__).resolve().parents[1]
SLEEPER = [sys.executable, "-c", "import time; time.sleep(60)"]


def _running(pid: int) -> bool:
    """Alive and not a zombie (an orphan's zombie may never be reaped in a container)."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            stat = fh.read()
    except FileNotFoundError:
        return False
    return stat[stat.rfind(b")") + 2:].split()[0] not in (b"Z", b"X")


def _gone_within(pid: int, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while _running(pid):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.02)
    return True


def _open_files_under(path: Path) -> list[str]:
    out = []
    for fd in os.listdir("/proc/self/fd"):
        with contextlib.suppress(OSError):
            target = os.readlink(f"/proc/self/fd/{fd}")
            if target.startswith(str(path)):
                out.append(target)
    return out


def test_stop_all_stops_the_group_of_a_leader_that_already_exited(tmp_path):
    """The netns supervisor's commands are in its process group: when the supervisor is gone
    first, they must still be stopped."""
    spawn = ("import subprocess, sys; "
             f"p = subprocess.Popen({SLEEPER!r}); print(p.pid, flush=True)")
    group = ChildGroup(tmp_path)
    leader = group.start("leader", [sys.executable, "-c", spawn], stdout_pipe=True)
    orphan = int(leader.stdout.readline())
    try:
        leader.wait(10)
        assert _running(orphan)
        t0 = time.monotonic()
        group.stop_all(grace_s=30.0)
        assert _gone_within(orphan, 5.0), "the leader's child outlived stop_all"
        assert time.monotonic() - t0 < 10.0  # SIGTERM did it, no wait for the 30 s grace
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.kill(orphan, signal.SIGKILL)


def test_stop_all_kills_a_group_that_ignores_sigterm(tmp_path):
    code = ("import signal, time; signal.signal(signal.SIGTERM, signal.SIG_IGN); "
            "print('ignoring', flush=True); time.sleep(60)")
    group = ChildGroup(tmp_path)
    p = group.start("stubborn", [sys.executable, "-c", code], stdout_pipe=True)
    assert p.stdout.readline() == b"ignoring\n"  # the handler is in place (however slow)
    group.stop_all(grace_s=0.5)
    assert p.returncode == -signal.SIGKILL


def test_no_log_file_or_pipe_stays_open_in_the_parent(tmp_path):
    group = ChildGroup(tmp_path)
    group.start("quiet", [sys.executable, "-c", "pass"])
    piped = group.start("piped", [sys.executable, "-c", "print('x')"], stdout_pipe=True)
    assert _open_files_under(tmp_path) == []  # the children hold their own copies
    group.stop_all()
    assert piped.stdout.closed
    assert (tmp_path / "quiet.stderr.log").exists() and (tmp_path / "piped.stderr.log").exists()


def test_a_second_signal_does_not_cut_the_cleanup_short(tmp_path, monkeypatch):
    """Ctrl-C (or SIGTERM) interrupts the run; further Ctrl-C and SIGTERM during stop_all are
    ignored, and the caller's handlers are back afterwards."""
    seen = {}

    def interrupted(*args, **kwargs):
        raise orchestrate._Interrupted("signal 2")  # the first Ctrl-C, while starting

    def stop_all(self, grace_s=5.0):
        seen["handlers"] = (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM))
        os.kill(os.getpid(), signal.SIGINT)
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.1)  # a handler would run here
        seen["finished"] = True

    monkeypatch.setattr(orchestrate, "_compile_packages", lambda: None)
    monkeypatch.setattr(orchestrate, "_link_args", interrupted)
    monkeypatch.setattr(ChildGroup, "stop_all", stop_all)
    before = (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM))
    scenario = load_scenario(ROOT / "hil" / "scenarios" / "smoke_10s.toml")
    with pytest.raises(KeyboardInterrupt):
        orchestrate.run_processes(scenario, "mavlink", "lockstep", tmp_path, progress=False)
    assert seen.get("finished"), "a signal during stop_all aborted the cleanup"
    assert seen["handlers"] == (signal.SIG_IGN, signal.SIG_IGN)
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


def test_link_args_has_no_unused_spin_parameter():
    import inspect

    assert "spin_us" not in inspect.signature(orchestrate._link_args).parameters


@pytest.mark.skipif(unshare_available() is not None,
                    reason=f"no private network namespaces here: {unshare_available()}")
def test_netns_commands_die_with_their_supervisor(tmp_path):
    """The netns supervisor gives its commands PR_SET_PDEATHSIG: when it is killed outright
    (SIGKILL, no chance to forward anything), the kernel stops them."""
    pids = tmp_path / "pids"
    sup = subprocess.Popen(["unshare", "-n", sys.executable, "-m", "hil.transports.netns",
                            "--pids", str(pids), "--", *SLEEPER], cwd=ROOT,
                           start_new_session=True, stdout=subprocess.DEVNULL)
    child = None
    try:
        deadline = time.monotonic() + 10.0
        while child is None:
            assert time.monotonic() < deadline and sup.poll() is None, "netns did not start"
            with contextlib.suppress(FileNotFoundError, json.JSONDecodeError, ValueError):
                (child,) = json.loads(pids.read_text())
            time.sleep(0.02)
        assert _running(child)
        os.kill(sup.pid, signal.SIGKILL)
        sup.wait(5)
        assert _gone_within(child, 5.0), "the command outlived its netns supervisor"
    finally:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(sup.pid, signal.SIGKILL)
        sup.wait(5)


def _fifo_allowed() -> bool:
    try:
        out = subprocess.run([sys.executable, "-c", "import os; os.sched_setscheduler(0, "
                              "os.SCHED_FIFO, os.sched_param(1))"], capture_output=True)
    except OSError:
        return False
    return out.returncode == 0


@pytest.mark.parametrize("extra", [[], ["--rt-priority", "0"]])
def test_lockstep_loops_in_sched_fifo_where_allowed_and_not_when_told(extra, tmp_path):
    """hil/realtime.py: the lockstep processes loop in SCHED_FIFO where the machine allows it;
    --rt-priority 0 keeps the ordinary class (the orchestrator started them in FIFO)."""
    from dataclasses import replace

    sc = load_scenario(ROOT / "hil" / "scenarios" / "smoke_10s.toml")
    sc = replace(sc, duration_s=1.0, schedule=replace(sc.schedule, segments=(
        replace(sc.schedule.segments[0], t1_s=1.0),)))
    extra = [*extra, "--no-rerun"]  # no .rrd timelines: plant.json and autopilot.json are read
    _, s, crashed = orchestrate.run_processes(sc, "mavlink", "lockstep", tmp_path,
                                              progress=False, extra_plant=extra,
                                              extra_autopilot=extra)
    assert not crashed
    pj = json.loads((tmp_path / "plant.json").read_text())
    aj = json.loads((tmp_path / "autopilot.json").read_text())
    fifo = _fifo_allowed() and "--rt-priority" not in extra
    assert pj["sched"] == ("fifo" if fifo else "other")
    assert (aj["realtime_setup"] or {}).get("sched", "other") == ("fifo" if fifo else "other")
