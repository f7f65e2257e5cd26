"""Waypoint missions with the C controllers (issue 9 item 4): the C autopilot takes the LOS
guidance's heading and depth per tick through ap_set_reference (firmware_c/src/ap_autopilot.h,
``CAutopilot.schedule``), so the 30 m square of tests/test_gcs_waypoints.py, uploaded through
the mission protocol, flies on c-double exactly as on the Python controllers (bit for bit:
the mirrors are), and on c-float and c-fixed reaches each corner within WP_RADIUS at its
depth."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_gcs_mission import upload
from test_gcs_protocol import SCENARIO, Gcs, fly, replies
from test_gcs_waypoints import SPEED, wp

from autopilot.core import Autopilot
from autopilot.gcs import GcsConfig, GcsSession, ParamServer, Vehicle
from autopilot.gcs.mission import home_item
from autopilot.reference import Schedule, Segment
from hil.cbinding import CAutopilot
from hil.scenario import load_scenario
from protocol.generated import mavlink_tork as M

SIDE, DEPTH = 30.0, 5.0
CORNERS = [(SIDE, 0.0), (SIDE, SIDE), (0.0, SIDE), (0.0, 0.0)]


def _session(controllers: str):
    """Table 7.2's vehicle, disarmed, with the py or a C autopilot, and a GCS for it."""
    sc = load_scenario(SCENARIO)
    ap = (Autopilot(sc.autopilot, sc.schedule) if controllers == "py"
          else CAutopilot(sc.autopilot, sc.schedule, controllers))
    v = Vehicle(ap, GcsConfig(arm_at_start=False))
    return sc, v, GcsSession(v, ParamServer(sc.autopilot, v.gcs)), Gcs()


def fly_square(controllers: str):
    sc, v, s, g = _session(controllers)
    items = [home_item(40.9, 29.1, 0.0), SPEED] + [wp(x, y, DEPTH) for x, y in CORNERS]
    got = upload(s, g, items)
    assert got[-1].get_type() == "MISSION_ACK" and got[-1].type == M.MAV_MISSION_ACCEPTED, got
    arm = g(g.mav.command_long_encode(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0,
                                      0, 0))
    assert replies(s.handle(arm, 0.0))[0].result == M.MAV_RESULT_ACCEPTED
    reached = []

    def each(k, t):
        reached.extend((m.seq, v.last_state) for m in s.poll(t)
                       if m.get_type() == "MISSION_ITEM_REACHED")

    # until the last corner's MISSION_ITEM_REACHED (at most 100 s): the flight after it is
    # the vehicle holding there, which no test here looks at
    traj = fly(sc, v, s, 100.0, each, until=lambda: len(reached) == len(CORNERS))
    return v, reached, traj


@pytest.fixture(scope="module")
def python_square():
    return fly_square("py")


def test_c_double_flies_the_square_bit_for_bit_as_the_python_controllers(python_square):
    v_py, reached_py, traj_py = python_square
    v, reached, traj = fly_square("c-double")
    assert [seq for seq, _ in reached] == [seq for seq, _ in reached_py] == [2, 3, 4, 5]
    assert v.waypoints.done and v_py.waypoints.done
    assert np.array_equal(traj, traj_py)  # every state of every tick, the same bits


@pytest.mark.parametrize("controllers", ["c-float", "c-fixed"])
def test_c_float_and_c_fixed_reach_each_corner_within_the_radius(controllers):
    v, reached, _ = fly_square(controllers)
    assert [seq for seq, _ in reached] == [2, 3, 4, 5]
    for (seq, st), (x, y) in zip(reached, CORNERS):
        assert math.hypot(st[0] - x, st[1] - y) <= v.gcs.wp_radius_m, (controllers, seq, st)
        assert abs(st[2] - DEPTH) < 0.3, (controllers, seq, st[:3])


def test_the_c_autopilot_takes_its_built_schedule_or_one_set_point():
    sc = load_scenario(SCENARIO)
    ap = CAutopilot(sc.autopilot, sc.schedule, "c-double")
    ap.schedule = Schedule((Segment(-1e9, 1e9, 1.2, 7.0, 0.5),))
    assert ap.state.has_reference and ap.state.reference.depth_d == 7.0
    st = [0.0] * 12
    st[6] = 1.5
    ap.step_values(0.0, st)
    assert (ap.telemetry.depth_ref, ap.telemetry.psi_ref) == (7.0, 0.5)
    ap.schedule = sc.schedule  # the built one: the schedule's reference again
    assert not ap.state.has_reference
    with pytest.raises(ValueError, match="one-segment"):
        ap.schedule = Schedule((Segment(0.0, 1.0, 1.0, 1.0, 0.0),
                                Segment(1.0, 2.0, 1.0, 1.0, 0.0)))
    assert not ap.lib.ap_set_reference(ap.state, math.nan, 1.0, 0.0)


