"""The typed CAN codec: zero case, golden frames, strictness tables, E2E state, properties.

Properties (hypothesis): every message the wire can carry round-trips to within half an LSB
of its signal's resolution, quantize() is idempotent, and decode of arbitrary input never
raises and never reports OK for a frame that does not re-encode to itself.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from protocol.can.e2e import e2e_crc
from protocol.can.golden import GOLDEN_MESSAGES, golden_frames
from protocol.can_codec import (
    ActuatorState,
    ApMode,
    ApStatus,
    Attitude,
    BodyVelocity,
    Decoded,
    DecodeStatus,
    Depth,
    E2EReceiver,
    E2ESender,
    FailsafeCause,
    FinCommand,
    FinFeedback,
    FinStatus,
    NavState,
    NavStatus,
    PlantState,
    Position,
    Rates,
    SimStatus,
    ThrusterCommand,
    ThrusterFeedback,
    ThrusterStatus,
    Tick,
    TorkCanCodec,
    default_codec,
    quantize,
    round_half_away,
    tick_echo_of,
)
from protocol.errors import ProtocolError

CODEC = default_codec()
DEG = math.radians


# --- zero case ---------------------------------------------------------------------------------

def test_zero_messages_encode_to_crc_and_counter_only():
    for msg in (FinCommand(0.0, 0.0, 0.0, 0.0), Depth(0.0), Position(0.0, 0.0)):
        frame_id, data = CODEC.encode(msg, 0)
        assert data[1:] == bytes(7)
        assert data[0] == e2e_crc(CODEC.info(type(msg)).data_id, data)
        d = CODEC.decode(frame_id, data)
        assert d == Decoded(DecodeStatus.OK, msg, 0)


# --- golden frames: fixed bytes, hand-checked layout --------------------------------------------

def test_golden_tick_layout_by_hand():
    frame_id, data = CODEC.encode(Tick(tick=0x89123456, sim_time_s=0x0ABCDE / 1000.0,
                                       version=2), 7)
    assert frame_id == 0x010
    # byte1 = version << 4 | counter; bytes 2..5 tick LE (32 bits); bytes 6..7 the time's low
    # 16 bits of ms LE (0x0ABCDE ms -> 0xBCDE)
    assert data[1:] == bytes([0x27, 0x56, 0x34, 0x12, 0x89, 0xDE, 0xBC])
    assert data[0] == e2e_crc(0x5410, data)


def test_golden_fin_command_layout_by_hand():
    # 10.00 deg = raw 1000 = 0x3E8, 13-bit fields from bit 12
    _, data = CODEC.encode(FinCommand(DEG(10.0), 0.0, 0.0, DEG(-0.01)), 1)
    word = int.from_bytes(data, "little")
    assert (word >> 8) & 0xF == 1
    assert (word >> 12) & 0x1FFF == 1000
    assert (word >> 25) & 0x1FFF == 0 and (word >> 38) & 0x1FFF == 0
    assert (word >> 51) & 0x1FFF == 0x1FFF  # -1 in 13-bit two's complement


def test_golden_frames_decode_back_to_their_messages():
    for (msg, counter), (frame_id, data) in zip(GOLDEN_MESSAGES, golden_frames(), strict=True):
        d = CODEC.decode(frame_id, data)
        assert d.status is DecodeStatus.OK and d.counter == counter
        assert d.message == quantize(msg)


def test_every_frame_has_a_golden_message():
    assert sorted(CODEC.info(type(m)).frame_id for m, _ in GOLDEN_MESSAGES) == sorted(
        f.frame_id for f in CODEC.frames)


# --- quantisation and rounding -----------------------------------------------------------------

@pytest.mark.parametrize("x,expected", [
    (0.5, 1), (-0.5, -1), (1.5, 2), (2.5, 3), (-2.5, -3), (0.49999999999999994, 0),
    (1e15 + 0.5, 10**15 + 1), (-0.0, 0), (3.0, 3), (-3.7, -4),
])
def test_round_half_away_matches_c_round(x, expected):
    assert round_half_away(x) == expected


def test_rounding_is_half_away_from_zero_not_bankers():
    # 0.0125 / 0.001 == 12.5 exactly in IEEE double: C round() gives 13, Python round() 12
    assert 0.0125 / 0.001 == 12.5 and round(12.5) == 12
    raw = CODEC.to_raw(BodyVelocity(0.0125, -0.0125, 0.0025))
    assert raw == {"U": 13, "V": -13, "W": 3}


def test_psi_and_phi_wrap_into_minus_pi_pi():
    q = quantize(Attitude(phi_rad=DEG(190.0), theta_rad=0.0, psi_rad=DEG(-181.0)))
    assert math.isclose(math.degrees(q.phi_rad), -170.0, abs_tol=1e-9)
    assert math.isclose(math.degrees(q.psi_rad), 179.0, abs_tol=1e-9)
    # 179.996 deg rounds to 180.00 which wraps to -180.00: never outside [-180, 180)
    q = quantize(Attitude(0.0, 0.0, DEG(179.996)))
    assert math.isclose(math.degrees(q.psi_rad), -180.0, abs_tol=1e-9)


def test_quantize_is_the_wire():
    msg = ThrusterCommand(x_prop_n=3.8604, k_prop_nm=-0.54316, tick_echo=12)
    assert quantize(msg) == ThrusterCommand(3.86, -0.5432, 12)


# --- strictness tables -------------------------------------------------------------------------

OUT_OF_RANGE = [
    FinCommand(DEG(40.01), 0.0, 0.0, 0.0),
    FinCommand(0.0, 0.0, 0.0, DEG(-40.006)),
    ThrusterCommand(64.001, 0.0, 0),
    ThrusterCommand(0.0, -6.50006, 0),
    ThrusterCommand(0.0, 0.0, 65536),
    ThrusterCommand(0.0, 0.0, -1),
    Tick(2**32, 0.0),
    Tick(-1, 0.0),
    Tick(0, -0.001),  # the time wraps from 0 upwards only: below 0 is an error
    Tick(0, -0.0005),  # rounds to -1 ms
    Tick(0, 0.0, version=16),
    Attitude(0.0, DEG(90.006), 0.0),
    Rates(DEG(320.01), 0.0, 0.0),
    BodyVelocity(0.0, 20.0006, 0.0),
    Depth(-10.001),
    Depth(1000.0006),
    Position(8000.001, 0.0),
    ApStatus(ApMode.RUNNING, FailsafeCause.NONE, 65536, 0),
    ApStatus(ApMode.RUNNING, FailsafeCause.NONE, 0, -1),
    FinStatus(ActuatorState.OK, 65536, 0),
    SimStatus(PlantState.RUNNING, 70000),
]


@pytest.mark.parametrize("msg", OUT_OF_RANGE, ids=repr)
def test_out_of_range_raises_never_clips(msg):
    with pytest.raises(ProtocolError):
        CODEC.encode(msg, 0)


NONFINITE_AND_TYPES = [
    FinCommand(math.nan, 0.0, 0.0, 0.0),
    Depth(math.inf),
    Position(-math.inf, 0.0),
    Attitude(0.0, 0.0, math.nan),  # wrapping never hides a NaN
    Rates(0.0, "0.1", 0.0),  # type: ignore[arg-type]
    ThrusterCommand(1.0, 1.0, 1.5),  # type: ignore[arg-type]
    ThrusterCommand(True, 0.0, 0),  # type: ignore[arg-type]
    Tick(1.0, 0.0),  # type: ignore[arg-type]
    ApStatus(7, FailsafeCause.NONE, 0, 0),  # type: ignore[arg-type]
    NavStatus(NavState.OK, 1, True, True, True, True),  # type: ignore[arg-type]
]


@pytest.mark.parametrize("msg", NONFINITE_AND_TYPES, ids=repr)
def test_nonfinite_and_wrong_types_raise(msg):
    with pytest.raises(ProtocolError):
        CODEC.encode(msg, 0)


@pytest.mark.parametrize("counter", [-1, 16, 1.0, None, True])
def test_bad_counter_raises(counter):
    with pytest.raises(ProtocolError):
        CODEC.encode(Depth(1.0), counter)  # type: ignore[arg-type]


def test_encode_raw_is_strict_too():
    with pytest.raises(ProtocolError):
        CODEC.encode_raw("NAV_Depth", {"Depth": 1_000_001}, 0)
    with pytest.raises(ProtocolError):
        CODEC.encode_raw("NAV_Depth", {}, 0)
    with pytest.raises(ProtocolError):
        CODEC.encode_raw("NAV_Depth", {"Depth": 1, "Extra": 2}, 0)
    assert CODEC.encode_raw("NAV_Depth", {"Depth": 12346}, 0) == CODEC.encode(Depth(12.346), 0)[1]


def test_not_a_message_raises():
    with pytest.raises(ProtocolError):
        CODEC.encode((1.0, 2.0), 0)  # type: ignore[arg-type]


def test_edges_of_the_range_are_accepted():
    for msg in (FinCommand(DEG(40.0), DEG(-40.0), 0.0, 0.0), ThrusterCommand(-64.0, 6.5, 65535),
                Depth(1000.0), Depth(-10.0), Position(-8000.0, 8000.0),
                Tick(2**32 - 1, 65.535, 15), Tick(2**32 - 1, 16777.2156, 15)):
        assert CODEC.decode(*CODEC.encode(msg, 15)).status is DecodeStatus.OK


# --- decode statuses ---------------------------------------------------------------------------

def _frame(msg, counter=0):
    return CODEC.encode(msg, counter)


def _with_raw(frame_name: str, raw: dict[str, int], counter: int = 0) -> bytes:
    """A frame with CRC fixed up whose raw values the strict encoder would refuse."""
    m = CODEC.db.get_message_by_name(frame_name)
    data = bytearray(m.encode({"Crc": 0, "Counter": counter, **raw}, scaling=False,
                              strict=False))
    data[0] = e2e_crc(CODEC.info(frame_name).data_id, data)
    return bytes(data)


def test_status_wrong_length_unknown_id_extended():
    frame_id, data = _frame(Depth(5.0))
    assert CODEC.decode(frame_id, data[:7]).status is DecodeStatus.WRONG_LENGTH
    assert CODEC.decode(frame_id, data + b"\0").status is DecodeStatus.WRONG_LENGTH
    assert CODEC.decode(frame_id, b"").status is DecodeStatus.WRONG_LENGTH
    assert CODEC.decode(0x7FF, data).status is DecodeStatus.UNKNOWN_ID
    assert CODEC.decode(-1, data).status is DecodeStatus.UNKNOWN_ID
    assert CODEC.decode(frame_id, data, is_extended_id=True).status is DecodeStatus.UNKNOWN_ID


def test_status_bad_crc_and_masquerade():
    frame_id, data = _frame(FinCommand(0.1, 0.1, 0.1, 0.1))
    assert CODEC.decode(frame_id, bytes([data[0] ^ 1]) + data[1:]).status is DecodeStatus.BAD_CRC
    # the same payload sent under another id (the data ID differs) fails the CRC
    assert CODEC.decode(0x180, data).status is DecodeStatus.BAD_CRC


def test_status_out_of_range_for_raw_beyond_dbc_limits():
    raw = {"UpperRudder": 4001, "LowerRudder": 0, "PortStern": 0, "StbdStern": 0}
    d = CODEC.decode(0x020, _with_raw("AP_FinCmd", raw, counter=3))
    assert d == Decoded(DecodeStatus.OUT_OF_RANGE, None, 3)
    d = CODEC.decode(0x103, _with_raw("NAV_Depth", {"Depth": -10001}))
    assert d.status is DecodeStatus.OUT_OF_RANGE
    d = CODEC.decode(0x100, _with_raw("NAV_Attitude", {"Phi": 0, "Theta": 0, "Psi": 18000}))
    assert d.status is DecodeStatus.OUT_OF_RANGE


def test_status_out_of_range_for_enum_value_not_in_table():
    d = CODEC.decode(0x700, _with_raw("AP_Status", {"Mode": 4, "FailsafeCause": 0,
                                                    "ErrorFlags": 0, "OverrunCount": 0}))
    assert d.status is DecodeStatus.OUT_OF_RANGE
    d = CODEC.decode(0x701, _with_raw("FIN_Status", {"State": 3, "RejectedE2ECount": 0,
                                                     "RejectedRangeCount": 0}))
    assert d.status is DecodeStatus.OUT_OF_RANGE


def test_status_undefined_bits():
    frame_id, data = _frame(Depth(1.0))
    corrupt = bytearray(data)
    corrupt[7] |= 0x80  # NAV_Depth defines bits 0..32 only
    corrupt[0] = e2e_crc(CODEC.info(Depth).data_id, corrupt)
    assert CODEC.decode(frame_id, bytes(corrupt)).status is DecodeStatus.UNDEFINED_BITS


def test_decode_rejects_non_bytes_with_protocol_error():
    with pytest.raises(ProtocolError):
        CODEC.decode(0x010, [1, 2, 3, 4, 5, 6, 7, 8])  # type: ignore[arg-type]
    with pytest.raises(ProtocolError):
        CODEC.decode("16", bytes(8))  # type: ignore[arg-type]


def test_decode_accepts_bytearray_and_memoryview():
    frame_id, data = _frame(Depth(2.5))
    assert CODEC.decode(frame_id, bytearray(data)).ok
    assert CODEC.decode(frame_id, memoryview(data)).ok


# --- E2E sender and receiver -------------------------------------------------------------------

def test_sender_counts_per_frame_and_wraps():
    tx = E2ESender(CODEC)
    counters = [CODEC.decode(*tx.encode(Depth(float(k)))).counter for k in range(20)]
    assert counters == [k % 16 for k in range(20)]
    assert CODEC.decode(*tx.encode(Position(0.0, 0.0))).counter == 0  # its own counter
    assert tx.next_counter(Depth) == 4


def test_sender_does_not_advance_on_error():
    tx = E2ESender(CODEC)
    with pytest.raises(ProtocolError):
        tx.encode(Depth(math.nan))
    assert tx.next_counter(Depth) == 0


def test_receiver_sequence():
    tx, rx = E2ESender(CODEC), E2EReceiver(CODEC)
    frames = [tx.encode(Depth(float(k))) for k in range(6)]
    statuses = [rx.receive(*frames[0]).status, rx.receive(*frames[1]).status,
                rx.receive(*frames[1]).status,  # repeated
                rx.receive(*frames[4]).status,  # jump (2 and 3 lost)
                rx.receive(*frames[5]).status]  # back in sequence
    S = DecodeStatus
    assert statuses == [S.OK, S.OK, S.REPEATED_COUNTER, S.COUNTER_JUMP, S.OK]
    assert rx.counts[S.OK] == 3 and rx.counts[S.REPEATED_COUNTER] == 1


def test_receiver_keeps_message_on_counter_faults_but_not_on_crc():
    tx, rx = E2ESender(CODEC), E2EReceiver(CODEC)
    f0 = tx.encode(Depth(1.0))
    assert rx.receive(*f0).ok
    d = rx.receive(*f0)
    assert d.status is DecodeStatus.REPEATED_COUNTER and d.message == Depth(1.0)
    fid, data = tx.encode(Depth(2.0))
    assert rx.receive(fid, bytes([data[0] ^ 0xFF]) + data[1:]).message is None
    assert rx.receive(fid, data).ok  # the corrupt frame did not move the counter


def test_receiver_counts_per_id_and_wrap_is_in_sequence():
    tx, rx = E2ESender(CODEC), E2EReceiver(CODEC)
    for k in range(40):
        assert rx.receive(*tx.encode(Depth(0.0))).ok, k
        assert rx.receive(*tx.encode(Rates(0.0, 0.0, float(k) * 1e-3))).ok, k
    rx.reset()
    assert rx.receive(*tx.encode(Depth(0.0))).ok and rx.counts[DecodeStatus.OK] == 1


def test_tick_echo_is_the_low_16_bits():
    assert tick_echo_of(0x12345) == 0x2345
    assert quantize(ThrusterCommand(0.0, 0.0, tick_echo_of(2**24 - 1))).tick_echo == 0xFFFF


def test_codecs_are_independent_objects():
    assert TorkCanCodec().encode(Depth(3.0), 2) == CODEC.encode(Depth(3.0), 2)


# --- properties ---------------------------------------------------------------------------------

def _floats(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


def _angles(lim_deg):
    return _floats(-math.radians(lim_deg), math.radians(lim_deg))


# strategy per message type, and the tolerance of each field (half an LSB, in the field's unit)
HALF = {"deg": math.radians(0.005), "mm": 0.0005, "ms": 0.0005, "mN": 0.0005, "N.m": 0.00005}
MESSAGES = st.one_of(
    st.builds(Tick, st.integers(0, 2**32 - 1), _floats(0, 65.535), st.integers(0, 15)),
    st.builds(FinCommand, _angles(40), _angles(40), _angles(40), _angles(40)),
    st.builds(FinFeedback, _angles(40), _angles(40), _angles(40), _angles(40)),
    st.builds(ThrusterCommand, _floats(-64, 64), _floats(-6.5, 6.5), st.integers(0, 65535)),
    st.builds(ThrusterFeedback, _floats(-64, 64), _floats(-6.5, 6.5)),
    st.builds(Attitude, _floats(-50, 50), _angles(90), _floats(-50, 50)),
    st.builds(Rates, _angles(320), _angles(320), _angles(320)),
    st.builds(BodyVelocity, _floats(-20, 20), _floats(-20, 20), _floats(-20, 20)),
    st.builds(Depth, _floats(-10, 1000)),
    st.builds(Position, _floats(-8000, 8000), _floats(-8000, 8000)),
    st.builds(ApStatus, st.sampled_from(ApMode), st.sampled_from(FailsafeCause),
              st.integers(0, 65535), st.integers(0, 65535)),
    st.builds(FinStatus, st.sampled_from(ActuatorState), st.integers(0, 65535),
              st.integers(0, 65535)),
    st.builds(ThrusterStatus, st.sampled_from(ActuatorState), st.integers(0, 65535),
              st.integers(0, 65535)),
    st.builds(NavStatus, st.sampled_from(NavState), st.booleans(), st.booleans(),
              st.booleans(), st.booleans(), st.booleans()),
    st.builds(SimStatus, st.sampled_from(PlantState), st.integers(0, 65535)),
)

TOLERANCE = {  # field -> absolute tolerance (half an LSB)
    "sim_time_s": 0.0005, "x_prop_n": 0.0005, "k_prop_nm": 0.00005,
    "u_m_s": 0.0005, "v_m_s": 0.0005, "w_m_s": 0.0005, "depth_m": 0.0005,
    "x_m": 0.0005, "y_m": 0.0005,
}


def _wrapped_diff(a, b):
    return math.remainder(a - b, 2 * math.pi)


@settings(max_examples=600, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(MESSAGES, st.integers(0, 15))
def test_round_trip_within_half_an_lsb(msg, counter):
    frame_id, data = CODEC.encode(msg, counter)
    d = CODEC.decode(frame_id, data)
    assert d.status is DecodeStatus.OK and d.counter == counter
    out = d.message
    assert type(out) is type(msg)
    for name in msg.__dataclass_fields__:
        a, b = getattr(msg, name), getattr(out, name)
        if isinstance(a, float) and not isinstance(a, bool):
            tol = TOLERANCE.get(name, math.radians(0.005))
            diff = _wrapped_diff(a, b) if name in ("phi_rad", "psi_rad") else a - b
            assert abs(diff) <= tol * (1 + 1e-9), (name, a, b)
        else:
            assert a == b, name
    # quantisation is idempotent and exact on the wire
    assert CODEC.quantize(out) == out
    assert CODEC.encode(out, counter) == (frame_id, data)


@settings(max_examples=1500, deadline=None)
@given(st.integers(-10, 0x900), st.binary(min_size=0, max_size=16), st.booleans())
def test_decode_of_garbage_never_raises(frame_id, data, extended):
    d = CODEC.decode(frame_id, data, is_extended_id=extended)
    assert isinstance(d.status, DecodeStatus)
    if d.status is DecodeStatus.OK:  # only possible with a matching CRC
        assert CODEC.encode(d.message, d.counter) == (frame_id, data)


FRAME_IDS = [f.frame_id for f in CODEC.frames]


@settings(max_examples=3000, deadline=None)
@given(st.sampled_from(FRAME_IDS), st.binary(min_size=8, max_size=8))
def test_crc_valid_garbage_is_ok_only_if_it_is_exactly_a_message(frame_id, payload):
    data = bytearray(payload)
    data[0] = e2e_crc(CODEC.info(frame_id).data_id, data)  # let it past the CRC
    d = CODEC.decode(frame_id, bytes(data))
    assert d.status in (DecodeStatus.OK, DecodeStatus.OUT_OF_RANGE, DecodeStatus.UNDEFINED_BITS)
    if d.status is DecodeStatus.OK:
        assert CODEC.encode(d.message, d.counter) == (frame_id, bytes(data))
    else:
        assert d.message is None


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(FRAME_IDS), st.binary(min_size=0, max_size=9)),
                max_size=30))
def test_receiver_never_raises_on_garbage_streams(frames):
    rx = E2EReceiver(CODEC)
    for frame_id, data in frames:
        assert isinstance(rx.receive(frame_id, data).status, DecodeStatus)
    assert sum(rx.counts.values()) == len(frames)
