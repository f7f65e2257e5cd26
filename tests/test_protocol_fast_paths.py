"""The fast paths of the codecs against their reference paths (cantools, pymavlink).

``TorkCanCodec.encode/decode`` run per-frame functions compiled from the DBC at load, and
``MavlinkEncoder`` / ``MavlinkDecoder`` pack and unpack the HIL link's messages with the dialect's
struct formats; the reference paths are the same classes built with ``fast=False``. Here both
must give the same bytes, the same decoded messages (compared by ``repr``, so that -0.0 and
every float bit count), the same statuses and counters, and the same exceptions with the same
messages, on many random messages of every frame and message type, values at and beyond the
edges of the ranges, odd types, and hostile frames and streams. The golden tests against the C
(``test_protocol_golden_c.py``, ``test_protocol_mavlink_c.py``) run on the fast paths.
"""

from __future__ import annotations

import enum
import inspect
import math
import random
import struct

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as stock_common

from protocol import mavlink_codec as mc
from protocol.can import e2e
from protocol.can.binding import Conversion
from protocol.can_codec import (
    ActuatorState,
    ApErrorFlags,
    ApMode,
    ApStatus,
    Attitude,
    BodyVelocity,
    DecodeStatus,
    Depth,
    E2EReceiver,
    E2ESender,
    FailsafeCause,
    FinFeedback,
    Position,
    Rates,
    ThrusterFeedback,
    Tick,
    TorkCanCodec,
    default_codec,
)
from protocol.errors import DefinitionError, ProtocolError
from protocol.generated import mavlink_tork as mavlink
from protocol.generated import tork_can_fast
from protocol.mavlink import framing, layout

FAST = default_codec()
REF = TorkCanCodec(fast=False)
FRAMES = FAST.frames


def _outcome(fn, *args):
    """What a call gives: ("ok", repr of the result) or (exception type, message)."""
    try:
        return "ok", repr(fn(*args))
    except Exception as exc:  # the exception is the outcome compared
        return type(exc), str(exc)


# --- CAN: E2E CRC ------------------------------------------------------------------------------

def test_crc_resume_python_equals_fastcrc_and_the_reference():
    rng = random.Random(1)
    for n in range(0, 12):
        for _ in range(40):
            prefix, data = rng.randbytes(rng.randrange(4)), rng.randbytes(n)
            crc = e2e.crc8_h2f(prefix)
            want = e2e.crc8_h2f(prefix + data)
            assert e2e._crc8_h2f_resume_py(data, crc) == want
            assert e2e.crc8_h2f_resume(data, crc) == want


def test_codec_with_the_python_crc_gives_the_same_frames(monkeypatch):
    monkeypatch.setattr(e2e, "crc8_h2f_resume", e2e._crc8_h2f_resume_py)
    slow_crc = TorkCanCodec()
    rng = random.Random(2)
    for info in FRAMES:
        for _ in range(50):
            msg = _random_message(rng, info, valid=True)
            counter = rng.randrange(16)
            frame = FAST.encode(msg, counter)
            assert slow_crc.encode(msg, counter) == frame
            assert repr(slow_crc.decode(*frame)) == repr(FAST.decode(*frame))


# --- CAN: random messages of every frame -------------------------------------------------------

class _Odd(enum.IntEnum):
    ZERO = 0
    ONE = 1


def _signals(info):
    return FAST._frame(info.frame_id).signals


