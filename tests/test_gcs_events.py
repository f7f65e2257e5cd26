"""Ground-station events on the run's timeline at the right tick (issue 9; autopilot/gcs/vehicle.py,
"Events"): a command at the tick of the first step it acts on, a report (an item reached, a
failsafe STATUSTEXT) at the tick of the step it reports on. Checked against what was flown:
in pure code against the states, across processes (``hil run --mode realtime --gcs``, a GCS
switching ALT_HOLD and back to AUTO while the run goes) against ``autopilot.npz``'s
references and the ``/autopilot/events`` text log of ``autopilot.rrd``, in process
(``--transport inproc --mode realtime``) against ``trajectory.npz`` and ``gcs_events.json``."""

from __future__ import annotations

import json
import math
import threading
from pathlib import Path

import numpy as np
import pytest
from pymavlink import mavutil
from test_gcs_mission import upload
from test_gcs_protocol import SCENARIO, Gcs, fly, replies
from test_gcs_waypoints import SPEED, wp

from autopilot.core import Autopilot, FailsafeCause
from autopilot.gcs import FlightMode, GcsConfig, GcsSession, ParamServer, Vehicle
from autopilot.gcs.mission import home_item
from hil.run import run_command
from hil.scenario import load_scenario
from hil.transports.mavlink_udp import free_udp_ports
from protocol.generated import mavlink_tork as M

SMOKE = Path(__file__).resolve().parents[1] / "hil" / "scenarios" / "smoke_10s.toml"
POINTS = [(20.0, 0.0), (20.0, 20.0)]


def test_items_reached_are_at_the_tick_of_the_step_that_reached_them():
    sc = load_scenario(SCENARIO)
    v = Vehicle(Autopilot(sc.autopilot, sc.schedule), GcsConfig(arm_at_start=False))
    s = GcsSession(v, ParamServer(sc.autopilot, v.gcs))
    g = Gcs()
    items = [home_item(40.9, 29.1, 0.0), SPEED] + [wp(x, y, 3.0) for x, y in POINTS]
    assert upload(s, g, items)[-1].type == M.MAV_MISSION_ACCEPTED
    arm = g(g.mav.command_long_encode(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0,
                                      0))
    assert replies(s.handle(arm, 0.0))[0].result == M.MAV_RESULT_ACCEPTED
    traj = fly(sc, v, s, 40.0, lambda k, t: s.poll(t))
    evs = v.close_events()
    assert [(e["event"], e["tick"]) for e in evs[:2]] == [("mission uploaded", 0), ("armed", 0)]
    reached = [e for e in evs if e["event"] == "mission item reached"]
    assert [e["seq"] for e in reached] == [2, 3]

    def dist(k, point):  # the position the step of tick k saw (fly: traj[k - 1])
        return math.hypot(traj[k - 1][0] - point[0], traj[k - 1][1] - point[1])

    for e, point in zip(reached, POINTS):
        k = e["tick"]  # the step of tick k was the first inside the radius
        assert e["t_s"] == k / sc.autopilot.rate_hz
        assert dist(k, point) <= v.gcs.wp_radius_m < dist(k - 1, point), (k, traj[k - 1][:2])
    assert all(e.get("flown", True) for e in evs)


def _stepped(v, s, ticks: range, dt: float, at=None):
    """Steps of ``ticks`` on a still vehicle at the surface, a poll before each (``at(k)``
    first: what happens between steps)."""
    st = [0.0] * 12
    for k in ticks:
        if at is not None:
            at(k)
        s.poll(k * dt)
        v.step_values(k * dt, list(st))


def test_the_failsafe_text_is_at_the_tick_of_the_first_step_that_flew_it():
    sc = load_scenario(SCENARIO)
    dt = 1.0 / sc.autopilot.rate_hz
    for where in ("in a step", "between steps"):
        v = Vehicle(Autopilot(sc.autopilot, sc.schedule), GcsConfig())
        s = GcsSession(v, ParamServer(sc.autopilot, v.gcs))
        _stepped(v, s, range(10), dt)
        if where == "in a step":  # the plausibility screen: a depth jump of 80 m, in step 10
            v.step_values(10 * dt, [0.0, 0.0, 80.0] + [0.0] * 9)
            cause = "SENSOR_IMPLAUSIBLE"
        else:  # as the pilot's sensor timeout: before step 10, which flies the safe setting
            v.enter_failsafe(FailsafeCause.SENSOR_TIMEOUT)
            cause = "SENSOR_TIMEOUT"
        _stepped(v, s, range(10 + (where == "in a step"), 13), dt)
        (fs,) = [e for e in v.close_events() if e["event"] == "statustext"]
        assert (fs["text"], fs["tick"], fs["severity"]) == (f"Failsafe: {cause}", 10,
                                                            "CRITICAL"), where


