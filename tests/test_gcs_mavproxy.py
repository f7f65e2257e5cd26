"""MAVProxy, a real ground station, on the GCS endpoint, driven non-interactively through its
command line on a pipe: ``param fetch`` gets every parameter, ``param set`` changes a gain
that then shows in the flown trajectory (bit for bit the flight with that gain from the
start), ``wp load`` uploads Table 7.2 into a vehicle holding another mission and ``wp list``
reads it back, ``param help`` shows the metadata file's description and range, the modes
are shown under ArduSub's names, ``arm throttle`` starts the mission
(flown bit for bit as the TOML's with the set gain).

MAVProxy lives in a venv of its own, build/mavproxy-venv (``make mavproxy-venv``; the fixture
installs it once when absent, and skips when that fails, e.g. offline)."""

from __future__ import annotations

import os
import queue
import subprocess
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from gcs_sim import Sim, baseline

from autopilot.config import parameters
from autopilot.gcs import GcsConfig
from autopilot.gcs.mission import items_from_schedule, qgc_wpl
from autopilot.gcs.pdef import pdef_xml
from autopilot.gcs.settings import gcs_parameters
from autopilot.reference import Schedule, Segment
from hil.transports.mavlink_udp import free_udp_ports

ROOT = Path(__file__).resolve().parents[1]
VENV = ROOT / "build" / "mavproxy-venv"
MAVPROXY = VENV / "bin" / "mavproxy.py"
PINS = ("MAVProxy==1.8.75", "pymavlink==2.4.50")


@pytest.fixture(scope="module")
def mavproxy() -> Path:
    if not MAVPROXY.exists():
        try:
            subprocess.run([sys.executable, "-m", "venv", str(VENV)], check=True,
                           capture_output=True, timeout=120)
            subprocess.run([str(VENV / "bin" / "pip"), "install", "-q", *PINS], check=True,
                           capture_output=True, timeout=600)
        except (subprocess.SubprocessError, OSError) as exc:
            pytest.skip(f"MAVProxy not installable into {VENV} ({type(exc).__name__}; offline?)"
                        f": make mavproxy-venv")
    return MAVPROXY


class Console:
    """MAVProxy with its command line on a pipe; its output read line by line."""

    def __init__(self, exe: Path, port: int, home: Path) -> None:
        home.mkdir(parents=True, exist_ok=True)
        self.p = subprocess.Popen(
            [str(exe), f"--master=udpin:127.0.0.1:{port}", "--no-state", "--default-modules=",
             "--load-module=param,mode,arm,cmdlong,wp"], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=home,
            env=dict(os.environ, HOME=str(home)))
        self.lines: list[str] = []
        self.q: queue.Queue = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.p.stdout:
            self.q.put(line.rstrip("\n"))

    def send(self, cmd: str) -> None:
        self.p.stdin.write(cmd + "\n")
        self.p.stdin.flush()

    def expect(self, text: str, timeout: float = 20.0) -> str:
        end = time.monotonic() + timeout
        for line in self.lines:
            if text in line:
                self.lines.remove(line)
                return line
        while time.monotonic() < end:
            try:
                line = self.q.get(timeout=0.2)
            except queue.Empty:
                continue
            if text in line:
                return line
            self.lines.append(line)
        raise AssertionError(f"MAVProxy never printed {text!r}; last lines: {self.lines[-15:]}")

    def ask(self, cmd: str, text: str, timeout: float = 20.0) -> str:
        """``cmd`` again every second until MAVProxy prints ``text``."""
        end = time.monotonic() + timeout
        while True:
            self.send(cmd)
            try:
                return self.expect(text, 1.0)
            except AssertionError:
                if time.monotonic() > end:
                    raise

    def close(self) -> None:
        try:
            self.send("exit")
            self.p.wait(5)
        except (OSError, subprocess.TimeoutExpired):
            self.p.kill()
            self.p.wait(5)


