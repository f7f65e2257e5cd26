"""hil/records.py: the schema both sides of a process run share (writer and collector)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from hil import records
from hil.orchestration.collection import collect
from hil.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def _plant(n: int) -> records.PlantArrays:
    state = np.zeros((n + 1, 12))
    state[:, 2] = np.arange(n + 1) * 0.1
    return records.PlantArrays(state=state, gamma=np.zeros((n, 4)), cmd_rx=np.zeros((n, 6)),
                               lockstep_wait_s=np.full(n, 1e-4), dt=0.05)


def _autopilot(n: int) -> records.AutopilotArrays:
    z = np.zeros(n)
    ref = np.zeros((n, 3))
    ref[:, 1] = 5.0
    return records.AutopilotArrays(tick=np.arange(n), t=np.arange(n) * 0.05,
                                   state=np.zeros((n, 12)), cmd=np.ones((n, 4)), ref=ref,
                                   depth_mode=np.zeros(n, dtype=np.int8), sigma=z,
                                   jitter_s=z, compute_s=z, dt=0.05)


def test_round_trip_and_the_collector_reads_what_the_writer_wrote(tmp_path):
    sc = load_scenario(ROOT / "hil" / "scenarios" / "smoke_10s.toml")
    n = int(round(sc.duration_s * sc.autopilot.rate_hz))
    records.write(tmp_path, _plant(n), records.PlantInfo(
        ticks=n, mode="lockstep", node={"rx": {"bad_crc": 2, "counter_jump": 1}},
        transport={"frames_sent": 10, "frames_received": 9}, loop_wall_s=2.0,
        first_answer_wait_s=1.0))
    records.write(tmp_path, _autopilot(n), records.AutopilotInfo(
        ticks=n, nan_count=3, node={"rx": {"bad_crc": 1}},
        transport={"datagrams_sent": 5, "datagrams_received": 4}, mode_final="AUTO"))
    back = records.read_plant(tmp_path)
    assert back.info.present and back.info.ticks == n and back.arrays.dt == 0.05
    np.testing.assert_array_equal(back.arrays.state, _plant(n).state)
    # the file keeps the keys the writers always wrote (no reader bookkeeping in it)
    keys = json.loads((tmp_path / records.PLANT_JSON).read_text()).keys()
    assert "present" not in keys and "extra" not in keys and "first_answer_wait_s" in keys
    tr, extra = collect(tmp_path, sc, "lockstep")
    assert "error" not in tr.meta
    assert tr.meta["nan_count"] == 3
    np.testing.assert_array_equal(tr.ref[:, 1], 5.0)
    assert extra["bus"]["crc_faults"] == 3 and extra["bus"]["lost"] == 1
    assert extra["bus"]["frames_sent"] == 15 and extra["bus"]["frames_received"] == 13
    assert extra["loop"]["loop_wall_s"] == pytest.approx(1.0)
    assert extra["autopilot_final"]["mode"] == "AUTO"


def test_a_process_that_wrote_nothing_or_garbage(tmp_path):
    """Missing: defaults and present False; a half-written json: an error, not a crash;
    an unknown key (another revision's writer) is kept in extra."""
    rec = records.read_autopilot(tmp_path)
    assert rec.arrays is None and not rec.info.present and rec.info.nan_count == 0
    (tmp_path / records.PLANT_JSON).write_text('{"ticks": 3, "node": null, "future": 1')
    bad = records.read_plant(tmp_path).info
    assert not bad.present and "unreadable" in bad.error
    (tmp_path / records.PLANT_JSON).write_text('{"ticks": 3, "node": null, "future": 1}')
    ok = records.read_plant(tmp_path).info
    assert ok.ticks == 3 and ok.node == {} and ok.extra == {"future": 1}
    assert records.info_dict(ok)["future"] == 1
    sc = load_scenario(ROOT / "hil" / "scenarios" / "smoke_10s.toml")
    tr, extra = collect(tmp_path, sc, "lockstep")  # no npz at all: an empty run
    assert tr.n == 0 and extra["bus"]["frames_sent"] == 0


def test_the_writer_is_held_to_the_schema(tmp_path):
    arrays = _plant(4)
    arrays.cmd_rx = np.zeros((3, 6))
    with pytest.raises(ValueError, match="cmd_rx"):
        records.write(tmp_path, arrays, records.PlantInfo())
    with pytest.raises(TypeError):
        records.write(tmp_path, _plant(4), records.AutopilotInfo())
    with pytest.raises(TypeError):
        records.PlantInfo(no_such_field=1)  # a field the reader does not know
    assert not (tmp_path / records.PLANT_NPZ).exists()


def test_the_process_shells_write_what_the_schema_reads(tmp_path):
    """A real 1 s run over MAVLink: both records are read back whole, with no key the schema
    does not know (the writers build the schema's dataclasses)."""
    from dataclasses import replace

    from hil.orchestrate import run_processes

    sc = load_scenario(ROOT / "hil" / "scenarios" / "smoke_10s.toml")
    sc = replace(sc, duration_s=1.0, schedule=replace(sc.schedule, segments=(
        replace(sc.schedule.segments[0], t1_s=1.0),)))
    _, _, crashed = run_processes(sc, "mavlink", "lockstep", tmp_path, progress=False,
                                  extra_plant=["--no-rerun"],  # the npz records, not the .rrd
                                  extra_autopilot=["--no-rerun"])
    assert not crashed
    plant, pilot = records.read_plant(tmp_path), records.read_autopilot(tmp_path)
    n = int(round(sc.duration_s * sc.autopilot.rate_hz))
    assert plant.info.present and plant.info.extra == {} and plant.info.ticks == n
    assert pilot.info.present and pilot.info.extra == {} and pilot.info.ticks >= n
    assert plant.arrays.state.shape == (n + 1, 12) and len(pilot.arrays.tick) == pilot.info.ticks
