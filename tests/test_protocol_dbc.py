"""The DBC itself: loads cleanly in cantools (strict) and canmatrix, and says what the issue asks.

Each requirement of the bus (ids in priority order, cycle times, resolutions and ranges of the
REMUS envelope, E2E attributes, enums) is a row of a table checked against the loaded DBC.
"""

from __future__ import annotations

import logging
import math
import warnings

import canmatrix.formats
import cantools
import pytest

from protocol.can import e2e
from protocol.can_codec import DBC_PATH, TorkCanCodec
from protocol.errors import DefinitionError


@pytest.fixture(scope="module")
def db():
    return cantools.database.load_file(str(DBC_PATH), strict=True)


def _load_capturing(loader, caplog, capsys):
    """Run ``loader``; return its result and every warning it raised, logged or printed
    (canmatrix reports some parse errors with print())."""
    caplog.clear()
    capsys.readouterr()
    with caplog.at_level(logging.WARNING), warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = loader()
    problems = [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING]
    problems += [str(w.message) for w in caught]
    out = capsys.readouterr()
    problems += [line for line in (out.out + out.err).splitlines() if line.strip()]
    return result, problems


def test_cantools_strict_load_has_no_warnings(caplog, capsys):
    db, problems = _load_capturing(
        lambda: cantools.database.load_file(str(DBC_PATH), strict=True), caplog, capsys)
    assert len(db.messages) == 15
    assert problems == []


def test_canmatrix_load_has_no_warnings(caplog, capsys):
    matrix, problems = _load_capturing(lambda: canmatrix.formats.loadp_flat(str(DBC_PATH)),
                                       caplog, capsys)
    assert len(matrix.frames) == 15
    assert problems == []
    tick = matrix.frame_by_name("SIM_Tick")
    assert tick.attributes["E2E_DataID"] == "21520" and tick.cycle_time == 10
    assert tick.attributes["E2E_CrcPolynomial"] == "47"  # 0x2F


def test_the_warning_capture_would_see_a_broken_dbc(tmp_path, caplog, capsys):
    text = DBC_PATH.read_text().replace('VAL_ 1796 State', 'CM_ SG_ 9999 Nope "x";\n'
                                        'VAL_ 9999 Nope 0 "A" ;\nVAL_ 1796 State')
    broken = tmp_path / "broken.dbc"
    broken.write_text(text)
    _, problems = _load_capturing(lambda: canmatrix.formats.loadp_flat(str(broken)), caplog,
                                  capsys)
    assert problems


# name, id, sender, cycle ms
FRAMES = [
    ("SIM_Tick", 0x010, "SIM", 10),
    ("AP_FinCmd", 0x020, "AP", 10),
    ("AP_ThrusterCmd", 0x021, "AP", 10),
    ("NAV_Attitude", 0x100, "NAV", 10),
    ("NAV_Rates", 0x101, "NAV", 10),
    ("NAV_Velocity", 0x102, "NAV", 10),
    ("NAV_Depth", 0x103, "NAV", 10),
    ("NAV_Position", 0x104, "NAV", 100),
    ("FIN_Feedback", 0x180, "FIN", 20),
    ("THR_Feedback", 0x181, "THR", 20),
    ("AP_Status", 0x700, "AP", 100),
    ("FIN_Status", 0x701, "FIN", 100),
    ("THR_Status", 0x702, "THR", 100),
    ("NAV_Status", 0x703, "NAV", 100),
    ("SIM_Status", 0x704, "SIM", 100),
]


@pytest.mark.parametrize("name,frame_id,sender,cycle", FRAMES)
def test_frame_table(db, name, frame_id, sender, cycle):
    m = db.get_message_by_name(name)
    assert (m.frame_id, m.senders, m.cycle_time, m.length) == (frame_id, [sender], cycle, 8)
    assert not m.is_extended_frame and m.comment
    for s in m.signals:
        assert s.comment, f"{name}.{s.name} has no comment"
        assert s.receivers, f"{name}.{s.name} has no receiver"
        assert s.minimum is not None and s.maximum is not None


def test_nodes(db):
    assert sorted(n.name for n in db.nodes) == ["AP", "FIN", "NAV", "SIM", "THR"]
    assert all(n.comment for n in db.nodes)


