"""hil montecarlo: uncertainty files (strict parsing, reproducible draws, application without
shared state), the interval statistics, and a small campaign on a real (in-process) Dask
cluster: Parquet rows, resume, refusal of another campaign, report and replay."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np
import pytest

from hil.montecarlo.mission import CampaignSpec, drawn_scenario, run_batch, scenario_from_text
from hil.montecarlo.stats import paired_rate_difference, spearman_ranking, wilson
from hil.montecarlo.uncertainty import (
    UncertaintyError,
    apply_draw,
    load_uncertainty,
    parse_uncertainty,
)
from hil.scenario import load_scenario
from plant_server.params import default_params

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "hil/scenarios/smoke_10s.toml"
DEFAULT = ROOT / "hil/uncertainty/remus_default.toml"


@pytest.fixture(scope="module")
def smoke():
    return load_scenario(SMOKE)


def test_default_file_loads_with_the_issue_defaults():
    u = load_uncertainty(DEFAULT)
    e = dict(u.entries)
    assert e["vehicle.Z_ww"].relative and e["vehicle.Z_ww"].width == pytest.approx(0.20)
    assert e["vehicle.M_uq"].width == pytest.approx(0.20)  # lift
    assert e["vehicle.Z_wdot"].width == pytest.approx(0.10)  # added mass
    for name in ("vehicle.W_minus_B_n", "vehicle.z_G", "vehicle.fin_effectiveness",
                 "vehicle.fin_rate_max_rad_s", "vehicle.thrust_tau_s",
                 "actuators.stern_bias_deg", "sensors.bias.z_m", "sensors.noise_std.z_m",
                 "current.speed_m_s", "current.direction_deg", "initial_state.psi_deg"):
        assert name in e, name


@pytest.mark.parametrize("body, message", [
    ("seed = 1\n[vehicle.Z_ww]\ndist = 'uniform'\npct = 20\nwidth = 3\n", "unknown key 'width'"),
    ("seed = 1\n[vehicle.Z_ww]\ndist = 'normal'\nsigma = -1\n", "sigma must be >= 0"),
    ("seed = 1\n[vehicle.Z_xx]\ndist = 'fixed'\n", "unknown parameter or group"),
    ("seed = 1\n[vehicle.Z_ww]\ndist = 'gamma'\n", "dist must be one of"),
    ("seed = 1\n[vehicle.Z_ww]\ndist = 'uniform'\nlow = 2\nhigh = 1\n", "low <= high"),
    ("seed = 1\n[vehicle.Z_ww]\ndist = 'uniform'\npct = 1\nhalf_width = 1\n", "exactly one"),
    ("seed = -3\n", "seed must be an integer >= 0"),
    ("[vehicle.Z_ww]\ndist = 'fixed'\n", "seed must be"),
    ("seed = 1\n[sea]\n", "unknown top-level key 'sea'"),
    ("seed = 1\n[sensors.bias.depth]\ndist = 'fixed'\n", "unknown state key"),
    ("seed = 1\n[initial_state.psi_deg]\ndist = 'normal'\nsigma = 1\ntruncate_sigma = 0\n",
     "truncate_sigma must be > 0"),
])
def test_bad_files_are_rejected_with_a_clear_line(body, message):
    with pytest.raises(UncertaintyError, match=message) as exc:
        parse_uncertainty(body, "bad.toml")
    assert str(exc.value).startswith("bad.toml")
    assert "\n" not in str(exc.value)


def test_draws_are_reproducible_and_independent_of_order_and_other_entries(smoke):
    u = load_uncertainty(DEFAULT)
    d5 = u.draw(5, smoke)
    assert u.draw(5, smoke) == d5  # the same run again
    assert [u.draw(i, smoke) for i in (9, 5, 2)][1] == d5  # in any order
    assert u.draw(6, smoke) != d5
    # one entry alone draws what it drew among all the others
    alone = parse_uncertainty(f"seed = {u.seed}\n[vehicle.Z_ww]\ndist = 'uniform'\n"
                              "pct = 20\n")
    assert alone.draw(5, smoke)["vehicle.Z_ww"] == d5["vehicle.Z_ww"]
    # golden values: run 5 of this seed is this vehicle on any machine (SeedSequence's words
    # are specified bit for bit; the normal is the inverse CDF of one 53-bit uniform)
    assert d5["vehicle.Z_ww"] == pytest.approx(-106.48060679225347, rel=1e-15)
    assert d5["initial_state.psi_deg"] == pytest.approx(2.0382891319552874, rel=1e-12)
    assert d5["sensors.noise_seed"] == 246158701
    other = parse_uncertainty(f"seed = {u.seed + 1}\n[vehicle.Z_ww]\ndist = 'uniform'\n"
                              "pct = 20\n")
    assert other.draw(5, smoke)["vehicle.Z_ww"] != d5["vehicle.Z_ww"]


def test_distributions_respect_their_bounds(smoke):
    u = parse_uncertainty(textwrap.dedent("""
        seed = 7
        [vehicle.Z_ww]
        dist = "uniform"
        pct = 20
        [vehicle.z_G]
        dist = "normal"
        sigma = 0.002
        truncate_sigma = 2
        [vehicle.M_qq]
        dist = "fixed"
        value = -150.0
        [current.speed_m_s]
        dist = "uniform"
        low = 0.0
        high = 0.1
    """))
    p = default_params()
    zw = np.array([u.draw(i, smoke)["vehicle.Z_ww"] for i in range(400)])
    zg = np.array([u.draw(i, smoke)["vehicle.z_G"] for i in range(400)])
    assert np.all(zw <= p.Z_ww * 0.8) and np.all(zw >= p.Z_ww * 1.2)
    assert np.ptp(zw) > 0.7 * 0.4 * abs(p.Z_ww)  # fills the interval
    assert np.all(np.abs(zg - p.z_G) <= 2 * 0.002 + 1e-15)
    assert abs(np.std(zg) - 0.002) < 0.0004
    assert {u.draw(i, smoke)["vehicle.M_qq"] for i in range(5)} == {-150.0}


def test_apply_draw_builds_a_new_scenario_and_leaves_shared_state(smoke):
    u = load_uncertainty(DEFAULT)
    before_params = default_params().as_dict()
    before_plant = smoke.plant
    d = u.draw(3, smoke)
    sc = apply_draw(smoke, d)
    assert default_params().as_dict() == before_params and smoke.plant == before_plant
    veh = dict(sc.plant.vehicle)
    p = default_params()
    assert veh["Z_ww"] == d["vehicle.Z_ww"]
    assert veh["W"] == pytest.approx(p.B + d["vehicle.W_minus_B_n"])
    assert veh["Z_uuds"] == pytest.approx(p.Z_uuds * d["vehicle.fin_effectiveness"])
    assert sc.plant.fin_bias_rad[0] == pytest.approx(math.radians(d["actuators.stern_bias_deg"]))
    assert sc.plant.noise.bias[2] == d["sensors.bias.z_m"]
    assert sc.initial_state[5] == pytest.approx(math.radians(d["initial_state.psi_deg"]))


def test_drawn_scenario_text_reads_back_to_the_scenario_flown(smoke):
    spec = CampaignSpec(smoke, load_uncertainty(DEFAULT), "c-double", "sil",
                        (("base", ()), ("heading=cascaded", (("heading", "cascaded"),))))
    for label in ("base", "heading=cascaded"):
        sc, text = drawn_scenario(spec, 4, label)
        back = scenario_from_text(text)
        assert back.plant == sc.plant and back.initial_state == sc.initial_state
        assert back.autopilot == sc.autopilot and back.acceptance == sc.acceptance
    assert back.autopilot.heading == "cascaded"


def test_wilson_and_newcombe_intervals():
    p, lo, hi = wilson(81, 263)  # Newcombe (1998) Table I example: 0.2553-0.3662 (score)
    assert p == pytest.approx(81 / 263)
    assert (lo, hi) == pytest.approx((0.2553, 0.3662), abs=5e-4)
    assert wilson(0, 10)[1] == 0.0 and wilson(10, 10)[2] == pytest.approx(1.0)
    base = np.array([True] * 50 + [False] * 50)
    alt = base.copy()
    alt[:5], alt[50:55] = False, True  # five discordant pairs each way: no difference
    d, dlo, dhi = paired_rate_difference(base, alt)
    assert d == 0.0 and -0.15 < dlo < 0.0 < dhi < 0.15
    alt = np.ones(100, bool)
    d, dlo, dhi = paired_rate_difference(base, alt)
    assert d == pytest.approx(0.5) and 0.35 < dlo < 0.5 < dhi <= 0.6


def test_spearman_ranking_finds_the_driver():
    rng = np.random.default_rng(0)
    x, y = rng.uniform(size=300), rng.uniform(size=300)
    failed = x > 0.7
    rank = spearman_ranking({"x": x, "y": y, "const": np.ones(300)}, failed)
    assert rank[0][0] == "x" and rank[0][1] > 0.5 and [r[0] for r in rank] == ["x", "y"]
    assert spearman_ranking({"x": x}, np.zeros(300, bool)) == []


def test_batch_rows_are_complete_and_deterministic(smoke):
    spec = CampaignSpec(smoke, load_uncertainty(DEFAULT), "c-double", "sil")
    a = run_batch(spec, 2, 4)
    b = run_batch(spec, 3, 4)
    assert [r["run"] for r in a["rows"]] == [2, 3]
    strip = [{k: v for k, v in r.items() if k != "wall_s"} for r in (a["rows"][1], b["rows"][0])]
    assert strip[0] == strip[1]
    row = a["rows"][0]
    for key in ("pass.depth_end", "pass.heading_end", "seg1.depth_error_end_m",
                "max.roll_deg", "iae.depth_m_s", "score", "draw.vehicle.Z_ww"):
        assert key in row
    assert a["series"].shape == (2, 8, 11) and np.isfinite(a["series"][:, :, -1]).all()


@pytest.fixture(scope="module")
def dask_client():
    from distributed import Client, LocalCluster

    # in this process, over inproc:// (no socket at all)
    cluster = LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                           dashboard_address=None, silence_logs=40)
    client = Client(cluster)
    yield client
    client.close()
    cluster.close()


def _strip(table):
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in table.to_pylist()]


def test_campaign_writes_parquet_resumes_and_refuses_another(tmp_path, smoke, dask_client):
    import pyarrow.parquet as pq

    from hil.montecarlo.campaign import CampaignError, batch_path, run_campaign
    from hil.montecarlo.report import write_report

    u = load_uncertainty(DEFAULT)
    spec = CampaignSpec(smoke, u, "c-double", "sil",
                        (("base", ()), ("heading=cascaded", (("heading", "cascaded"),))))
    out = tmp_path / "mc"
    t4 = run_campaign(spec, 4, out, batch_size=2, progress=False, client=dask_client)
    assert sorted(set(zip(t4.column("run").to_pylist(), t4.column("variant").to_pylist()))) \
        == [(i, v) for i in range(4) for v in ("base", "heading=cascaded")]
    assert pq.read_table(out / "results.parquet").num_rows == 8
    first = batch_path(out, 0, 2)
    stamp = first.stat().st_mtime_ns
    # resume: more runs, same folder: the batches there are kept, the new ones flown
    t6 = run_campaign(spec, 6, out, progress=False, client=dask_client)
    assert first.stat().st_mtime_ns == stamp
    assert t6.num_rows == 12 and _strip(t6)[:8] == _strip(t4)
    # a lost batch file is flown again, to the same rows
    batch_path(out, 2, 4).unlink()
    again = run_campaign(spec, 6, out, progress=False, client=dask_client)
    assert _strip(again) == _strip(t6)
    # the same rows as flying the runs here, one by one
    direct = run_batch(spec, 0, 6)["rows"]
    assert _strip(again) == [{k: v for k, v in r.items() if k != "wall_s"} for r in direct]
    other = CampaignSpec(smoke, parse_uncertainty(u.text.replace(f"seed = {u.seed}",
                                                                 "seed = 1"), "other"))
    with pytest.raises(CampaignError, match="holds another campaign"):
        run_campaign(other, 2, out, progress=False, client=dask_client)

    series = np.load(out / "series.npy")
    key = write_report(out, spec, again, series, 1.0, "hil montecarlo ...")
    text = (out / "report.md").read_text()
    assert "Pass rate" in text and "Wilson" in text and "## Paired comparisons" in text
    assert (out / "envelopes.png").stat().st_size > 10_000
    assert len(key["worst"]) == 6 and key["runs"] == 6
    worst = key["worst"][0]
    replay = scenario_from_text((out / "worst" / f"run_{worst['run']:06d}.toml").read_text())
    assert replay.plant == drawn_scenario(spec, worst["run"])[0].plant
    assert "--controllers c-double" in worst["command"]


def test_a_batch_failing_on_every_try_stops_with_a_clear_error(tmp_path, smoke, dask_client):
    from hil.montecarlo.campaign import CampaignError, run_campaign

    spec = CampaignSpec(smoke, load_uncertainty(DEFAULT), "py", "no-such-engine")
    with pytest.raises(CampaignError, match="failed: ValueError: engine must be one of.*resume"):
        run_campaign(spec, 2, tmp_path / "bad", batch_size=1, progress=False,
                     client=dask_client)
