"""The MAVLink HIL link: dialect ids, message mapping, GCS messages, round trips, hostile streams.

The GCS messages are checked by parsing them with pymavlink's stock ``common`` dialect, as a
ground station would; the HIL messages by the generated TORK dialect module.
"""

from __future__ import annotations

import glob
import math
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pymavlink
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import common as stock_common

from protocol import mavlink_codec as mc
from protocol.can_codec import (
    ApMode,
    ApStatus,
    Attitude,
    BodyVelocity,
    DecodeStatus,
    Depth,
    FailsafeCause,
    FinCommand,
    FinFeedback,
    Position,
    Rates,
    ThrusterFeedback,
    Tick,
)
from protocol.errors import ProtocolError
from protocol.generated import mavlink_tork as mavlink

XML_DIR = Path(mc.__file__).with_name("mavlink")
# pymavlink's own dialects: tork.xml is ours, installed beside them by `make setup`
# (hil/dialect.py) so that mavlogdump.py --dialect tork finds it
PYMAVLINK_XMLS = sorted(p for p in glob.glob(os.path.join(os.path.dirname(pymavlink.__file__),
                                                          "dialects", "v*", "*.xml"))
                        if os.path.basename(p) != "tork.xml")
TORK_RANGE = range(47800, 47900)


def _ids(path) -> set[int]:
    return {int(m.get("id")) for m in ET.parse(path).iter("message")}


# --- the dialect ---------------------------------------------------------------------------

def test_pymavlink_ships_dialects_to_check_against():
    assert len(PYMAVLINK_XMLS) >= 20


@pytest.mark.parametrize("path", PYMAVLINK_XMLS, ids=lambda p: os.path.relpath(p, XML_DIR.root))
def test_no_shipped_dialect_uses_the_tork_id_range(path):
    assert not [i for i in _ids(path) if i in TORK_RANGE]


def test_tork_messages_are_in_the_range_and_include_common():
    own = _ids(XML_DIR / "tork.xml")
    assert own and all(i in TORK_RANGE for i in own)
    root = ET.parse(XML_DIR / "tork.xml").getroot()
    assert [e.text for e in root.iter("include")] == ["common.xml"]


@pytest.mark.parametrize("name", ["common.xml", "standard.xml", "minimal.xml"])
def test_vendored_xml_is_pymavlinks_verbatim(name):
    shipped = Path(pymavlink.__file__).parent / "dialects" / "v20" / name
    assert (XML_DIR / name).read_bytes() == shipped.read_bytes()


def test_generated_module_is_wire_2_and_knows_the_messages():
    assert mavlink.WIRE_PROTOCOL_VERSION == "2.0"
    for name in ("TORK_HIL_TICK", "TORK_HIL_NAV", "TORK_HIL_ACTUATOR_FEEDBACK",
                 "TORK_AP_STATUS", "HIL_ACTUATOR_CONTROLS", "HIL_STATE_QUATERNION"):
        assert getattr(mavlink, f"MAVLINK_MSG_ID_{name}") in mavlink.mavlink_map


def _xml_enum(name: str) -> dict[str, int]:
    prefix = name + "_"
    return {v.name.removeprefix(prefix): k for k, v in mavlink.enums[name].items()
            if not v.name.endswith("_ENUM_END")}


def test_xml_enums_match_the_can_enums():
    assert _xml_enum("TORK_AP_MODE") == {e.name: e.value for e in ApMode}
    assert _xml_enum("TORK_FAILSAFE_CAUSE") == {e.name: e.value for e in FailsafeCause}


# --- the HIL mapping -----------------------------------------------------------------------

SAMPLE = mc.PlantSample(
    tick=Tick(tick=42, sim_time_s=0.42), attitude=Attitude(0.05, -0.1, 2.5),
    rates=Rates(0.01, -0.02, 0.03), velocity=BodyVelocity(1.5, 0.02, -0.01),
    depth=Depth(12.5), position=Position(310.25, -42.0))


