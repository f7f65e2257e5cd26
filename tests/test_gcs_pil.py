"""Ground-station set points on the PIL target (issue 9 items 2 and 4, on the firmware image of
issue 10): the PIL frames carry the set point (SET_REFERENCE: u_d, depth_d, psi_d in the
state slots; CLEAR_REFERENCE; hil/pil/frame.py), so a waypoint mission uploaded through the
mission protocol and ALT_HOLD fly on pil-fixed and pil-float as on the C builds. pil-fixed is
the c-fixed library on the Cortex-M4, so its flight is c-fixed's bit for bit; pil-float
reaches each waypoint within WP_RADIUS at its depth. QEMU runs each tick (~1-2 ms), so the
mission is short: two legs of 20 m at 3 m depth."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_gcs_mission import upload
from test_gcs_protocol import SCENARIO, Gcs, fly, replies
from test_gcs_waypoints import SPEED, wp

from autopilot.gcs import FlightMode, GcsConfig, GcsSession, ParamServer, Vehicle
from autopilot.gcs.mission import home_item
from hil.cbinding import CAutopilot
from hil.pil import target as pt
from hil.scenario import load_scenario
from protocol.generated import mavlink_tork as M

pytestmark = pytest.mark.skipif(pt.tool_reason() is not None, reason=str(pt.tool_reason()))

DEPTH = 3.0
POINTS = [(20.0, 0.0), (20.0, 20.0)]
SECONDS = 45.0


def make(controllers: str):
    sc = load_scenario(SCENARIO)
    if controllers.startswith("pil-"):
        from hil.pil.autopilot import PilAutopilot

        ap = PilAutopilot(sc.autopilot, sc.schedule, controllers)
    else:
        ap = CAutopilot(sc.autopilot, sc.schedule, controllers)
    v = Vehicle(ap, GcsConfig(arm_at_start=False))
    return sc, v, GcsSession(v, ParamServer(sc.autopilot, v.gcs))


def fly_legs(controllers: str):
    sc, v, s = make(controllers)
    try:
        g = Gcs()
        items = [home_item(40.9, 29.1, 0.0), SPEED] + [wp(x, y, DEPTH) for x, y in POINTS]
        got = upload(s, g, items)
        assert got[-1].get_type() == "MISSION_ACK" and got[-1].type == M.MAV_MISSION_ACCEPTED
        arm = g(g.mav.command_long_encode(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0,
                                          0, 0, 0))
        assert replies(s.handle(arm, 0.0))[0].result == M.MAV_RESULT_ACCEPTED
        reached = []

        def each(k, t):
            reached.extend((m.seq, v.last_state) for m in s.poll(t)
                           if m.get_type() == "MISSION_ITEM_REACHED")

        # until the last point's MISSION_ITEM_REACHED (at most SECONDS): the flight after it
        # is the vehicle holding there, which no test here looks at
        traj = fly(sc, v, s, SECONDS, each, until=lambda: len(reached) == len(POINTS))
        return v, reached, traj
    finally:
        if controllers.startswith("pil-"):
            v.ap.close()


@pytest.fixture(scope="module")
def c_fixed_legs():
    return fly_legs("c-fixed")


def test_pil_fixed_flies_a_waypoint_mission_bit_for_bit_as_c_fixed(c_fixed_legs):
    _, reached_c, traj_c = c_fixed_legs
    v, reached, traj = fly_legs("pil-fixed")
    assert [seq for seq, _ in reached] == [seq for seq, _ in reached_c] == [2, 3]
    assert np.array_equal(traj, traj_c)  # every state of every tick, the same bits
    assert v.ap.instructions > 0  # the last tick ran on the target


def test_pil_float_reaches_each_waypoint_within_the_radius():
    v, reached, _ = fly_legs("pil-float")
    assert [seq for seq, _ in reached] == [2, 3]
    for (seq, st), (x, y) in zip(reached, POINTS):
        assert math.hypot(st[0] - x, st[1] - y) <= v.gcs.wp_radius_m, (seq, st[:3])
        assert abs(st[2] - DEPTH) < 0.3, (seq, st[:3])


def test_pil_alt_hold_takes_the_set_point_and_gives_the_mission_back():
    sc, v, s = make("pil-fixed")
    try:
        g = Gcs()
        seen = {}

        def each(k, t):
            if k == 20:
                assert s.handle(g(g.mav.set_mode_encode(1, 1, int(FlightMode.ALT_HOLD))), t) == []
            elif k == 30:
                seen["hold"] = v.ap.schedule.segments
                seen["tm"] = v.ap.telemetry
            elif k == 40:
                s.handle(g(g.mav.set_mode_encode(1, 1, int(FlightMode.AUTO))), t)
                seen["auto"] = v.ap.schedule

        fly(sc, v, s, 0.5, each)
        (hold,) = seen["hold"]  # one segment: the depth and heading of mode entry
        tm = seen["tm"]
        assert (tm.depth_ref, tm.psi_ref) == (pytest.approx(hold.depth_m, abs=2 ** -16),
                                              pytest.approx(hold.heading_rad, abs=2 ** -16))
        assert seen["auto"] == sc.schedule  # CLEAR_REFERENCE: the schedule it was built with
        assert v.ap.telemetry.depth_ref == 0.0  # Table 7.2's first segment again
    finally:
        v.ap.close()
