"""The ground-station protocol as pure code (autopilot/gcs/): no socket, time passed in.

Messages are packed by a pymavlink GCS (system 255) and parsed back, as the endpoint does."""

from __future__ import annotations

import math
import tomllib
from dataclasses import replace

import numpy as np
import pytest
from pymavlink import mavutil

from autopilot.config import parameters
from autopilot.core import SAFE_GAMMA, Autopilot, FailsafeCause
from autopilot.gcs import FlightMode, GcsConfig, GcsSession, ParamServer, Vehicle, heartbeat
from autopilot.gcs.settings import gcs_parameters
from autopilot.gcs.telemetry import EARTH_RADIUS_M, global_position
from hil.files import file_store, load_gcs_params
from hil.scenario import load_scenario
from plant_server.actuators import ActuatorCommand
from plant_server.plant import Plant
from protocol.generated import mavlink_tork as M

SCENARIO = "hil/scenarios/table_7_2.toml"


class Gcs:
    """A ground station's side: packs a message and the vehicle parses it."""

    def __init__(self, sysid: int = 255) -> None:
        self.mav = M.MAVLink(None, sysid, 190)
        self.parser = M.MAVLink(None)

    def __call__(self, msg):
        self.parser.robust_parsing = False
        (got,) = self.parser.parse_buffer(msg.pack(self.mav))
        return got


def make(gcs: GcsConfig | None = None, save=None):
    sc = load_scenario(SCENARIO)
    ap = Autopilot(sc.autopilot, sc.schedule)
    v = Vehicle(ap, gcs or GcsConfig())
    s = GcsSession(v, ParamServer(sc.autopilot, v.gcs, file_store(save) if save else None))
    return sc, v, s


def fly(sc, v, s, seconds: float, each=None, until=None) -> np.ndarray:
    """Close the loop on the plant for ``seconds`` at the scenario's rate; ``each(k, t)`` is
    called before every step (the GCS's messages arrive between ticks); ``until()``, asked
    after ``each``, ends the flight before that step (e.g. once the mission's last item is
    reached: the rest would be the vehicle holding its last point)."""
    plant = Plant(sc.initial_state, options=sc.plant)
    dt = 1.0 / sc.autopilot.rate_hz
    out = []
    for k in range(int(round(seconds / dt))):
        t = k * dt
        if each is not None:
            each(k, t)
        if until is not None and until():
            break
        gamma = v.step_values(t, plant.sensors())
        plant.command(ActuatorCommand.from_gamma(*gamma))
        plant.advance(dt)
        out.append(list(plant.state))
    return np.array(out)


def replies(out):
    return [m for _, m in out]


def test_heartbeat_names_modes_as_ardusub():
    for mode, name in ((FlightMode.AUTO, "AUTO"), (FlightMode.ALT_HOLD, "ALT_HOLD"),
                       (FlightMode.MANUAL, "MANUAL"), (FlightMode.SURFACE, "SURFACE")):
        hb = heartbeat(mode, armed=True)
        assert hb.autopilot == M.MAV_AUTOPILOT_ARDUPILOTMEGA and hb.type == M.MAV_TYPE_SUBMARINE
        assert mavutil.mode_mapping_bynumber(hb.type)[hb.custom_mode] == name
        assert hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED
    assert not heartbeat(FlightMode.AUTO, armed=False).base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED
    assert heartbeat(FlightMode.AUTO, False, finished=True).system_status == M.MAV_STATE_POWEROFF


def test_sensor_failsafe_shows_as_surface_with_its_cause():
    sc, v, s = make()
    s.poll(0.0)
    v.enter_failsafe(FailsafeCause.SENSOR_TIMEOUT)
    out = s.poll(0.01)
    texts = [m.text for m in out if m.get_type() == "STATUSTEXT"]
    hbs = [m for m in out if m.get_type() == "HEARTBEAT"]
    assert texts == ["Failsafe: SENSOR_TIMEOUT"]
    assert hbs and hbs[0].custom_mode == FlightMode.SURFACE
    assert hbs[0].system_status == M.MAV_STATE_CRITICAL
    g = Gcs()
    out = s.handle(g(g.mav.command_long_encode(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, 3, 0, 0,
                                               0, 0, 0)), 0.02)
    assert replies(out)[0].result == M.MAV_RESULT_DENIED


