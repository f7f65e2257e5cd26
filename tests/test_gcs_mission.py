"""The mission protocol (autopilot/gcs/mission.py), pure: Table 7.2 as MAVLink mission items,
uploaded item by item through MISSION_COUNT / REQUEST_INT / ITEM_INT / ACK and flown bit for
bit as from the TOML; download, clear, set current, reached, refusals and retries."""

from __future__ import annotations

import numpy as np
import pytest
from gcs_sim import baseline
from test_gcs_protocol import SCENARIO, Gcs, fly, replies

from autopilot.core import Autopilot
from autopilot.gcs import GcsConfig, GcsSession, ParamServer, Vehicle
from autopilot.gcs.mission import Item, home_item, items_from_schedule, schedule_from_items
from autopilot.reference import Schedule, Segment
from hil.scenario import load_scenario
from protocol.generated import mavlink_tork as M


def vehicle(schedule=None, gcs=None):
    sc = load_scenario(SCENARIO)
    ap = Autopilot(sc.autopilot, schedule or sc.schedule)
    v = Vehicle(ap, gcs or GcsConfig())
    return sc, v, GcsSession(v, ParamServer(sc.autopilot, v.gcs))


def upload(s, g, items, now=0.0):
    """A GCS's upload: COUNT, then each requested item; returns every message it got."""
    got = replies(s.handle(g(g.mav.mission_count_encode(1, 1, len(items), 0)), now))
    seen = list(got)
    while got and got[-1].get_type() == "MISSION_REQUEST_INT":
        it = items[got[-1].seq]
        msg = g.mav.mission_item_int_encode(1, 1, got[-1].seq, it.frame, it.command, 0, 1,
                                            it.param1, it.param2, it.param3, it.param4, it.x,
                                            it.y, it.z, 0)
        got = replies(s.handle(g(msg), now))
        seen += got
    return seen


def table_items():
    sc = load_scenario(SCENARIO)
    return items_from_schedule(sc.schedule, home_item(40.9, 29.1, 0.0))[0]


def test_table_7_2_round_trips_the_items_exactly():
    sc = load_scenario(SCENARIO)
    items = table_items()
    kinds = [it.command for it in items]
    assert kinds[0] == M.MAV_CMD_NAV_WAYPOINT  # home
    assert kinds.count(M.MAV_CMD_NAV_LOITER_TIME) == len(sc.schedule.segments)
    assert kinds.count(M.MAV_CMD_DO_CHANGE_SPEED) == 1  # 1.54 m/s throughout
    assert schedule_from_items(items) == sc.schedule


def test_an_uploaded_table_7_2_flies_bit_for_bit_as_the_toml():
    other = Schedule((Segment(0.0, 180.0, 0.5, 1.0, 0.0),))
    sc, v, s = vehicle(other, GcsConfig(arm_at_start=False))
    g = Gcs()
    got = upload(s, g, table_items())
    assert got[-1].get_type() == "MISSION_ACK" and got[-1].type == M.MAV_MISSION_ACCEPTED
    assert sum(m.get_type() == "MISSION_REQUEST_INT" for m in got) == len(table_items())
    assert v.ap.schedule == sc.schedule  # every float as the TOML's
    arm = g(g.mav.command_long_encode(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0,
                                      0, 0))
    assert replies(s.handle(arm, 0.0))[0].result == M.MAV_RESULT_ACCEPTED
    flown = fly(sc, v, s, 12.0)  # across the first segment's end (10 s)
    assert np.array_equal(flown, baseline(12.0))
    # download: the same items back
    (count,) = replies(s.handle(g(g.mav.mission_request_list_encode(1, 1, 0)), 1.0))
    assert count.count == len(table_items())
    back = []
    for i in range(count.count):
        (m,) = replies(s.handle(g(g.mav.mission_request_int_encode(1, 1, i, 0)), 1.0))
        back.append(Item(m.command, m.frame, m.param1, m.param2, m.param3, m.param4, m.x, m.y,
                         m.z))
    assert schedule_from_items(back) == sc.schedule


