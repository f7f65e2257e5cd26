"""End to end across processes: one suite, re-run on every transport the machine has.

The socketcan case (marker ``socketcan``) runs on a kernel vcan0: on the host when its kernel
has CAN, else inside the user-mode Linux guest (tests/socketcan_guest.py); can-server (the CAN
hub on 127.0.0.1), udp-multicast (in a private network namespace) and MAVLink/UDP run
everywhere. Lockstep runs must give the in-process trajectory with the same
link's quantization bit for bit.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from hil.inproc import run_inproc
from hil.links import make_quantizing_link
from hil.orchestrate import run_processes, transport_reason
from hil.scenario import load_scenario
from hil.summary import build_summary

ROOT = Path(__file__).resolve().parents[1]
SCEN = ROOT / "hil" / "scenarios"
TRANSPORTS = ["can-server", "socketcan", "udp-multicast", "mavlink"]
LINK = {"can-server": "can", "socketcan": "can", "udp-multicast": "can", "mavlink": "mavlink"}
#: ``hil run --no-rerun`` for both processes, in the runs whose test reads no ``.rrd``: rerun
#: is not loaded (about 2 s of CPU per process) and the run is otherwise the same
#: (tests/test_no_rerun.py); the Table 7.2 runs and the depth-lost run keep their recordings
NO_RERUN = ["--no-rerun"]
QUIET = {"extra_plant": NO_RERUN, "extra_autopilot": NO_RERUN}


def need(transport: str) -> None:
    reason = transport_reason(transport)
    if reason:
        pytest.skip(f"{transport} unavailable here: {reason}")


@pytest.fixture(scope="module")
def table():
    return load_scenario(SCEN / "table_7_2.toml")


@pytest.fixture(scope="module")
def smoke():
    return load_scenario(SCEN / "smoke_10s.toml")


class _InprocSha(dict):
    """{link kind: the in-process run's trajectory_sha256 with that link's quantization},
    each run flown when first asked for (the socketcan case, alone in the vcan guest, needs
    the CAN one only: the MAVLink run was ~8 s of CPU there for nothing)."""

    def __init__(self, table) -> None:
        super().__init__()
        self.table = table

    def __missing__(self, kind: str) -> str:
        tr = run_inproc(self.table, make_quantizing_link(kind, self.table))
        sha = self[kind] = build_summary(tr, self.table, "inproc")["trajectory_sha256"]
        return sha


@pytest.fixture(scope="module")
def reference_sha(table):
    """In-process runs with each link's quantization (flown on first use)."""
    return _InprocSha(table)


#: one xdist worker for the tests of ``reference_sha`` (two in-process Table 7.2 runs), so
#: they are flown once (the socketcan case keeps the vcan guest's group: tests/socketcan_guest.py)
TABLE_GROUP = pytest.mark.xdist_group("e2e-table-7-2")


@pytest.mark.parametrize("transport", [pytest.param(t, marks=pytest.mark.socketcan)
                                       if t == "socketcan" else pytest.param(t, marks=TABLE_GROUP)
                                       for t in TRANSPORTS])
def test_table_7_2_lockstep_is_bit_identical_to_inproc(transport, table, reference_sha, tmp_path):
    need(transport)
    tr, s, crashed = run_processes(table, transport, "lockstep", tmp_path, progress=False)
    assert not crashed, (tmp_path / "plant-server.stderr.log").read_text() if (
        tmp_path / "plant-server.stderr.log").exists() else ""
    assert s["acceptance"]["passed"]
    assert s["trajectory_sha256"] == reference_sha[LINK[transport]]
    assert set(s["processes"]) >= {"plant-server", "autopilot"}
    assert s["bus"]["crc_faults"] == 0
    if transport != "udp-multicast":  # UDP may lose a frame; lockstep then asks again
        assert s["bus"]["lost"] == 0
        assert s["bus"]["frames_sent"] == s["bus"]["frames_received"] > 10_000
    assert s["loop"]["overruns"] == 0
    for name in ("plant.rrd", "autopilot.rrd", "plant.npz", "autopilot.npz"):
        assert (tmp_path / name).stat().st_size > 1000, name
    capture = "link.tlog" if transport == "mavlink" else "bus.log"
    assert (tmp_path / capture).stat().st_size > 100_000


