"""The thesis's decoupled subsystems, computed from the full model."""

from __future__ import annotations

import numpy as np
import pytest

from plant_server import decoupled as dc
from plant_server import dynamics as d


@pytest.mark.parametrize("u0", [1.0, 1.54, 2.5])
def test_coefficient_fits_are_exact(u0):
    for fn in (dc.lon_coefficients, dc.lat_coefficients, dc.surge_coefficients):
        assert fn(u0)["residual"] < 1e-10
    assert dc.roll_coefficients()["residual"] < 1e-10


def test_pseudo_inverse_is_the_left_inverse():
    for name in dc.SUBSYSTEMS:
        sub = dc.subsystem(name)
        np.testing.assert_allclose(sub.pinv @ sub.M_s, np.eye(len(sub.idx)), atol=1e-12)
        np.testing.assert_allclose(sub.pinv, np.linalg.pinv(sub.M_s), atol=1e-12)


def test_columns_are_the_printed_M_blocks(params):
    p = params
    m, zG = p.m, p.z_G
    np.testing.assert_allclose(dc.subsystem("surge").M_s[:, 0],
                               [m - p.X_udot, 0, 0, 0, m * zG, 0])  # (4.1)
    np.testing.assert_allclose(dc.subsystem("roll").M_s[:, 0],
                               [0, -m * zG, 0, p.I_x - p.K_pdot, 0, 0])  # (4.10)
    np.testing.assert_allclose(dc.subsystem("lon").M_s,  # (5.2)
                               [[0, m * zG], [0, 0], [m - p.Z_wdot, -p.Z_qdot], [0, 0],
                                [-p.M_wdot, p.I_y - p.M_qdot], [0, 0]])
    np.testing.assert_allclose(dc.subsystem("lat").M_s,  # (6.2)
                               [[0, 0], [m - p.Y_vdot, -p.Y_rdot], [0, 0], [-m * zG, 0], [0, 0],
                                [-p.N_vdot, p.I_z - p.N_rdot]])


def test_input_gains_scale_with_u_squared():
    for u0 in (1.0, 2.0):
        lon, lat = dc.lon_coefficients(u0), dc.lat_coefficients(u0)
        ref_lon, ref_lat = dc.lon_coefficients(1.0), dc.lat_coefficients(1.0)
        assert lon["b_q"] == pytest.approx(ref_lon["b_q"] * u0**2)
        assert lat["b_r"] == pytest.approx(ref_lat["b_r"] * u0**2)


def test_zero_case_has_no_forces():
    for name in ("lon", "lat"):
        sub = dc.subsystem(name)
        f0 = sub.f([0.0, 0.0])
        # at (w, q) = 0 only the surge row's drag survives in lon (through m z_G); lat is clean
        if name == "lat":
            np.testing.assert_allclose(f0, 0.0, atol=1e-15)
        else:
            assert abs(f0[1]) > 0.0


def test_decoupled_f_matches_the_full_model_where_the_rows_are_square(params, rng):
    """With z_G = 0 the tall M_s blocks lose their extra rows' coupling and the pseudo-inverse
    equals the full model's accelerations: a check that f and b carry the right terms."""
    p = params.replace(z_G=0.0)
    sub = dc.subsystem("lat", 1.54, p)
    for _ in range(10):
        v, r = rng.normal(scale=0.3, size=2)
        dr_ = rng.normal(scale=0.1)
        state = np.zeros(12)
        state[[6, 7, 11]] = [1.54, v, r]
        full = d.derivatives_reference(state, [0, 0, 0, dr_], p)
        dec = sub.f([v, r]) + sub.b * dr_
        np.testing.assert_allclose(dec, full[[7, 11]], rtol=1e-10, atol=1e-12)


def test_linear_forms_are_the_linear_parts():
    lat = dc.lateral_linear()
    c = dc.lat_coefficients()
    assert lat.A[0, 0] == c["f_v"]["v"] and lat.A[1, 0] == c["f_r"]["v"]
    assert lat.B[1, 0] == c["b_r"]
    pitch = dc.pitch_linear()
    assert pitch.A[0, 1] == -1.54 and pitch.A[1, 2] == 1.0
    assert pitch.B[2, 0] == dc.lon_coefficients()["b_q"]