def _random_float_value(rng: random.Random, sig, valid: bool) -> object:
    lo, hi = sig.raw_min, sig.raw_max
    if valid:
        raw = rng.randint(lo, hi)
    else:
        raw = rng.choice([rng.randint(lo - 3, hi + 3), lo, hi, lo - 1, hi + 1,
                          rng.randint(2 * lo, 2 * hi)])
    frac = rng.choice([0.0, 0.5, -0.5, 0.49999999999, -0.49999999999, rng.uniform(-0.5, 0.5)])
    if valid and (raw == lo and frac < 0 or raw == hi and frac > 0):
        frac = 0.0
    phys = (raw + frac) * sig.scale + sig.offset
    if sig.bind.conversion is Conversion.DEG_WRAP and rng.random() < 0.3:
        phys += rng.choice([-720.0, -360.0, 360.0, 720.0])
    if sig.bind.conversion is Conversion.SI_WRAP and rng.random() < 0.3:  # beyond one span
        phys += (hi - lo + 1) * sig.scale * rng.choice([1, 2, 2637])
    si = sig.bind.conversion in (Conversion.SI, Conversion.SI_WRAP)
    value = phys if si else math.radians(phys)
    if not valid and rng.random() < 0.3:
        return rng.choice([math.nan, math.inf, -math.inf, 1e308, -1e308, 10**400, 3, -0.0, 0,
                           True, False, "1.0", None, np.float64(value), np.float32(value),
                           np.int64(1), -0.0])
    if rng.random() < 0.05:
        return rng.choice([-0.0, 0.0, np.float64(value)])
    return value


def _random_int_value(rng: random.Random, sig, valid: bool) -> object:
    lo, hi = sig.raw_min, sig.raw_max
    if valid:
        return rng.choice([rng.randint(lo, hi), lo, hi])
    return rng.choice([rng.randint(lo - 3, hi + 3), lo - 1, hi + 1, True, False, 1.0, None,
                       "3", np.int64(hi), _Odd.ONE, ApErrorFlags.NAV_STALE, 2**70])


def _random_enum_value(rng: random.Random, sig, valid: bool) -> object:
    members = list(sig.bind.enum_type)
    if valid:
        return rng.choice(members)
    return rng.choice([rng.choice(members), int(rng.choice(members)), len(members),
                       -1, 1.0, True, None, "OK", _Odd.ONE, 2.5, [1]])


def _random_message(rng: random.Random, info, valid: bool):
    values = {}
    for sig in _signals(info):
        kind = sig.bind.conversion
        if kind in (Conversion.SI, Conversion.DEG, Conversion.DEG_WRAP, Conversion.SI_WRAP):
            v = _random_float_value(rng, sig, valid)
        elif kind is Conversion.INT:
            v = _random_int_value(rng, sig, valid)
        elif kind is Conversion.BOOL:
            v = rng.choice([True, False]) if valid else rng.choice([True, False, 1, 0, None])
        else:
            v = _random_enum_value(rng, sig, valid)
        values[sig.bind.field] = v
    return info.message_type(**values)


@pytest.mark.parametrize("info", FRAMES, ids=lambda i: i.name)
def test_fast_encode_equals_cantools_on_valid_messages(info):
    rng = random.Random(info.frame_id)
    fast = FAST._fast_encode[info.message_type]
    for _ in range(1500):
        msg = _random_message(rng, info, valid=True)
        counter = rng.randrange(16)
        ref = REF.encode(msg, counter)
        if all(type(getattr(msg, s.bind.field)) is float for s in _signals(info)
               if s.bind.conversion in (Conversion.SI, Conversion.DEG, Conversion.DEG_WRAP)):
            assert fast(msg, counter) == ref, msg  # taken by the fast path itself
        assert FAST.encode(msg, counter) == ref, msg
        assert repr(FAST.decode(*ref)) == repr(REF.decode(*ref))
        assert repr(FAST.quantize(msg)) == repr(REF.quantize(msg))


@pytest.mark.parametrize("info", FRAMES, ids=lambda i: i.name)
def test_fast_encode_raises_as_cantools_on_invalid_messages(info):
    rng = random.Random(1000 + info.frame_id)
    for _ in range(1500):
        msg = _random_message(rng, info, valid=False)
        counter = rng.choice([rng.randrange(16), rng.randrange(16), -1, 16, 1.0, True, None,
                              np.int64(3), _Odd.ONE])
        assert _outcome(FAST.encode, msg, counter) == _outcome(REF.encode, msg, counter), msg