def test_python_can_remote_serves_the_bus_too(smoke, tmp_path):
    """The CAN bus server can also be python-can-remote serving a virtual bus (slower)."""
    sc = _short(smoke, 3.0)
    ref = build_summary(run_inproc(sc, make_quantizing_link("can", sc)), sc, "inproc")
    _, s, crashed = run_processes(sc, "can-server", "lockstep", tmp_path, progress=False,
                                  can_server="python-can-remote", **QUIET)
    assert not crashed and "python-can-remote" in s["transport_info"]["can_server"]
    assert s["trajectory_sha256"] == ref["trajectory_sha256"]


# Real-time tests assert what holds on a busy two-core machine: the pacing (a 6 s mission
# cannot end sooner), no lost ticks, the failsafe and the timeouts firing, and timing bounds ten
# times the targets; the targets themselves (jitter p99 <= 200 us, ...) are measured by
# `make bench` (hil/bench.py), never asserted here.


@pytest.mark.serial  # wall-clock bounds: run after the parallel pass (make pytest)
@pytest.mark.parametrize("transport", ["can-server", "mavlink"])
def test_realtime_run_paces_itself_and_passes(transport, smoke, tmp_path):
    need(transport)
    sc = replace(smoke, duration_s=6.0, schedule=replace(smoke.schedule, segments=(
        replace(smoke.schedule.segments[0], t1_s=6.0),)))
    sc = replace(sc, acceptance_base=replace(sc.acceptance_base, depth_error_end_m=0.5,
                                             heading_error_end_deg=5.0, roll_end_deg=2.0))
    t0 = time.monotonic()
    tr, s, crashed = run_processes(sc, transport, "realtime", tmp_path, progress=False,
                                   **QUIET)
    wall = time.monotonic() - t0
    assert not crashed
    pj = json.loads((tmp_path / "plant.json").read_text())
    aj = json.loads((tmp_path / "autopilot.json").read_text())
    assert 6.0 - 0.011 < pj["loop_wall_s"] < 12.0  # paced by the clock: not faster
    assert 6.0 < wall < 60.0
    assert pj["ticks"] == 600  # no tick lost
    assert aj["ticks"] >= 590  # the plant starts once the autopilot is on the bus
    assert s["loop"]["jitter_us"]["p50"] < 10_000.0  # 10x the 1 ms a step may start late
    assert s["loop"]["overruns"] is not None
    assert s["acceptance"]["passed"], [c for c in s["acceptance"]["checks"] if not c["passed"]]


@pytest.mark.serial  # wall-clock bounds: run after the parallel pass (make pytest)
def test_realtime_sensor_loss_enters_failsafe(smoke, tmp_path):
    """Real time: the depth frames stop at 2 s; the autopilot fails safe on its wall clock
    (0.25 s plus the depth period), whatever else the machine does (bound: ten times that)."""
    sc = _short(smoke, 4.0)
    sc = replace(sc, acceptance_base=replace(sc.acceptance_base, depth_error_end_m=10.0,
                                             heading_error_end_deg=90.0, roll_end_deg=90.0,
                                             surge_error_end_m_s=2.0))
    _, s, crashed = run_processes(sc, "can-server", "realtime", tmp_path, progress=False,
                                  faults=["off:nav_depth:from_s=2"], **QUIET)
    assert not crashed
    aj = json.loads((tmp_path / "autopilot.json").read_text())
    ev = [e for e in aj["events"] if e["event"] == "failsafe"]
    assert len(ev) == 1 and ev[0]["cause"] == "SENSOR_TIMEOUT" and ev[0]["kinds"] == ["depth"]
    assert 2.25 <= ev[0]["t_s"] <= 2.0 + 10 * 0.26
    assert aj["mode_final"] == "FAILSAFE"


def _short(smoke, seconds):
    seg = replace(smoke.schedule.segments[0], t1_s=seconds)
    return replace(smoke, duration_s=seconds, schedule=replace(smoke.schedule, segments=(seg,)))


@pytest.fixture(scope="module")
def depth_lost(smoke, tmp_path_factory):
    """5 s of the smoke mission over can-server in lockstep, the depth frames off from 3 s:
    the sensor-loss test and the recordings test read this one run."""
    out = tmp_path_factory.mktemp("depth_lost")
    tr, s, crashed = run_processes(_short(smoke, 5.0), "can-server", "lockstep", out,
                                   progress=False, faults=["off:nav_depth:from_s=3"])
    return tr, s, crashed, out