def test_priority_order_commands_and_ticks_win(db):
    ids = {m.name: m.frame_id for m in db.messages}
    tick_and_commands = [ids["SIM_Tick"], ids["AP_FinCmd"], ids["AP_ThrusterCmd"]]
    others = [i for n, i in ids.items() if n not in ("SIM_Tick", "AP_FinCmd", "AP_ThrusterCmd")]
    assert max(tick_and_commands) < min(others)
    sensors = [ids[n] for n in ids if n.startswith("NAV_") and n != "NAV_Status"]
    statuses = [ids[n] for n in ids if n.endswith("_Status")]
    assert max(sensors) < min(statuses)


def test_e2e_attributes_on_every_frame(db):
    data_ids = []
    for m in db.messages:
        a = m.dbc.attributes
        # P01 layout with the CRC8H2F CRC, not pure Profile 1 (whose CRC is SAE J1850)
        assert a["E2E_Profile"].value == "P01_CRC8H2F"
        assert a["E2E_CrcPolynomial"].definition.type_name == "HEX"
        assert a["E2E_CrcPolynomial"].value == 0x2F == e2e.CRC_POLY
        assert a["E2E_DataIDMode"].value == "BOTH_LOW_FIRST"
        assert a["E2E_CrcSignal"].value == "Crc" and a["E2E_CounterSignal"].value == "Counter"
        crc, counter = m.get_signal_by_name("Crc"), m.get_signal_by_name("Counter")
        assert (crc.start, crc.length, counter.start, counter.length) == (0, 8, 8, 4)
        data_ids.append(a["E2E_DataID"].value)
    assert len(set(data_ids)) == len(data_ids) == 15
    assert all(0 < d <= 0xFFFF for d in data_ids)


# frame, signal, unit, max resolution, must cover [lo, hi]
SIGNALS = [
    # protocol v2: the time's low 16 bits of ms (the receiver restores it from the tick: a
    # 48 h mission at 100 Hz is 17,280,000 ticks, well within the 32-bit counter)
    ("SIM_Tick", "SimTime", "s", 0.001, 0.0, 65.535),
    ("SIM_Tick", "TickCounter", "", 1, 0, 48 * 3600 * 1000),
    ("SIM_Tick", "ProtocolVersion", "", 1, 0, 15),
    ("AP_FinCmd", "UpperRudder", "deg", 0.01, -30.0, 30.0),
    ("AP_FinCmd", "LowerRudder", "deg", 0.01, -30.0, 30.0),
    ("AP_FinCmd", "PortStern", "deg", 0.01, -30.0, 30.0),
    ("AP_FinCmd", "StbdStern", "deg", 0.01, -30.0, 30.0),
    ("FIN_Feedback", "UpperRudder", "deg", 0.01, -30.0, 30.0),
    ("FIN_Feedback", "StbdStern", "deg", 0.01, -30.0, 30.0),
    ("AP_ThrusterCmd", "XProp", "N", 0.001, -32.0, 32.0),
    ("AP_ThrusterCmd", "KProp", "N.m", 1e-4, -3.0, 3.0),
    ("AP_ThrusterCmd", "TickEcho", "", 1, 0, 65535),
    ("THR_Feedback", "XProp", "N", 0.001, -32.0, 32.0),
    ("THR_Feedback", "KProp", "N.m", 1e-4, -3.0, 3.0),
    ("NAV_Attitude", "Phi", "deg", 0.01, -180.0, 179.99),
    ("NAV_Attitude", "Theta", "deg", 0.01, -90.0, 90.0),
    ("NAV_Attitude", "Psi", "deg", 0.01, -180.0, 179.99),
    ("NAV_Rates", "P", "deg/s", 0.01, -300.0, 300.0),
    ("NAV_Rates", "Q", "deg/s", 0.01, -300.0, 300.0),
    ("NAV_Rates", "R", "deg/s", 0.01, -300.0, 300.0),
    ("NAV_Velocity", "U", "m/s", 0.001, -10.0, 10.0),
    ("NAV_Velocity", "V", "m/s", 0.001, -10.0, 10.0),
    ("NAV_Velocity", "W", "m/s", 0.001, -10.0, 10.0),
    ("NAV_Depth", "Depth", "m", 0.001, -10.0, 1000.0),
    ("NAV_Position", "X", "m", 0.001, -8000.0, 8000.0),
    ("NAV_Position", "Y", "m", 0.001, -8000.0, 8000.0),
]


