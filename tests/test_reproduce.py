"""The reproduction report: reproducible numbers stay reproduced, documented mismatches stay
mismatches for their stated reasons."""

from __future__ import annotations

import json

import pytest

from hil.reports import reproduce as rp

REQUIRED_IDS = """surge.b_u surge.f_u.u|u| surge.e_ss roll.b_p lon.f_q.sin_theta lon.f_q.q
lon.f_q.q|q| lon.f_q.q^2 lon.f_q.const lon.b_q lat.f_v.v lat.f_v.v|v| lat.f_v.r lat.f_v.r|r|
lat.f_r.r lat.f_r.r|r| lat.f_r.v lat.f_r.v|v| lat.b_v lat.b_r pitch.A32 pitch.A33 pitch.B3
pitch.poles_re pitch.poles_im pitch.zeta pitch.omega_n pitch.K_theta_p pitch.K_theta_d
depth.closed_loop_poles_re depth.closed_loop_poles_im trim.X_prop""".split()


#: one xdist worker: ``records`` is built once for the module
pytestmark = pytest.mark.xdist_group("reproduce")


@pytest.fixture(scope="module")
def records():
    return {r.id: r for r in rp.build_records()}


def test_every_required_id_is_reported(records):
    assert set(REQUIRED_IDS) <= set(records)


def test_verdicts_are_as_documented(records):
    for rid, r in records.items():
        expected = "mismatch" if rid in rp.EXPECTED_MISMATCH else "match"
        assert r.verdict == expected, (rid, r.thesis, r.computed, r.tolerance)


def test_tolerances_are_tight_enough_to_mean_something(records):
    """A match within rounding: no tolerance above 1 % of the value (the largest, v|v| and
    q|q|, come from Y_vv and M_qq printed to three digits)."""
    for r in records.values():
        if r.verdict == "match" and r.thesis:
            assert r.tolerance < 0.01 * abs(r.thesis), r.id


def test_rounding_tolerance_is_the_sensitivity_to_the_tables(params):
    """Half a unit in the third digit of M_qq (188 +- 0.5) moves f_q's q|q| coefficient by
    0.5 / (I_y - M_qdot) ~ 0.06: the tolerance must include at least that."""
    tol = rp.rounding_tolerances(params, ["lon.f_q.q|q|"])["lon.f_q.q|q|"]
    assert 0.06 < tol < 0.2


def test_mismatches_keep_their_reason(records, params):
    # pitch model: the tables give the Sec 5.3 numbers, not the printed (5.7)
    assert records["pitch.A32"].computed == pytest.approx(records["lon.f_q.sin_theta"].computed)
    assert records["pitch.B3"].computed == pytest.approx(records["lon.b_q"].computed)
    # the printed depth poles are 1 + K_pz G_theta = 0, not the cascade
    assert "1 + K_pz G_theta" in records["depth.closed_loop_poles_re"].note
    assert "-0.4123 +- 1.8512i" in records["depth.closed_loop_poles_re"].note
    # surge e_ss: 1/(1 + G(0)) with G(0) = 1/(2 |X_uu| u0)
    g0 = 1.0 / (2 * abs(params.X_uu) * 1.54)
    assert records["surge.e_ss"].computed == pytest.approx(1 / (1 + g0), rel=1e-3)


def test_gains_from_the_printed_model_reproduce_with_B3_as_rounded(records):
    from autopilot.design import pitch_pd_from_specs

    g = pitch_pd_from_specs(-0.6892, -0.8247, -4.154, 5.0, 0.7)
    assert round(g.K_theta_p, 4) == -9.0920
    assert round(g.K_theta_d, 4) == -1.8619


def test_json_output(tmp_path, records):
    out = tmp_path / "r.json"
    assert rp.main_reproduce(str(out), doc=False, printer=lambda s: None,
                             records=list(records.values())) == 0
    data = json.loads(out.read_text())
    assert {d["id"] for d in data} >= set(REQUIRED_IDS)
    for d in data:
        assert set(d) == {"id", "equation", "thesis", "computed", "rel_error", "verdict", "note"}


def test_doc_is_up_to_date(records):
    text = rp.DOC_PATH.read_text()
    generated = rp.render_markdown(list(records.values()))
    assert generated in text, "docs/reproduction.md is stale: run `hil reproduce`"