def _expand(coef: dict[str, float], name: str, s: np.ndarray, angle: float) -> float:
    """The basis expansion of a coefficient dict at the kept variables ``s`` and ``angle``."""
    a, b = (s[0], s[1]) if len(s) == 2 else (s[0], 0.0)
    values = {"const": 1.0, "sin_phi": np.sin(angle), "cos_phi": np.cos(angle),
              "sin_theta": np.sin(angle), "cos_theta": np.cos(angle)}
    var = dict(zip(dc._VELOCITY_NAMES[name], (a, b)))
    for x, v in var.items():
        values[x] = v
        values[f"{x}|{x}|"] = v * abs(v)
        values[f"{x}^2"] = v * v
    if len(var) == 2:
        values["".join(var)] = a * b
    return sum(c * values[t] for t, c in coef.items())


@pytest.mark.parametrize("name,u0", [("surge", 1.54), ("roll", 0.0), ("lon", 1.54),
                                     ("lat", 2.2), ("lon", 0.7)])
def test_exact_coefficients_reproduce_the_numpy_reference_f(name, u0, rng):
    """The exact extraction against Subsystem.f (numpy, from dynamics) at random points."""
    fn = {"surge": lambda: dc.surge_coefficients(u0), "roll": dc.roll_coefficients,
          "lon": lambda: dc.lon_coefficients(u0), "lat": lambda: dc.lat_coefficients(u0)}[name]
    c = fn()
    keys = dc._VELOCITY_NAMES[name]
    sub = dc.subsystem(name, u0)
    angle_index = {"roll": 3, "lon": 4}.get(name)
    for _ in range(25):
        s = rng.uniform(-1.5, 1.5, size=len(keys))
        ang = rng.uniform(-1.0, 1.0) if angle_index is not None else 0.0
        eta = np.zeros(6)
        if angle_index is not None:
            eta[angle_index] = ang
        ref = sub.f(list(s), eta)
        for k, key in enumerate(keys):
            got = _expand(c[f"f_{key}"], name, s, ang)
            assert got == pytest.approx(ref[k], rel=1e-12, abs=1e-12), (name, key)


def test_least_squares_on_samples_agrees_with_the_exact_extraction():
    """The former method (a LAPACK least-squares fit on random samples) gives the same
    coefficients to its round-off."""
    sub = dc.subsystem("lat", 1.54)
    basis = dict(dc.LAT_BASIS, const=lambda x: np.ones(len(x)))
    samples = np.random.default_rng(7).uniform(-0.6, 0.6, size=(48, 2))
    fit, resid = dc.fit_coefficients(lambda x: sub.f([x[0], x[1]]), basis, samples)
    exact = dc.lat_coefficients(1.54)
    assert resid < 1e-10
    for term, v in fit.items():
        assert v[0] == pytest.approx(exact["f_v"][term], abs=1e-10)
        assert v[1] == pytest.approx(exact["f_r"][term], abs=1e-10)


def test_a_term_outside_the_basis_is_the_residual(monkeypatch):
    """Negative control: drop v|v| from the lateral basis and the residual is its size."""
    full = dc._basis

    def short(name):
        b = full(name)
        return {m: t for m, t in b.items() if t != "v|v|"} if name == "lat" else b

    monkeypatch.setattr(dc, "_basis", short)
    dc._exact.cache_clear()
    c = dc.lat_coefficients(1.54)
    monkeypatch.undo()
    ref = dc.lat_coefficients(1.54)
    assert c["residual"] == max(abs(ref["f_v"]["v|v|"]), abs(ref["f_r"]["v|v|"]))
    with pytest.raises(ArithmeticError):
        monkeypatch.setattr(dc, "_basis", short)
        dc.speed_polynomials("lat")


@pytest.mark.parametrize("name", ["lon", "lat"])
def test_speed_polynomials_are_the_decoupling_at_any_speed(name):
    poly = dc.speed_polynomials(name, trim_thrust=(name == "lon"))
    for u0 in (0.8, 3.1):
        at = (dc.lon_coefficients(u0, trim_thrust=True) if name == "lon"
              else dc.lat_coefficients(u0))
        for key, value in poly.items():
            terms = value.items() if isinstance(value, dict) else [(None, value)]
            for term, a in terms:
                got = at[key][term] if term else at[key]
                assert a[0] + a[1] * u0 + a[2] * u0 * u0 == pytest.approx(got, rel=1e-15,
                                                                          abs=1e-300)