def test_an_autopilot_without_set_point_input_refuses_a_waypoint_mission():
    """An autopilot without ``takes_set_points`` cannot take the guidance's set point per
    tick: the upload is refused with a STATUSTEXT, not flown wrong (the PIL target takes it:
    tests/test_gcs_pil.py)."""
    sc = load_scenario(SCENARIO)

    class Fixed:  # an autopilot whose schedule is its own
        def __init__(self):
            self.inner = Autopilot(sc.autopilot, sc.schedule)

        def __getattr__(self, name):
            return getattr(self.inner, name)

    v = Vehicle(Fixed(), GcsConfig(arm_at_start=False))
    s = GcsSession(v, ParamServer(sc.autopilot, v.gcs))
    got = upload(s, Gcs(), [home_item(40.9, 29.1, 0.0), SPEED, wp(SIDE, 0.0, DEPTH)])
    assert [m.type for m in got if m.get_type() == "MISSION_ACK"] == [M.MAV_MISSION_UNSUPPORTED]
    texts = [m.text for m in got if m.get_type() == "STATUSTEXT"]
    assert texts and "no set point input" in texts[0], texts
    assert v.waypoints is None


def test_do_change_speed_on_a_c_build_in_a_waypoint_mission_only():
    """A C build's schedule mission is in its params (DO_CHANGE_SPEED: UNSUPPORTED, saying
    why); in a waypoint mission the set point is per tick, so the speed changes, bit for bit
    as on the Python controllers."""
    def run(controllers: str):
        sc, v, s, g = _session(controllers)
        speed = g(g.mav.command_long_encode(1, 1, M.MAV_CMD_DO_CHANGE_SPEED, 0, 0, 1.0, -1, 0,
                                            0, 0, 0))
        before = s.handle(speed, 0.0)
        assert upload(s, g, [home_item(40.9, 29.1, 0.0), SPEED, wp(60.0, 0.0, 2.0)]
                      )[-1].type == M.MAV_MISSION_ACCEPTED
        arm = g(g.mav.command_long_encode(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0,
                                          0, 0, 0))
        assert replies(s.handle(arm, 0.0))[0].result == M.MAV_RESULT_ACCEPTED
        acks = []
        traj = fly(sc, v, s, 20.0, lambda k, t: acks.extend(s.handle(speed, t)) if k == 1000
                   else None)
        return before, acks, v, traj

    before, acks, v, traj = run("c-double")
    assert replies(before)[0].result == M.MAV_RESULT_UNSUPPORTED
    assert replies(before)[1].text == "speed: a waypoint mission on this build"
    assert replies(acks)[0].result == M.MAV_RESULT_ACCEPTED
    assert v.ap.telemetry.u_ref == 1.0 and abs(traj[-1][6] - 1.0) < 0.05  # u, from 1.54 m/s
    _, acks_py, _, traj_py = run("py")
    assert replies(acks_py)[0].result == M.MAV_RESULT_ACCEPTED
    assert np.array_equal(traj, traj_py)


def test_a_c_build_takes_a_mission_only_disarmed():
    """A schedule mission builds a C autopilot anew (its controller states restart): an upload
    while armed is refused with MAV_MISSION_DENIED, the mission flown unchanged."""
    sc = load_scenario(SCENARIO)
    ap = CAutopilot(sc.autopilot, sc.schedule, "c-double")
    v = Vehicle(ap, GcsConfig())  # armed at start
    s = GcsSession(v, ParamServer(sc.autopilot, v.gcs))
    g = Gcs()
    got = replies(s.handle(g(g.mav.mission_count_encode(1, 1, 3, 0)), 0.0))
    assert [m.type for m in got] == [M.MAV_MISSION_DENIED]
    assert v.ap is ap and v._mission == sc.schedule
    s.handle(g(g.mav.command_long_encode(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 0, 0, 0,
                                         0, 0, 0)), 0.1)
    got = upload(s, g, [home_item(40.9, 29.1, 0.0), SPEED, wp(SIDE, 0.0, DEPTH)])
    assert got[-1].type == M.MAV_MISSION_ACCEPTED and v.waypoints is not None