def test_param_list_read_types_and_indices():
    sc, v, s = make()
    g = Gcs()
    out = replies(s.handle(g(g.mav.param_request_list_encode(1, 1)), 0.0))
    n = len(parameters()) + len(gcs_parameters())
    assert len(out) == n and [m.param_index for m in out] == list(range(n))
    assert all(m.param_count == n and len(m.param_id) <= 16 for m in out)
    by = {m.param_id: m for m in out}
    assert by["DEPTH_MU1"].param_value == pytest.approx(0.4)
    assert by["DEPTH_MU1"].param_type == M.MAV_PARAM_TYPE_REAL32
    assert by["DEPTH_SCHED"].param_type == M.MAV_PARAM_TYPE_INT32
    assert by["FS_PILOT_TMO"].param_value == pytest.approx(3.0)
    (m,) = replies(s.handle(g(g.mav.param_request_read_encode(1, 1, b"HDG_POLE1", -1)), 0.0))
    assert m.param_value == pytest.approx(-1.0)
    (m2,) = replies(s.handle(g(g.mav.param_request_read_encode(1, 1, b"", m.param_index)), 0))
    assert m2.param_id == "HDG_POLE1"
    assert s.handle(g(g.mav.param_request_read_encode(1, 1, b"NO_SUCH", -1)), 0.0) == []


def test_param_set_refusals_send_the_old_value():
    sc, v, s = make()
    g = Gcs()
    out = replies(s.handle(g(g.mav.param_set_encode(1, 1, b"DEPTH_MU1", 99.0, 9)), 0.0))
    assert out[0].get_type() == "PARAM_VALUE" and out[0].param_value == pytest.approx(0.4)
    assert "refused" in out[1].text
    out = replies(s.handle(g(g.mav.param_set_encode(1, 1, b"NO_SUCH_PARAM", 1.0, 9)), 0.0))
    assert [m.get_type() for m in out] == ["STATUSTEXT"] and "unknown" in out[0].text
    # armed (the default): a controller choice is refused, a gain is not
    out = replies(s.handle(g(g.mav.param_set_encode(1, 1, b"DEPTH_CTRL", 1.0, 6)), 0.0))
    assert "only disarmed" in out[1].text
    # a cross-parameter constraint of the design: far-law poles mu1~ mu2~ must exceed 0.25
    out = replies(s.handle(g(g.mav.param_set_encode(1, 1, b"DEPTH_MU1_T", 0.1, 9)), 0.0))
    assert out[0].param_value == pytest.approx(1.0) and "refused" in out[1].text
    assert s.params.refused == 4 and s.params.accepted == 0
    assert v.pending is None


def test_param_set_applies_at_a_tick_boundary_and_shows_in_the_trajectory(tmp_path):
    g = Gcs()
    save = tmp_path / "params.toml"

    def run(value: float | None):
        sc, v, s = make(save=save if value else None)

        def each(k, t):
            if k == 100 and value is not None:
                out = s.handle(g(g.mav.param_set_encode(1, 1, b"DEPTH_MU2", value, 9)), t)
                assert replies(out)[0].param_value == pytest.approx(value)
        out = fly(sc, v, s, 4.0, each)
        assert s.params.dirty == (value is not None)  # not written yet: no poll ran
        s.params.flush()  # the end of a run (GcsSession.final) writes what was set
        return out, v

    base, _ = run(None)
    same, _ = run(1.2)
    changed, v = run(2.0)
    assert np.array_equal(base, same)  # a set of the value in force: bit for bit the same
    # the set arrives before step 100: steps 0..99 as without it, step 100 flies it
    assert np.array_equal(base[:100], changed[:100])
    assert not np.array_equal(base[100], changed[100])
    assert np.max(np.abs(base[:, 4] - changed[:, 4])) > 1e-4  # theta differs after it
    assert v.config.depth_switched.mu2 == 2.0
    doc = tomllib.loads(save.read_text())
    assert doc["autopilot"]["depth_switched"]["mu2"] == 2.0
    sc = load_scenario(SCENARIO)
    cfg, gcs = load_gcs_params(save, sc.autopilot, GcsConfig())
    assert cfg == replace(sc.autopilot, depth_switched=replace(sc.autopilot.depth_switched,
                                                               mu2=2.0))
    assert gcs == GcsConfig()