def _parse_stock(data: bytes, module=mavlink):
    mav = module.MAVLink(None)
    return mav.parse_buffer(data) or []


def test_sample_is_state_nav_then_tick():
    msgs = _parse_stock(mc.MavlinkEncoder(*mc.PLANT_ID).sample(SAMPLE))
    assert [m.get_type() for m in msgs] == ["HIL_STATE_QUATERNION", "TORK_HIL_NAV",
                                            "TORK_HIL_TICK"]
    state, nav, tick = msgs
    assert state.time_usec == nav.time_usec == tick.time_usec == 420_000
    assert (tick.tick, tick.version, nav.tick) == (42, 2, 42)  # protocol version 2
    assert state.alt == -12_500  # mm, up positive
    assert math.isclose(sum(q * q for q in state.attitude_quaternion), 1.0, rel_tol=1e-6)
    n, e, d = mc.body_to_ned(SAMPLE.attitude, SAMPLE.velocity)
    assert (state.vx, state.vy, state.vz) == tuple(round(100 * v) for v in (n, e, d))
    assert (state.lat, state.lon, state.xacc) == (0, 0, 0)
    assert [m.get_seq() for m in msgs] == [0, 1, 2]
    assert {(m.get_srcSystem(), m.get_srcComponent()) for m in msgs} == {mc.PLANT_ID}


def test_command_carries_lockstep_flag_time_and_normalized_controls():
    """controls[0..3] = X_prop / 64 N, K_prop / 6.5 N m, delta_s and delta_r / 40 deg, in
    -1..1 as the MAVLink spec asks (layout.CONTROL_SCALE); beyond the full scale: refused."""
    from protocol.mavlink.layout import CONTROL_SCALE

    assert CONTROL_SCALE == (64.0, 6.5, math.radians(40.0), math.radians(40.0))
    cmd = mc.HilCommand(sim_time_s=0.42, x_prop_n=3.86, k_prop_nm=-0.543, delta_s_rad=0.1,
                        delta_r_rad=-0.05)
    (m,) = _parse_stock(mc.MavlinkEncoder(*mc.AUTOPILOT_ID).command(cmd))
    assert m.get_type() == "HIL_ACTUATOR_CONTROLS" and m.time_usec == 420_000
    assert m.flags == mavlink.HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP
    assert m.mode & mavlink.MAV_MODE_FLAG_HIL_ENABLED
    want = [3.86 / 64.0, -0.543 / 6.5, 0.1 / math.radians(40.0), -0.05 / math.radians(40.0)]
    assert m.controls[:4] == [float(np.float32(v)) for v in want]
    assert m.controls[4:] == [0.0] * 12
    for fast in (True, False):
        enc = mc.MavlinkEncoder(*mc.AUTOPILOT_ID, fast=fast)
        for bad in (mc.HilCommand(0.1, 64.5, 0.0, 0.0, 0.0),
                    mc.HilCommand(0.1, 0.0, -6.6, 0.0, 0.0),
                    mc.HilCommand(0.1, 0.0, 0.0, 0.0, math.radians(40.1))):
            with pytest.raises(ProtocolError, match="full scale"):
                enc.command(bad)
    # a receiver refuses a control beyond -1..1
    mav = mavlink.MAVLink(None, *mc.AUTOPILOT_ID)
    frame = mav.hil_actuator_controls_encode(420_000, [1.5] + [0.0] * 15, 0, 1).pack(mav)
    (d,) = mc.MavlinkDecoder().feed(frame)
    assert d.message is None and d.status is not DecodeStatus.OK


def test_realtime_command_has_no_lockstep_flag():
    cmd = mc.HilCommand(1.0, 0.0, 0.0, 0.0, 0.0, lockstep=False)
    assert mc.quantize_command(cmd).lockstep is False