@pytest.mark.xdist_group("e2e-depth-lost")  # one worker: depth_lost once
def test_sensor_loss_enters_failsafe_and_says_so_on_the_bus(depth_lost):
    tr, s, crashed, tmp_path = depth_lost
    assert not crashed
    aj = json.loads((tmp_path / "autopilot.json").read_text())
    ev = [e for e in aj["events"] if e["event"] == "failsafe"]
    assert ev and ev[0]["cause"] == "SENSOR_TIMEOUT" and ev[0]["kinds"] == ["depth"]
    assert 3.0 <= ev[0]["t_s"] <= 3.03  # declared lost after the bounded declines of tick 300
    assert aj["mode_final"] == "FAILSAFE"
    after = tr.cmd[int(ev[0]["t_s"] / tr.dt) + 1:]
    assert np.all(after == 0.0)  # the safe setting: no thrust, fins neutral
    out = subprocess.run([sys.executable, "-m", "cantools", "decode", "--single-line",
                          str(ROOT / "protocol" / "can" / "tork.dbc")],
                         stdin=open(tmp_path / "bus.log"), capture_output=True, text=True)
    status = [ln for ln in out.stdout.splitlines() if "AP_Status(" in ln]
    assert any("Mode: RUNNING" in ln for ln in status)
    assert any("Mode: FAILSAFE" in ln and "SENSOR_TIMEOUT" in ln for ln in status)


def test_invalid_frames_are_counted_and_fail_safe(smoke, tmp_path):
    sc = _short(smoke, 5.0)
    tr, s, crashed = run_processes(sc, "can-server", "lockstep", tmp_path, progress=False,
                                   faults=["corrupt:nav_attitude:from_s=2"], **QUIET)
    assert not crashed
    aj = json.loads((tmp_path / "autopilot.json").read_text())
    assert aj["node"]["rx"].get("bad_crc", 0) > 250
    assert aj["failsafe_cause"] == "SENSOR_INVALID"
    assert s["bus"]["crc_faults"] == aj["node"]["rx"]["bad_crc"]


@pytest.mark.parametrize("transport", ["can-server", "mavlink"])
def test_lost_commands_are_asked_again_and_change_nothing(transport, smoke, tmp_path):
    """Lockstep with 5 % of the answers lost: the plant republishes the tick, the autopilot
    answers from its cache without stepping again, and the trajectory is the fault-free one:
    the in-process loop with the link's quantization, which a fault-free lockstep run gives bit
    for bit (test_table_7_2_lockstep_is_bit_identical_to_inproc; a process run is not flown
    again for it)."""
    sc = _short(smoke, 5.0)
    fast = ["--lockstep-timeout-s", "0.02"]
    clean = build_summary(run_inproc(sc, make_quantizing_link(LINK[transport], sc)), sc,
                          "inproc")
    fault = "drop:ap_thrustercmd:p=0.05" if transport != "mavlink" else "drop:ap_fincmd:p=0.05"
    _, s, crashed = run_processes(sc, transport, "lockstep", tmp_path / "lossy", progress=False,
                                  faults=[fault], extra_plant=[*fast, *NO_RERUN],
                                  extra_autopilot=NO_RERUN)
    assert not crashed
    pj = json.loads((tmp_path / "lossy" / "plant.json").read_text())
    aj = json.loads((tmp_path / "lossy" / "autopilot.json").read_text())
    assert pj["node"]["lockstep_timeouts"] > 5
    assert aj["repeated_ticks_answered"] == pj["node"]["lockstep_timeouts"]
    assert s["trajectory_sha256"] == clean["trajectory_sha256"]


def _children_of(marker: str) -> list[int]:
    pids = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                cmd = open(f"/proc/{d}/cmdline", "rb").read().decode(errors="replace")
            except OSError:
                continue
            if marker in cmd and int(d) != os.getpid():
                pids.append(int(d))
    return pids


