"""The kind table (protocol/kinds.py): every frame of the DBC and every message of the MAVLink
sample in it once, the sensor kinds' state indices disjoint and complete over the 12 states,
lookups, the fault injector's components and value indices read from it, and the generated C
header."""

from __future__ import annotations

import math
import random
import shutil

import cantools
import pytest

from hil import faults
from hil.protocol_tools import cbuild
from protocol import kinds
from protocol.can.dbc import DBC_PATH
from protocol.can_codec import default_codec
from protocol.generated import mavlink_tork as mavlink
from protocol.kinds import KINDS, SENSORS, STATE_NAMES, Role, kind
from protocol.mavlink import MavlinkEncoder, message_ids
from protocol.mavlink.framing import PLANT_ID
from protocol.messages import (
    Attitude,
    BodyVelocity,
    Depth,
    PlantSample,
    Position,
    Rates,
    Tick,
)


@pytest.fixture(scope="module")
def db():
    return cantools.database.load_file(str(DBC_PATH), strict=True)


def test_every_dbc_frame_is_one_kind(db):
    frames = [k.frame for k in KINDS]
    assert len(frames) == len(set(frames))
    assert set(frames) == {m.name for m in db.messages}
    nav = {m.name for m in db.messages if m.name.startswith("NAV_") and m.name != "NAV_Status"}
    assert {k.frame for k in SENSORS} == nav and len(nav) == 5


def test_each_kind_names_the_codecs_message_type_and_the_dbc_ids():
    codec = default_codec()
    for k in KINDS:
        info = codec.info(k.frame)
        assert info.message_type is k.message_type, k.name
        assert k.frame_id == info.frame_id == codec.info(k.message_type).frame_id
        assert k.side == ("autopilot" if info.sender == "AP" else "plant")
        assert k.fields == tuple(s.bind.field for s in codec._frame(k.frame).signals)


def test_sensor_state_indices_are_disjoint_and_complete():
    indices = [i for k in SENSORS for i in k.state]
    assert sorted(indices) == list(range(12)) == list(range(len(STATE_NAMES)))
    for k in SENSORS:
        assert len(k.state) == len(k.fields), k.name
        for i, f in zip(k.state, k.fields, strict=True):
            # each field is the state entry it names (depth is z, NED down positive)
            assert STATE_NAMES[i] == ("z" if f == "depth_m" else f.split("_")[0]), (k.name, f)
    assert all(not k.state for k in KINDS if k.role is not Role.SENSOR)


def test_commands_and_feedback_carry_the_inputs_and_nothing_else_does():
    for k in KINDS:
        if k.role in (Role.COMMAND, Role.FEEDBACK):
            assert sorted(k.inputs) in ([0, 1], [2, 3]), k.name
        else:
            assert k.inputs == (), k.name
    for role in (Role.COMMAND, Role.FEEDBACK):
        assert sorted(i for k in KINDS if k.role is role for i in k.inputs) == [0, 1, 2, 3]


def test_the_mavlink_sample_is_covered():
    sample = PlantSample(Tick(3, 0.03), Attitude(0.1, -0.2, 3.0), Rates(0.01, 0.02, 0.03),
                         BodyVelocity(1.5, 0.0, 0.1), Depth(10.0), Position(5.0, -6.0))
    ids = message_ids(MavlinkEncoder(*PLANT_ID).sample(sample))
    assert ids == [mavlink.MAVLINK_MSG_ID_HIL_STATE_QUATERNION, mavlink.MAVLINK_MSG_ID_TORK_HIL_NAV,
                   mavlink.MAVLINK_MSG_ID_TORK_HIL_TICK]
    carried = [k for k in KINDS if set(ids) & set(k.mavlink_ids)]
    assert {k.name for k in carried} == {*kinds.SENSOR_NAMES, "tick"}
    assert kinds.components_of_mavlink(ids) == ("nav_attitude", "nav_rates", "nav_velocity",
                                                "nav_depth", "nav_position", "sim_tick")
    # every sample field is a kind's message, and every MAVLink name is in the dialect
    assert [type(getattr(sample, f)) for f in ("attitude", "rates", "velocity", "depth",
                                               "position")] == [k.message_type for k in SENSORS]
    for k in KINDS:
        assert all(i in mavlink.mavlink_map for i in k.mavlink_ids), k.name
    assert {k.name for k in KINDS if not k.mavlink} == {"fin_status", "thruster_status",
                                                        "nav_status", "sim_status"}


