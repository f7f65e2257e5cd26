"""Waypoint following (issue 9 item 4): the LOS guidance unit (autopilot/guidance.py) alone, and
a square of four NAV_WAYPOINT items at 5 m depth uploaded through the mission protocol and
flown in process (Python controllers, the REMUS plant) until each is reached within WP_RADIUS;
hold times, acceptance radii and NAV_LOITER_TIME flown; frames, MISSION_CURRENT /
MISSION_ITEM_REACHED, refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_gcs_mission import upload, vehicle
from test_gcs_protocol import Gcs, fly, replies

from autopilot import guidance as G
from autopilot.gcs import GcsConfig
from autopilot.gcs.mission import Item, home_item
from autopilot.gcs.waypoints import ned_of
from protocol.generated import mavlink_tork as M

SPEED = Item(M.MAV_CMD_DO_CHANGE_SPEED, M.MAV_FRAME_MISSION, 0.0, 1.54, -1.0)


def wp(x_m: float, y_m: float, depth_m: float) -> Item:
    return Item(M.MAV_CMD_NAV_WAYPOINT, M.MAV_FRAME_LOCAL_NED, x=round(x_m * 1e4),
                y=round(y_m * 1e4), z=depth_m)


def test_los_law_cross_track_and_acceptance():
    p = G.params_for(8.0, 2.0, [(100.0, 0.0, 5.0), (100.0, 100.0, 10.0)])
    st = G.init(p)
    out = G.step(p, st, G.GuidanceInput(0.0, 0.0), 0.01)  # the leg starts here: due north
    assert out.psi_d == 0.0 and out.e_m == 0.0 and out.depth_d == 5.0 and out.reached == -1
    # 3 m east of the line (e = +3): steer back west by atan(3 / 8)
    out = G.step(p, st, G.GuidanceInput(50.0, 3.0), 0.01)
    assert out.e_m == 3.0
    assert math.isclose(out.psi_d, -math.atan(3.0 / 8.0), rel_tol=0, abs_tol=1e-15)
    out = G.step(p, st, G.GuidanceInput(50.0, -3.0), 0.01)
    assert math.isclose(out.psi_d, math.atan(3.0 / 8.0), rel_tol=0, abs_tol=1e-15)
    # outside the circle of acceptance, then inside: the next leg (east, 10 m deep)
    assert G.step(p, st, G.GuidanceInput(97.9, 0.0), 0.01).reached == -1
    out = G.step(p, st, G.GuidanceInput(98.1, 0.0), 0.01)
    assert (out.reached, out.leg, out.depth_d) == (0, 1, 10.0)
    assert math.isclose(out.psi_d, math.pi / 2 + math.atan(-1.9 / 8.0), abs_tol=1e-15)
    # heading wrapped to [-pi, pi): flying the leg backwards west of it
    out = G.step(p, st, G.GuidanceInput(100.5, -50.0), 0.01)
    assert -math.pi <= out.psi_d < math.pi
    # non-finite input: counted, the last output kept, no state moved
    before = (st.leg, st.x0, st.y0)
    bad = G.step(p, st, G.GuidanceInput(math.nan, 0.0), 0.01)
    assert st.nan_count == 1 and bad.psi_d == out.psi_d and (st.leg, st.x0, st.y0) == before
    assert G.step(p, st, G.GuidanceInput(0.0, 0.0), math.inf).psi_d == out.psi_d
    assert st.nan_count == 2
    out = G.step(p, st, G.GuidanceInput(100.0, 99.0), 0.01)
    assert out.done and out.reached == 1 and out.depth_d == 10.0
    G.reset(st)
    assert st.leg == 0 and not st.started
    with pytest.raises(ValueError):
        G.params_for(0.0, 2.0, [(1.0, 1.0, 1.0)])
    with pytest.raises(ValueError):
        G.params_for(8.0, 2.0, [(1.0, 1.0, 1.0)] * (G.WP_MAX + 1))


def test_own_atan_atan2_sqrt_against_libm():
    """atan and sqrt within 1 ulp of libm's, atan2 within 4 (the quotient and the +-pi)."""
    import random
    r = random.Random(9)
    for _ in range(20000):
        x, y = r.uniform(-1e3, 1e3) * 10 ** r.uniform(-8, 3), r.uniform(-1e3, 1e3)
        for got, want, ulps in ((G.atan(x), math.atan(x), 1),
                                (G.atan2(y, x), math.atan2(y, x), 4),
                                (G.sqrt(abs(x)), math.sqrt(abs(x)), 1)):
            assert abs(got - want) <= ulps * math.ulp(want)
    assert G.atan2(0.0, 0.0) == 0.0 and G.atan2(0.0, -1.0) == math.pi
    assert G.atan2(-1.0, 0.0) == -math.pi / 2 and G.sqrt(0.0) == 0.0