def test_arming_prearm_checks_and_mission_start_on_arm():
    sc, v, s = make(GcsConfig(arm_at_start=False))
    g = Gcs()
    arm = g(g.mav.command_long_encode(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0,
                                      0, 0))
    log = []

    def each(k, t):
        if k == 50:
            s.poll(t, sensors_fresh=False)
            out = replies(s.handle(arm, t))
            assert out[0].result == M.MAV_RESULT_DENIED and out[0].target_system == 255
            assert out[1].text == "PreArm: sensors not fresh"
            log.append(v.armed)
        if k == 100:
            s.poll(t, sensors_fresh=True)
            assert replies(s.handle(arm, t))[0].result == M.MAV_RESULT_ACCEPTED
            log.append(v.armed)

    traj = fly(sc, v, s, 2.0, each)
    assert log == [False, True]
    assert v.mission_t0 == pytest.approx(1.0)
    assert np.all(traj[:100, 6] == 0.0)  # disarmed: no thrust, the vehicle at rest
    assert traj[-1, 6] > 0.0
    disarm = g(g.mav.command_long_encode(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 0, 0, 0,
                                         0, 0, 0))
    assert replies(s.handle(disarm, 3.0))[0].result == M.MAV_RESULT_ACCEPTED
    assert v.step_values(2.0, list(traj[-1])) == SAFE_GAMMA


def test_manual_control_and_the_pilot_input_timeout():
    sc, v, s = make()
    g = Gcs()
    fly(sc, v, s, 0.1)
    out = replies(s.handle(g(g.mav.command_long_encode(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, 19,
                                                       0, 0, 0, 0, 0)), 10.0))
    assert out[0].result == M.MAV_RESULT_ACCEPTED and v.flight_mode is FlightMode.MANUAL
    s.handle(g(g.mav.manual_control_encode(1, 500, 0, 1000, -250, 0)), 10.5)
    x, k, ds, dr = v.step_values(0.2, [0.0] * 12)
    assert x == pytest.approx(10.0) and k == 0.0
    assert ds == pytest.approx(math.radians(20.0)) and dr == pytest.approx(math.radians(-5.0))
    assert s.poll(13.4) and v.flight_mode is FlightMode.MANUAL
    s.handle(g(g.mav.heartbeat_encode(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)), 13.4)
    out = s.poll(13.6)  # 3.1 s after the last MANUAL_CONTROL
    assert v.flight_mode is FlightMode.SURFACE
    assert "Failsafe: pilot input lost" in [m.text for m in out if m.get_type() == "STATUSTEXT"]
    assert v.step_values(0.3, [0.0] * 12) == (0.0, 0.0, 0.0, 0.0)


def test_gcs_loss_failsafe_is_parameterized():
    sc, v, s = make(GcsConfig(gcs_loss_s=2.0, gcs_loss_action="disarm"))
    g = Gcs()
    fly(sc, v, s, 0.1)
    s.handle(g(g.mav.heartbeat_encode(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)), 0.0)
    s.handle(g(g.mav.set_mode_encode(1, 1, 2)), 0.0)
    assert v.flight_mode is FlightMode.ALT_HOLD
    assert v.ap.schedule.segments[0].depth_m == pytest.approx(v.last_state[2])
    s.poll(1.9)
    assert v.armed
    out = s.poll(2.1)
    assert not v.armed
    assert any("GCS lost" in m.text for m in out if m.get_type() == "STATUSTEXT")


