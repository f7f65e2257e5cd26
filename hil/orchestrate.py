"""Run plant and autopilot as separate OS processes over a transport, watch, collect.

``run_processes`` starts the bus server if the transport needs one (the CAN hub for
``can-server``), then ``plant-server`` and ``autopilot`` (for ``udp-multicast`` both inside one
private network namespace, see :mod:`hil.transports.netns`), shows the plant's progress, waits,
and merges their records into one :class:`hil.trajectory.Trajectory` and summary. A child that
dies stops the others (exit code 3 for ``hil run``); Ctrl-C or SIGTERM stop every child.

Every child runs in a session (and process group) of its own, and stopping signals the whole
group, not only its leader: SIGTERM, then SIGKILL to whatever still runs after the grace time,
also when the leader has already exited (the netns supervisor's commands are in its group). A
second Ctrl-C or SIGTERM during that cleanup is ignored, so it cannot cut the cleanup short.
Each child, and each command the netns supervisor starts, also gets SIGTERM from the kernel if
its parent dies, even by SIGKILL (PR_SET_PDEATHSIG, see :func:`hil.transports.netns.pdeathsig`).
So no child outlives a run or keeps a port. The one gap: if this process is killed outright,
nobody is left to send SIGKILL, so a child that hung after its SIGTERM would stay (the
project's processes only finish writing their records, then exit).
"""

from __future__ import annotations

import contextlib
import json
import os
import selectors
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path
from typing import Any

import numpy as np

from hil.faults import FaultInjector, parse_fault
from hil.realtime import LOCKSTEP_PRIORITY, REALTIME_PRIORITY
from hil.scenario import Scenario
from hil.summary import build_summary
from hil.trajectory import Trajectory
from hil.transports.mavlink_udp import free_ports, free_udp_ports
from hil.transports.netns import pdeathsig, unshare_available
from protocol.mixer import unmix_angles

PY = sys.executable
MULTICAST_GROUP = "239.74.163.2"
#: lockstep: how long plant and autopilot poll for the other's frames before they sleep. 0:
#: they sleep at once in one ``ppoll`` and run in SCHED_FIFO (:mod:`hil.realtime`). Polling
#: pays only while a CPU is free for each poller: Table 7.2 on an idle two-core VM, real-time
#: factor, can-server 23.5x sleeping vs 30.6x polling 300 us, MAVLink 25.9x vs 31.3x; but
#: once anything else runs, a poller takes the CPU from the process that has the work
#: (can-server polling 12.8x when load came during the run; with two busy loops beside it,
#: loop only: 8-12x polling, 19-25x sleeping in SCHED_FIFO). Sleeping is the default that
#: holds on a busy machine; polling and SCHED_FIFO are never combined.
SPIN_US = 0.0


class TransportUnavailable(RuntimeError):
    """The transport cannot run on this machine; the message says why."""


def vcan_reason() -> str | None:
    """None when socketcan on vcan0 works here, else why not."""
    import socket

    if not hasattr(socket, "AF_CAN"):
        return "this Python has no AF_CAN"
    try:
        s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    except OSError as exc:
        return f"the kernel has no CAN (AF_CAN: {exc.strerror})"
    try:
        s.bind(("vcan0",))
    except OSError as exc:
        return f"no vcan0 ({exc.strerror}); run hil/vcan_setup.sh as root"
    finally:
        s.close()
    return None


def transport_reason(transport: str) -> str | None:
    """None when ``transport`` can run here, else the reason it cannot."""
    if transport == "socketcan":
        return vcan_reason()
    if transport == "udp-multicast":
        return unshare_available()
    return None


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


class _Interrupted(Exception):
    pass


def _raise_interrupt(signum, frame):
    raise _Interrupted(f"signal {signum}")


CAN_SERVERS = ("hub", "python-can-remote")


