"""`hil export`: a run folder as MATLAB .mat, CSV and MCAP, each read back with its own
reader (scipy.io.loadmat, csv, mcap's reader) and compared with trajectory.npz."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from hil.cli import main
from hil.export import INPUTS, STATE, export_run
from hil.trajectory import Trajectory


@pytest.fixture
def run_dir(tmp_path, rng):
    n, dt = 50, 0.01
    tr = Trajectory.allocate(n, dt)
    tr.state[:] = rng.normal(size=tr.state.shape)
    tr.cmd[:] = rng.normal(size=tr.cmd.shape)
    tr.gamma[:] = rng.normal(size=tr.gamma.shape)
    tr.ref[:] = rng.normal(size=tr.ref.shape)
    tr.depth_mode[:] = rng.integers(0, 3, n)
    tr.sigma[:] = rng.normal(size=n)
    d = tmp_path / "run"
    d.mkdir()
    tr.save(d / "trajectory.npz")
    # a capture's first line gives the run's epoch
    (d / "bus.log").write_text("(1797000000.000000) can0 100#0000000000000000 R\n")
    return d, tr


def test_mat_read_back(run_dir):
    from scipy.io import loadmat

    d, tr = run_dir
    assert main(["export", str(d), "--format", "mat"]) == 0
    m = loadmat(d / "run.mat", simplify_cells=True)
    st = m["plant_state"]
    np.testing.assert_array_equal(st["t_s"], tr.t)
    for i, (c, _) in enumerate(STATE):
        np.testing.assert_array_equal(st[c], tr.state[:, i])
    for i, (c, _) in enumerate(INPUTS):
        np.testing.assert_array_equal(m["autopilot_cmd"][c], tr.cmd[:, i])
        np.testing.assert_array_equal(m["plant_actuators"][c], tr.gamma[:, i])
    np.testing.assert_array_equal(m["autopilot_ref"]["depth_ref_m"], tr.ref[:, 1])
    np.testing.assert_array_equal(m["autopilot_depth"]["depth_mode"], tr.depth_mode)
    assert m["dt_s"] == tr.dt


def test_csv_read_back(run_dir):
    d, tr = run_dir
    files = export_run(d, "csv")
    assert sorted(p.name for p in files) == sorted(
        ["plant_state.csv", "autopilot_cmd.csv", "plant_actuators.csv", "autopilot_ref.csv",
         "autopilot_depth.csv"])
    with open(d / "csv" / "plant_state.csv") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t_s", *(c for c, _ in STATE)]
    vals = np.array(rows[1:], dtype=np.float64)
    np.testing.assert_array_equal(vals[:, 0], tr.t)
    np.testing.assert_array_equal(vals[:, 1:], tr.state)  # exact: repr round-trips
    with open(d / "csv" / "autopilot_cmd.csv") as fh:
        rows = list(csv.reader(fh))
    np.testing.assert_array_equal(np.array(rows[1:], dtype=np.float64)[:, 1:], tr.cmd)


def test_mcap_read_back(run_dir):
    from mcap.reader import make_reader

    d, tr = run_dir
    (p,) = export_run(d, "mcap")
    with open(p, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        topics = {c.topic: c for c in summary.channels.values()}
        assert set(topics) == {"/plant/state", "/autopilot/cmd", "/plant/actuators",
                               "/autopilot/ref", "/autopilot/depth"}
        for ch in topics.values():
            sch = summary.schemas[ch.schema_id]
            assert sch.encoding == "jsonschema" and ch.message_encoding == "json"
        state_schema = json.loads(summary.schemas[topics["/plant/state"].schema_id].data)
        assert list(state_schema["properties"]) == ["t_s", *(c for c, _ in STATE)]
        got, last = [], -1
        for _schema, _ch, msg in reader.iter_messages(topics=["/plant/state"]):
            assert msg.log_time >= last
            last = msg.log_time
            got.append(json.loads(msg.data))
    assert len(got) == len(tr.t)
    np.testing.assert_array_equal([g["z_m"] for g in got], tr.state[:, 2])
    np.testing.assert_array_equal([g["t_s"] for g in got], tr.t)
    # log time = the run's epoch (from bus.log) + sim time
    assert last == 1797000000 * 10**9 + round(tr.t[-1] * 1e9)


def test_bad_format_and_missing_folder(tmp_path, capsys):
    with pytest.raises(ValueError, match="--format"):
        export_run(tmp_path, "xlsx")
    assert main(["export", str(tmp_path), "--format", "csv"]) == 2
    assert "no trajectory.npz" in capsys.readouterr().err
