"""The GCS endpoint (hil/gcs/) on real UDP sockets with a pymavlink client: parameters,
commands, modes and arming as a script sees them, two ground stations at once, and hostile
input on the port (random bytes, broken frames, a PARAM_SET flood, a second system id)."""

from __future__ import annotations

import os
import time

import numpy as np
import pytest
from gcs_sim import Sim, baseline
from pymavlink import mavutil

from autopilot.config import parameters
from autopilot.gcs import GcsConfig
from autopilot.gcs.settings import gcs_parameters
from hil.gcs import parse_url
from hil.transports.mavlink_udp import free_udp_ports
from protocol.generated import mavlink_tork as M

N_PARAMS = len(parameters()) + len(gcs_parameters())


def client(port: int, sysid: int = 255):
    c = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=sysid,
                                   source_component=190, dialect="common")
    c.port.bind(("127.0.0.1", 0))
    c.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    return c


def wait(c, kind: str, cond=lambda m: True, timeout: float = 5.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        m = c.recv_match(type=kind, blocking=True, timeout=0.2)
        if m is not None and cond(m):
            return m
    raise AssertionError(f"no {kind} within {timeout} s")


def test_parse_url():
    assert parse_url("udpout:127.0.0.1:14550") == ("udpout", "127.0.0.1", 14550)
    assert parse_url("udp:127.0.0.1:5") == ("udpin", "127.0.0.1", 5)
    for bad in ("tcp:1.2.3.4:5", "udpout:14550", "udpout:127.0.0.1:0", "udpout:h:99999"):
        with pytest.raises(ValueError, match="udpout:HOST:PORT"):
            parse_url(bad)


def test_a_script_fetches_sets_and_arms_and_the_set_shows_in_the_trajectory(tmp_path):
    (port,) = free_udp_ports(1)
    sim = Sim([f"udpin:127.0.0.1:{port}"], 6.0, GcsConfig(arm_at_start=False),
              save=tmp_path / "p.toml")
    sim.start()
    try:
        c = client(port)
        hb = wait(c, "HEARTBEAT")
        assert (hb.type, hb.autopilot) == (M.MAV_TYPE_SUBMARINE, M.MAV_AUTOPILOT_ARDUPILOTMEGA)
        assert mavutil.mode_string_v10(hb) == "AUTO" and not hb.base_mode & 128
        c.mav.param_request_list_send(1, 1)
        got = {}
        end = time.monotonic() + 5.0
        while len(got) < N_PARAMS and time.monotonic() < end:
            m = c.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.2)
            if m is not None:
                got[m.param_index] = m
        assert sorted(got) == list(range(N_PARAMS))
        c.mav.param_set_send(1, 1, b"DEPTH_MU2", 2.0, M.MAV_PARAM_TYPE_REAL32)
        m = wait(c, "PARAM_VALUE", lambda m: m.param_id == "DEPTH_MU2")
        assert m.param_value == 2.0
        c.mav.command_long_send(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        ack = wait(c, "COMMAND_ACK", lambda m: m.command == M.MAV_CMD_COMPONENT_ARM_DISARM)
        assert ack.result == M.MAV_RESULT_ACCEPTED
        wait(c, "HEARTBEAT", lambda m: m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)
        sim.go.set()
        c.mav.command_long_send(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, 19, 0, 0, 0, 0, 0)
        wait(c, "COMMAND_ACK", lambda m: m.command == M.MAV_CMD_DO_SET_MODE)
        assert mavutil.mode_string_v10(wait(c, "HEARTBEAT", lambda m: m.custom_mode == 19)) \
            == "MANUAL"
        c.mav.command_long_send(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, 3, 0, 0, 0, 0, 0)
        wait(c, "HEARTBEAT", lambda m: m.custom_mode == 3)
        wait(c, "GLOBAL_POSITION_INT")
        while sim.is_alive() and len(sim.states) < sim.n:
            time.sleep(0.05)
    finally:
        sim.stop()
    assert sim.error is None
    base = baseline(6.0)
    flown = np.array(sim.states)
    # the mission started at arming (tick 0: the set applied before it) with DEPTH_MU2 = 2
    # and flew a MANUAL stretch: it is not the default run
    assert flown.shape == base.shape and not np.array_equal(flown, base)
    assert sim.vehicle.config.depth_switched.mu2 == 2.0
    assert "mu2 = 2.0" in (tmp_path / "p.toml").read_text()


def test_two_ground_stations_and_hostile_input():
    p1, p2 = free_udp_ports(2)
    sim = Sim([f"udpin:127.0.0.1:{p1}", f"udpin:127.0.0.1:{p2}"], 4.0, tick_s=0.001)
    sim.go.set()
    sim.start()
    try:
        a, b = client(p1), client(p2, sysid=77)
        wait(a, "HEARTBEAT")
        wait(b, "HEARTBEAT")
        rng = np.random.default_rng(9)
        for _ in range(300):  # random bytes, broken frames, truncated and corrupted MAVLink
            b.write(os.urandom(int(rng.integers(1, 300))))
            frame = bytearray(M.MAVLink_param_request_list_message(1, 1).pack(b.mav))
            frame[int(rng.integers(0, len(frame)))] ^= 0xFF
            b.write(bytes(frame[: int(rng.integers(1, len(frame) + 1))]))
            b.write(b"\xfd\xff" + os.urandom(20))
        for i in range(2000):  # a flood of PARAM_SETs, many out of range, from system 77
            b.mav.param_set_send(1, 1, parameters()[i % 36].name.encode(),
                                 float(rng.normal() * 50), M.MAV_PARAM_TYPE_REAL32)
        for _ in range(200):  # commands to and from another system
            b.mav.command_long_send(int(rng.integers(0, 255)), 1, int(rng.integers(0, 600)),
                                    0, *rng.normal(size=7) * 1e3)
        # the vehicle still answers the first station
        a.mav.command_long_send(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0,
                                M.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
        wait(a, "AUTOPILOT_VERSION", timeout=15.0)
        a.mav.ping_send(int(time.time() * 1e6), 3, 0, 0)
        assert wait(a, "PING", lambda m: m.seq == 3, timeout=10.0).target_system == 255
        # the flood's answers drained from b first: a full socket buffer would drop the next
        quiet = time.monotonic() + 1.0
        end = time.monotonic() + 30.0
        while time.monotonic() < min(quiet, end):
            if b.recv_match(blocking=True, timeout=0.2) is not None:
                quiet = time.monotonic() + 1.0
        # an accepted set from one station reaches the other
        a.mav.param_set_send(1, 1, b"FS_PILOT_TMO", 4.0, M.MAV_PARAM_TYPE_REAL32)
        wait(b, "PARAM_VALUE", lambda m: m.param_id == "FS_PILOT_TMO" and m.param_value == 4.0,
             timeout=15.0)
        end = time.monotonic() + 20.0
        while len(sim.states) < sim.n and time.monotonic() < end:
            time.sleep(0.05)
    finally:
        sim.stop()
    assert sim.error is None and sim.is_alive() is False
    st = sim.endpoint.stats()
    assert st["received"]["PARAM_SET"] >= 1 and st["received"].get("errors", 0) == 0
    assert st["bad_data"] > 0  # the garbage was seen and counted
    assert len(sim.states) == sim.n and np.all(np.isfinite(np.array(sim.states)))


def test_signing_setup_signed_traffic_and_unsigned_or_replayed_refused(tmp_path):
    (port,) = free_udp_ports(1)
    key_file = tmp_path / "gcs.key"
    sim = Sim([f"udpin:127.0.0.1:{port}"], 2.0, tick_s=0.002)
    sim.endpoint.key_file = key_file
    sim.go.set()
    sim.start()
    key = bytes(range(1, 33))
    try:
        c = client(port)
        wait(c, "HEARTBEAT")
        c.mav.setup_signing_send(1, 1, key, 0)  # signing is off: taken unsigned
        c.setup_signing(key, sign_outgoing=True, link_id=7)
        wait(c, "STATUSTEXT", lambda m: m.text == "Signing on")
        assert wait(c, "HEARTBEAT", lambda m: m.get_signed()).get_signed()
        # signed: answered
        c.mav.command_long_send(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0,
                                M.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
        wait(c, "AUTOPILOT_VERSION")
        # unsigned, from a second client: refused (no answer), counted
        u = client(port, sysid=66)
        u.mav.command_long_send(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 0, 0, 0, 0, 0, 0)
        # a signed disarm, then the same bytes again (a replay): the second is refused
        frame = M.MAVLink_command_long_message(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 0,
                                               0, 0, 0, 0, 0).pack(c.mav)
        c.write(frame)
        wait(c, "COMMAND_ACK", lambda m: m.command == M.MAV_CMD_COMPONENT_ARM_DISARM)
        armed_after_first = sim.vehicle.armed
        sim.vehicle.armed = True
        c.write(frame)
        time.sleep(0.5)
        assert sim.vehicle.armed  # the replayed disarm was not taken
    finally:
        sim.stop()
    assert sim.error is None and not armed_after_first
    st = sim.endpoint.stats()
    assert st["signed"] and st["refused_unsigned"] >= 1 and st["refused_bad_signature"] >= 1
    assert key_file.read_text().strip() == key.hex()
    assert (key_file.stat().st_mode & 0o777) == 0o600


def test_in_process_polling_and_pacing():
    from hil.gcs import Polled

    class Endpoint:
        def __init__(self):
            self.polls = []

        def poll(self, now_s):
            self.polls.append(now_s)

        def hold_for_arm(self):
            self.polls.append("hold")

    class Vehicle:
        telemetry = "tm"

        def step_values(self, t_s, st, measured=None):
            return (t_s, 0.0, 0.0, 0.0)

    ep = Endpoint()
    ap = Polled(Vehicle(), ep, paced=True)
    t0 = time.monotonic()
    out = [ap.step_values(k * 0.05, [0.0] * 12) for k in range(5)]
    wall = time.monotonic() - t0
    assert [o[0] for o in out] == [k * 0.05 for k in range(5)] and ap.telemetry == "tm"
    assert ep.polls[0] == "hold" and ep.polls.count("hold") == 1  # the first step only
    assert len(ep.polls) == 6 and wall >= 0.2 - 1e-3  # paced: sim time on the wall clock
    fast = Polled(Vehicle(), Endpoint())
    t0 = time.monotonic()
    for k in range(5):
        fast.step_values(k * 10.0, [0.0] * 12)
    assert time.monotonic() - t0 < 0.5  # unpaced: as fast as it computes
