"""ALT_HOLD (ArduSub's depth hold, issue 9 item 2) on every autopilot build: SET_MODE ALT_HOLD in
the middle of Table 7.2's dive holds the depth and heading of mode entry, where the mission
would have gone on to 5 m and turned to 60 deg; AUTO again resumes the mission. The C builds
take the hold through ``ap_set_reference`` (firmware_c/src/ap_autopilot.h): c-double flies it
bit for bit as the Python controllers, c-float and c-fixed hold within the same bounds. The
mode changes are on the run's timeline at the tick of the first step they act on."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_gcs_protocol import SCENARIO, Gcs, fly

from autopilot.core import Autopilot
from autopilot.gcs import FlightMode, GcsConfig, GcsSession, ParamServer, Vehicle
from hil.cbinding import CAutopilot
from hil.scenario import load_scenario
from protocol.generated import mavlink_tork as M

T_HOLD, T_AUTO, T_END = 16.0, 45.0, 52.0  # s: ALT_HOLD mid-dive, back to AUTO after the turn


def fly_hold(controllers: str):
    sc = load_scenario(SCENARIO)
    ap = (Autopilot(sc.autopilot, sc.schedule) if controllers == "py"
          else CAutopilot(sc.autopilot, sc.schedule, controllers))
    v = Vehicle(ap, GcsConfig())  # armed at start, AUTO: the scenario's mission
    s = GcsSession(v, ParamServer(sc.autopilot, v.gcs))
    g = Gcs()
    k_hold, k_auto = round(T_HOLD * sc.autopilot.rate_hz), round(T_AUTO * sc.autopilot.rate_hz)
    entry = {}

    def each(k, t):
        if k == k_hold:
            entry["state"] = list(v.last_state)
            got = s.handle(g(g.mav.set_mode_encode(1, 1, int(FlightMode.ALT_HOLD))), t)
            assert got == [] and v.flight_mode is FlightMode.ALT_HOLD, got
        elif k == k_auto:
            ack = s.handle(g(g.mav.command_long_encode(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, 3,
                                                       0, 0, 0, 0, 0)), t)
            assert ack[0][1].result == M.MAV_RESULT_ACCEPTED

    traj = fly(sc, v, s, T_END, each)
    return sc, v, traj, entry["state"]


@pytest.fixture(scope="module")
def python_hold():
    return fly_hold("py")


def check_hold(sc, traj, entry, depth_tol_m: float, psi_tol_deg: float) -> None:
    dt = 1.0 / sc.autopilot.rate_hz
    t = np.arange(len(traj)) * dt
    z_hold, psi_hold = entry[2], entry[5]
    assert 1.0 < z_hold < 4.5  # entered mid-dive: the mission wanted 5 m
    late = (t >= T_AUTO - 10.0) & (t < T_AUTO)  # after the mission's turn to 60 deg at 40 s
    assert np.max(np.abs(traj[late, 2] - z_hold)) <= depth_tol_m
    assert np.max(np.abs(np.degrees(traj[late, 5] - psi_hold))) <= psi_tol_deg
    resumed = t >= T_END - 1.0  # AUTO again: the mission's 5 m and 60 deg are being flown
    assert np.all(traj[resumed, 2] > z_hold + 0.3)
    assert np.all(np.degrees(traj[resumed, 5]) > 20.0)


def test_python_controllers_hold_depth_and_heading(python_hold):
    sc, v, traj, entry = python_hold
    check_hold(sc, traj, entry, 0.05, 0.5)


def test_c_double_holds_bit_for_bit_as_the_python_controllers(python_hold):
    sc, v, traj, entry = fly_hold("c-double")
    assert np.array_equal(traj, python_hold[2])  # every state of every tick, the same bits
    check_hold(sc, traj, entry, 0.05, 0.5)


@pytest.mark.parametrize("controllers", ["c-float", "c-fixed"])
def test_c_float_and_c_fixed_hold(controllers):
    sc, v, traj, entry = fly_hold(controllers)
    check_hold(sc, traj, entry, 0.05, 0.5)


def test_mode_events_are_at_the_tick_they_act_on(python_hold):
    sc, v, _, _ = python_hold
    modes = [(e["mode"], e["tick"], e["t_s"]) for e in v.events if e["event"] == "mode"]
    rate = sc.autopilot.rate_hz
    assert modes == [("ALT_HOLD", round(T_HOLD * rate), pytest.approx(T_HOLD)),
                     ("AUTO", round(T_AUTO * rate), pytest.approx(T_AUTO))]
    assert all(e.get("flown", True) for e in v.close_events())


def test_alt_hold_is_refused_without_a_set_point_input():
    sc = load_scenario(SCENARIO)

    class Fixed:  # an autopilot whose schedule is its own (no takes_set_points)
        def __init__(self):
            self.inner = Autopilot(sc.autopilot, sc.schedule)

        def __getattr__(self, name):
            return getattr(self.inner, name)

    v = Vehicle(Fixed(), GcsConfig())
    s = GcsSession(v, ParamServer(sc.autopilot, v.gcs))
    g = Gcs()
    got = s.handle(g(g.mav.set_mode_encode(1, 1, int(FlightMode.ALT_HOLD))), 0.0)
    assert v.flight_mode is FlightMode.AUTO
    assert [m.text for _, m in got] == ["ALT_HOLD: no set point input"]
    assert not math.isnan(v.mission_time(0.0))