def test_lookup_by_name_frame_component_and_type():
    k = kind("depth")
    assert kind("NAV_Depth") is kind("nav_depth") is kind(Depth) is k
    assert (k.frame, k.frame_id, k.component, k.state, k.mavlink) == (
        "NAV_Depth", 0x103, "nav_depth", (2,), ("TORK_HIL_NAV",))
    with pytest.raises(KeyError):
        kind("sonar")
    with pytest.raises(KeyError):
        kind(int)


def test_from_state_and_write_state_round_trip():
    rng = random.Random(1)
    for _ in range(200):
        x = [rng.uniform(-10.0, 10.0) for _ in range(12)]
        msgs = kinds.sensor_messages(x)
        assert list(msgs) == list(kinds.SENSOR_NAMES)
        back = [math.nan] * 12
        for k in SENSORS:
            k.write_state(back, msgs[k.name])
        want = list(x)
        want[5] = (x[5] + math.pi) % (2.0 * math.pi) - math.pi  # psi wrapped, nothing else
        assert back == want
    with pytest.raises(ValueError):
        kind("tick").from_state([0.0] * 12)


# --- what reads the table ----------------------------------------------------------------------

def test_fault_components_and_value_indices_are_the_tables():
    assert kinds.COMPONENTS + ("*",) == faults.COMPONENTS
    assert faults.VALUE_INDEX == {k.component: k.state or k.inputs for k in KINDS
                                  if k.role in (Role.SENSOR, Role.COMMAND)}
    for k in KINDS:
        assert faults.side_of(faults.parse_fault(f"drop:{k.component}")) == (k.side,)


def test_the_autopilot_node_caches_the_tables_sensor_kinds():
    from autopilot.node import SensorCache

    cache = SensorCache()
    assert tuple(cache.last_tick) == kinds.SENSOR_NAMES
    for k in SENSORS:
        msg = k.from_state([0.1 * i for i in range(12)])
        assert cache.update(msg, 0.0)
    assert cache.x == [0.1 * i for i in range(12)]
    assert not cache.update(Tick(0, 0.0), 0.0)


# --- the C header --------------------------------------------------------------------------------

def test_kinds_header_is_the_table_and_compiles(tmp_path):
    header = cbuild.PACKAGE_DIR / "generated" / "c" / "tork_kinds.h"
    text = header.read_text()
    for i, name in enumerate(STATE_NAMES):
        assert f"#define TORK_STATE_{name.upper()} ({i}u)" in text
    for k in KINDS:
        assert f"#define TORK_KIND_{k.name.upper()}_FRAME_ID (0x{k.frame_id:03x}u)" in text
    if shutil.which("gcc") is None:
        pytest.skip("gcc missing (apt-get install gcc)")
    checks = "\n".join(
        f"static const unsigned s_{k.name}[] = TORK_KIND_{k.name.upper()}_STATES;\n"
        f"_Static_assert(sizeof s_{k.name} / sizeof s_{k.name}[0] == "
        f"TORK_KIND_{k.name.upper()}_N_STATES, \"{k.name}\");" for k in SENSORS)
    src = tmp_path / "kinds.c"
    src.write_text('#include "tork_kinds.h"\n' + checks + "\n"
                   "unsigned tork_first_state(int i);\n"
                   "unsigned tork_first_state(int i) { return i ? s_depth[0] : s_attitude[0]"
                   " + s_rates[0] + s_velocity[0] + s_position[0]; }\n")
    proc = cbuild.compile_object(src, tmp_path / "kinds.o",
                                 extra_flags=(f"-I{header.parent}",))
    assert proc.returncode == 0, proc.stderr
