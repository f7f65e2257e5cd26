"""The GCS endpoint inside the autopilot process (``autopilot --gcs URL``), across processes in
lockstep: a pymavlink GCS fetches every parameter while the mission flies, the flight is the
same trajectory bit for bit as without a GCS, the sensor failsafe reaches the GCS as mode
SURFACE with its cause, and the last heartbeat says the run is over."""

from __future__ import annotations

import threading
from dataclasses import replace
from pathlib import Path

from pymavlink import mavutil
from pymavlink.dialects.v20 import common as common_v20

from autopilot.config import parameters
from autopilot.gcs.settings import gcs_parameters
from hil.orchestrate import run_processes
from hil.scenario import load_scenario
from hil.transports.mavlink_udp import free_udp_ports
from protocol.generated import mavlink_tork as M

SCEN = Path(__file__).resolve().parents[1] / "hil" / "scenarios"
#: no .rrd timelines for the runs across processes: nothing here reads them, and loading rerun
#: is about half of a short run's CPU (the npz and json records are all written)
NO_RERUN = ["--no-rerun"]


def _short(seconds: float):
    sc = load_scenario(SCEN / "smoke_10s.toml")
    seg = replace(sc.schedule.segments[0], t1_s=seconds)
    return replace(sc, duration_s=seconds, schedule=replace(sc.schedule, segments=(seg,)))


class Listener(threading.Thread):
    """A GCS on udpin: asks for the parameter list at the first heartbeat, keeps everything."""

    def __init__(self, port: int) -> None:
        super().__init__(daemon=True)
        self.c = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect="common",
                                            source_system=255)
        # MAVLink 2 whatever MAVLINK20 says (mavutil's default is MAVLink 1, which cannot sign:
        # the signing test passed only after another test had set MAVLINK20)
        self.c.mav = common_v20.MAVLink(self.c, srcSystem=255)
        self.c.mav.robust_parsing = True
        self.msgs: list = []
        self.stop = threading.Event()

    def run(self) -> None:
        asked = False
        while not self.stop.is_set():
            m = self.c.recv_match(blocking=True, timeout=0.1)
            if m is None:
                continue
            self.msgs.append(m)
            if m.get_type() == "HEARTBEAT" and not asked:
                asked = True
                self.c.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                self.c.mav.param_request_list_send(1, 1)

    def of(self, kind: str) -> list:
        return [m for m in self.msgs if m.get_type() == kind]


def _fly(sc, out: Path, mode: str, may_crash: bool = False, extra=(), **kw):
    (port,) = free_udp_ports(1)
    gcs = Listener(port)
    gcs.start()
    try:
        _, s, crashed = run_processes(sc, "mavlink", mode, out, progress=False,
                                      extra_plant=NO_RERUN,
                                      extra_autopilot=["--gcs", f"udpout:127.0.0.1:{port}",
                                                       *extra, *NO_RERUN], **kw)
    finally:
        gcs.stop.set()
        gcs.join(5)
        gcs.c.close()
    assert may_crash or not crashed
    return s, gcs


def test_lockstep_with_a_gcs_is_bit_for_bit_the_run_without(tmp_path):
    sc = _short(4.0)
    _, s0, crashed = run_processes(sc, "mavlink", "lockstep", tmp_path / "plain",
                                   progress=False, extra_plant=NO_RERUN,
                                   extra_autopilot=NO_RERUN)
    s1, gcs = _fly(sc, tmp_path / "gcs", "lockstep")
    assert not crashed and s1["trajectory_sha256"] == s0["trajectory_sha256"]
    hbs = gcs.of("HEARTBEAT")
    assert hbs[0].autopilot == M.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert mavutil.mode_string_v10(hbs[0]) == "AUTO"


def test_realtime_a_gcs_fetches_every_parameter_and_sees_the_end(tmp_path):
    s, gcs = _fly(_short(3.0), tmp_path, "realtime")
    ids = {m.param_id for m in gcs.of("PARAM_VALUE")}
    assert len(ids) == len(parameters()) + len(gcs_parameters())
    hbs = gcs.of("HEARTBEAT")
    assert mavutil.mode_string_v10(hbs[0]) == "AUTO" and hbs[0].base_mode & 128
    assert hbs[-1].system_status == M.MAV_STATE_POWEROFF  # the final state, then silence
    assert "Mission complete" in [m.text for m in gcs.of("STATUSTEXT")]
    assert gcs.of("GLOBAL_POSITION_INT") and gcs.of("SYS_STATUS") and gcs.of("VFR_HUD")