def _link_args(transport: str, out: Path, group: ChildGroup, can_server: str = "hub",
               mode: str = "lockstep") -> tuple[list[str], list[str], dict[str, Any]]:
    """Command-line arguments that put plant and autopilot on ``transport`` (the caller adds
    ``--spin-us``: the same for every transport)."""
    info: dict[str, Any] = {}
    if transport == "can-server" and can_server == "python-can-remote":
        (port,) = free_ports(1)
        group.start("can-remote", [PY, "-m", "can_remote", "--interface", "virtual",
                                   "--channel", f"tork{port}", "--host", "127.0.0.1",
                                   "--port", str(port)])
        _wait_tcp(port, group.procs["can-remote"])
        info["can_server"] = f"python-can-remote (virtual bus) 127.0.0.1:{port}"
        a = ["--link", "can", "--can-interface", "remote", "--can-channel",
             f"ws://127.0.0.1:{port}/"]
        return a, list(a), info
    if transport == "can-server":
        port_file = out / "canhub.port"
        with contextlib.suppress(FileNotFoundError):
            port_file.unlink()
        # the hub writes the bus capture, off the plant's critical path. It starts beside the
        # plant and the autopilot (their clients retry the connection while it comes up)
        (port,) = free_ports(1)
        # lockstep: the capture formatted at the end; the hub in SCHED_FIFO like the plant and
        # the autopilot where allowed (hil/realtime.py), real time a step above
        extra = (["--capture-hold-mb", "64", "--rt-priority", str(LOCKSTEP_PRIORITY)]
                 if mode == "lockstep" else ["--rt-priority", str(REALTIME_PRIORITY)])
        group.start("canhub", [PY, "-m", "hil.transports.canhub", "--port", str(port),
                               "--port-file", str(port_file), "--capture", str(out / "bus.log"),
                               *extra])
        info["can_server"] = f"torkhub 127.0.0.1:{port}"
        a = ["--link", "can", "--can-interface", "torkhub", "--can-channel", f"127.0.0.1:{port}"]
        return [*a, "--no-capture"], list(a), info
    if transport == "socketcan":
        a = ["--link", "can", "--can-interface", "socketcan", "--can-channel", "vcan0"]
        return a, list(a), info
    if transport == "udp-multicast":
        port = 43113 + (os.getpid() % 1000)  # a private namespace: the port is ours alone
        info["multicast"] = f"{MULTICAST_GROUP}:{port} (private network namespace)"
        a = ["--link", "can", "--can-interface", "udp_multicast", "--can-channel",  # in netns
             MULTICAST_GROUP, "--can-option", f"port={port}"]
        return a, list(a), info
    if transport == "mavlink":
        pp, ap = free_udp_ports(2)
        info["mavlink_udp"] = f"plant 127.0.0.1:{pp}, autopilot 127.0.0.1:{ap}"
        return (["--link", "mavlink", "--mavlink-port", str(pp), "--mavlink-peer-port", str(ap)],
                ["--link", "mavlink", "--mavlink-port", str(ap), "--mavlink-peer-port", str(pp)],
                info)
    raise TransportUnavailable(f"unknown transport {transport!r}")


def _wait_tcp(port: int, proc: subprocess.Popen, timeout_s: float = 10.0) -> None:
    import socket

    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            break
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.05)
    raise TransportUnavailable(f"the CAN server on 127.0.0.1:{port} did not start")


def _compile_packages() -> None:
    """Byte-compile the project's packages (a no-op when up to date): with
    PYTHONDONTWRITEBYTECODE set, every child would otherwise compile them from source at
    start-up (0.3 s for the generated MAVLink dialect alone)."""
    import compileall

    root = Path(__file__).resolve().parents[1]
    with contextlib.suppress(OSError):
        for pkg in ("autopilot", "plant_server", "protocol", "hil"):
            compileall.compile_dir(str(root / pkg), quiet=1)