def test_fast_encode_raises_on_exactly_the_reference_edge_cases():
    deg = math.radians
    for msg in [Depth(1000.0005), Depth(1000.0004999), Depth(-10.0005), Depth(-10.00050001),
                Attitude(deg(179.995), 0.0, deg(-180.005)), Attitude(0.0, deg(90.005), 0.0),
                Attitude(0.0, deg(90.0049999), 0.0), Tick(0, 16777.2155), Tick(0, 16777.2156),
                Tick(0, -0.0005), Tick(0, -0.0004999), Depth(-0.0), Depth(1e-300),
                Depth(np.float64(3.25)), Depth(3), Depth(10**400), Depth(1e308),
                Attitude(1e306, 0.0, 0.0), Attitude(math.nan, 0.0, 0.0)]:
        assert _outcome(FAST.encode, msg, 5) == _outcome(REF.encode, msg, 5), msg
    with pytest.raises(OverflowError):  # not clipped to anything: the reference's own error
        FAST.encode(Depth(1e308), 0)


def test_not_a_message_and_unknown_type():
    assert _outcome(FAST.encode, (1.0,), 0) == _outcome(REF.encode, (1.0,), 0)
    assert _outcome(FAST.encode, None, 0)[0] is ProtocolError


# --- CAN: decode of valid, hostile and odd frames ----------------------------------------------

def _frame_with_crc(info, payload: bytes) -> bytes:
    data = bytearray(payload)
    data[0] = e2e.e2e_crc(info.data_id, data)
    return bytes(data)


@pytest.mark.parametrize("info", FRAMES, ids=lambda i: i.name)
def test_fast_decode_equals_cantools_on_random_frames(info):
    rng = random.Random(2000 + info.frame_id)
    fast = FAST._fast_decode[info.frame_id]
    frames = []
    for _ in range(600):
        raw = {s.name: rng.randint(s.raw_min, s.raw_max) for s in _signals(info)}
        frames.append(REF.encode_raw(info.name, raw, rng.randrange(16)))  # OK frames
        word = int.from_bytes(rng.randbytes(8), "little")
        frames.append(_frame_with_crc(info, word.to_bytes(8, "little")))  # mostly bad bits
        frames.append(_frame_with_crc(info, (word & info.defined_mask).to_bytes(8, "little")))
        frames.append(rng.randbytes(8))  # mostly bad CRC
        good = frames[-4]
        flipped = int.from_bytes(good, "little") ^ (1 << rng.randrange(64))
        frames.append(flipped.to_bytes(8, "little"))  # one bit flipped: BAD_CRC
    statuses = set()
    for data in frames:
        ref = REF.decode(info.frame_id, data)
        statuses.add(ref.status)
        assert repr(fast(data)) == repr(ref), data.hex()
        assert repr(fast(bytearray(data))) == repr(ref)
        assert repr(FAST.decode(info.frame_id, data)) == repr(ref)
        assert repr(FAST.decode(info.frame_id, memoryview(data))) == repr(ref)
        assert repr(FAST.decode(info.frame_id, data, True)) == repr(REF.decode(
            info.frame_id, data, True))
    assert {DecodeStatus.OK, DecodeStatus.BAD_CRC, DecodeStatus.OUT_OF_RANGE} <= statuses or (
        {DecodeStatus.OK, DecodeStatus.BAD_CRC} <= statuses)
    if info.defined_mask != 2**64 - 1:
        assert DecodeStatus.UNDEFINED_BITS in statuses


def test_fast_decode_odd_ids_lengths_and_types():
    rng = random.Random(3)
    ids = [f.frame_id for f in FRAMES] + [0, 0x7FF, 0x800, -1, True, 2**40]
    for _ in range(3000):
        fid = rng.choice(ids)
        data = rng.randbytes(rng.choice([0, 1, 7, 8, 8, 8, 9, 16]))
        if len(data) == 8 and rng.random() < 0.5 and fid in FAST._fast_decode:
            data = _frame_with_crc(FAST.info(fid), data)
        ext = rng.random() < 0.1
        for d in (data, bytearray(data), memoryview(data)):
            assert _outcome(FAST.decode, fid, d, ext) == _outcome(REF.decode, fid, d, ext)
    for fid, data in [(0x103, [0] * 8), (0x103, "12345678"), ("259", bytes(8)), (None, bytes(8)),
                      (1.0, bytes(8)), ([0x103], bytes(8))]:
        assert _outcome(FAST.decode, fid, data) == _outcome(REF.decode, fid, data)
        assert _outcome(FAST.decode, fid, data)[0] is ProtocolError