def test_mavproxy_fetches_sets_names_modes_and_arms(mavproxy, tmp_path):
    (port,) = free_udp_ports(1)
    seconds = 8.0
    sim = Sim([f"udpout:127.0.0.1:{port}"], seconds, GcsConfig(arm_at_start=False),
              tick_s=0.002, start_when_armed=True, save=tmp_path / "gcs_params.toml")
    # the vehicle holds another mission; Table 7.2 comes by `wp load` (a QGC WPL file)
    v = sim.vehicle
    v.ap.schedule = v._mission = Schedule((Segment(0.0, 180.0, 0.5, 1.0, 0.0),))
    items, _ = items_from_schedule(sim.sc.schedule, v.home)
    (tmp_path / "table_7_2.txt").write_text(qgc_wpl(items))
    sim.start()
    con = Console(mavproxy, port, tmp_path / "home")
    try:
        con.expect("Detected vehicle 1:1")
        con.expect("Mode AUTO")
        con.send("param fetch")
        n = len(parameters()) + len(gcs_parameters())
        con.expect(f"Received {n} parameters", timeout=30.0)
        con.send("param show DEPTH_MU2")
        assert con.expect("DEPTH_MU2 ").split()[-1].startswith("1.2")
        (tmp_path / "tork.pdef.xml").write_text(pdef_xml())  # the metadata file
        con.send(f"param set_xml_filepath {tmp_path / 'tork.pdef.xml'}")
        con.send("param help DEPTH_MU1")
        con.expect("DEPTH_MU1: near law: pole of x1 = z - z_d")
        con.expect("Range : 0.01 10")
        con.send("param set DEPTH_MU2 2.0")
        con.ask("param show DEPTH_MU2", "DEPTH_MU2        2.0")
        con.send("param set DEPTH_MU2 99")  # out of range: refused, the old value back
        con.expect("AP: refused autopilot.depth_switched.mu2: must be in [")
        con.expect("Failed to set DEPTH_MU2 to 99 (invalid returned value 2.0)")
        con.send(f"wp load {tmp_path / 'table_7_2.txt'}")
        con.expect(f"Sent all {len(items)} waypoints")
        con.expect("Got MISSION_ACK: TYPE_MISSION: ACCEPTED")
        con.send("wp list")
        con.expect(f"Requesting {len(items)} waypoints")
        con.expect("19 1 0.0000000000 0.0000000000 1.000000 p1=40.0")  # the last segment
        assert v._mission == sim.sc.schedule
        con.send("mode MANUAL")
        con.expect("Mode MANUAL")
        con.send("mode ALT_HOLD")
        con.expect("Mode ALT_HOLD")
        con.send("mode AUTO")
        con.expect("Mode AUTO")
        con.send("mode GUIDED")  # a mode this vehicle does not fly
        con.expect("DO_SET_MODE: DENIED")
        con.send("arm throttle")
        con.expect("COMPONENT_ARM_DISARM: ACCEPTED")
        end = time.monotonic() + 30.0
        while len(sim.states) < sim.n and time.monotonic() < end:
            time.sleep(0.1)
    finally:
        con.close()
        sim.stop()
    assert sim.error is None
    flown = np.array(sim.states)
    sc = sim.sc
    cfg = replace(sc.autopilot, depth_switched=replace(sc.autopilot.depth_switched, mu2=2.0))
    assert np.array_equal(flown, baseline(seconds, cfg=cfg))  # the set gain, bit for bit
    assert not np.array_equal(flown, baseline(seconds))
    assert "mu2 = 2.0" in (tmp_path / "gcs_params.toml").read_text()