def test_sensor_failsafe_reaches_the_gcs(tmp_path):
    # real time (in lockstep a lost frame is waited for, not failed safe); the autopilot then
    # ends by its idle timeout (the plant stops first), which is not what is tested here
    _, gcs = _fly(_short(3.0), tmp_path, "realtime", may_crash=True,
                  faults=["off:nav_depth:from_s=1.5"], extra=["--idle-timeout-s", "1.5"])
    texts = [m.text for m in gcs.of("STATUSTEXT")]
    assert any(t.startswith("Failsafe: SENSOR_") for t in texts), texts
    modes = [mavutil.mode_string_v10(m) for m in gcs.of("HEARTBEAT")]
    assert "SURFACE" in modes and modes[0] == "AUTO"
    crit = [m for m in gcs.of("HEARTBEAT") if m.system_status == M.MAV_STATE_CRITICAL]
    assert crit and all(m.custom_mode == 9 for m in crit)


def test_hil_run_inproc_with_a_gcs(tmp_path):
    import json

    from hil.run import run_command

    scen = str(SCEN / "smoke_10s.toml")
    assert run_command(scen, "inproc", out=str(tmp_path / "plain"), plots=False,
                       progress=False) == 0
    (port,) = free_udp_ports(1)
    gcs = Listener(port)
    gcs.start()
    try:
        rc = run_command(scen, "inproc", out=str(tmp_path / "gcs"), plots=False,
                         progress=False, gcs=[f"udpout:127.0.0.1:{port}"])
    finally:
        gcs.stop.set()
        gcs.join(5)
        gcs.c.close()
    assert rc == 0
    sha = [json.loads((tmp_path / d / "summary.json").read_text())["trajectory_sha256"]
           for d in ("plain", "gcs")]
    assert sha[0] == sha[1]
    hbs = gcs.of("HEARTBEAT")
    assert mavutil.mode_string_v10(hbs[0]) == "AUTO"
    assert hbs[-1].system_status == M.MAV_STATE_POWEROFF
    assert "[gcs]" in (tmp_path / "gcs" / "gcs_params.toml").read_text()
    assert run_command(scen, "inproc", out=str(tmp_path / "bad"), plots=False,
                       progress=False, gcs=["tcp:1.2.3.4:5"]) == 2


def test_hil_run_cli_passes_gcs_to_the_autopilot_process(tmp_path):
    import json

    from hil.cli import main

    (port,) = free_udp_ports(1)
    gcs = Listener(port)
    gcs.start()
    url = f"udpout:127.0.0.1:{port}"
    try:  # the command line's entry in this process (a process of its own adds its start)
        rc = main(["run", str(SCEN / "smoke_10s.toml"), "--transport", "mavlink",
                   "--out", str(tmp_path), "--no-plots", "--no-progress", "--no-rerun",
                   "--gcs", url])
    finally:
        gcs.stop.set()
        gcs.join(5)
        gcs.c.close()
    assert rc == 0, (tmp_path / "autopilot.stderr.log").read_text()[-2000:]
    info = json.loads((tmp_path / "autopilot.json").read_text())
    assert info["gcs"]["urls"] == [url]
    assert mavutil.mode_string_v10(gcs.of("HEARTBEAT")[0]) == "AUTO"


def test_hil_run_gcs_key_signs_the_link(tmp_path):
    """``hil run --gcs-key FILE``: in process the endpoint signs with the key in FILE (every
    heartbeat signed); across processes the autopilot gets ``--gcs-key``; without --gcs the
    option is refused."""
    from hil.cli import build_parser
    from hil.gcs import process_args
    from hil.run import run_command

    key = bytes(range(7, 39))
    key_file = tmp_path / "gcs.key"
    key_file.write_text(key.hex() + "\n")
    scen = str(SCEN / "smoke_10s.toml")
    (port,) = free_udp_ports(1)
    gcs = Listener(port)
    gcs.c.setup_signing(key, sign_outgoing=True, link_id=3)
    gcs.start()
    try:
        rc = run_command(scen, "inproc", out=str(tmp_path / "signed"), plots=False,
                         progress=False, gcs=[f"udpout:127.0.0.1:{port}"],
                         gcs_key=str(key_file))
    finally:
        gcs.stop.set()
        gcs.join(5)
        gcs.c.close()
    assert rc == 0
    hbs = gcs.of("HEARTBEAT")
    assert hbs and all(m.get_signed() for m in hbs)
    assert len(gcs.of("PARAM_VALUE")) == len(parameters()) + len(gcs_parameters())  # answered
    args = build_parser().parse_args(["run", scen, "--gcs", "udpout:127.0.0.1:14550",
                                      "--gcs-key", str(key_file)])
    assert args.gcs_key == str(key_file)
    extra = process_args(args.gcs, load_scenario(scen), scen, tmp_path / "p", args.gcs_key)
    assert extra[-2:] == ["--gcs-key", str(key_file.resolve())]
    assert run_command(scen, "inproc", out=str(tmp_path / "nogcs"), plots=False,
                       progress=False, gcs_key=str(key_file)) == 2