def test_receivers_agree_on_hostile_streams():
    rng = random.Random(4)
    tx = E2ESender(REF)
    pool = []
    for _ in range(300):
        info = rng.choice(FRAMES)
        msg = _random_message(rng, info, valid=True)
        pool.append(tx.encode(msg))
    rx_fast, rx_ref = E2EReceiver(FAST), E2EReceiver(REF)
    for _ in range(5000):
        fid, data = rng.choice(pool[:rng.randrange(1, len(pool) + 1)])
        r = rng.random()
        if r < 0.1:
            data = bytes([data[0] ^ 1 << rng.randrange(8)]) + data[1:]
        elif r < 0.15:
            data = data[:rng.randrange(8)]
        elif r < 0.2:
            fid = rng.choice([f.frame_id for f in FRAMES])
        a, b = rx_fast.receive(fid, data), rx_ref.receive(fid, data)
        assert repr(a) == repr(b)
    assert rx_fast.counts == rx_ref.counts
    assert rx_fast._last == rx_ref._last
    assert {DecodeStatus.OK, DecodeStatus.REPEATED_COUNTER, DecodeStatus.COUNTER_JUMP,
            DecodeStatus.BAD_CRC, DecodeStatus.WRONG_LENGTH} <= set(rx_fast.counts)


def test_decode_status_hashes_by_identity_and_counts_work():
    assert len({s: 1 for s in DecodeStatus}) == len(DecodeStatus)
    assert hash(DecodeStatus.OK) == object.__hash__(DecodeStatus.OK)
    assert list(DecodeStatus)[0] is DecodeStatus.OK  # __hash__ is not a member


def test_fast_codec_is_used_and_reference_codec_is_not():
    assert set(FAST._fast_encode) == {f.message_type for f in FRAMES}
    assert set(FAST._fast_decode) == {f.frame_id for f in FRAMES}
    assert FAST.fast and not REF.fast and not REF._fast_encode and not REF._fast_decode
    encode = FAST._fast_encode[Attitude]
    assert encode.__code__.co_filename == tork_can_fast.__file__  # a real file in tracebacks
    assert "_crc(" in inspect.getsource(encode)


# --- MAVLink: X.25 -----------------------------------------------------------------------------

def test_x25_python_table_equals_pymavlink():
    rng = random.Random(5)
    for n in range(0, 90, 7):
        data = rng.randbytes(n)
        want = mavlink._x25crc_slow(data).crc
        assert framing.x25_py(data) == want
        if mavlink.mcrf4xx is not None:
            assert mavlink.mcrf4xx(data) == want
        head = rng.randrange(n + 1)
        assert framing.x25_py(data[head:], framing.x25_py(data[:head])) == want


def test_wire_layout_is_checked_against_the_dialect():
    with pytest.raises(DefinitionError):
        layout.wire(mavlink.MAVLink_tork_hil_tick_message, (("time_usec", 1), ("tick", 1)))
    with pytest.raises(DefinitionError):
        layout.wire(mavlink.MAVLink_hil_actuator_controls_message,
                 (("time_usec", 1), ("controls", 16), ("mode", 1), ("flags", 1)))


# --- MAVLink: encoder --------------------------------------------------------------------------

F32_MAX = 3.4028234663852886e38
F32_ABOVE = math.nextafter(F32_MAX, math.inf)