def test_square_of_four_waypoints_at_5_m_each_reached_within_the_radius():
    side, depth = 30.0, 5.0
    corners = [(side, 0.0), (side, side), (0.0, side), (0.0, 0.0)]
    items = [home_item(40.9, 29.1, 0.0), SPEED] + [wp(x, y, depth) for x, y in corners]
    sc, v, s = vehicle(gcs=GcsConfig(arm_at_start=False))
    g = Gcs()
    got = upload(s, g, items)
    assert got[-1].get_type() == "MISSION_ACK" and got[-1].type == M.MAV_MISSION_ACCEPTED
    arm = g(g.mav.command_long_encode(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0,
                                      0, 0))
    assert replies(s.handle(arm, 0.0))[0].result == M.MAV_RESULT_ACCEPTED
    reached, current = [], []

    def each(k, t):
        for m in s.poll(t):
            if m.get_type() == "MISSION_ITEM_REACHED":
                reached.append((m.seq, v.last_state))
            elif m.get_type() == "MISSION_CURRENT":
                current.append(m.seq)

    fly(sc, v, s, 100.0, each)
    radius = v.gcs.wp_radius_m
    assert [seq for seq, _ in reached] == [2, 3, 4, 5]
    for (seq, st), (x, y) in zip(reached, corners):
        # the state of the tick that entered the circle (the message goes out at the next)
        assert math.hypot(st[0] - x, st[1] - y) <= radius, (seq, st[:3])
        assert abs(st[2] - depth) < 0.2, (seq, st[:3])
    assert current[0] == 2 and current[-1] == 0 and sorted(set(current) - {0}) == [2, 3, 4, 5]
    assert v.waypoints.done
    # downloaded after the flight: the items as uploaded
    (count,) = replies(s.handle(g(g.mav.mission_request_list_encode(1, 1, 0)), 101.0))
    back = []
    for i in range(count.count):
        (m,) = replies(s.handle(g(g.mav.mission_request_int_encode(1, 1, i, 0)), 101.0))
        back.append(Item(m.command, m.frame, m.param1, m.param2, m.param3, m.param4, m.x, m.y,
                         m.z))
    f32 = [(b.command, b.frame, float(np.float32(b.param2)), b.x, b.y, b.z) for b in back]
    assert f32[1:] == [(a.command, a.frame, float(np.float32(a.param2)), a.x, a.y, a.z)
                       for a in items[1:]]


def test_global_frames_about_the_documented_home():
    gcs = GcsConfig(home_lat_deg=40.9, home_lon_deg=29.1, home_alt_m=0.0)
    # 0.001 deg north, 0.001 deg east; 5 m below the surface three ways
    lat, lon = round((40.9 + 0.001) * 1e7), round((29.1 + 0.001) * 1e7)
    for frame, z in ((M.MAV_FRAME_GLOBAL, -5.0), (M.MAV_FRAME_GLOBAL_INT, -5.0),
                     (M.MAV_FRAME_GLOBAL_RELATIVE_ALT, -5.0),
                     (M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, -5.0)):
        x, y, d = ned_of(Item(M.MAV_CMD_NAV_WAYPOINT, frame, x=lat, y=lon, z=z), gcs)
        assert abs(x - 111.32) < 0.05 and abs(y - 84.14) < 0.05 and d == 5.0
    deep = GcsConfig(home_alt_m=10.0)  # the surface 10 m AMSL: altitude 5 m is 5 m deep
    assert ned_of(Item(M.MAV_CMD_NAV_WAYPOINT, M.MAV_FRAME_GLOBAL, x=409000000,
                       y=291000000, z=5.0), deep) == (0.0, 0.0, 5.0)
    assert ned_of(wp(12.5, -3.25, 7.0), gcs) == (12.5, -3.25, 7.0)


