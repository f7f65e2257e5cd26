"""Supervision of a run's child processes: spawning, watching, stopping.

Owns :class:`ChildGroup` (every child in a session and process group of its own, its stderr and
stdout in the run folder, SCHED_FIFO and PR_SET_PDEATHSIG set before it runs), stopping a whole
group (SIGTERM, then SIGKILL after the grace time, also when the leader has already exited),
:func:`watch` (waits for the children, shows the plant's progress, decides "crashed") and the
signal plumbing that turns Ctrl-C or SIGTERM into :class:`Interrupted`. What the children are
and what their command lines hold is :mod:`hil.orchestrate`'s and
:mod:`hil.orchestration.transport_args`'s business; reading what they wrote is
:mod:`hil.orchestration.collection`'s.
"""

from __future__ import annotations

import contextlib
import os
import selectors
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

from hil.scenario import Scenario
from hil.transports.netns import pdeathsig


def _killpg(pgid: int, sig: int) -> None:
    """Signal a whole process group; one that is gone (or not ours) is left alone."""
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(pgid, sig)


def _group_running(pgid: int) -> bool:
    """True while a process of group ``pgid`` runs (zombies do not count: an orphan's zombie
    stays until its new parent reaps it, which a container's init may never do)."""
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return False  # only processes we may not signal: not ours
    try:
        entries = os.listdir("/proc")
    except OSError:
        return True
    for e in entries:
        if not e.isdigit():
            continue
        try:
            with open(f"/proc/{e}/stat", "rb") as fh:
                stat = fh.read()
        except OSError:
            continue
        fields = stat[stat.rfind(b")") + 2:].split()  # after "pid (comm) "
        if len(fields) > 2 and int(fields[2]) == pgid and fields[0] not in (b"Z", b"X"):
            return True
    return False


class ChildGroup:
    """Children in their own sessions (process groups), stopped together."""

    def __init__(self, log_dir: Path, rt_priority: int = 0) -> None:
        """``rt_priority``: start the children in SCHED_FIFO at this priority where the
        machine allows it (0: the ordinary class; see :mod:`hil.realtime`)."""
        self.log_dir = log_dir
        self.rt_priority = rt_priority
        self.procs: dict[str, subprocess.Popen] = {}

    def start(self, name: str, cmd: list[str], stdout_pipe: bool = False) -> subprocess.Popen:
        # the child gets its own copies of the log files: the parent closes its own
        with contextlib.ExitStack() as files:
            err = files.enter_context(open(self.log_dir / f"{name}.stderr.log", "wb"))
            out = subprocess.PIPE if stdout_pipe else files.enter_context(
                open(self.log_dir / f"{name}.stdout.log", "wb"))
            p = subprocess.Popen(cmd, stdout=out, stderr=err, start_new_session=True,
                                 preexec_fn=_preexec(self.rt_priority))
        self.procs[name] = p
        return p

    def stop_all(self, grace_s: float = 5.0) -> None:
        """SIGTERM to every child's process group, SIGKILL to what still runs after
        ``grace_s``; the leader's exit does not end its group (the netns supervisor's
        commands live on in it), so every group is signalled and waited for."""
        for p in self.procs.values():
            _killpg(p.pid, signal.SIGTERM)  # the pid of a session leader is its group's id
        deadline = time.monotonic() + grace_s
        for p in self.procs.values():
            with contextlib.suppress(subprocess.TimeoutExpired):
                p.wait(max(0.0, deadline - time.monotonic()))
        while time.monotonic() < deadline and any(
                p.poll() is None or _group_running(p.pid) for p in self.procs.values()):
            time.sleep(0.01)
        for p in self.procs.values():
            if p.poll() is None or _group_running(p.pid):
                _killpg(p.pid, signal.SIGKILL)
            p.wait()
            if p.stdout is not None:
                p.stdout.close()


def _preexec(rt_priority: int):
    """The children's ``preexec_fn``: PR_SET_PDEATHSIG, and SCHED_FIFO at ``rt_priority`` (from
    the interpreter's start on: a lockstep run's start-up on a busy machine is seconds in the
    ordinary class) where allowed."""
    death = pdeathsig()

    def run() -> None:
        death()
        if rt_priority > 0:
            with contextlib.suppress(AttributeError, OSError):
                os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(rt_priority))

    return run


def failure_cause(codes: dict[str, int | None]) -> str | None:
    """What ended a failed run, from the children's exit codes as :func:`watch` left them
    (before :meth:`ChildGroup.stop_all` signalled the rest): a child killed by a signal first
    (``autopilot killed by SIGKILL``: what the others then wrote, e.g. "stopped by signal 15",
    is the consequence), else each child that exited non-zero, with its code's name."""
    from hil.processes.exitcodes import NAMES

    def signame(n: int) -> str:
        try:
            return signal.Signals(n).name
        except ValueError:
            return f"signal {n}"

    killed = [f"{name} killed by {signame(-c)}" for name, c in codes.items()
              if c is not None and c < 0]
    failed = [f"{name} exited with {c} ({NAMES.get(c, 'unknown code')})"
              for name, c in codes.items() if c is not None and c > 0]
    return "; ".join(killed or failed) or None


class Interrupted(Exception):
    """Ctrl-C or SIGTERM arrived during a run (see :func:`raise_interrupt`)."""


def raise_interrupt(signum, frame):
    """Signal handler: turn SIGINT / SIGTERM into :class:`Interrupted`."""
    raise Interrupted(f"signal {signum}")