def test_a_crashed_child_stops_the_run_and_leaves_nothing_behind(smoke, tmp_path):
    out = tmp_path / "crash"
    killed = []

    def crash():  # kill the autopilot mid-flight as a crash would, without cleaning up
        deadline = time.monotonic() + 60
        while not (out / "autopilot.ready").exists() and time.monotonic() < deadline:
            time.sleep(0.02)
        time.sleep(1.0)
        for p in _children_of(str(out)):
            with open(f"/proc/{p}/cmdline", "rb") as f:
                if b"hil.processes.autopilot" in f.read():
                    os.kill(p, signal.SIGKILL)
                    killed.append(p)

    killer = threading.Thread(target=crash, daemon=True)
    killer.start()  # run_processes stays in the main thread (it installs signal handlers)
    tr, s, crashed = run_processes(_short(smoke, 5.0), "can-server", "realtime", out,
                                   progress=False, **QUIET)  # real time: 5 s of wall to hit
    killer.join(5)
    assert len(killed) == 1
    assert crashed and s["exit_codes"]["autopilot"] == -signal.SIGKILL
    assert not s["acceptance"]["passed"]
    time.sleep(0.2)
    assert _children_of(str(out)) == []
    port = int((out / "canhub.port").read_text())
    assert port not in _listening_tcp_ports()  # nobody holds the hub's port
    with socket.socket() as probe:  # and a new server may take it (TIME_WAIT aside)
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        probe.bind(("127.0.0.1", port))


def _listening_tcp_ports() -> set[int]:
    ports = set()
    for line in open("/proc/net/tcp").read().splitlines()[1:]:
        f = line.split()
        if f[3] == "0A":  # LISTEN
            ports.add(int(f[1].split(":")[1], 16))
    return ports


