"""Golden bytes on both sides of the MAVLink link: pymavlink (Python) against mavgen's C.

For random HIL-link traffic (every message type of the link, seeded): the packets the Python
codec sends are rebuilt by the generated C ``mavlink_msg_*_pack_chan`` from the same field
values, sequence number and ids, and must be identical byte for byte (header, payload with
MAVLink 2 zero truncation, CRC with CRC_EXTRA). The C parser (``mavlink_frame_char_buffer``)
must then read every Python packet back to the same field values, and a stream with garbage
between the packets must give both parsers the same packets.
"""

from __future__ import annotations

import math
import random
import struct

import pytest

from hil.protocol_tools import cbuild
from protocol import mavlink_codec as mc
from protocol.can_codec import (
    ApMode,
    ApStatus,
    Attitude,
    BodyVelocity,
    Depth,
    FailsafeCause,
    FinFeedback,
    Position,
    Rates,
    ThrusterFeedback,
    Tick,
)
from protocol.generated import mavlink_tork as mavlink

ROUNDS = 400  # x (3 sample packets + command + feedback + status) = 2,400 packets


@pytest.fixture(scope="session")
def c():
    return cbuild.load_binding()


def _f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def _traffic(rng: random.Random) -> bytes:
    plant, ap = mc.MavlinkEncoder(*mc.PLANT_ID), mc.MavlinkEncoder(*mc.AUTOPILOT_ID)
    out = []
    for k in range(ROUNDS):
        t = k * 0.01 + rng.random() * 1e-3
        u = rng.uniform
        s = mc.PlantSample(Tick(rng.randrange(2**32), t, rng.randrange(16)),
                           Attitude(u(-3.14, 3.14), u(-1.4, 1.4), u(-3.14, 3.14)),
                           Rates(u(-2, 2), u(-2, 2), u(-2, 2)),
                           BodyVelocity(u(-3, 3), u(-1, 1), u(-1, 1)), Depth(u(-10, 1000)),
                           Position(u(-8000, 8000), u(-8000, 8000)))
        out.append(plant.sample(s))
        zero = rng.random() < 0.2  # exercise MAVLink 2 trailing-zero truncation
        out.append(ap.command(mc.HilCommand(t, 0.0 if zero else u(-64, 64), u(-6, 6), u(-0.3, 0.3),
                                            0.0 if zero else u(-0.3, 0.3),
                                            lockstep=rng.random() < 0.9)))
        out.append(plant.actuator_feedback(mc.HilActuatorFeedback(
            k, t, FinFeedback(u(-0.3, 0.3), u(-0.3, 0.3), u(-0.3, 0.3), u(-0.3, 0.3)),
            ThrusterFeedback(u(-64, 64), u(-6, 6)))))
        out.append(ap.ap_status(ApStatus(rng.choice(list(ApMode)),
                                         rng.choice(list(FailsafeCause)),
                                         rng.randrange(65536), rng.randrange(65536))))
    return b"".join(out)


def _c_pack(c, m) -> bytes:
    """Rebuild pymavlink message ``m`` with the generated C, same ids and sequence number."""
    ffi, lib = c.ffi, c.lib
    out = ffi.new("uint8_t[280]")
    ids = (m.get_srcSystem(), m.get_srcComponent(), m.get_seq())
    name = m.get_type()
    if name == "HIL_ACTUATOR_CONTROLS":
        n = lib.tork_harness_pack_hil_actuator_controls(*ids, m.time_usec,
                                                        ffi.new("float[16]", m.controls),
                                                        m.mode, m.flags, out)
    elif name == "HIL_STATE_QUATERNION":
        n = lib.tork_harness_pack_hil_state_quaternion(
            *ids, m.time_usec, ffi.new("float[4]", m.attitude_quaternion), m.rollspeed,
            m.pitchspeed, m.yawspeed, m.lat, m.lon, m.alt, m.vx, m.vy, m.vz, out)
    elif name == "TORK_HIL_TICK":
        n = lib.tork_harness_pack_tork_hil_tick(*ids, m.time_usec, m.tick, m.version, out)
    elif name == "TORK_HIL_NAV":
        n = lib.tork_harness_pack_tork_hil_nav(*ids, m.time_usec, m.tick, m.u, m.v, m.w,
                                               m.depth, m.x, m.y, out)
    elif name == "TORK_HIL_ACTUATOR_FEEDBACK":
        n = lib.tork_harness_pack_tork_hil_actuator_feedback(
            *ids, m.time_usec, m.tick, ffi.new("float[4]", m.fin_angles), m.x_prop, m.k_prop,
            out)
    elif name == "TORK_AP_STATUS":
        n = lib.tork_harness_pack_tork_ap_status(*ids, m.mode, m.failsafe_cause, m.error_flags,
                                                 m.overrun_count, out)
    else:
        raise AssertionError(name)
    return bytes(ffi.buffer(out, n))