def compile_packages() -> None:
    """Byte-compile the project's packages (a no-op when up to date): with
    PYTHONDONTWRITEBYTECODE set, every child would otherwise compile them from source at
    start-up (0.3 s for the generated MAVLink dialect alone). Without it the children write
    their own bytecode as Python does, and the walk (a stat and a read of every .pyc) is
    skipped."""
    if not sys.flags.dont_write_bytecode:
        return
    import compileall

    root = Path(__file__).resolve().parents[2]
    with contextlib.suppress(OSError):
        for pkg in ("autopilot", "plant_server", "protocol", "hil"):
            compileall.compile_dir(str(root / pkg), quiet=1)


#: ``hil run --stall-timeout-s``'s default: wall seconds without the plant's sim time advancing
STALL_TIMEOUT_S = 60.0
#: the allowance for the first progress line, in stall time-outs (two interpreters start and
#: import numpy, the codecs and the controllers: tens of seconds on a loaded machine)
START_STALLS = 3.0


class TimedOut(str):
    """The watch's verdict when the run made no progress: the one line to print."""


#: a child failed while the plant runs: how long the plant is given to see the silence (its
#: actuators go neutral after --command-timeout-s in real time; lockstep: it gives up on its
#: retries and exits) before it is stopped
NEUTRAL_WAIT_S = 5.0


def _plant_may_go_neutral(procs: dict[str, subprocess.Popen], failed: list[str],
                          neutral: bool) -> bool:
    """True while the plant still runs after another child failed and has not said
    ``neutral``: stopping it now would cut its failsafe short."""
    plant = procs.get("plant-server")
    return (not neutral and plant is not None and "plant-server" not in failed
            and plant.poll() is None)


#: wall seconds per simulated second the processes may take to pack their records at the end
#: (after the plant's ``finishing`` line) on top of the stall time: 30 min for a 10 h mission
FINISH_S_PER_SIM_S = 0.05


def watch(procs: dict[str, subprocess.Popen], stdout, scenario: Scenario, mode: str,
          progress: bool | None, timeout_s: float | None,
          restart: Callable[[str, int, float], bool] | None = None,
          stall_s: float = STALL_TIMEOUT_S) -> bool | TimedOut:
    """Wait for the children, show progress; True when one of them failed, a
    :class:`TimedOut` (true too) when the plant's sim time did not advance for ``stall_s``
    wall seconds (``START_STALLS`` times that for the first progress line) or the run took
    longer than ``timeout_s`` (None: no overall limit), False when every child ended well.
    A run slowed by faults or load goes on as long as it advances. ``restart``
    (``hil run --restart-on-crash``): called as ``restart(name, exit_code, sim_s)`` for a
    child that failed (``sim_s``: the plant's last progress); when it returns True it has put
    a fresh child into ``procs[name]`` and the watch goes on."""
    from hil.inproc import Progress

    bar = Progress(scenario.duration_s, f"{scenario.name} {mode}", progress)
    sel = selectors.DefaultSelector()
    sel.register(stdout, selectors.EVENT_READ)
    os.set_blocking(stdout.fileno(), False)
    buf = b""
    start = last_advance = time.monotonic()
    crashed: bool | TimedOut = False
    sim_s = 0.0
    seen = False
    neutral, grace = False, 0.0
    finishing = False
    while True:
        for _key, _ in sel.select(timeout=0.02):
            chunk = stdout.read() or b""
            buf += chunk
            *lines, buf = buf.split(b"\n")
            for ln in lines:
                parts = ln.decode(errors="replace").split()
                if len(parts) == 2 and parts[0] in ("neutral", "commands"):
                    neutral = parts[0] == "neutral"  # the plant's actuators, latest
                if len(parts) == 2 and parts[0] == "finishing":
                    finishing = True  # the plant packs its records now (no progress lines)
                if len(parts) == 2 and parts[0] in ("progress", "done"):
                    with contextlib.suppress(ValueError):
                        t = float(parts[1])
                        if t > sim_s or not seen:
                            last_advance, seen = time.monotonic(), True
                        sim_s = max(sim_s, t)
                        bar(sim_s)
        codes = {n: p.poll() for n, p in procs.items()}
        failed = [n for n, c in codes.items() if c not in (None, 0)]
        if failed and restart is not None and all(restart(n, codes[n], sim_s) for n in failed):
            last_advance = time.monotonic()  # the new child's start-up is not a stall
            continue
        if failed and _plant_may_go_neutral(procs, failed, neutral):
            grace = grace or time.monotonic() + NEUTRAL_WAIT_S
            if time.monotonic() < grace:
                continue
        if failed:
            crashed = True
            break
        if all(c == 0 for c in codes.values()):
            break
        now = time.monotonic()
        if timeout_s is not None and now - start > timeout_s:
            crashed = TimedOut(f"timed out after {now - start:.0f} s (the --timeout limit) "
                               f"at sim time {sim_s:.1f} s of {scenario.duration_s:g} s")
            break
        allowed = stall_s if seen else stall_s * START_STALLS
        if finishing:  # the end's packing of a long run's records: minutes on a loaded machine
            allowed = stall_s + FINISH_S_PER_SIM_S * scenario.duration_s
        if now - last_advance > allowed:
            what = (f"the plant's sim time to advance past {sim_s:.1f} s of "
                    f"{scenario.duration_s:g} s" if seen else "the plant's first tick")
            crashed = TimedOut(f"timed out after {now - last_advance:.0f} s waiting for {what}")
            break
    bar.done()
    sel.close()
    return crashed