def test_mavproxy_shows_a_failsafe_as_a_mode_change(mavproxy, tmp_path):
    """A depth sensor that jumps in flight (80 m more from 1 s on, beyond what the vehicle can
    move in a tick): the autopilot's plausibility failsafe reaches MAVProxy as the mode
    SURFACE."""
    (port,) = free_udp_ports(1)
    sim = Sim([f"udpout:127.0.0.1:{port}"], 4.0, GcsConfig(arm_at_start=False),
              tick_s=0.002, start_when_armed=True)
    step = sim.vehicle.step_values

    def corrupted(t_s, state, *args, **kwargs):
        state = list(state)
        if t_s >= 1.0:
            state[2] += 80.0  # z, the depth sensor's state
        return step(t_s, state, *args, **kwargs)

    sim.vehicle.step_values = corrupted
    sim.start()
    con = Console(mavproxy, port, tmp_path / "home")
    try:
        con.expect("Detected vehicle 1:1")
        con.expect("Mode AUTO")
        con.send("arm throttle")
        con.expect("COMPONENT_ARM_DISARM: ACCEPTED")
        con.expect("Mode SURFACE", timeout=30.0)
    finally:
        con.close()
        sim.stop()
    assert sim.error is None
    assert sim.vehicle.failsafe_cause.name == "SENSOR_IMPLAUSIBLE"


def test_hil_run_realtime_with_mavproxy_attached(mavproxy, tmp_path):
    """The issue's "done when", on Table 7.2 cut to its first 20 s (the whole mission is 180 s
    of wall clock; cut, its acceptance fails by design: exit 1): ``hil run
    hil/scenarios/table_7_2.toml --gcs udpout:127.0.0.1:PORT --mode realtime`` with MAVProxy
    attached: the mode names (AUTO, armed), every parameter, the mission (``wp list``: Table
    7.2's items), the position (GLOBAL_POSITION_INT from the home), and the end of the
    mission as the final STATUSTEXT and heartbeat (DISARMED)."""
    from autopilot.gcs.mission import home_item
    from hil.run import run_command
    from hil.scenario import load_scenario

    text = (ROOT / "hil" / "scenarios" / "table_7_2.toml").read_text()
    assert "duration_s = 180.0" in text
    scen = tmp_path / "table_7_2.toml"
    scen.write_text(text.replace("duration_s = 180.0", "duration_s = 20.0"))
    (port,) = free_udp_ports(1)
    con = Console(mavproxy, port, tmp_path / "home")
    con.expect("Waiting for heartbeat", timeout=60.0)  # listening before the run sends
    rc: list[int] = []
    run = threading.Thread(target=lambda: rc.append(run_command(
        str(scen), "inproc", "realtime", out=str(tmp_path / "run"), plots=False,
        progress=False, gcs=[f"udpout:127.0.0.1:{port}"])), daemon=True)
    run.start()
    try:
        con.expect("Detected vehicle 1:1", timeout=60.0)
        con.send("param fetch")
        con.expect("Mode AUTO")
        con.expect("ARMED")
        con.expect(f"Received {len(parameters()) + len(gcs_parameters())} parameters")
        g = GcsConfig()
        items, _ = items_from_schedule(load_scenario(str(scen)).schedule,
                                       home_item(g.home_lat_deg, g.home_lon_deg, g.home_alt_m))
        con.send("wp list")
        con.expect(f"Requesting {len(items)} waypoints")
        con.expect("19 1 0.0000000000 0.0000000000 1.000000 p1=40.0")  # the last segment
        line = con.ask("status GLOBAL_POSITION_INT", "GLOBAL_POSITION_INT {")
        lat = int(line.split("lat : ")[1].split(",")[0])
        assert abs(lat - 409 * 10 ** 6) < 10 ** 4, line  # the home (40.9 N, 1e-7 deg) + < 100 m
        con.expect("AP: Mission complete", timeout=60.0)  # the final STATUSTEXT ...
        con.expect("DISARMED")  # ... and heartbeat
        run.join(30.0)
    finally:
        con.close()
    assert rc == [1]  # the acceptance of the cut mission (not a crash: that is 3)