def test_the_full_model_eigenvalues_are_not_its_diagonal_blocks():
    """The 'all couplings' column is the whole Jacobian's spectrum (checked against LAPACK to
    1e-9), split by mode; the roll and sway-yaw blocks differ from it."""
    import numpy as np

    from hil.reports import eigen
    from plant_server import decoupled as dc
    from plant_server.model import trim_surge

    rows = {r[0]: r for r in eigen.eigen_rows()}
    assert rows["roll (phi, p)"][1] == "+0.0000-4.9216i, +0.0000+4.9216i"
    assert rows["roll (phi, p)"][2] == "-0.0078-4.9289i, -0.0078+4.9289i"
    assert rows["sway-yaw (v, r)"][1] == "-2.3127, +0.9873"
    assert rows["sway-yaw (v, r)"][2] == "-2.3298, +1.0199"
    s0 = np.zeros(12)
    s0[6] = 1.54
    A, _ = dc.linearize_full(s0, trim_surge(1.54), None)
    ours = sorted((z for ev in eigen.full_model_modes(A).values() for z in ev),
                  key=lambda z: (round(z.real, 6), z.imag))
    lapack = sorted(np.linalg.eigvals(A), key=lambda z: (round(z.real, 6), z.imag))
    assert len(ours) == 12
    np.testing.assert_allclose(ours, lapack, atol=1e-9)


def test_exact_eigenvalues_of_a_quartic_with_two_complex_pairs():
    import numpy as np

    from hil.reports import eigen

    a = np.array([[0.0, 1.0, 0.0, 0.0], [-4.0, -0.2, 0.5, 0.0], [0.0, 0.0, 0.0, 1.0],
                  [0.3, 0.0, -9.0, -0.1]])
    ours = sorted(eigen.eigvals(a), key=lambda z: (z.real, z.imag))
    assert all(abs(z.imag) > 1.0 for z in ours)
    np.testing.assert_allclose(ours, sorted(np.linalg.eigvals(a), key=lambda z: (z.real, z.imag)),
                               atol=1e-12)
    with pytest.raises(ValueError):
        eigen.eigvals(np.kron(np.eye(3), np.array([[0.0, 1.0], [-1.0, 0.0]])))  # three pairs


def test_the_tp_figures_of_the_prose_are_the_measured_ones():
    """Sec 5.2.2's Tp = 0.7 s: the thesis's gains cycle from the fin saturation (stable linear
    loop, the cycle stays with an ideal-rate servo, goes with a wider fin limit); the project's
    Tp = 0.7 s design cycles from the servo's rate limit. The prose quotes the measured sizes."""
    rows = {r["label"]: r for r in rp.limit_cycles()}
    sat = rows["thesis's gains, ideal-rate servo"]
    wide = rows["thesis's gains, ideal-rate servo, fin limit 0.6 rad"]
    rate = rows["project's Tp = 0.7 s design, 40 deg/s servo"]
    fast = rows["project's Tp = 0.7 s design, ideal-rate servo"]
    assert (sat["K_theta_p"], sat["K_theta_d"], sat["K_pz"]) == (-9.092, -1.8619, -0.7)
    assert all(z.real < 0 for r in rows.values() for z in r["poles"])  # linear loops stable
    assert sat["z_peak_to_peak_m"] > 1.0 and sat["fin_max_last_deg"] > 14.9
    assert wide["z_peak_to_peak_m"] < 0.01 and wide["fin_max_last_deg"] < 1.0
    assert rate["z_peak_to_peak_m"] > 1.0 and fast["z_peak_to_peak_m"] < 0.01
    assert rate["K_pz"] != -0.7
    text = rp.DOC_PATH.read_text()
    row = next(ln for ln in text.splitlines() if ln.startswith("| Sec 5.2.2, Tp = 0.7 s |"))
    assert f"{sat['z_peak_to_peak_m']:.2f} m peak to peak" in row
    assert f"{rate['z_peak_to_peak_m']:.2f} m peak to peak" in row
    assert f"+-{rate['z_peak_to_peak_m'] / 2:.2f} m" in row
    assert "+-0.7 m" not in row