def run_processes(scenario: Scenario, transport: str, mode: str, out_dir: Path,
                  controllers: str = "py", faults: list[str] | None = None,
                  progress: bool | None = None, extra_plant: list[str] | None = None,
                  extra_autopilot: list[str] | None = None,
                  timeout_s: float | None = None,
                  can_server: str = "hub") -> tuple[Trajectory, dict, bool]:
    """Fly ``scenario`` across processes; return (trajectory, summary, crashed)."""
    reason = transport_reason(transport)
    if reason:
        raise TransportUnavailable(f"{transport}: {reason}")
    faults = list(faults or [])
    for f in faults:
        parse_fault(f)  # reject a bad spec before starting anything
    _compile_packages()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    for stale in ("plant.npz", "plant.json", "autopilot.npz", "autopilot.json"):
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
    old = {s: signal.signal(s, _raise_interrupt) for s in (signal.SIGINT, signal.SIGTERM)}
    crashed = False
    interrupted = None
    t_wall = time.perf_counter()
    pids: dict[str, int] = {}
    try:
        plant_link, ap_link, info = _link_args(transport, out_dir, group, can_server, mode)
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
        plant_cmd = [PY, "-m", "plant_server.server", *common, *plant_link, *fault_args,
                     "--start-after", str(ready), *(extra_plant or [])]
        ap_cmd = [PY, "-m", "autopilot.process", *common, *ap_link, "--controllers",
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
        crashed = _watch(watched, stdout, scenario, mode, progress, timeout_s)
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
    if interrupted:
        raise KeyboardInterrupt(interrupted)
    wall = time.perf_counter() - t_wall
    tr, extra = collect(out_dir, scenario, mode)
    tr.meta["wall_time_s"] = wall
    tr.meta["controllers"] = controllers
    extra.update(mode=mode, processes=pids, transport_info=info,
                 exit_codes={n: p.returncode for n, p in group.procs.items()},
                 faults=faults)
    if crashed:
        extra["crashed"] = True
    summary = build_summary(tr, scenario, transport, extra)
    return tr, summary, crashed


def _watch(procs: dict[str, subprocess.Popen], stdout, scenario: Scenario, mode: str,
           progress: bool | None, timeout_s: float | None) -> bool:
    """Wait for the children, show progress; True when one of them failed."""
    from hil.inproc import Progress

    bar = Progress(scenario.duration_s, f"{scenario.name} {mode}", progress)
    sel = selectors.DefaultSelector()
    sel.register(stdout, selectors.EVENT_READ)
    os.set_blocking(stdout.fileno(), False)
    buf = b""
    limit = timeout_s or (60.0 + scenario.duration_s * (2.0 if mode == "realtime" else 1.0))
    start = time.monotonic()
    crashed = False
    while True:
        for _key, _ in sel.select(timeout=0.02):
            chunk = stdout.read() or b""
            buf += chunk
            *lines, buf = buf.split(b"\n")
            for ln in lines:
                parts = ln.decode(errors="replace").split()
                if len(parts) == 2 and parts[0] in ("progress", "done"):
                    with contextlib.suppress(ValueError):
                        bar(float(parts[1]))
        codes = {n: p.poll() for n, p in procs.items()}
        if any(c not in (None, 0) for c in codes.values()):
            crashed = True
            break
        if all(c == 0 for c in codes.values()):
            break
        if time.monotonic() - start > limit:
            crashed = True
            break
    bar.done()
    sel.close()
    return crashed


def collect(out_dir: Path, scenario: Scenario, mode: str) -> tuple[Trajectory, dict]:
    """Merge plant.npz and autopilot.npz (and their json) into one trajectory and extras."""
    pn = _load_npz(out_dir / "plant.npz")
    an = _load_npz(out_dir / "autopilot.npz")
    pj = json.loads((out_dir / "plant.json").read_text()) if (
        out_dir / "plant.json").exists() else {}
    aj = json.loads((out_dir / "autopilot.json").read_text()) if (
        out_dir / "autopilot.json").exists() else {}
    dt = 1.0 / scenario.autopilot.rate_hz
    n = int(pn["gamma"].shape[0]) if pn is not None else 0
    tr = Trajectory.allocate(n, dt)
    if pn is not None:
        tr.state[:] = pn["state"][: n + 1]
        tr.gamma[:] = pn["gamma"]
        rx = pn["cmd_rx"]  # the four fins, thrust, roll moment the plant accepted
        dr, ds = unmix_angles(rx[:, 0], rx[:, 1], rx[:, 2], rx[:, 3])
        tr.cmd[:] = np.column_stack([rx[:, 4], rx[:, 5], ds, dr])
    if an is not None and n:
        ticks = an["tick"]
        if mode == "lockstep":
            ok = (ticks >= 0) & (ticks < n)
            # the last answer to each tick (a restart would repeat ticks)
            tr.cmd[ticks[ok]] = an["cmd"][ok]
            tr.ref[ticks[ok]] = an["ref"][ok]
            tr.depth_mode[ticks[ok]] = an["depth_mode"][ok]
            tr.sigma[ticks[ok]] = an["sigma"][ok]
        elif len(ticks):
            idx = np.clip(np.searchsorted(an["t"], tr.t[:n], side="right") - 1, 0,
                          len(ticks) - 1)
            tr.ref[:] = an["ref"][idx]
            tr.depth_mode[:] = an["depth_mode"][idx]
            tr.sigma[:] = an["sigma"][idx]
    errors = [e for e in (pj.get("error"), aj.get("error")) if e]
    if errors or (pn is not None and n < int(round(scenario.duration_s / dt))):
        tr.meta["error"] = "; ".join(errors) or f"the plant stopped after {n} ticks"
    tr.meta["nan_count"] = aj.get("nan_count", 0)
    node_p, node_a = pj.get("node", {}), aj.get("node", {})
    rx_p, rx_a = node_p.get("rx", {}), node_a.get("rx", {})

    def count(d: dict, key: str) -> int:
        return int(d.get(key, 0))

    bus = {
        "plant": {"transport": pj.get("transport"), "rx_status": rx_p,
                  "rejected_e2e": node_p.get("rejected_e2e"),
                  "rejected_range": node_p.get("rejected_range"),
                  "tx_errors": node_p.get("tx_errors"),
                  "lockstep_timeouts": node_p.get("lockstep_timeouts", 0)},
        "autopilot": {"transport": aj.get("transport"), "rx_status": rx_a,
                      "invalid_sensor_frames": node_a.get("invalid_sensor_frames"),
                      "repeated_ticks_answered": aj.get("repeated_ticks_answered", 0)},
        "crc_faults": count(rx_p, "bad_crc") + count(rx_a, "bad_crc"),
        "counter_faults": (count(rx_p, "repeated_counter") + count(rx_a, "repeated_counter")
                           + count(rx_p, "counter_jump") + count(rx_a, "counter_jump")),
        "lost": count(rx_p, "counter_jump") + count(rx_a, "counter_jump"),
        "frames_sent": _sent(pj) + _sent(aj),
        "frames_received": _received(pj) + _received(aj),
    }
    loop_s = pj.get("loop_wall_s") or 0.0
    loop_s -= pj.get("first_answer_wait_s") or 0.0  # the autopilot's start-up
    loop = {"mode": mode, "jitter_us": aj.get("jitter_us"), "overruns": aj.get("overruns"),
            "loop_wall_s": loop_s,
            "loop_real_time_factor": (n * dt / loop_s) if loop_s > 0 else None,
            "compute_us": aj.get("compute_us"),
            "lockstep_wait_ms_p50": pj.get("lockstep_wait_ms_p50")}
    extra = {"bus": bus, "loop": loop,
             "autopilot_final": {"mode": aj.get("mode_final"),
                                 "failsafe_cause": aj.get("failsafe_cause"),
                                 "events": aj.get("events", [])[:50]},
             "plant_final": {"actuator_state": pj.get("actuator_state"),
                             "events": pj.get("events", [])[:50]},
             "fault_counts": {"plant": pj.get("faults", {}), "autopilot": aj.get("faults", {})}}
    return tr, extra


def _load_npz(path: Path) -> dict[str, np.ndarray] | None:
    """Every array of an .npz file, read now (the file is closed again), or None."""
    if not path.exists():
        return None
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


def _sent(j: dict) -> int:
    t = j.get("transport") or {}
    return int(t.get("frames_sent", t.get("datagrams_sent", 0)))


def _received(j: dict) -> int:
    t = j.get("transport") or {}
    return int(t.get("frames_received", t.get("datagrams_received", 0)))


__all__ = ["FaultInjector", "TransportUnavailable", "collect", "run_processes",
           "transport_reason"]