def test_a_command_after_the_last_step_is_marked_not_flown():
    sc = load_scenario(SCENARIO)
    v = Vehicle(Autopilot(sc.autopilot, sc.schedule), GcsConfig())
    s = GcsSession(v, ParamServer(sc.autopilot, v.gcs))
    fly(sc, v, s, 0.05)
    g = Gcs()
    s.handle(g(g.mav.set_mode_encode(1, 1, int(FlightMode.ALT_HOLD))), 1.0)
    (ev,) = v.close_events()
    assert (ev["mode"], ev["tick"], ev["flown"]) == ("ALT_HOLD", 5, False)


class ModeGcs(threading.Thread):
    """ALT_HOLD at the 3rd GLOBAL_POSITION_INT after the first heartbeat, AUTO 10 later."""

    def __init__(self, port: int) -> None:
        super().__init__(daemon=True)
        self.c = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect="common",
                                            source_system=255)
        self.stop = threading.Event()
        self.sent: list[int] = []

    def run(self) -> None:
        n = None
        while not self.stop.is_set():
            m = self.c.recv_match(blocking=True, timeout=0.1)
            if m is None:
                continue
            if m.get_type() == "HEARTBEAT" and n is None:
                self.c.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                n = 0
            elif m.get_type() == "GLOBAL_POSITION_INT" and n is not None:
                n += 1
                if n in (3, 13):
                    mode = FlightMode.ALT_HOLD if n == 3 else FlightMode.AUTO
                    self.c.mav.set_mode_send(1, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, int(mode))
                    self.sent.append(int(mode))
                    self.c.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)


def _rrd_events(path: Path) -> list[tuple[int, str]]:
    """(tick, text) of every ``/autopilot/events`` row of an .rrd."""
    from rerun.chunk import RrdReader

    out = []
    for ch in RrdReader(path).stream().to_chunks():
        if ch.entity_path == "/autopilot/events":
            rb = ch.to_record_batch()
            for t, texts in zip(rb.column("tick").to_pylist(),
                                rb.column("TextLog:text").to_pylist()):
                out.extend((int(t), x) for x in texts)
    return out


@pytest.mark.parametrize("transport", ["mavlink", "inproc"])
def test_a_run_has_its_mode_events_at_the_ticks_the_references_change(tmp_path, transport):
    """Across processes (autopilot.json, autopilot.npz, autopilot.rrd) and in process, paced
    to the wall clock (gcs_events.json, trajectory.npz: row k is tick k)."""
    (port,) = free_udp_ports(1)
    gcs = ModeGcs(port)
    gcs.start()
    try:
        rc = run_command(str(SMOKE), transport, "realtime", out=str(tmp_path), plots=False,
                         progress=False, gcs=[f"udpout:127.0.0.1:{port}"])
    finally:
        gcs.stop.set()
        gcs.join(5)
        gcs.c.close()
    assert rc in (0, 1), rc  # ALT_HOLD is not the mission: its acceptance may fail
    assert gcs.sent == [int(FlightMode.ALT_HOLD), int(FlightMode.AUTO)], gcs.sent
    if transport == "inproc":
        events = json.loads((tmp_path / "gcs_events.json").read_text())
        arr = np.load(tmp_path / "trajectory.npz")
        ref, state, t = arr["ref"], arr["state"], arr["t"]
        ticks = np.arange(len(ref))
    else:
        events = json.loads((tmp_path / "autopilot.json").read_text())["events"]
        arr = np.load(tmp_path / "autopilot.npz")
        ticks, ref, state, t = arr["tick"], arr["ref"], arr["state"], arr["t"]
    modes = [e for e in events if e["event"] == "mode"]
    assert [e["mode"] for e in modes] == ["ALT_HOLD", "AUTO"]
    seg = load_scenario(str(SMOKE)).schedule.segments[0]
    hold_k, auto_k = modes[0]["tick"], modes[1]["tick"]
    assert 0 < hold_k < auto_k < ticks[-1]
    i, j = int(np.argmax(ticks == hold_k)), int(np.argmax(ticks == auto_k))
    assert ticks[i] == hold_k and ticks[j] == auto_k  # steps ran at those ticks
    assert modes[0]["t_s"] == t[i] and modes[1]["t_s"] == t[j]
    # before the hold the mission's reference; from its tick on the depth and heading of the
    # step before (in process: the plant's state of the tick before, whose heading the
    # sensor wraps: an ulp off)
    assert ref[i - 1, 1] == seg.depth_m and ref[i - 1, 2] == seg.heading_rad
    assert ref[i, 1] == state[i - 1, 2]
    assert ref[i, 2] == (state[i - 1, 5] if transport != "inproc" else
                         pytest.approx(state[i - 1, 5], abs=1e-12))
    assert np.all(ref[i:j, 1] == ref[i, 1])
    assert ref[j, 1] == seg.depth_m and ref[j, 2] == seg.heading_rad  # AUTO from its tick
    if transport != "inproc":
        on_timeline = [(k, json.loads(x)) for k, x in _rrd_events(tmp_path / "autopilot.rrd")]
        assert [(k, e["mode"]) for k, e in on_timeline if e.get("event") == "mode"] == [
            (hold_k, "ALT_HOLD"), (auto_k, "AUTO")]