@pytest.mark.parametrize("phi,theta,psi", [(0, 0, 0), (0.3, -0.2, 3.1), (-3.0, 1.2, -3.1),
                                           (math.pi - 1e-9, 0.0, -math.pi + 1e-9)])
def test_quaternion_round_trip(phi, theta, psi):
    got = mc.quaternion_to_euler(mc.euler_to_quaternion(phi, theta, psi))
    for a, b in zip(got, (phi, theta, psi), strict=True):
        assert abs(math.remainder(a - b, 2 * math.pi)) < 1e-9


def test_body_to_ned_golden():
    # yaw 90 deg: surge goes east; pitch up 90 deg would send it up (-down)
    n, e, d = mc.body_to_ned(Attitude(0.0, 0.0, math.pi / 2), BodyVelocity(1.0, 0.0, 0.0))
    assert (round(n, 12), round(e, 12), round(d, 12)) == (0.0, 1.0, 0.0)
    n, e, d = mc.body_to_ned(Attitude(0.0, math.radians(30), 0.0), BodyVelocity(1.0, 0.0, 0.0))
    assert math.isclose(d, -0.5) and math.isclose(n, math.sqrt(3) / 2)


# --- ground station ------------------------------------------------------------------------

def test_heartbeat_is_a_submarine_for_a_stock_gcs():
    (hb,) = _parse_stock(mc.MavlinkEncoder(*mc.AUTOPILOT_ID).heartbeat(ApMode.RUNNING),
                         stock_common)
    assert hb.type == mavlink.MAV_TYPE_SUBMARINE == 12
    assert hb.custom_mode == ApMode.RUNNING and hb.system_status == mavlink.MAV_STATE_ACTIVE
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED


def test_gcs_telemetry_for_a_stock_gcs():
    fins = FinCommand(math.radians(10), math.radians(10), math.radians(-20), math.radians(-40))
    data = mc.MavlinkEncoder(*mc.AUTOPILOT_ID).gcs_telemetry(SAMPLE, fins, x_prop_n=32.0)
    att, pos, pres, servo = _parse_stock(data, stock_common)
    assert att.get_type() == "ATTITUDE" and att.time_boot_ms == 420
    assert math.isclose(att.yaw, 2.5, rel_tol=1e-6) and math.isclose(att.rollspeed, 0.01,
                                                                      rel_tol=1e-6)
    assert pos.get_type() == "LOCAL_POSITION_NED" and math.isclose(pos.z, 12.5)
    assert math.isclose(pos.x, 310.25) and math.isclose(pos.y, -42.0)
    # p = 101325 Pa + 1030 kg/m^3 * 9.80665 m/s^2 * 12.5 m, in hPa
    assert math.isclose(pres.press_abs, (101325 + 1030 * 9.80665 * 12.5) / 100, rel_tol=1e-6)
    assert math.isclose(pres.press_diff, 1030 * 9.80665 * 12.5 / 100, rel_tol=1e-6)
    assert pres.temperature == 1500
    # 1500 us +- 500 us at +-40 deg / +-64 N
    assert (servo.servo1_raw, servo.servo2_raw, servo.servo3_raw, servo.servo4_raw,
            servo.servo5_raw, servo.servo6_raw) == (1625, 1625, 1250, 1000, 1750, 0)


def test_pwm_mapping_table():
    assert [mc.fin_pwm_us(math.radians(a)) for a in (-40, -15, 0, 15, 40)] == [
        1000, 1312, 1500, 1688, 2000]
    assert [mc.thruster_pwm_us(x) for x in (-64, 0, 3.2, 64)] == [1000, 1500, 1525, 2000]
    with pytest.raises(ProtocolError):
        mc.fin_pwm_us(math.radians(40.1))