def test_commands_ping_timesync_and_streams():
    sc, v, s = make()
    g = Gcs()
    fly(sc, v, s, 0.5)

    def cmd(c, *p, sysid=1):
        p = (list(p) + [0.0] * 7)[:7]
        return replies(s.handle(g(g.mav.command_long_encode(sysid, 1, c, 0, *p)), 1.0))

    out = cmd(M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert out[0].result == M.MAV_RESULT_ACCEPTED and out[1].get_type() == "AUTOPILOT_VERSION"
    assert out[1].capabilities & M.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
    assert cmd(M.MAV_CMD_REQUEST_MESSAGE, 99999)[0].result == M.MAV_RESULT_UNSUPPORTED
    assert cmd(M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_VFR_HUD, 20000)[0].result == 0
    assert s.intervals["VFR_HUD"] == pytest.approx(0.02)
    cmd(M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT, -1)
    assert cmd(M.MAV_CMD_DO_CHANGE_SPEED, 0, 1.2)[0].result == M.MAV_RESULT_ACCEPTED
    assert {seg.u_m_s for seg in v.ap.schedule.segments} == {1.2}
    assert cmd(M.MAV_CMD_DO_CHANGE_SPEED, 0, 9.0)[0].result == M.MAV_RESULT_DENIED
    assert cmd(M.MAV_CMD_DO_SET_MODE, 1, 4)[0].result == M.MAV_RESULT_DENIED  # GUIDED
    assert cmd(12345)[0].result == M.MAV_RESULT_UNSUPPORTED
    assert cmd(M.MAV_CMD_COMPONENT_ARM_DISARM, 0, sysid=7) == []  # another system's
    assert s.counts["not_for_us"] == 1 and v.armed
    assert cmd(M.MAV_CMD_MISSION_START)[0].result == M.MAV_RESULT_ACCEPTED
    assert cmd(M.MAV_CMD_DO_FLIGHTTERMINATION, 1)[0].result == M.MAV_RESULT_ACCEPTED
    assert v.flight_mode is FlightMode.SURFACE
    (p,) = replies(s.handle(g(g.mav.ping_encode(123, 7, 0, 0)), 1.0))
    assert (p.time_usec, p.seq, p.target_system) == (123, 7, 255)
    (ts,) = replies(s.handle(g(g.mav.timesync_encode(0, 555)), 2.0))
    assert (ts.tc1, ts.ts1) == (2_000_000_000, 555)
    out = s.poll(5.0)
    kinds = {m.get_type() for m in out}
    assert {"HEARTBEAT", "SYS_STATUS", "GLOBAL_POSITION_INT", "VFR_HUD", "MISSION_CURRENT",
            "ATTITUDE", "LOCAL_POSITION_NED"} <= kinds and "NAMED_VALUE_FLOAT" not in kinds
    again = {m.get_type() for m in s.poll(5.05)}
    assert "VFR_HUD" in again and "HEARTBEAT" not in again


def test_global_position_from_home():
    home = GcsConfig(home_lat_deg=10.0, home_lon_deg=20.0, home_alt_m=0.0)
    st = [1000.0, 500.0, 5.0, 0.0, 0.0, math.radians(90.0), 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    m = global_position(2.5, st, home)
    assert m.lat == round((10.0 + math.degrees(1000.0 / EARTH_RADIUS_M)) * 1e7)
    lon = 20.0 + math.degrees(500.0 / (EARTH_RADIUS_M * math.cos(math.radians(10.0))))
    assert m.lon == round(lon * 1e7)
    assert (m.relative_alt, m.alt, m.hdg, m.time_boot_ms) == (-5000, -5000, 9000, 2500)
    assert (m.vx, m.vy) == (0, 100)


def test_hostile_messages_do_not_raise():
    sc, v, s = make()
    g = Gcs(sysid=42)
    fly(sc, v, s, 0.1)
    rng = np.random.default_rng(1)
    for i in range(500):
        value = float(rng.choice([np.nan, np.inf, -1e30, 1e30, rng.normal() * 100]))
        name = parameters()[i % len(parameters())].name.encode()
        s.handle(g(g.mav.param_set_encode(1, 1, name, value, 9)), i * 1e-3)
        s.handle(g(g.mav.command_long_encode(1, 1, int(rng.integers(0, 65535)), 0, value,
                                             value, value, value, value, value, value)), 0.0)
        s.handle(g(g.mav.manual_control_encode(1, 32767, -32768, 32767, -32768, 0)), 0.0)
    s.poll(1.0)
    assert s.counts["PARAM_SET"] == 500 and s.counts["errors"] == 0
    assert all(map(math.isfinite, v.step_values(0.2, v.last_state)))


def test_parameter_metadata_file_lists_every_parameter():
    import xml.etree.ElementTree as ET

    from autopilot.gcs.pdef import pdef_xml

    root = ET.fromstring(pdef_xml())
    veh = {p.get("name"): p for p in root.find("vehicles/parameters")}
    lib = {p.get("name"): p for p in root.find("libraries/parameters")}
    assert set(veh) == {f"ArduSub:{p.name}" for p in parameters()}
    assert set(lib) == {p.name for p in gcs_parameters()}
    mu1 = veh["ArduSub:DEPTH_MU1"]
    assert mu1.find("field[@name='Range']").text == "0.01 10"
    assert mu1.find("field[@name='Units']").text == "1/s"
    ctrl = veh["ArduSub:DEPTH_CTRL"]
    assert [v.text for v in ctrl.find("values")] == ["switched", "cascaded_pid"]
    assert "disarmed only" in ctrl.get("documentation")


def test_the_sensor_failsafe_flies_the_surfacing_action():
    sc, v, s = make()
    fly(sc, v, s, 0.1)
    v.enter_failsafe(FailsafeCause.SENSOR_INVALID)
    assert v.step_values(0.2, v.last_state) == SAFE_GAMMA  # the defaults: the safe setting
    v.configure(v.config, GcsConfig(surface_thrust_n=5.0, surface_pitch_deg=-10.0))
    x, k, ds, dr = v.step_values(0.4, v.last_state)
    assert (x, k, dr) == (5.0, 0.0, 0.0) and ds == pytest.approx(math.radians(-10.0))