def _float(rng: random.Random, lo: float, hi: float, hostile: bool) -> object:
    if hostile and rng.random() < 0.15:
        return rng.choice([math.nan, math.inf, -math.inf, F32_MAX, -F32_MAX, F32_ABOVE,
                           -F32_ABOVE, 1e39, 0, 3, True, None, "1", np.float64(0.25),
                           np.float32(0.5), -0.0, 1e-45, 10**400])
    if rng.random() < 0.1:
        return rng.choice([0.0, -0.0, float(lo), float(hi)])
    return rng.uniform(lo, hi)


def _time(rng: random.Random, hostile: bool) -> object:
    r = rng.random()
    if hostile and r < 0.15:
        return rng.choice([-1e-6, -0.0, math.nan, math.inf, 1e14, 2e13, 1.8446744073709552e13,
                           1e300, 1e303, 0, 1, True, None, np.float64(0.5)])
    if r < 0.3:  # exact and near ties of the 1 us rounding
        return (rng.randrange(10**7) + rng.choice([0.5, 0.4999999, 0.5000001])) / 1e6
    return rng.uniform(0.0, 1e5)


def _int(rng: random.Random, hi: int, hostile: bool) -> object:
    if hostile and rng.random() < 0.15:
        return rng.choice([-1, hi + 1, 2**64, True, 1.0, None, np.int64(3), _Odd.ONE])
    return rng.choice([0, hi, rng.randrange(hi + 1)])


def _random_sample(rng: random.Random, hostile: bool, w_max: float = 400.0) -> mc.PlantSample:
    """A random sample; ``w_max`` beyond 327 m/s can overflow the int16 NED cm/s."""
    f = _float
    return mc.PlantSample(
        tick=Tick(_int(rng, 2**32 - 1, hostile), _time(rng, hostile), _int(rng, 255, hostile)),
        attitude=Attitude(f(rng, -4, 4, hostile), f(rng, -1.6, 1.6, hostile),
                          f(rng, -4, 4, hostile)),
        rates=Rates(f(rng, -5, 5, hostile), f(rng, -5, 5, hostile), f(rng, -5, 5, hostile)),
        velocity=BodyVelocity(f(rng, -20, 20, hostile), f(rng, -20, 20, hostile),
                              f(rng, -w_max, w_max, hostile)),
        depth=Depth(f(rng, -10, 1000, hostile)),
        position=Position(f(rng, -8000, 8000, hostile), f(rng, -8000, 8000, hostile)))


def _random_command(rng: random.Random, hostile: bool) -> mc.HilCommand:
    lockstep = rng.choice([True, False]) if not hostile or rng.random() < 0.9 else rng.choice(
        [1, 0, None, np.bool_(True)])
    return mc.HilCommand(_time(rng, hostile), _float(rng, -64, 64, hostile),
                         _float(rng, -6.5, 6.5, hostile), _float(rng, -0.698, 0.698, hostile),
                         _float(rng, -0.698, 0.698, hostile), lockstep)  # the full scales


def _random_feedback(rng: random.Random, hostile: bool) -> mc.HilActuatorFeedback:
    f = _float
    return mc.HilActuatorFeedback(
        _int(rng, 2**32 - 1, hostile), _time(rng, hostile),
        FinFeedback(f(rng, -1, 1, hostile), f(rng, -1, 1, hostile), f(rng, -1, 1, hostile),
                    f(rng, -1, 1, hostile)),
        ThrusterFeedback(f(rng, -64, 64, hostile), f(rng, -6.5, 6.5, hostile)))


def _random_status(rng: random.Random, hostile: bool) -> ApStatus:
    if hostile and rng.random() < 0.3:
        mode = rng.choice([1, 7, -1, None, ActuatorState.OK, True, 1.0])
        cause = rng.choice([0, 9, FailsafeCause.NONE, None])
    else:
        mode, cause = rng.choice(list(ApMode)), rng.choice(list(FailsafeCause))
    flags = rng.choice([0, 0xFFFF, ApErrorFlags.E2E_REJECT | ApErrorFlags.SENSOR_IMPLAUSIBLE,
                        rng.randrange(0x10000)] + ([0x10000, -1, True, 1.0] if hostile else []))
    return ApStatus(mode, cause, flags, _int(rng, 0xFFFF, hostile))