def test_hold_time_and_acceptance_radius_of_the_guidance():
    """wp 0 held 2 s within its own 5 m circle; the hold steers at the waypoint outside the
    circle and keeps the heading inside; the next leg starts the step the time is up."""
    p = G.params_for(8.0, 2.0, [(100.0, 0.0, 5.0), (100.0, 100.0, 10.0)], [2.0, 0.0],
                     [5.0, 0.0])
    assert G.radius_of(p, 0) == 5.0 and G.radius_of(p, 1) == 2.0
    st = G.init(p)
    G.step(p, st, G.GuidanceInput(0.0, 0.0), 0.01)
    assert G.step(p, st, G.GuidanceInput(94.9, 0.0), 0.01).reached == -1
    out = G.step(p, st, G.GuidanceInput(95.1, 0.0), 0.01)  # inside 5 m (not 2 m): reached
    assert (out.reached, out.leg, out.holding, out.depth_d) == (0, 0, True, 5.0)
    psi_in = out.psi_d
    out = G.step(p, st, G.GuidanceInput(101.0, 1.0), 0.01)  # inside: the heading kept
    assert out.psi_d == psi_in and out.holding and out.reached == -1
    out = G.step(p, st, G.GuidanceInput(110.0, 0.0), 0.01)  # outside: straight back at it
    assert out.psi_d == G.atan2(0.0, -10.0) == math.pi and out.holding and out.leg == 0
    assert G.step(p, st, G.GuidanceInput(math.nan, 0.0), 0.01).holding  # NaN: nothing moved
    steps = 3
    while G.step(p, st, G.GuidanceInput(100.0, 0.0), 0.01).holding:
        steps += 1
    assert steps == 200 and st.leg == 1 and not st.holding  # 2 s at 100 Hz after the arrival
    with pytest.raises(ValueError):
        G.params_for(8.0, 2.0, [(1.0, 1.0, 1.0)], [-1.0], [0.0])
    with pytest.raises(ValueError):
        G.params_for(8.0, 2.0, [(1.0, 1.0, 1.0)], [0.0, 0.0], [0.0])


