"""Records streamed in bounded chunks (issue 14 item 2: missions of any length in flat memory):
hil/npzstream.py, hil/recordstream.py, the chunked buffers of PlantCore and StepRecords, the
chunked collection (hil/orchestration/streamed.py) and ``hil run --record-rate``. Each long
run is stood in for by a short one with small chunks: what is held stays at the chunk's
size, and every output is what the whole-run path writes."""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
import tracemalloc
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from autopilot.process import StepRecords
from hil import recording, records
from hil.npzstream import NpzStream, iter_rows
from hil.orchestration import collection, streamed
from hil.recordstream import AutopilotRecorder, Samples, decimation
from hil.scenario import load_scenario
from hil.summary import build_summary

ROOT = Path(__file__).resolve().parents[1]
TEL = SimpleNamespace(u_ref=1.5, depth_ref=2.0, psi_ref=0.3, depth_mode=1, sigma=0.25)


def test_an_npz_streamed_in_parts_loads_as_savez_wrote_it(tmp_path):
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=(1003, 12)), rng.integers(-5, 5, 1003).astype(np.int8)
    for compress, save in ((False, np.savez), (True, np.savez_compressed)):
        out = NpzStream(tmp_path / "s.npz", {"a": ("f8", (12,)), "b": ("i1", ())}, compress)
        out.append(a=a[:10], b=b[:10])
        out.discard()  # a restart: nothing before it stays
        for i in range(0, 1003, 97):
            out.append(a=a[i:i + 97], b=b[i:i + 97])
        out.finish({"dt": 0.01})
        save(tmp_path / "w.npz", a=a, b=b, dt=0.01)
        got, want = np.load(tmp_path / "s.npz"), np.load(tmp_path / "w.npz")
        assert sorted(got.files) == sorted(want.files)
        for k in want.files:
            assert got[k].dtype == want[k].dtype and np.array_equal(got[k], want[k])
        assert not list(tmp_path.glob(".*.part"))  # the parts are gone
        rows = list(iter_rows(tmp_path / "s.npz", ["a", "b"], 100))
        assert [len(r["a"]) for r in rows] == [100] * 10 + [3]
        assert np.array_equal(np.concatenate([r["a"] for r in rows]), a)


def _steps(rec: StepRecords, n: int) -> None:
    for i in range(n):
        rec.add(i, i * 0.01, np.full(12, i * 1e-3), (1.0, 0.0, 0.01 * i, -0.01), TEL, 1e-5 * i,
                1e-6 * (i % 7) if i % 10 == 0 else math.nan, i, 0)