ENCODERS = {"sample": _random_sample, "command": _random_command,
            "actuator_feedback": _random_feedback, "ap_status": _random_status}


@pytest.mark.parametrize("hostile", [False, True], ids=["valid", "hostile"])
def test_fast_encoder_is_byte_identical_to_pymavlink(hostile):
    rng = random.Random(6 + hostile)
    fast = mc.MavlinkEncoder(*mc.PLANT_ID)
    ref = mc.MavlinkEncoder(*mc.PLANT_ID, fast=False)
    assert fast.fast and not ref.fast
    seen_errors = 0
    for i in range(2500):  # several wraps of the 8-bit sequence number
        name = rng.choice(list(ENCODERS))
        msg = ENCODERS[name](rng, hostile)
        a, b = _outcome(getattr(fast, name), msg), _outcome(getattr(ref, name), msg)
        assert a == b, (name, msg)
        seen_errors += a[0] != "ok"
        assert fast.seq == ref.seq
        if i % 50 == 0:  # pymavlink-packed messages in between share the sequence number
            assert fast.heartbeat(ApMode.RUNNING) == ref.heartbeat(ApMode.RUNNING)
    assert (seen_errors > 100) == hostile


def test_fast_encoder_takes_valid_messages_itself():
    rng = random.Random(8)
    fast = mc.MavlinkEncoder(*mc.AUTOPILOT_ID)
    ref = mc.MavlinkEncoder(*mc.AUTOPILOT_ID, fast=False)
    for _ in range(300):
        s, c = _random_sample(rng, False, w_max=20.0), _random_command(rng, False)
        fb, st = _random_feedback(rng, False), _random_status(rng, False)
        if rng.random() < 0.5:
            s = _random_sample(rng, False, w_max=20.0)
        assert fast._sample_fast(s) == ref.sample(s)
        assert fast._command_fast(c) == ref.command(c)
        assert fast._actuator_feedback_fast(fb) == ref.actuator_feedback(fb)
        assert fast._ap_status_fast(st) == ref.ap_status(st)


def _edge_samples():
    base = _random_sample(random.Random(10), False, w_max=20.0)
    level = Attitude(0.0, 0.0, 0.0)
    out = []
    for delta in (-0.6, -0.5, -0.4999, 0.0, 0.4999, 0.5, 0.6):
        for alt in (2**31 + delta, -2**31 - 1 + delta):  # alt (mm) = -depth * 1000
            out.append(mc.PlantSample(base.tick, level, base.rates, base.velocity,
                                      Depth(-alt / 1000.0), base.position))
        for vx in (32767.5 + delta, -32768.5 + delta):  # NED cm/s; level: north = u
            out.append(mc.PlantSample(base.tick, level, base.rates,
                                      BodyVelocity(vx / 100.0, 0.0, 0.0), base.depth,
                                      base.position))
    for t in (2**64 / 1e6, math.nextafter(2**64 / 1e6, 0.0), 1.8446744073709550e13,
              math.nextafter(0.0, 1.0), 0.0000005, 0.0000015, 0.0000025):
        out.append(mc.PlantSample(Tick(2**32 - 1, t, 255), *_fields(base)[1:]))
    out.append(mc.PlantSample(Tick(2**32, 1.0), *_fields(base)[1:]))
    for v in (F32_MAX, -F32_MAX, F32_ABOVE):
        out.append(mc.PlantSample(base.tick, base.attitude, Rates(v, 0.0, 0.0), base.velocity,
                                  base.depth, base.position))
    return out


def _fields(s: mc.PlantSample) -> tuple:
    return s.tick, s.attitude, s.rates, s.velocity, s.depth, s.position


