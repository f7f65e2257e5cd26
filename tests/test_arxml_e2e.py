"""The E2E description where converters keep it: the ARXML export (hil/protocol_tools/arxml.py)
read back by cantools with AUTOSAR end-to-end properties and the DBC's scalings; frames
protected by the codec checked against the exported data IDs with crccheck's CRC8H2F (the
CRC of AUTOSAR Profile 2) as the oracle; and a DBC that lost its attributes rejected with a
message naming the attribute (protocol/can/dbc.py)."""

from __future__ import annotations

import re

import cantools
import pytest

from hil.protocol_tools.arxml import write_arxml
from protocol.can import dbc, e2e
from protocol.errors import DefinitionError


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = write_arxml(tmp_path_factory.mktemp("arxml") / "tork.arxml")
    return cantools.database.load_file(str(out), strict=True)


def test_arxml_keeps_frames_signals_and_scalings(exported):
    ref = cantools.database.load_file(str(dbc.DBC_PATH))
    assert sorted(m.name for m in exported.messages) == sorted(m.name for m in ref.messages)

    def key(s):
        return (s.start, s.length, s.byte_order, s.is_signed, s.scale, s.offset, s.minimum,
                s.maximum, s.unit)

    for m in ref.messages:
        a = exported.get_message_by_name(m.name)
        assert (a.frame_id, a.length, a.cycle_time) == (m.frame_id, m.length, m.cycle_time)
        for s in m.signals:
            assert key(a.get_signal_by_name(s.name)) == key(s), (m.name, s.name)
    sim_time = exported.get_message_by_name("SIM_Tick").get_signal_by_name("SimTime")
    assert sim_time.scale == 0.001 and sim_time.unit == "s"  # canmatrix's export made it 1


def test_arxml_carries_the_e2e_properties(exported):
    _, frames = dbc.load()
    for f in frames:
        p = exported.get_message_by_name(f.info.name).autosar.e2e
        assert p is not None, f.info.name
        assert p.category == dbc.E2E_PROFILE
        assert p.data_ids == [f.info.data_id]
        assert p.payload_length == dbc.FRAME_LENGTH


def test_codec_frames_check_against_the_exported_data_ids(exported, rng):
    from crccheck.crc import Crc8Autosar

    for m in exported.messages:
        (data_id,) = m.autosar.e2e.data_ids
        for counter in range(16):
            frame = bytearray(rng.integers(0, 256, 8, dtype=int).tolist())
            e2e.protect(data_id, frame, counter)
            oracle = Crc8Autosar.calc(bytes([data_id & 0xFF, data_id >> 8]) + frame[1:8])
            assert frame[0] == oracle, m.name
            assert frame[1] & 0x0F == counter


def _without(tmp_path, pattern: str):
    text = dbc.DBC_PATH.read_text()
    cut = re.sub(pattern, "", text, flags=re.M)
    assert cut != text
    p = tmp_path / "cut.dbc"
    p.write_text(cut)
    return p


def test_dbc_without_protocol_version_names_it(tmp_path):
    p = _without(tmp_path, r'^BA_ "ProtocolVersion".*\n|^BA_DEF(_DEF)?_ +"ProtocolVersion".*\n')
    with pytest.raises(DefinitionError, match="attribute ProtocolVersion missing"):
        dbc.load(p)


def test_dbc_without_a_frames_e2e_attribute_names_it(tmp_path):
    p = _without(tmp_path, r'^BA_ "E2E_DataID" BO_ 16 .*\n|^BA_DEF_DEF_ +"E2E_DataID".*\n')
    with pytest.raises(DefinitionError, match="SIM_Tick: DBC attribute E2E_DataID missing"):
        dbc.load(p)
