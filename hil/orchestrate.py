"""Run plant and autopilot as separate OS processes over a transport, watch, collect.

``run_processes`` starts the bus server if the transport needs one (the CAN hub for
``can-server``), then ``plant-server`` and ``autopilot`` (for ``udp-multicast`` both inside one
private network namespace, see :mod:`hil.transports.netns`), shows the plant's progress, waits,
and merges their records into one :class:`hil.trajectory.Trajectory` and summary. A child that
dies stops the others (exit code 3 for ``hil run``); Ctrl-C or SIGTERM stop every child.

This module owns the order of a run (what starts when, the lockstep polling policy, the
effective scenario, the summary's extras) and nothing else; its parts live in
:mod:`hil.orchestration`: ``supervision`` (spawning in process groups, watching, stopping:
why no child outlives a run is written there), ``transport_args`` (what each transport puts
on the command lines, the servers it needs) and ``collection`` (reading the records,
:mod:`hil.records`, into the run's result). Their public names are re-exported here.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import sys
import time
import uuid
from pathlib import Path

from hil.capture_time import ENV as EPOCH_ENV
from hil.capture_time import run_epoch
from hil.faults import FaultInjector, parse_fault
from hil.orchestration.collection import collect
from hil.orchestration.supervision import (
    STALL_TIMEOUT_S,
    ChildGroup,
    TimedOut,
    _group_running,
    _killpg,
    compile_packages,
    failure_cause,
    raise_interrupt,
    watch,
)
from hil.orchestration.supervision import Interrupted as _Interrupted
from hil.orchestration.transport_args import (
    CAN_SERVERS,
    MULTICAST_GROUP,
    TransportUnavailable,
    transport_reason,
    vcan_reason,
)
from hil.orchestration.transport_args import link_args as _link_args
from hil.realtime import LOCKSTEP_PRIORITY
from hil.recording import EVERY_ENV, LIVE_ENV
from hil.records import RECORD_FILES
from hil.scenario import Scenario
from hil.summary import build_summary
from hil.trajectory import Trajectory

#: the interpreter of the children (a wrapper may stand in: hil/bench_syscalls.py)
PY = sys.executable
#: the process shells run_processes starts (``python -m``)
PLANT_MODULE = "hil.processes.plant"
AUTOPILOT_MODULE = "hil.processes.autopilot"
_compile_packages = compile_packages  # a module global: the name tests replace
#: lockstep: how long plant and autopilot poll for the other's frames before they sleep. 0:
#: they sleep at once in one ``ppoll`` and run in SCHED_FIFO (:mod:`hil.realtime`). Polling
#: pays only while a CPU is free for each poller: Table 7.2 on an idle two-core VM, real-time
#: factor, can-server 23.5x sleeping vs 30.6x polling 300 us, MAVLink 25.9x vs 31.3x; but
#: once anything else runs, a poller takes the CPU from the process that has the work
#: (can-server polling 12.8x when load came during the run; with two busy loops beside it,
#: loop only: 8-12x polling, 19-25x sleeping in SCHED_FIFO). Sleeping is the default that
#: holds on a busy machine; polling and SCHED_FIFO are never combined.
SPIN_US = 0.0


def run_processes(scenario: Scenario, transport: str, mode: str, out_dir: Path,
                  controllers: str = "py", faults: list[str] | None = None,
                  progress: bool | None = None, extra_plant: list[str] | None = None,
                  extra_autopilot: list[str] | None = None,
                  timeout_s: float | None = None,
                  can_server: str = "hub",
                  restart_on_crash: int = 0,
                  stall_timeout_s: float = STALL_TIMEOUT_S,
                  view_url: str | None = None,
                  record_rate_hz: float | None = None) -> tuple[Trajectory, dict, bool]:
    """Fly ``scenario`` across processes; return (trajectory, summary, crashed).
    ``timeout_s``: an overall wall-time limit (None: none); ``stall_timeout_s``: the run is
    stopped when the plant's sim time has not advanced for so long (the summary then holds
    ``timed_out``, the line that says so). ``view_url``: a rerun gRPC proxy URL
    (``rerun+http://127.0.0.1:PORT/proxy``) the processes stream their timelines to while the
    run goes (``hil run --view``), beside their ``.rrd`` files.
    ``restart_on_crash``: an autopilot that dies mid-mission is started again, up to this many
    times (:func:`_restarter`). ``record_rate_hz`` (``--record-rate``): the processes'
    ``.rrd`` timelines keep that many rows per second of sim time (every m-th tick; the
    ``.npz`` records, the summary and the trajectory keep every tick); a ValueError when it
    is not in (0, control rate]."""
    reason = transport_reason(transport)
    if reason:
        raise TransportUnavailable(f"{transport}: {reason}")
    if restart_on_crash and transport == "udp-multicast":
        raise TransportUnavailable("udp-multicast: --restart-on-crash needs the autopilot as a "
                                   "child of hil run (here both run under the netns helper)")
    from hil.recordstream import COMPACT_ENV
    from hil.runfolder import record_plan

    # a ValueError first; a long mission: compact records, thinned timelines (hil/runfolder.py)
    every, compact = record_plan(scenario.duration_s, scenario.autopilot.rate_hz, record_rate_hz)
    faults = list(faults or [])
    for f in faults:
        parse_fault(f)  # reject a bad spec before starting anything
    _compile_packages()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    from hil.runfolder import disk_note

    note = disk_note(out_dir, transport, scenario.duration_s, scenario.autopilot.rate_hz,
                     every, compact)
    if note:
        print(note, file=sys.stderr)
    for stale in RECORD_FILES:
        with contextlib.suppress(FileNotFoundError):
            (out_dir / stale).unlink()
    run_id = uuid.uuid4().hex
    from hil.scenario import dump_scenario

    effective = out_dir / "scenario.toml"  # what the processes fly: the caller's scenario
    effective.write_text(dump_scenario(scenario), encoding="utf-8")
    # lockstep: every child in SCHED_FIFO where allowed unless they poll (hil/realtime.py);
    # real time: the processes take their own real-time class for the loop
    spin = SPIN_US if mode == "lockstep" else 0.0
    group = ChildGroup(out_dir, LOCKSTEP_PRIORITY if mode == "lockstep" and not spin else 0)
    # one run-start epoch for the captures of every process and of the hub (hil.capture_time)
    epoch_before = os.environ.get(EPOCH_ENV)
    os.environ[EPOCH_ENV] = str(run_epoch())
    live_before = os.environ.pop(LIVE_ENV, None)
    if view_url:
        os.environ[LIVE_ENV] = view_url
    every_before = os.environ.pop(EVERY_ENV, None)
    if every > 1:  # the processes' timelines (hil.recording.Timeline) keep every m-th tick
        os.environ[EVERY_ENV] = str(every)
    compact_before = os.environ.get(COMPACT_ENV)
    os.environ[COMPACT_ENV] = "1" if compact else "0"  # the processes' npz and capture
    old = {s: signal.signal(s, raise_interrupt) for s in (signal.SIGINT, signal.SIGTERM)}
    crashed = False
    cause = timed_out = None
    interrupted = None
    t_wall = time.perf_counter()
    pids: dict[str, int] = {}
    restarts: list[dict] = []
    try:
        plant_link, ap_link, info = _link_args(transport, out_dir, group, can_server, mode, PY)
        if mode == "lockstep":
            info["lockstep_policy"] = (f"poll {spin:g} us" if spin
                                       else "sleep in ppoll, SCHED_FIFO where allowed")
        plant_link += ["--spin-us", str(spin)]
        ap_link += ["--spin-us", str(spin)]
        common = ["--scenario", str(effective), "--mode", mode, "--out", str(out_dir),
                  "--run-id", run_id]
        fault_args = [x for f in faults for x in ("--fault", f)]
        # both start at once; the plant's first tick waits until the autopilot is on the bus
        ready = out_dir / "autopilot.ready"
        with contextlib.suppress(FileNotFoundError):
            ready.unlink()
        plant_cmd = [PY, "-m", PLANT_MODULE, *common, *plant_link, *fault_args,
                     "--start-after", str(ready), *(extra_plant or [])]
        ap_cmd = [PY, "-m", AUTOPILOT_MODULE, *common, *ap_link, "--controllers",
                  controllers, *fault_args, "--ready-file", str(ready),
                  *(extra_autopilot or [])]
        if transport == "udp-multicast":
            pid_file = out_dir / "netns.pids"
            p = group.start("netns", ["unshare", "-n", PY, "-m", "hil.transports.netns",
                                      "--pids", str(pid_file), "--", *plant_cmd, "---",
                                      *ap_cmd], stdout_pipe=True)
            watched = {"netns": p}
        else:
            watched = {"autopilot": group.start("autopilot", ap_cmd),
                       "plant-server": group.start("plant-server", plant_cmd,
                                                   stdout_pipe=True)}
        stdout = next(p for p in watched.values() if p.stdout is not None).stdout
        restart = (_restarter(group, watched, [a for a in ap_cmd if a not in
                                               ("--ready-file", str(ready))],
                              restart_on_crash, restarts, t_wall)
                   if restart_on_crash else None)
        crashed = watch(watched, stdout, scenario, mode, progress, timeout_s, restart,
                        stall_timeout_s)
        if isinstance(crashed, TimedOut):
            timed_out = str(crashed)
            cause = timed_out
        elif crashed:  # the codes before stop_all signals the rest: who failed first
            cause = (failure_cause({n: p.poll() for n, p in group.procs.items()})
                     or "the run did not finish")
        if transport == "udp-multicast" and (out_dir / "netns.pids").exists():
            plant_pid, ap_pid = json.loads((out_dir / "netns.pids").read_text())
            pids = {"netns": watched["netns"].pid, "plant-server": plant_pid,
                    "autopilot": ap_pid}
        else:
            pids = {name: p.pid for name, p in group.procs.items()}
    except _Interrupted as exc:
        interrupted = str(exc)
    finally:
        # a second Ctrl-C or SIGTERM must not cut the cleanup short (and leave children)
        for s in old:
            signal.signal(s, signal.SIG_IGN)
        try:
            group.stop_all()
        finally:
            for s, h in old.items():
                signal.signal(s, h)
            for name, before in ((EPOCH_ENV, epoch_before), (LIVE_ENV, live_before),
                                 (EVERY_ENV, every_before), (COMPACT_ENV, compact_before)):
                if before is None:
                    os.environ.pop(name, None)
                else:
                    os.environ[name] = before
    if interrupted:
        raise KeyboardInterrupt(interrupted)
    wall = time.perf_counter() - t_wall
    tr, extra = collect(out_dir, scenario, mode)
    tr.meta["wall_time_s"] = wall
    tr.meta["controllers"] = controllers
    if cause:  # the cause first; what the survivors wrote after it is its consequence
        tr.meta["error"] = cause + (f"; then: {tr.meta['error']}" if tr.meta.get("error")
                                    else "")
    extra.update(mode=mode, processes=pids, transport_info=info,
                 exit_codes={n: p.returncode for n, p in group.procs.items()},
                 faults=faults)
    if crashed:
        extra["crashed"] = True
    if timed_out:
        extra["timed_out"] = timed_out
    if restarts:
        extra["supervisor_restarts"] = restarts
        _timeline_restarts(out_dir, run_id, restarts, scenario.autopilot.rate_hz)
    fs = failsafe_block(extra)
    if fs:
        extra["failsafe"] = fs
    summary = build_summary(tr, scenario, transport, extra)
    return tr, summary, bool(crashed)


def failsafe_block(extra: dict) -> dict | None:
    """Whether the autopilot's failsafe took over, when, why, and whether it held to the end
    (the summary's ``failsafe``; None when it never did). From the autopilot's final mode and
    its failsafe events (e.g. after a SIGSTOP: SENSOR_TIMEOUT when the plant stopped, OVERRUN
    when the autopilot itself did)."""
    af = extra.get("autopilot_final") or {}
    events = [e for e in af.get("events") or [] if e.get("event") == "failsafe"]
    if af.get("mode") != "FAILSAFE" and not events:
        return None
    first = events[0] if events else {}
    cause = first.get("cause") or af.get("failsafe_cause")
    t_s = first.get("t_s")
    held = af.get("mode") == "FAILSAFE"
    text = ("the autopilot's failsafe took over" + (f" at {t_s:.2f} s" if t_s is not None else "")
            + f" ({cause}); " + ("it held to the end" if held else "it was left before the end"))
    return {"cause": cause, "t_s": t_s, "held_to_end": held, "mode_final": af.get("mode"),
            "text": text}

def _restarter(group: ChildGroup, watched: dict, ap_cmd: list[str], most: int,
               restarts: list[dict], t_wall: float):
    """``hil run --restart-on-crash``: the watch's ``restart`` callback. An autopilot that
    failed is started again with the same command line (its log files numbered), up to
    ``most`` times; each restart is noted (the cause, the plant's sim time, the wall time). The
    plant meanwhile re-asks the unanswered tick (lockstep; the fresh autopilot answers it from
    the current mission segment, its integrators reset) or puts its actuator nodes neutral
    when commands stop (real time)."""

    def restart(name: str, code: int, sim_s: float) -> bool:
        if name != "autopilot" or len(restarts) >= most:
            return False
        restarts.append({"child": name, "cause": failure_cause({name: code}), "exit_code": code,
                         "plant_sim_s": sim_s, "wall_s": time.perf_counter() - t_wall})
        watched[name] = group.start(f"autopilot.restart{len(restarts)}", ap_cmd)
        return True

    return restart


def _timeline_restarts(out_dir: Path, run_id: str, restarts: list[dict], rate_hz: float) -> None:
    """The restarts as events on the run's timeline (``supervisor.rrd``, the same recording
    id as the processes' recordings: ``hil view`` shows them together)."""
    from hil.recording import Timeline

    tl = Timeline(run_id, out_dir / "supervisor.rrd")
    for r in restarts:
        tl.event("/supervisor/events", int(round(r["plant_sim_s"] * rate_hz)),
                 r["plant_sim_s"], f"autopilot restarted ({r['cause']})", "WARN")
    tl.close()


__all__ = ["CAN_SERVERS", "MULTICAST_GROUP", "ChildGroup", "FaultInjector",
           "TransportUnavailable", "_group_running", "_killpg", "collect", "run_processes",
           "transport_reason", "vcan_reason"]