def test_sigterm_to_hil_run_stops_every_child(tmp_path):
    out = tmp_path / "term"
    p = subprocess.Popen([sys.executable, "-m", "hil.cli", "run",
                          str(SCEN / "table_7_2.toml"), "--transport", "can-server",
                          "--out", str(out), "--no-plots", "--no-progress", "--no-rerun"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT)
    deadline = time.monotonic() + 120  # three Python processes' start on a busy machine
    while (len(_children_of(str(out))) < 3 and time.monotonic() < deadline
           and p.poll() is None):
        time.sleep(0.05)
    assert len(_children_of(str(out))) >= 3, (p.poll(), _children_of(str(out)))  # hub, plant, AP
    time.sleep(1.0)
    p.send_signal(signal.SIGTERM)
    rc = p.wait(timeout=30)
    assert rc == 130
    time.sleep(0.3)
    assert _children_of(str(out)) == []


@pytest.mark.xdist_group("e2e-depth-lost")
def test_recordings_read_back_with_rerun(depth_lost, tmp_path):
    from rerun.chunk import RrdReader

    _, s, crashed, run = depth_lost
    assert not crashed
    rec_ids = set()
    rows: dict[str, dict[str, int]] = {}
    timelines: dict[str, set] = {}
    for name in ("plant.rrd", "autopilot.rrd"):
        r = RrdReader(run / name)
        (entry,) = r.recordings()
        rec_ids.add(entry.recording_id)
        rows[name] = {}
        for ch in r.stream().to_chunks():
            if not ch.timeline_names and ch.entity_path != "/world/path":
                continue  # static styling (series colours and names), the hull box
            rows[name][ch.entity_path] = rows[name].get(ch.entity_path, 0) + ch.num_rows
            timelines.setdefault(ch.entity_path, set()).update(ch.timeline_names)
    assert len(rec_ids) == 1  # one recording, viewable together
    plant, ap = rows["plant.rrd"], rows["autopilot.rrd"]
    assert plant["/plant/state/u_m_s"] == 501
    assert {"sim_time", "tick"} <= timelines["/plant/state/u_m_s"]
    assert plant["/world/vehicle"] == 501 and plant["/world/path"] == 1
    assert plant["/plant/actuators/delta_s_deg"] == 500
    assert ap["/autopilot/cmd/delta_s_deg"] == 500 and ap["/autopilot/ref/depth_m"] == 500
    assert ap["/autopilot/events"] >= 1  # the failsafe event
    assert RrdReader(run / "plant.rrd").blueprints()  # the thesis layout

    _, s, crashed = run_processes(_short(load_scenario(SCEN / "smoke_10s.toml"), 5.0),
                                  "mavlink", "lockstep", tmp_path / "mav", progress=False,
                                  **QUIET)  # its capture is read, not its .rrd
    assert not crashed
    tlog = tmp_path / "mav" / "link.tlog"
    mavlogdump = Path(sys.executable).with_name("mavlogdump.py")
    out = subprocess.run([sys.executable, str(mavlogdump), "--types",
                          "HIL_ACTUATOR_CONTROLS,HIL_STATE_QUATERNION", str(tlog)],
                         capture_output=True, text=True, timeout=120)
    lines = out.stdout.splitlines()

    def ticks(kind: str) -> set[str]:  # tick 0 goes out again while the autopilot starts
        return {ln.split("time_usec : ")[1].split(",")[0] for ln in lines if kind in ln}

    assert len(ticks("HIL_ACTUATOR_CONTROLS")) == 500
    assert len(ticks("HIL_STATE_QUATERNION")) == 501  # with the end marker


def test_process_commands_have_help_and_reject_bad_input(tmp_path):
    for mod in ("hil.processes.plant", "hil.processes.autopilot"):
        h = subprocess.run([sys.executable, "-m", mod, "--help"], capture_output=True,
                           text=True, cwd=ROOT)
        assert h.returncode == 0 and "lockstep" in h.stdout
    bad = tmp_path / "bad.toml"
    bad.write_text((SCEN / "smoke_10s.toml").read_text().replace("rate_hz = 100",
                                                                 "rate_hz = fast"))
    for mod in ("hil.processes.plant", "hil.processes.autopilot"):
        r = subprocess.run([sys.executable, "-m", mod, "--scenario", str(bad), "--out",
                            str(tmp_path / "o"), "--link", "mavlink", "--mavlink-port", "1",
                            "--mavlink-peer-port", "2"], capture_output=True, text=True,
                           cwd=ROOT)
        assert r.returncode == 2 and "bad.toml" in r.stderr


def test_hil_view_names_every_recording(tmp_path):
    (tmp_path / "plant.rrd").write_bytes(b"x")
    (tmp_path / "autopilot.rrd").write_bytes(b"x")
    r = subprocess.run([sys.executable, "-m", "hil.cli", "view", str(tmp_path), "--dry-run"],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0
    assert "autopilot.rrd" in r.stdout and "plant.rrd" in r.stdout and "rerun" in r.stdout


def test_a_ground_station_sees_the_submarine(smoke, tmp_path):
    """--gcs-port: HEARTBEAT (MAV_TYPE_SUBMARINE), ATTITUDE, LOCAL_POSITION_NED,
    SCALED_PRESSURE, SERVO_OUTPUT_RAW, STATUSTEXT, read by pymavlink as a GCS would."""
    from pymavlink import mavutil

    from hil.transports.mavlink_udp import free_udp_ports

    (port,) = free_udp_ports(1)
    gcs = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect="common")
    try:
        _, s, crashed = run_processes(_short(smoke, 3.0), "mavlink", "lockstep", tmp_path,
                                      progress=False, extra_plant=NO_RERUN,
                                      extra_autopilot=["--gcs-port", str(port), *NO_RERUN])
        assert not crashed
        seen = {}
        while (m := gcs.recv_match(blocking=True, timeout=0.5)) is not None:
            seen.setdefault(m.get_type(), m)
    finally:
        gcs.close()
    assert seen["HEARTBEAT"].type == mavutil.mavlink.MAV_TYPE_SUBMARINE
    for t in ("ATTITUDE", "LOCAL_POSITION_NED", "SCALED_PRESSURE", "SERVO_OUTPUT_RAW",
              "STATUSTEXT"):
        assert t in seen, t
    assert "RUNNING" in seen["STATUSTEXT"].text


@TABLE_GROUP
@pytest.mark.parametrize("variant", ["c-double", "c-float", "c-fixed"])
def test_table_7_2_across_processes_with_each_c_build(variant, table, reference_sha, tmp_path):
    """The firmware's controllers fly the mission across processes and pass the same
    acceptance; the double build gives Python's trajectory bit for bit."""
    _, s, crashed = run_processes(table, "can-server", "lockstep", tmp_path, variant,
                                  progress=False, **QUIET)
    assert not crashed and s["implementation"] == variant
    assert s["acceptance"]["passed"], [c for c in s["acceptance"]["checks"] if not c["passed"]]
    if variant == "c-double":
        assert s["trajectory_sha256"] == reference_sha["can"]


@pytest.mark.serial  # wall-clock bounds: run after the parallel pass (make pytest)
def test_actuator_nodes_go_neutral_when_commands_stop(smoke, tmp_path):
    """Real time: the autopilot's commands stop at 2 s; after the command timeout the fin and
    thruster nodes drive to neutral and report TIMEOUT_NEUTRAL in their status frames."""
    sc = _short(smoke, 4.0)
    sc = replace(sc, acceptance_base=replace(sc.acceptance_base, depth_error_end_m=10.0,
                                             heading_error_end_deg=90.0, roll_end_deg=90.0,
                                             surge_error_end_m_s=2.0))
    tr, s, crashed = run_processes(sc, "can-server", "realtime", tmp_path, progress=False,
                                   faults=["off:ap_fincmd:from_s=2",
                                           "off:ap_thrustercmd:from_s=2"], **QUIET)
    assert not crashed
    pj = json.loads((tmp_path / "plant.json").read_text())
    assert pj["actuator_state"] == {"fin": 1, "thr": 1}  # TIMEOUT_NEUTRAL
    end = tr.gamma[-20:]
    assert np.all(np.abs(end[:, 2:]) < 1e-9)  # fins at neutral (servos slewed back)
    assert np.all(np.abs(end[:, 0]) < 0.2)  # thrust decayed toward zero through its lag
    before = tr.gamma[int(1.9 / tr.dt)]
    assert abs(before[0]) > 1.0  # it was pushing before the commands stopped
    out = subprocess.run([sys.executable, "-m", "cantools", "decode", "--single-line",
                          str(ROOT / "protocol" / "can" / "tork.dbc")],
                         stdin=open(tmp_path / "bus.log"), capture_output=True, text=True)
    fin = [ln for ln in out.stdout.splitlines() if "FIN_Status(" in ln]
    ok = [i for i, ln in enumerate(fin) if "State: OK" in ln]
    assert ok and "State: TIMEOUT_NEUTRAL" in fin[-1] and ok[-1] < len(fin) - 1
    # before the first command the node is at neutral too, and says so


def test_mavlink_faults_hit_only_the_message_they_name(smoke, tmp_path):
    """On MAVLink the status and the actuator feedback travel in datagrams of their own: losing
    every AP status costs the lockstep nothing (no retransmit) and leaves the trajectory that
    of the fault-free link; losing every fin feedback costs the lockstep nothing either, but
    the autopilot then flies without the fins' feedback (its anti-windup uses it): another
    trajectory."""
    sc = _short(smoke, 3.0)
    ref = build_summary(run_inproc(sc, make_quantizing_link("mavlink", sc)), sc,
                        "inproc")["trajectory_sha256"]
    for fault, same in (("drop:ap_status", True), ("drop:fin_feedback", False)):
        out = tmp_path / fault.split(":")[1]
        # the first re-ask and the lockstep timeout at 5 s (defaults 3 ms and 0.5 s): a
        # retransmit then means a missing answer, not a busy machine that held a process up
        _, s, crashed = run_processes(sc, "mavlink", "lockstep", out, progress=False,
                                      faults=[fault], extra_plant=["--lockstep-timeout-s", "5",
                                                                   "--lockstep-retry-s", "5",
                                                                   *NO_RERUN],
                                      extra_autopilot=NO_RERUN)
        assert not crashed
        pj = json.loads((out / "plant.json").read_text())
        aj = json.loads((out / "autopilot.json").read_text())
        assert pj["node"]["lockstep_timeouts"] == 0
        assert (pj["faults"] if fault.endswith("feedback") else aj["faults"])[fault] > 0
        assert (s["trajectory_sha256"] == ref) is same, fault


@pytest.mark.serial  # wall-clock bounds: run after the parallel pass (make pytest)
def test_realtime_at_150_hz_ends_on_the_plants_last_tick(smoke, tmp_path):
    """The CAN tick carries sim time in whole milliseconds (at 150 Hz the last tick reads
    1.993 s, not 1.99333 s): the autopilot ends on the tick number, not on a float compare."""
    sc = _short(smoke, 2.0)
    sc = replace(sc, autopilot=replace(sc.autopilot, rate_hz=150.0),
                 acceptance_base=replace(sc.acceptance_base, depth_error_end_m=5.0,
                                         heading_error_end_deg=90.0, roll_end_deg=10.0))
    t0 = time.monotonic()
    _, s, crashed = run_processes(sc, "can-server", "realtime", tmp_path, progress=False,
                                  **QUIET)
    wall = time.monotonic() - t0
    assert not crashed
    aj = json.loads((tmp_path / "autopilot.json").read_text())
    # exit 0: it saw the plant's last tick (else: exit 4 after its 20 s idle timeout)
    assert aj["exit_code"] == 0 and aj["ticks"] >= 290  # of 300 (it is on the bus first)
    assert wall < 20.0