def _c_parse(c, data: bytes):
    ffi, lib = c.ffi, c.lib
    cap = 4 * ROUNDS * 6
    out = ffi.new("tork_harness_msg_t[]", cap)
    bad = ffi.new("uint32_t *")
    n = lib.tork_harness_parse(data, len(data), out, cap, bad)
    msgs = []
    for i in range(min(n, cap)):
        r = out[i]
        values: dict[str, list[float]] = {}
        for k in range(r.nvalues):
            values.setdefault(ffi.string(r.names[k]).decode(), []).append(r.values[k])
        msgs.append((r.msgid, r.seq, r.sysid, r.compid, values))
    return msgs, bad[0]


def _py_values(m) -> dict[str, list[float]]:
    out = {}
    for name in m.get_fieldnames():
        v = getattr(m, name)
        out[name] = [float(x) for x in v] if isinstance(v, list) else [float(v)]
    return out


def test_python_packets_equal_c_packets(c):
    data = _traffic(random.Random(5))
    msgs = mavlink.MAVLink(None).parse_buffer(data)
    assert msgs is not None and len(msgs) == 6 * ROUNDS
    types = set()
    for m in msgs:
        assert _c_pack(c, m) == bytes(m.get_msgbuf()), m.get_type()
        types.add(m.get_type())
    assert types == {"HIL_STATE_QUATERNION", "TORK_HIL_NAV", "TORK_HIL_TICK",
                     "HIL_ACTUATOR_CONTROLS", "TORK_HIL_ACTUATOR_FEEDBACK", "TORK_AP_STATUS"}
    # some packets were truncated by MAVLink 2's trailing-zero rule on both sides
    assert any(len(m.get_msgbuf()) < 12 + m.__class__.unpacker.size for m in msgs)


def test_c_parser_reads_python_packets(c):
    data = _traffic(random.Random(6))
    py = mavlink.MAVLink(None).parse_buffer(data)
    got, bad = _c_parse(c, data)
    assert bad == 0 and len(got) == len(py) == 6 * ROUNDS
    for (msgid, seq, sysid, compid, values), m in zip(got, py, strict=True):
        assert (msgid, seq, sysid, compid) == (m.get_msgId(), m.get_seq(), m.get_srcSystem(),
                                               m.get_srcComponent())
        assert values == _py_values(m), m.get_type()


def test_both_parsers_agree_on_a_stream_with_garbage(c):
    rng = random.Random(9)
    packets = [m.get_msgbuf() for m in
               mavlink.MAVLink(None).parse_buffer(_traffic(random.Random(8)))[:300]]
    # garbage without start markers, so neither parser may lose a packet
    junk = [bytes(b for b in rng.randbytes(rng.randrange(30)) if b not in (0xFD, 0xFE))
            for _ in packets]
    stream = b"".join(j + bytes(p) for j, p in zip(junk, packets, strict=True))
    got, _bad = _c_parse(c, stream)
    assert [g[1] for g in got] == [p[4] for p in packets]  # same sequence numbers
    dec = mc.MavlinkDecoder()  # datagrams: the junk ones refused, the packets whole
    typed = [d for j, p in zip(junk, packets, strict=True)
             for d in (dec.feed(j) if j else []) + dec.feed(p) if d.message is not None]
    assert len(typed) == len(packets)


def test_float32_is_the_wire_precision(c):
    cmd = mc.HilCommand(1.0, math.pi, -math.e, 0.1, -0.1)
    q = mc.quantize_command(cmd)  # normalized on the wire: float32 of value / full scale
    fin = math.radians(40.0)
    assert (q.x_prop_n, q.k_prop_nm, q.delta_s_rad) == (
        _f32(math.pi / 64.0) * 64.0, _f32(-math.e / 6.5) * 6.5, _f32(0.1 / fin) * fin)