def test_fast_encoder_edges_of_the_integer_fields():
    fast = mc.MavlinkEncoder(*mc.PLANT_ID)
    ref = mc.MavlinkEncoder(*mc.PLANT_ID, fast=False)
    outcomes = [(_outcome(fast.sample, s), _outcome(ref.sample, s)) for s in _edge_samples()]
    for (a, b), s in zip(outcomes, _edge_samples(), strict=True):
        assert a == b, s
    kinds = {a[0] for a, _ in outcomes}
    assert kinds == {"ok", ProtocolError}
    for t in (2**64 / 1e6, 0.0000025, 1e300):
        cmd = mc.HilCommand(t, 1.0, 0.0, 0.0, 0.0)
        assert _outcome(fast.command, cmd) == _outcome(ref.command, cmd)


def test_payload_truncation_matches_pymavlink_including_all_zero():
    fast = mc.MavlinkEncoder(3, 4)
    ref = mc.MavlinkEncoder(3, 4, fast=False)
    zero = mc.HilActuatorFeedback(0, 0.0, FinFeedback(0.0, 0.0, 0.0, 0.0),
                                  ThrusterFeedback(0.0, -0.0))
    assert fast.actuator_feedback(zero) == ref.actuator_feedback(zero)
    status = ApStatus(ApMode.INIT, FailsafeCause.NONE, 0, 0)
    pkt = fast.ap_status(status)
    assert pkt == ref.ap_status(status) and pkt[1] == 1  # one zero byte kept


def test_encoder_with_ids_beyond_a_byte_falls_back_to_pymavlink():
    for ids in [(256, 1), (1, -1)]:
        fast, ref = mc.MavlinkEncoder(*ids), mc.MavlinkEncoder(*ids, fast=False)
        assert not fast.fast
        cmd = mc.HilCommand(0.5, 1.0, 0.0, 0.0, 0.0)
        assert _outcome(fast.command, cmd) == _outcome(ref.command, cmd)
        assert _outcome(fast.command, cmd)[0] is ProtocolError


# --- MAVLink: decoder --------------------------------------------------------------------------

def _forged(msg_id: int, payload: bytes, crc_extra: int | None, seq: int = 0,
            src: tuple[int, int] = (1, 25)) -> bytes:
    """A MAVLink 2 packet with any payload length; CRC right when ``crc_extra`` is given."""
    head = struct.pack("<BBBBBBBHB", 0xFD, len(payload), 0, 0, seq, *src, msg_id & 0xFFFF,
                       msg_id >> 16)
    body = head + payload
    crc = framing.x25_py(body[1:] + bytes([crc_extra])) if crc_extra is not None else 0x1234
    return body + struct.pack("<H", crc)


def _link_packets(rng: random.Random) -> list[bytes]:
    plant = mc.MavlinkEncoder(*mc.PLANT_ID)
    autopilot = mc.MavlinkEncoder(*mc.AUTOPILOT_ID)
    gcs = stock_common.MAVLink(None, srcSystem=255, srcComponent=190)
    raw = mavlink.MAVLink(None, srcSystem=1, srcComponent=25)
    out = []
    for k in range(60):
        out.append(plant.sample(_random_sample(rng, False, w_max=20.0)))
        out.append(autopilot.command(_random_command(rng, False)))
        out.append(plant.actuator_feedback(_random_feedback(rng, False)))
        out.append(autopilot.ap_status(_random_status(rng, False)))
        out.append(gcs.heartbeat_encode(6, 8, 0, 0, 0).pack(gcs))
        # invalid content with valid CRCs, by pymavlink's own encoder
        out.append(raw.tork_hil_nav_encode(k, k, math.nan, 0, 0, 0, 0, 0).pack(raw))
        out.append(raw.hil_state_quaternion_encode(k, [0.5, 0, 0, 0], 0, 0, 0, 0, 0, 0, 0, 0,
                                                   0, 0, 0, 0, 0, 0).pack(raw))
        out.append(raw.hil_actuator_controls_encode(k, [0.0] * 15 + [1.0], 0, 1).pack(raw))
        out.append(raw.hil_actuator_controls_encode(k, [0.0] * 16, 0, 2).pack(raw))
        out.append(raw.tork_ap_status_encode(7, 0, 0, 0).pack(raw))
        out.append(raw.tork_hil_tick_encode(2**64 - 1, 2**32 - 1, 255).pack(raw))
        # forged lengths: payload longer than the dialect's, truncated to nothing, bad CRC,
        # an id the dialect lacks
        for w in (layout.W_TICK, layout.W_STATE, layout.W_CONTROLS, layout.W_AP_STATUS):
            extra = w.crc_extra[0]
            full = rng.randbytes(w.struct.size)
            out.append(_forged(w.msg_id, full + rng.randbytes(rng.randrange(1, 9)), extra, k))
            out.append(_forged(w.msg_id, full[:rng.randrange(w.struct.size)], extra, k))
            out.append(_forged(w.msg_id, b"", extra, k))
            out.append(_forged(w.msg_id, full, None, k))
        out.append(_forged(47899, rng.randbytes(10), 0, k))
    # every float field of every message non-finite in turn (in an otherwise valid message),
    # and each unused control set
    bases = {layout.W_STATE: (7, 1.0, 0.0, 0.0, 0.0, 0.1, 0.2, 0.3) + (0,) * 11,
             layout.W_NAV: (7, 7, 1.0, 0.1, 0.2, 10.0, 5.0, 6.0),
             layout.W_FEEDBACK: (7, 7, 0.1, 0.1, -0.1, -0.1, 3.0, 0.3),
             layout.W_CONTROLS: (7, 1, 3.0, 0.3, 0.1, 0.1) + (0.0,) * 12 + (137,)}
    for w, base in bases.items():
        for i, v in enumerate(base):
            if type(v) is float:
                for bad in (math.nan, math.inf, -math.inf, 1.0):
                    fields = list(base)
                    fields[i] = bad
                    out.append(_forged(w.msg_id, w.struct.pack(*fields), w.crc_extra[0]))
    return out