def test_statustext():
    enc = mc.MavlinkEncoder(*mc.AUTOPILOT_ID)
    (m,) = _parse_stock(enc.statustext("FAILSAFE: LOCKSTEP_LOST",
                                       mavlink.MAV_SEVERITY_CRITICAL), stock_common)
    assert m.text == "FAILSAFE: LOCKSTEP_LOST" and m.severity == mavlink.MAV_SEVERITY_CRITICAL
    for bad in ("x" * 51, "déjà"):
        with pytest.raises(ProtocolError):
            enc.statustext(bad)


# --- strictness ----------------------------------------------------------------------------

def _sample(**kw):
    fields = dict(tick=SAMPLE.tick, attitude=SAMPLE.attitude, rates=SAMPLE.rates,
                  velocity=SAMPLE.velocity, depth=SAMPLE.depth, position=SAMPLE.position)
    fields.update(kw)
    return mc.PlantSample(**fields)


@pytest.mark.parametrize("bad", [
    _sample(depth=Depth(math.nan)),
    _sample(rates=Rates(math.inf, 0.0, 0.0)),
    _sample(position=Position(1e39, 0.0)),
    _sample(tick=Tick(-1, 0.0)),
    _sample(tick=Tick(1, -0.5)),
    _sample(attitude=Attitude(0.0, math.nan, 0.0)),
    _sample(velocity=BodyVelocity(1000.0, 0.0, 0.0)),  # NED cm/s no longer fits int16
])
def test_sample_encode_is_strict(bad):
    with pytest.raises(ProtocolError):
        mc.MavlinkEncoder(*mc.PLANT_ID).sample(bad)


def test_command_encode_is_strict():
    enc = mc.MavlinkEncoder(*mc.AUTOPILOT_ID)
    for bad in (mc.HilCommand(0.0, math.nan, 0, 0, 0), mc.HilCommand(math.inf, 0, 0, 0, 0),
                mc.HilCommand(0.0, 0, 0, 0, 0, lockstep=1)):  # type: ignore[arg-type]
        with pytest.raises(ProtocolError):
            enc.command(bad)
    assert enc.seq == 0  # nothing was sent


# --- decoder statuses ----------------------------------------------------------------------

def test_decoder_assembles_the_sample_and_counts_sequence():
    enc, dec, asm = mc.MavlinkEncoder(*mc.PLANT_ID), mc.MavlinkDecoder(), mc.SampleAssembler()
    out = [asm.push(d) for d in dec.feed(enc.sample(SAMPLE))]
    assert out[:2] == [None, None] and out[2] == mc.quantize_sample(SAMPLE)
    assert dec.counts[DecodeStatus.OK] == 3
    again = enc.sample(SAMPLE)
    enc.sample(SAMPLE)  # lost
    assert [d.status for d in dec.feed(again)] == [DecodeStatus.OK] * 3
    lost_then = dec.feed(enc.sample(SAMPLE))
    assert lost_then[0].status is DecodeStatus.COUNTER_JUMP
    assert lost_then[0].message is not None


def test_decoder_repeated_packet():
    enc, dec = mc.MavlinkEncoder(*mc.AUTOPILOT_ID), mc.MavlinkDecoder()
    pkt = enc.command(mc.HilCommand(0.01, 1.0, 0.0, 0.0, 0.0))
    assert [d.status for d in dec.feed(pkt + pkt)] == [DecodeStatus.OK,
                                                       DecodeStatus.REPEATED_COUNTER]


def test_assembler_rejects_mismatched_ticks():
    enc, dec, asm = mc.MavlinkEncoder(*mc.PLANT_ID), mc.MavlinkDecoder(), mc.SampleAssembler()
    a = dec.feed(enc.sample(SAMPLE))
    b = dec.feed(enc.sample(_sample(tick=Tick(43, 0.43))))
    assert asm.push(a[0]) is None and asm.push(b[1]) is None and asm.push(a[2]) is None
    assert asm.mismatches == 1


