"""A lockstep run across processes started by a ground station (issue 9, "done when"): ``hil
run`` over the MAVLink HIL link with ``--gcs``, the scenario's ``[gcs]`` saying "wait for an
arm" (GCS_ARM_START false, GCS_ARM_WAIT 15 s: the first tick is held, the plant waiting for
its answer); a pymavlink GCS clears the mission (an arm is then refused: no mission), uploads
smoke_10s's schedule through the mission protocol, sets AUTO and arms. The run passes its
acceptance and its trajectory hash equals the TOML run's, bit for bit."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

from pymavlink import mavutil

from autopilot.gcs.mission import home_item, items_from_schedule
from hil.run import run_command
from hil.scenario import load_scenario
from hil.transports.mavlink_udp import free_udp_ports
from protocol.generated import mavlink_tork as M

SCEN = Path(__file__).resolve().parents[1] / "hil" / "scenarios" / "smoke_10s.toml"


class MissionGcs(threading.Thread):
    """Clears, tries to arm, uploads ``items``, sets AUTO, arms; keeps what it receives."""

    def __init__(self, port: int, items) -> None:
        super().__init__(daemon=True)
        self.c = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect="common",
                                            source_system=255)
        self.items = items
        self.msgs: list = []
        self.stop = threading.Event()
        self.error: BaseException | None = None

    def _wait(self, kinds, cond=lambda m: True, timeout_s: float = 10.0):
        end = time.monotonic() + timeout_s
        while time.monotonic() < end and not self.stop.is_set():
            m = self.c.recv_match(blocking=True, timeout=0.1)
            if m is None:
                continue
            self.msgs.append(m)
            if m.get_type() in kinds and cond(m):
                return m
        raise TimeoutError(kinds)

    def _command(self, cmd: int, *p: float):
        self.c.mav.command_long_send(1, 1, cmd, 0, *p, *([0.0] * (7 - len(p))))
        return self._wait(("COMMAND_ACK",), lambda m: m.command == cmd)

    def run(self) -> None:
        try:
            self._wait(("HEARTBEAT",))
            self.c.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            self.c.mav.mission_clear_all_send(1, 1, 0)
            self.cleared = self._wait(("MISSION_ACK",)).type
            self.arm_before = self._command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result
            self.c.mav.mission_count_send(1, 1, len(self.items), 0)
            while (m := self._wait(("MISSION_REQUEST_INT", "MISSION_ACK"))
                   ).get_type() == "MISSION_REQUEST_INT":
                it = self.items[m.seq]
                self.c.mav.mission_item_int_send(1, 1, m.seq, it.frame, it.command, 0, 1,
                                                 it.param1, it.param2, it.param3, it.param4,
                                                 it.x, it.y, it.z, 0)
            self.uploaded = m.type
            self.mode = self._command(M.MAV_CMD_DO_SET_MODE, 1, 3).result  # AUTO
            self.arm = self._command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result
            while not self.stop.is_set():
                m = self.c.recv_match(blocking=True, timeout=0.1)
                if m is not None:
                    self.msgs.append(m)
        except BaseException as exc:  # reported by the test
            self.error = exc

    def of(self, kind: str) -> list:
        return [m for m in self.msgs if m.get_type() == kind]


def test_lockstep_run_started_by_an_uploaded_mission_equals_the_toml_run(tmp_path):
    """Both runs without .rrd timelines (``rerun=False``, ``--no-rerun``): nothing here reads
    them, and loading rerun is a second or two of CPU in each process."""
    plain = tmp_path / "plain"
    assert run_command(str(SCEN), "mavlink", "lockstep", out=str(plain), plots=False,
                       progress=False, rerun=False) == 0
    scen = tmp_path / "smoke_10s.toml"  # the same scenario, waiting for a GCS to arm it
    scen.write_text(SCEN.read_text() + "\n[gcs]\narm_at_start = false\narm_wait_s = 15.0\n")
    items, _ = items_from_schedule(load_scenario(SCEN).schedule, home_item(40.9, 29.1, 0.0))
    (port,) = free_udp_ports(1)
    gcs = MissionGcs(port, items)
    gcs.start()
    try:
        rc = run_command(str(scen), "mavlink", "lockstep", out=str(tmp_path / "gcs"),
                         plots=False, progress=False, gcs=[f"udpout:127.0.0.1:{port}"],
                         rerun=False)
    finally:
        gcs.stop.set()
        gcs.join(5)
        gcs.c.close()
    assert gcs.error is None, gcs.error
    assert gcs.cleared == M.MAV_MISSION_ACCEPTED
    assert gcs.arm_before == M.MAV_RESULT_DENIED  # no mission: the upload is what flies
    assert gcs.uploaded == M.MAV_MISSION_ACCEPTED
    assert (gcs.mode, gcs.arm) == (M.MAV_RESULT_ACCEPTED, M.MAV_RESULT_ACCEPTED)
    assert rc == 0
    s0, s1 = (json.loads((d / "summary.json").read_text()) for d in (plain, tmp_path / "gcs"))
    assert s1["acceptance"]["passed"]
    assert s1["trajectory_sha256"] == s0["trajectory_sha256"]
    info = json.loads((tmp_path / "gcs" / "autopilot.json").read_text())
    assert info["gcs"]["arm_waits"] == 1
    assert "PreArm: no mission" in [m.text for m in gcs.of("STATUSTEXT")]