def test_square_with_a_hold_a_radius_and_a_loiter_time_flown():
    """The 30 m square with corner 2 held 10 s (NAV_WAYPOINT param1), corner 1's acceptance
    radius 5 m (param2) and a NAV_LOITER_TIME of 8 s at corner 3: each reached within its
    radius, each hold as long as asked (the mission goes on no sooner, two ticks later at
    most), near the waypoint and at its depth meanwhile; MISSION_ITEM_REACHED of a held
    waypoint once its hold is over (as ArduPilot)."""
    side, depth = 30.0, 5.0
    corner1 = Item(M.MAV_CMD_NAV_WAYPOINT, M.MAV_FRAME_LOCAL_NED, 0.0, 5.0, x=round(side * 1e4),
                   y=0, z=depth)
    corner2 = Item(M.MAV_CMD_NAV_WAYPOINT, M.MAV_FRAME_LOCAL_NED, 10.0, x=round(side * 1e4),
                   y=round(side * 1e4), z=depth)
    loiter = Item(M.MAV_CMD_NAV_LOITER_TIME, M.MAV_FRAME_LOCAL_NED, 8.0, x=0,
                  y=round(side * 1e4), z=6.0)
    items = [home_item(40.9, 29.1, 0.0), SPEED, corner1, corner2, loiter, wp(0.0, 0.0, depth)]
    sc, v, s = vehicle(gcs=GcsConfig(arm_at_start=False))
    g = Gcs()
    assert upload(s, g, items)[-1].type == M.MAV_MISSION_ACCEPTED
    arm = g(g.mav.command_long_encode(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0,
                                      0, 0))
    assert replies(s.handle(arm, 0.0))[0].result == M.MAV_RESULT_ACCEPTED
    reached, ticks = {}, []

    def each(k, t):
        for m in s.poll(t):
            if m.get_type() == "MISSION_ITEM_REACHED":
                reached[m.seq] = (t, v.last_state)
        last = v.waypoints.last
        if last is not None:  # the guidance's output of the tick before, and its state
            ticks.append((t, last.leg, last.holding, v.last_state))

    fly(sc, v, s, 125.0, each)
    assert sorted(reached) == [2, 3, 4, 5] and v.waypoints.done
    dt = 1.0 / sc.autopilot.rate_hz
    for seq, (x, y), r in ((2, (side, 0.0), 5.0), (5, (0.0, 0.0), 2.0)):
        st = reached[seq][1]  # the state of the tick that entered the circle
        assert math.hypot(st[0] - x, st[1] - y) <= r, (seq, st[:3])
    assert math.hypot(reached[2][1][0] - side, reached[2][1][1]) > 2.0  # 5 m, not WP_RADIUS
    for seq, leg, hold, (x, y, z) in ((3, 1, 10.0, (side, side, depth)),
                                      (4, 2, 8.0, (0.0, side, 6.0))):
        t_in, _, _, st = next(row for row in ticks if row[1] == leg and row[2])
        assert math.hypot(st[0] - x, st[1] - y) <= 2.0, (seq, st[:3])
        t_out = next(t for t, lg, _, _ in ticks if lg > leg)
        assert hold <= t_out - t_in <= hold + 2 * dt, (seq, t_in, t_out)
        assert t_out <= reached[seq][0] <= t_out + 2 * dt  # reached once the hold is over
        held = [st for t, lg, _, st in ticks if t_in + 2.0 < t < t_out]
        assert max(math.hypot(st[0] - x, st[1] - y) for st in held) < 15.0
        assert max(abs(st[2] - z) for st in held[200:]) < 0.5, seq


@pytest.mark.parametrize("items, result", [
    ([SPEED, wp(10, 0, 5), Item(M.MAV_CMD_CONDITION_YAW, M.MAV_FRAME_LOCAL_NED, 30.0)],
     M.MAV_MISSION_UNSUPPORTED),
    ([wp(10, 0, 5)], M.MAV_MISSION_ERROR),  # no speed first
    ([SPEED, wp(10, 0, 150.0)], M.MAV_MISSION_INVALID_PARAM7),
    ([SPEED, Item(M.MAV_CMD_NAV_WAYPOINT, M.MAV_FRAME_LOCAL_NED, -3.0, z=5.0)],
     M.MAV_MISSION_INVALID_PARAM1),
    ([SPEED, Item(M.MAV_CMD_NAV_WAYPOINT, M.MAV_FRAME_LOCAL_NED, 0.0, 500.0, z=5.0)],
     M.MAV_MISSION_INVALID_PARAM2),
    ([SPEED, wp(10, 0, 5), Item(M.MAV_CMD_NAV_LOITER_TIME, M.MAV_FRAME_LOCAL_NED, 0.0, z=1.0)],
     M.MAV_MISSION_INVALID_PARAM1),
    ([SPEED, Item(M.MAV_CMD_NAV_WAYPOINT, M.MAV_FRAME_BODY_FRD, z=5.0)],
     M.MAV_MISSION_UNSUPPORTED_FRAME),
])
def test_waypoint_missions_refused_with_their_result(items, result):
    sc, v, s = vehicle(gcs=GcsConfig(arm_at_start=False))
    before = list(v.mission_items)
    got = upload(s, Gcs(), [home_item(40.9, 29.1, 0.0), *items])
    acks = [m for m in got if m.get_type() == "MISSION_ACK"]
    assert [a.type for a in acks] == [result]
    assert any(m.get_type() == "STATUSTEXT" for m in got)
    assert v.mission_items == before and v.waypoints is None