@pytest.mark.parametrize("frame,signal,unit,resolution,lo,hi", SIGNALS)
def test_signal_resolution_and_range(db, frame, signal, unit, resolution, lo, hi):
    s = db.get_message_by_name(frame).get_signal_by_name(signal)
    assert (s.unit or "") == unit
    assert s.conversion.scale <= resolution * (1 + 1e-12)
    assert s.minimum <= lo and s.maximum >= hi
    # the declared range fits in the raw bits
    cap = 2 ** (s.length - 1) if s.is_signed else 2**s.length
    lo_raw = -cap if s.is_signed else 0
    hi_raw = cap - 1
    assert lo_raw * s.conversion.scale <= s.minimum and s.maximum <= hi_raw * s.conversion.scale


def test_psi_range_is_one_turn_wrapped_to_minus_180_plus_180(db):
    s = db.get_message_by_name("NAV_Attitude").get_signal_by_name("Psi")
    assert s.minimum == -180.0 and math.isclose(s.maximum + s.conversion.scale, 180.0)


ENUMS = [
    ("AP_Status", "Mode", ["INIT", "RUNNING", "FAILSAFE", "STOPPED"]),
    ("AP_Status", "FailsafeCause", ["NONE", "SENSOR_TIMEOUT", "SENSOR_INVALID", "LOCKSTEP_LOST",
                                    "NONFINITE", "OVERRUN", "DEPTH_LIMIT", "PITCH_LIMIT",
                                    "SPEED_LOW", "SENSOR_IMPLAUSIBLE", "DUPLICATE_SOURCE"]),
    ("FIN_Status", "State", ["OK", "TIMEOUT_NEUTRAL", "FAULT"]),
    ("THR_Status", "State", ["OK", "TIMEOUT_NEUTRAL", "FAULT"]),
    ("SIM_Status", "State", ["RUNNING", "WAITING_LOCKSTEP", "FAULT"]),
    ("NAV_Status", "State", ["OK", "DEGRADED", "FAULT"]),
]


@pytest.mark.parametrize("frame,signal,names", ENUMS)
def test_enum_value_tables(db, frame, signal, names):
    s = db.get_message_by_name(frame).get_signal_by_name(signal)
    assert [str(s.choices[k]) for k in sorted(s.choices)] == names
    # values keep their numbers: one nothing sends is a reserved hole, not a renumbering
    assert sorted(s.choices)[0] == 0 and (s.minimum, s.maximum) == (0, max(s.choices))


def test_counts_and_flags_present(db):
    for frame in ("FIN_Status", "THR_Status"):
        m = db.get_message_by_name(frame)
        assert {"RejectedE2ECount", "RejectedRangeCount"} <= {s.name for s in m.signals}
    ap = db.get_message_by_name("AP_Status")
    assert {"ErrorFlags", "OverrunCount"} <= {s.name for s in ap.signals}


def test_codec_accepts_the_dbc_and_binds_every_signal():
    codec = TorkCanCodec()
    assert [f.name for f in codec.frames] == [name for name, *_ in FRAMES]
    db = codec.db
    for f in codec.frames:
        assert set(codec.signal_names(f.name)) == {s.name for s in
                                                   db.get_message_by_name(f.name).signals}


@pytest.mark.parametrize("old,new", [
    ('BA_ "E2E_CrcPolynomial" BO_ 259 47;', 'BA_ "E2E_CrcPolynomial" BO_ 259 29;'),  # 0x1D
    ('BA_ "E2E_Profile" BO_ 259 "P01_CRC8H2F";', 'BA_ "E2E_Profile" BO_ 259 "P01";'),
    ('BA_ "E2E_CrcPolynomial" BO_ 259 47;\n', ''),
])
def test_codec_rejects_a_dbc_whose_crc_is_not_the_codes(tmp_path, old, new):
    text = DBC_PATH.read_text()
    assert text.count(old) == 1
    other = tmp_path / "other.dbc"
    other.write_text(text.replace(old, new))
    with pytest.raises(DefinitionError, match="NAV_Depth"):
        TorkCanCodec(other)