def test_the_autopilot_holds_one_chunk_and_writes_what_the_whole_run_would(tmp_path):
    n, chunk = 5000, 64
    whole = StepRecords(n + 1)
    _steps(whole, n)
    rec = StepRecords(n + 1, chunk)
    sent = []
    recorder = AutopilotRecorder(tmp_path, rec, realtime=True,
                                 timeline_chunk=lambda: sent.append(rec.held))
    _steps(rec, n)
    assert rec.state.shape == (chunk, 12) and rec.held == n % chunk  # one chunk is held
    assert sent == [chunk] * (n // chunk)  # each full buffer went to the timeline whole
    figures = recorder.finish(0.01)
    got = np.load(tmp_path / records.AUTOPILOT_NPZ)
    for k, v in whole.arrays(0.01).items():
        np.testing.assert_array_equal(got[k], v)
    assert figures["jitter_us"] == whole.jitter_us()
    from autopilot.process import stats_us

    assert figures["compute_us"] == stats_us(whole.compute[:n])


def test_a_plant_restart_starts_the_streamed_records_again(tmp_path):
    rec = StepRecords(1001, 50)
    recorder = AutopilotRecorder(tmp_path, rec, realtime=False)
    _steps(rec, 420)
    rec.count = 0  # what the shell does when the plant restarts
    _steps(rec, 130)
    recorder.finish(0.01)
    got = np.load(tmp_path / records.AUTOPILOT_NPZ)
    assert len(got["tick"]) == 130 and got["tick"][-1] == 129


def test_resident_records_do_not_grow_with_the_mission(tmp_path):
    """tracemalloc sees numpy's buffers: 100,000 steps with 1,000-row chunks hold about one
    chunk (~0.2 MB), where the whole run would hold ~23 MB."""
    n = 100_000
    tracemalloc.start()
    try:
        rec = StepRecords(n + 1, 1000)
        recorder = AutopilotRecorder(tmp_path, rec, realtime=True)
        _steps(rec, 2000)
        base = tracemalloc.get_traced_memory()[0]
        tracemalloc.reset_peak()
        _steps(rec, n - 2000)
        peak = tracemalloc.get_traced_memory()[1]
        recorder.finish(0.01)
    finally:
        tracemalloc.stop()
    assert peak - base < 2_000_000, f"grew {(peak - base) / 1e6:.1f} MB"
    assert len(np.load(tmp_path / records.AUTOPILOT_NPZ)["tick"]) == n


def test_samples_keep_every_value_up_to_their_bound_then_thin_out():
    s = Samples(exact=1000)
    v = np.arange(999.0)
    s.add(v)
    assert np.array_equal(s.values(), v)
    for i in range(20):
        s.add(np.arange(1000.0) + 1000 * (i + 1))
    assert len(s.values()) <= 1000 and s.stride > 1
    assert np.median(s.values()) == pytest.approx(np.median(np.arange(20999.0)), rel=0.01)


def test_a_can_capture_goes_to_its_file_while_the_run_goes(tmp_path):
    held = recording.CandumpWriter(tmp_path / "a.log", epoch_s=100.0, hold_bytes=1 << 30)
    small = recording.CandumpWriter(tmp_path / "b.log", epoch_s=100.0, hold_bytes=2048)
    for i in range(500):
        for w in (held, small):
            w.write(i * 0.01, 0x100 + i % 7, bytes([i % 256, 1, 2]))
    assert (tmp_path / "b.log").stat().st_size > 0  # written before the end
    assert (tmp_path / "a.log").stat().st_size == 0
    held.close()
    small.close()
    assert (tmp_path / "a.log").read_text() == (tmp_path / "b.log").read_text()


def test_record_rate_must_be_within_the_control_rate():
    assert decimation(100.0, None) == 1 and decimation(100.0, 10.0) == 10
    for bad in (0.0, -1.0, math.nan, 200.0):
        with pytest.raises(ValueError, match="record-rate"):
            decimation(100.0, bad)


def _synthetic(tmp_path: Path, n: int, ticks: np.ndarray, t: np.ndarray) -> None:
    rng = np.random.default_rng(3)
    records.write(tmp_path, records.PlantArrays(
        state=rng.normal(size=(n + 1, 12)), gamma=rng.normal(size=(n, 4)),
        cmd_rx=rng.normal(size=(n, 6)), lockstep_wait_s=np.full(n, 1e-4), dt=0.01),
        records.PlantInfo(ticks=n, mode="lockstep"))
    m = len(ticks)
    records.write(tmp_path, records.AutopilotArrays(
        tick=ticks, t=t, state=rng.normal(size=(m, 12)), cmd=rng.normal(size=(m, 4)),
        ref=rng.normal(size=(m, 3)), depth_mode=rng.integers(0, 3, m).astype(np.int8),
        sigma=rng.normal(size=m), jitter_s=np.zeros(m), compute_s=np.zeros(m), dt=0.01),
        records.AutopilotInfo(ticks=m))


@pytest.mark.parametrize("mode", ["lockstep", "realtime"])
def test_the_chunked_collection_gives_the_whole_runs_trajectory_and_summary(
        tmp_path, monkeypatch, mode):
    sc = load_scenario(ROOT / "hil" / "scenarios" / "smoke_10s.toml")
    n = int(round(sc.duration_s * sc.autopilot.rate_hz))
    # the autopilot's rows: a tick answered twice, ticks missing, one before the start
    ticks = np.r_[-1, np.arange(0, 400), 399, np.arange(420, n)]
    t = np.maximum(ticks, 0) * 0.01 + (0.004 if mode == "realtime" else 0.0)
    _synthetic(tmp_path, n, ticks, t)
    tr1, ex1 = collection.collect(tmp_path, sc, mode)
    s1 = build_summary(tr1, sc, "mavlink", ex1)
    tr1.save(tmp_path / "whole.npz")
    monkeypatch.setattr(collection, "STREAM_FROM_TICKS", 0)
    monkeypatch.setattr(streamed, "READ_ROWS", 128)
    tr2, ex2 = collection.collect(tmp_path, sc, mode)
    assert isinstance(tr2, streamed.StreamedTrajectory)
    s2 = build_summary(tr2, sc, "mavlink", ex2)
    assert json.dumps(s1, sort_keys=True) == json.dumps(s2, sort_keys=True)
    want, got = np.load(tmp_path / "whole.npz"), np.load(tmp_path / "trajectory.npz")
    assert sorted(want.files) == sorted(got.files)
    for k in want.files:
        assert np.array_equal(want[k], got[k]), k
    np.testing.assert_array_equal(tr2.state, tr1.state)  # the plots' arrays (not thinned here)


_ROWS = re.compile(r"with (\d+) rows .*? - (/\S*) - data columns: \[([^\]]*)\]")


def _rrd_rows(path: Path) -> dict[str, int]:
    from hil.view import view_command

    exe = view_command(path.parent)[0]
    if not Path(exe).exists():
        pytest.skip(f"no rerun executable at {exe}")
    r = subprocess.run([exe, "rrd", "print", str(path)], capture_output=True, text=True,
                       timeout=120)
    rows: dict[str, int] = {}
    for m in _ROWS.finditer(re.sub(r"\x1b\[[0-9;]*m", "", r.stdout + r.stderr)):
        if "Scalars:scalars" in m.group(3):
            rows[m.group(2)] = rows.get(m.group(2), 0) + int(m.group(1))
    return rows


def _run(tmp_path: Path, name: str, env: dict, *args: str) -> Path:
    from hil import soak

    sc = tmp_path / "m.toml"
    sc.write_text(soak.scenario_text(3.0))
    out = tmp_path / name
    r = subprocess.run([sys.executable, "-m", "hil.cli", "run", str(sc), "--transport",
                        "mavlink", "--out", str(out), "--no-plots", "--no-progress", *args],
                       cwd=ROOT, env={**os.environ, **env}, capture_output=True, text=True,
                       timeout=240)
    assert r.returncode in (0, 1), r.stderr[-2000:]  # 3 s: not every acceptance check holds
    assert (out / "summary.json").exists()
    return out


def test_a_run_in_small_chunks_writes_what_a_whole_run_writes(tmp_path):
    """3 s over MAVLink in lockstep, once as usual and once in 64-row chunks with the rrd at
    10 rows/s: the same records, summary and trajectory; a tenth of the timeline rows."""
    whole = _run(tmp_path, "whole", {})
    parts = _run(tmp_path, "parts", {"TORK_RECORD_CHUNK_ROWS": "64"}, "--record-rate", "10")
    for f in (records.PLANT_NPZ, records.AUTOPILOT_NPZ, "trajectory.npz"):
        a, b = np.load(whole / f), np.load(parts / f)
        assert sorted(a.files) == sorted(b.files)
        for k in a.files:
            if k in ("lockstep_wait_s", "compute_s"):  # wall-clock figures: where timed
                assert np.array_equal(np.isnan(a[k]), np.isnan(b[k])), (f, k)
            else:
                assert a[k].dtype == b[k].dtype and np.array_equal(a[k], b[k]), (f, k)
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (whole, parts))
    assert sa["trajectory_sha256"] == sb["trajectory_sha256"]
    assert sa["segments"] == sb["segments"] and sa["acceptance"] == sb["acceptance"]
    ra, rb = _rrd_rows(whole / "plant.rrd"), _rrd_rows(parts / "plant.rrd")
    assert ra["/plant/state/u_m_s"] == 301 and rb["/plant/state/u_m_s"] == 31
    ra, rb = _rrd_rows(whole / "autopilot.rrd"), _rrd_rows(parts / "autopilot.rrd")
    assert ra["/autopilot/sigma"] == 300 and rb["/autopilot/sigma"] == 30


def test_record_rate_is_refused_where_it_cannot_apply(capsys):
    import hil.run

    smoke = str(ROOT / "hil" / "scenarios" / "smoke_10s.toml")
    assert hil.run.run_command(smoke, "inproc", plots=False, progress=False,
                               record_rate_hz=10.0) == 2
    assert "--record-rate" in capsys.readouterr().err
    assert hil.run.run_command(smoke, "mavlink", plots=False, progress=False,
                               record_rate_hz=0.0) == 2
    assert "must be in (0, 100] Hz" in capsys.readouterr().err