def test_decoder_flags_invalid_content_as_out_of_range():
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=25)
    nan_nav = mav.tork_hil_nav_encode(1, 1, math.nan, 0, 0, 0, 0, 0).pack(mav)
    bad_quat = mav.hil_state_quaternion_encode(1, [0.5, 0, 0, 0], 0, 0, 0, 0, 0, 0, 0, 0, 0,
                                               0, 0, 0, 0, 0).pack(mav)
    extra = mav.hil_actuator_controls_encode(1, [0.0] * 15 + [1.0], 0, 1).pack(mav)
    statuses = [d.status for d in mc.MavlinkDecoder().feed(nan_nav + bad_quat + extra)]
    assert statuses == [DecodeStatus.OUT_OF_RANGE] * 3


def test_decoder_unknown_and_foreign_messages():
    mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    hb = mav.heartbeat_encode(6, 8, 0, 0, 0).pack(mav)
    assert [d.status for d in mc.MavlinkDecoder().feed(hb)] == [DecodeStatus.UNKNOWN_ID]


def test_decoder_rejects_corruption_and_signing():
    pkt = bytearray(mc.MavlinkEncoder(*mc.AUTOPILOT_ID).command(mc.HilCommand(0, 1, 2, 0.3, 0.4)))
    corrupt = bytes(pkt[:20]) + bytes([pkt[20] ^ 1]) + bytes(pkt[21:])
    dec = mc.MavlinkDecoder()
    assert all(d.status is not DecodeStatus.OK for d in dec.feed(corrupt))
    signed = bytearray(pkt)
    signed[2] = mavlink.MAVLINK_IFLAG_SIGNED
    assert all(d.status is not DecodeStatus.OK for d in dec.feed(bytes(signed) + bytes(13)))


# --- properties ----------------------------------------------------------------------------

