"""The whole mission: Table 7.2 with the Table 7.1 controllers, the alternatives, the figure
scenarios and the thesis's design-model findings, in process (the comparisons of Figs 5.7
and 6.6: tests/test_compare.py)."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from hil.inproc import run_inproc
from hil.run import run_command
from hil.scenario import load_scenario
from hil.summary import build_summary
from plant_server.params import default_params

SCEN = Path(__file__).resolve().parents[1] / "hil" / "scenarios"
TABLE_7_2 = SCEN / "table_7_2.toml"
SEGMENT_KEYS = {"t0", "t1", "depth_ref_m", "heading_ref_deg", "depth_error_end_m",
                "heading_error_end_deg", "roll_abs_end_deg", "surge_error_end_m_s",
                "depth_overshoot_m"}


@pytest.fixture(scope="module")
def table_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("t72")
    rc = run_command(str(TABLE_7_2), "inproc", out=str(out), progress=False)
    return rc, out, json.loads((out / "summary.json").read_text())


def test_table_7_2_passes_its_acceptance(table_run):
    rc, out, s = table_run
    assert rc == 0 and s["acceptance"]["passed"]
    for c in s["acceptance"]["checks"]:
        assert c["passed"], c


def test_summary_has_every_field(table_run):
    _, out, s = table_run
    for key in ("scenario", "transport", "sim_time_s", "wall_time_s", "real_time_factor",
                "control_rate_hz", "fin_max_abs_deg", "roll_max_abs_deg", "acceptance",
                "segments", "trajectory_sha256"):
        assert key in s, key
    assert s["transport"] == "inproc" and s["control_rate_hz"] == 100
    assert s["sim_time_s"] == pytest.approx(180.0)
    assert len(s["segments"]) == 5
    for seg in s["segments"]:
        assert set(seg) >= SEGMENT_KEYS
    assert [seg["depth_ref_m"] for seg in s["segments"]] == [0, 5, 5, 5, 1]
    assert [round(seg["heading_ref_deg"]) for seg in s["segments"]] == [0, 0, 60, -30, 0]
    assert s["fin_max_abs_deg"] <= 15.0 + 1e-9


def test_run_folder_has_plots_and_trajectory(table_run):
    _, out, s = table_run
    for name in ("fig_7_2_speed", "fig_7_3_roll", "fig_7_4_heading", "fig_7_5_depth",
                 "fig_7_6_path3d", "fins", "thrust"):
        png = out / f"{name}.png"
        assert png.stat().st_size > 10_000, name
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    d = np.load(out / "trajectory.npz")
    assert d["state"].shape == (18001, 12) and d["cmd"].shape == (18000, 4)
    assert (out / "summary.md").read_text().count("|") > 50


@pytest.fixture(scope="module")
def second_run():
    """Table 7.2 flown a second time in this process (the determinism test's, and the f_q test's
    run with the w terms: the default)."""
    sc = load_scenario(TABLE_7_2)
    return sc, run_inproc(sc)


def test_the_run_is_deterministic(table_run, second_run):
    sc, tr = second_run
    assert build_summary(tr, sc, "inproc")["trajectory_sha256"] == \
        table_run[2]["trajectory_sha256"]


@pytest.mark.parametrize("choice", [{"surge": "p"}, {"depth": "cascaded_pid"},
                                    {"heading": "cascaded"},
                                    {"surge": "p", "depth": "cascaded_pid",
                                     "heading": "cascaded"}])
def test_alternative_controllers_pass_their_criteria(choice):
    sc = load_scenario(TABLE_7_2).with_controllers(**choice)
    s = build_summary(run_inproc(sc), sc, "inproc")
    assert s["acceptance"]["passed"], [c for c in s["acceptance"]["checks"] if not c["passed"]]
    if choice.get("surge") == "p":  # the P loop's documented steady-state error
        assert sc.acceptance.surge_error_end_m_s == 0.065
        assert s["segments"][-1]["surge_error_end_m_s"] == pytest.approx(-0.0592, abs=5e-4)


@pytest.mark.parametrize("path", sorted(SCEN.glob("fig_*.toml")), ids=lambda p: p.stem)
def test_each_controller_closes_the_loop_on_the_full_model(path):
    sc = load_scenario(path)
    s = build_summary(run_inproc(sc), sc, "inproc")
    assert s["acceptance"]["passed"], [c for c in s["acceptance"]["checks"] if not c["passed"]]


def test_thesis_design_model_flies_shallow_by_the_artifact():
    """f_q's constant -0.033384 of Sec 5.3, cancelled by the switched law, holds the vehicle at
    e = f_q0 u0 / (mu1 mu2 mu3) from the target (docs/reproduction.md)."""
    sc = load_scenario(TABLE_7_2)
    sc = replace(sc, autopilot=replace(sc.autopilot, design_model="thesis"))
    s = build_summary(run_inproc(sc), sc, "inproc")
    d = sc.autopilot.depth_switched
    expect = -0.033384 * 1.54 / (d.mu1 * d.mu2 * d.mu3)
    for seg in s["segments"][1:]:
        assert seg["depth_error_end_m"] == pytest.approx(expect, abs=2e-3)
    assert not s["acceptance"]["passed"]


def _with_fq_w_terms(on: bool):
    sc = load_scenario(TABLE_7_2)
    spec = replace(sc.autopilot.depth_switched, fq_w_terms=on)
    return replace(sc, autopilot=replace(sc.autopilot, depth_switched=spec))


def test_the_thesis_f_q_passes_table_7_2_but_pitches_past_the_stall_limit(second_run):
    """DEPTH_FQ_W off (Sec 5.3's f_q, no w terms): the acceptance passes, but the pitch
    reaches the 36.6 deg docs/reproduction.md states (against theta_bar = 20 deg); with the w
    terms (the default) it stays at theta_bar. The run with them is the module's second
    Table 7.2 run: the scenario is checked to be the same."""
    text = (Path(__file__).resolve().parents[1] / "docs" / "reproduction.md").read_text()
    peaks = {}
    assert _with_fq_w_terms(True) == second_run[0]  # the default: w terms on
    for on in (True, False):
        sc = _with_fq_w_terms(on)
        tr = second_run[1] if on else run_inproc(sc)
        s = build_summary(tr, sc, "inproc")
        assert s["acceptance"]["passed"], (on, [c for c in s["acceptance"]["checks"]
                                                if not c["passed"]])
        peaks[on] = math.degrees(np.max(np.abs(tr.state[:, 4])))
    assert peaks[True] < 20.1
    assert f"{peaks[False]:.1f} deg" == "36.6 deg" and "36.6 deg" in text
    assert f"{peaks[True]:.1f} deg" in text


def _cascade_with_tp(tp):
    sc = load_scenario(TABLE_7_2).with_controllers(depth="cascaded_pid")
    spec = replace(sc.autopilot.depth_cascaded, peak_time_s=tp)
    return replace(sc, autopilot=replace(sc.autopilot, depth_cascaded=spec), duration_s=40.0,
                   schedule=replace(sc.schedule, segments=sc.schedule.segments[:2]))


def test_cascade_with_the_thesis_tp_limit_cycles_against_the_servo_rate():
    sc = _cascade_with_tp(0.7)
    slow = run_inproc(sc)
    fast = run_inproc(sc, params=default_params().replace(fin_rate_max_rad_s=math.radians(200)))
    last10 = slice(-1000, None)
    assert np.ptp(slow.state[last10, 2]) > 0.5  # +-0.7 m limit cycle with the 40 deg/s servo
    assert np.ptp(fast.state[last10, 2]) < 0.05  # settling, no cycle, with a 200 deg/s servo
    assert abs(run_inproc(_cascade_with_tp(1.2)).state[-1, 2] - 5.0) < 0.01


def test_hil_run_exits_non_zero_when_acceptance_fails(tmp_path):
    """The exit code follows the acceptance, whatever the mission: the 10 s smoke scenario
    passes as written (0) and fails with a depth bound no run meets (1)."""
    text = (SCEN / "smoke_10s.toml").read_text()
    strict = text.replace("depth_error_end_m = 0.1", "depth_error_end_m = 1e-9")
    assert strict != text
    for name, body, rc in (("as_is", text, 0), ("strict", strict, 1)):
        path = tmp_path / f"{name}.toml"
        path.write_text(body)
        assert run_command(str(path), out=str(tmp_path / name), plots=False,
                           progress=False) == rc, name
    s = json.loads((tmp_path / "strict" / "summary.json").read_text())
    assert not s["acceptance"]["passed"]
    assert [c for c in s["acceptance"]["checks"] if not c["passed"]]


@pytest.mark.parametrize("path", sorted(SCEN.glob("*.toml")), ids=lambda p: p.stem)
def test_scenarios_round_trip_through_toml(path, tmp_path):
    from hil.scenario import dump_scenario

    sc = load_scenario(path).with_controllers(surge="p")
    out = tmp_path / "s.toml"
    out.write_text(dump_scenario(sc))
    back = load_scenario(out)
    assert replace(back, path=sc.path) == sc