def test_refusals_retries_and_out_of_sequence():
    sc, v, s = vehicle()
    g = Gcs()
    bad = table_items()[:2] + [Item(M.MAV_CMD_NAV_RETURN_TO_LAUNCH, M.MAV_FRAME_MISSION)]
    got = upload(s, g, bad)
    assert got[-2].type == M.MAV_MISSION_UNSUPPORTED and "not flown" in got[-1].text
    assert v.ap.schedule == sc.schedule  # unchanged
    # out of sequence: the expected item is asked for again
    s.handle(g(g.mav.mission_count_encode(1, 1, 3, 0)), 10.0)
    it = table_items()[1]
    (req,) = replies(s.handle(g(g.mav.mission_item_int_encode(
        1, 1, 2, it.frame, it.command, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0)), 10.0))
    assert (req.get_type(), req.seq) == ("MISSION_REQUEST_INT", 0)
    # a silent partner: asked again every 1.5 s, five times, then the upload is dropped
    again = [m for t in np.arange(11.6, 20.0, 1.6) for m in s.poll(float(t))
             if m.get_type() == "MISSION_REQUEST_INT"]
    assert len(again) == 5 and s.missions.upload is None
    assert s.missions.counts["dropped"] == 1
    got = replies(s.handle(g(g.mav.mission_count_encode(1, 1, 0, 0)), 30.0))
    assert got[0].type == M.MAV_MISSION_ERROR


def test_clear_set_current_and_reached():
    sc, v, s = vehicle()
    g = Gcs()
    got = replies(s.handle(g(g.mav.mission_clear_all_encode(1, 1, 0)), 0.0))
    assert got[0].type == M.MAV_MISSION_DENIED  # armed
    reached = []
    fly(sc, v, s, 10.5, lambda k, t: reached.extend(
        m.seq for m in s.poll(t) if m.get_type() == "MISSION_ITEM_REACHED"))
    assert reached == [v.segment_seq[0]]  # the first segment ended at 10 s
    cur = replies(s.handle(g(g.mav.mission_set_current_encode(1, 1, v.segment_seq[3])), 11.0))
    assert cur[0].seq == v.segment_seq[3]
    assert v.segment() == 3 and v.mission_time() == pytest.approx(100.0)
    ack = replies(s.handle(g(g.mav.command_long_encode(
        1, 1, M.MAV_CMD_DO_SET_MISSION_CURRENT, 0, v.segment_seq[1], 0, 0, 0, 0, 0, 0)), 12.0))
    assert ack[0].result == M.MAV_RESULT_ACCEPTED and v.segment() == 1
    disarm = g(g.mav.command_long_encode(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 0, 0, 0,
                                         0, 0, 0))
    s.handle(disarm, 13.0)
    got = replies(s.handle(g(g.mav.mission_clear_all_encode(1, 1, 0)), 13.0))
    assert got[0].type == M.MAV_MISSION_ACCEPTED and v.mission_items == [v.home]
    assert s.prearm() == "PreArm: no mission"


def test_hostile_mission_messages_do_not_raise():
    sc, v, s = vehicle()
    g = Gcs(sysid=9)
    rng = np.random.default_rng(3)
    for _ in range(300):
        seq = int(rng.integers(0, 65536))
        f = float(rng.choice([np.nan, np.inf, -1e30, rng.normal() * 1e3]))
        for msg in (g.mav.mission_count_encode(1, 1, int(rng.integers(0, 65535)), 0),
                    g.mav.mission_item_int_encode(1, 1, seq % 5, int(rng.integers(0, 20)),
                                                  int(rng.integers(0, 300)), 0, 1, f, f, f, f,
                                                  int(rng.integers(-2**31, 2**31)), 0, f, 0),
                    g.mav.mission_request_int_encode(1, 1, seq, 0),
                    g.mav.mission_set_current_encode(1, 1, seq),
                    g.mav.mission_count_encode(1, 1, 3, int(rng.integers(0, 256)))):
            s.handle(g(msg), 0.0)
        s.poll(float(rng.uniform(0, 100)))
    assert s.counts["errors"] == 0 and v.ap.schedule == sc.schedule