def _f(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


SAMPLES = st.builds(
    mc.PlantSample,
    st.builds(Tick, st.integers(0, 2**32 - 1), _f(0, 1e5), st.integers(0, 15)),
    st.builds(Attitude, _f(-math.pi, math.pi), _f(-1.45, 1.45), _f(-math.pi, math.pi)),
    st.builds(Rates, _f(-5, 5), _f(-5, 5), _f(-5, 5)),
    st.builds(BodyVelocity, _f(-20, 20), _f(-20, 20), _f(-20, 20)),
    st.builds(Depth, _f(-10, 1000)),
    st.builds(Position, _f(-8000, 8000), _f(-8000, 8000)),
)


def _close32(a: float, b: float, scale: float = 1.0) -> bool:
    return abs(a - b) <= 1.2e-7 * max(abs(a), scale)


@settings(max_examples=300, deadline=None)
@given(SAMPLES)
def test_sample_round_trip_to_float32(s):
    q = mc.quantize_sample(s)
    assert q.tick.tick == s.tick.tick and q.tick.version == s.tick.version
    assert abs(q.tick.sim_time_s - s.tick.sim_time_s) <= 0.5e-6 + 1e-12 * s.tick.sim_time_s
    for a, b in zip((q.attitude.phi_rad, q.attitude.theta_rad, q.attitude.psi_rad),
                    (s.attitude.phi_rad, s.attitude.theta_rad, s.attitude.psi_rad), strict=True):
        assert abs(math.remainder(a - b, 2 * math.pi)) < 2e-6
    for name in ("p_rad_s", "q_rad_s", "r_rad_s"):
        assert _close32(getattr(q.rates, name), getattr(s.rates, name))
    for name in ("u_m_s", "v_m_s", "w_m_s"):
        assert _close32(getattr(q.velocity, name), getattr(s.velocity, name))
    assert _close32(q.depth.depth_m, s.depth.depth_m)
    assert _close32(q.position.x_m, s.position.x_m) and _close32(q.position.y_m, s.position.y_m)
    assert mc.quantize_sample(q).velocity == q.velocity  # idempotent on the float32 fields


@settings(max_examples=300, deadline=None)
@given(st.builds(mc.HilCommand, _f(0, 1e5), _f(-64, 64), _f(-6.5, 6.5), _f(-0.698, 0.698),
                 _f(-0.698, 0.698), st.booleans()))
def test_command_round_trip(c):
    q = mc.quantize_command(c)
    assert q.lockstep == c.lockstep
    assert abs(q.sim_time_s - c.sim_time_s) <= 0.5e-6 + 1e-12 * c.sim_time_s
    for name in ("x_prop_n", "k_prop_nm", "delta_s_rad", "delta_r_rad"):
        assert _close32(getattr(q, name), getattr(c, name))
    assert mc.quantize_command(q) == q


def test_feedback_and_status_round_trip():
    enc, dec = mc.MavlinkEncoder(*mc.PLANT_ID), mc.MavlinkDecoder()
    fb = mc.HilActuatorFeedback(7, 0.07, FinFeedback(0.25, 0.25, -0.5, -0.5),
                                ThrusterFeedback(4.0, -0.5))
    st_ = ApStatus(ApMode.FAILSAFE, FailsafeCause.NONFINITE, 3, 12)
    got = [d.message for d in dec.feed(enc.actuator_feedback(fb) + enc.ap_status(st_))]
    assert got == [fb, st_]
    assert mc.quantize(fb) == fb and mc.quantize(st_) == st_  # all values exact in float32
    assert mc.quantize(SAMPLE) == mc.quantize_sample(SAMPLE)
    with pytest.raises(ProtocolError):
        mc.quantize(Depth(1.0))  # type: ignore[arg-type]


@settings(max_examples=400, deadline=None)
@given(st.binary(max_size=600), st.integers(1, 64))
def test_random_bytes_never_crash_the_decoder(data, chunk):
    dec = mc.MavlinkDecoder()
    for i in range(0, len(data), chunk):
        for d in dec.feed(data[i:i + chunk]):
            assert isinstance(d.status, DecodeStatus)
    assert dec.garbage_bytes <= len(data)


def _packets():
    enc_p, enc_a = mc.MavlinkEncoder(*mc.PLANT_ID), mc.MavlinkEncoder(*mc.AUTOPILOT_ID)
    out = []
    for k in range(4):
        s = _sample(tick=Tick(k, k * 0.01))
        out.append(enc_p.sample(s))
        out.append(enc_a.command(mc.HilCommand(k * 0.01, 1.0 + k, 0.1, 0.02, -0.03)))
    return out


PACKETS = _packets()


@settings(max_examples=300, deadline=None)
@given(st.lists(st.binary(max_size=40), min_size=len(PACKETS) + 1, max_size=len(PACKETS) + 1),
       st.booleans())
def test_garbage_datagrams_between_packets_cost_no_packet(garbage, markers):
    if markers:  # make the garbage hostile: start markers with random lengths
        garbage = [bytes([mavlink.PROTOCOL_MARKER_V2]) + g for g in garbage]
    dec = mc.MavlinkDecoder()
    decoded = []
    for g, p in zip(garbage, PACKETS + [b""], strict=True):
        decoded += dec.feed(g) + (dec.feed(p) if p else [])
    good = [d.message for d in decoded if d.message is not None]
    expected = [d.message for p in PACKETS for d in mc.MavlinkDecoder().feed(p)]
    assert good == expected


def test_a_datagram_with_garbage_in_it_is_refused_whole():
    dec = mc.MavlinkDecoder()
    bads = (b"\x00" + PACKETS[0], PACKETS[0] + b"\x00", PACKETS[0][:-1],
            PACKETS[0][:20] + PACKETS[1], PACKETS[1] + bytes([0xFD, 0, 0]), b"")
    for bad in bads:
        assert dec.feed(bad) == [(DecodeStatus.WRONG_LENGTH, None, None)]
    assert dec.garbage_bytes == sum(map(len, bads))
    assert [d.status for d in dec.feed(PACKETS[0])] == [DecodeStatus.OK] * 3