def _hostile_datagrams(rng: random.Random, packets: list[bytes]) -> list[bytes]:
    out = []
    for p in packets:
        r = rng.random()
        if r < 0.1:
            i = rng.randrange(len(p))
            p = p[:i] + bytes([p[i] ^ (1 << rng.randrange(8))]) + p[i + 1:]
        elif r < 0.15:
            p = p[:rng.randrange(len(p))]
        elif r < 0.2:
            out.append(p)  # repeated sequence number
        elif r < 0.25:
            p = p + p  # repeated in one datagram
        if rng.random() < 0.2:
            out.append(bytes([0xFD]) + rng.randbytes(rng.randrange(30)))
        out.append(p)
    return out


@pytest.mark.parametrize("seed", range(4))
def test_fast_decoder_equals_pymavlink_on_hostile_streams(seed):
    rng = random.Random(100 + seed)
    packets = _link_packets(rng)
    rng.shuffle(packets)
    datagrams = _hostile_datagrams(rng, packets) if seed else packets
    fast, ref = mc.MavlinkDecoder(), mc.MavlinkDecoder(fast=False)
    assert fast.fast and not ref.fast
    got_fast, got_ref = [], []
    for datagram in datagrams:
        got_fast += fast.feed(datagram)
        got_ref += ref.feed(bytearray(datagram))
    assert [repr(d) for d in got_fast] == [repr(d) for d in got_ref]
    assert fast.counts == ref.counts and fast.garbage_bytes == ref.garbage_bytes
    assert fast._last_seq == ref._last_seq
    statuses = set(fast.counts)
    assert {DecodeStatus.OK, DecodeStatus.UNKNOWN_ID, DecodeStatus.OUT_OF_RANGE,
            DecodeStatus.BAD_CRC} <= statuses


def test_fast_decoder_handles_the_link_itself():
    enc = mc.MavlinkEncoder(*mc.PLANT_ID)
    pkt = bytearray(enc.sample(_random_sample(random.Random(9), False, w_max=20.0)))
    total = 12 + pkt[1]
    decoded, verified = mc.MavlinkDecoder()._decode_fast(bytes(pkt), total)
    assert verified and decoded.ok and isinstance(decoded.message, mc.HilState)
    assert mc.MavlinkDecoder()._decode_fast(bytearray(_forged(0, bytes(9), 50)), 21) is None
