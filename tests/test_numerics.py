"""The exact arithmetic behind the CPU-independent numbers (docs/numerics.md):
protocol.exact (the shared linear algebra), plant_server.exact, plant_server.exact_model,
autopilot.exact and the exact designs."""

from __future__ import annotations

import ast
import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from autopilot import design
from autopilot import exact as ax
from autopilot.vehicle_model import load_design_model
from plant_server import decoupled as dc
from plant_server import exact as px
from plant_server import exact_model, kernel
from plant_server.exact import Poly
from protocol import exact as lx

# --- protocol.exact: one copy of the shared linear algebra -----------------------------------

def _defs(module) -> set[str]:
    tree = ast.parse(Path(module.__file__).read_text(encoding="utf-8"))
    return {n.name for n in tree.body if isinstance(n, ast.FunctionDef | ast.ClassDef)}


def test_the_shared_linear_algebra_is_defined_once():
    """frac, matrix, inverse, ... live in protocol.exact; autopilot.exact and
    plant_server.exact define only their own (the duplicates tool flagged the old copies)."""
    shared = _defs(lx)
    assert {"frac", "matrix", "vector", "matmul", "matvec", "inverse", "rref",
            "null_vector"} <= shared
    assert _defs(ax) & shared == set() and _defs(px) & shared == set()
    assert _defs(ax) == {"poly_from_roots", "ln"}


# --- plant_server.exact ------------------------------------------------------------------------

def test_poly_arithmetic_substitution_and_grouping():
    x, y = Poly.var("x"), Poly.var("y")
    p = (x + 1) * (x - 1) * y
    assert p.terms == {("x", "x", "y"): 1, ("y",): -1}
    assert p.subs({"y": Fraction(3)}).terms == {("x", "x"): 3, (): -3}
    assert p.subs({"x": Fraction(2), "y": Fraction(1, 3)}).value() == 1
    assert {k: v.terms for k, v in p.split(["y"]).items()} == {("x", "x"): {("y",): 1},
                                                              (): {("y",): -1}}
    assert p.rename({"y": "x"}).coefficients_in("x", 3) == [0, -1, 0, 1]
    with pytest.raises(ValueError):
        p.coefficients_in("x", 2)
    with pytest.raises(ValueError):
        p.value()
    assert (x - x).terms == {}  # zero coefficients are dropped


def test_exact_inverse_is_exact(rng):
    for n in (1, 2, 4):
        a = lx.matrix(rng.normal(size=(n, n)))
        inv = lx.inverse(a)
        prod = [[sum(a[i][k] * inv[k][j] for k in range(n)) for j in range(n)] for i in range(n)]
        assert prod == [[int(i == j) for j in range(n)] for i in range(n)]
    with pytest.raises(ZeroDivisionError):
        lx.inverse([[Fraction(1), Fraction(2)], [Fraction(2), Fraction(4)]])
    with pytest.raises(ValueError):
        lx.frac(math.nan)


def test_block_inverse_keeps_the_structural_zeros_and_inverts(params):
    from plant_server import dynamics

    M = dynamics.M(params)
    Mi = kernel.block_inverse(M)
    reach = (M != 0.0) | np.eye(6, dtype=bool)  # M's blocks: the connected index sets
    for _ in range(6):
        reach = (reach.astype(int) @ reach.astype(int)) > 0
    assert np.array_equal(Mi != 0.0, reach)
    np.testing.assert_allclose(Mi @ M, np.eye(6), atol=1e-15)
    exact = lx.inverse(lx.matrix(M))
    assert Mi.tolist() == [[float(x) for x in row] for row in exact]  # each rounded once


@pytest.mark.parametrize("n", [1, 2, 3])
def test_eigvals_agree_with_lapack(n, rng):
    for _ in range(30):
        a = rng.normal(size=(n, n))
        ours = np.sort_complex(px.eigvals(a))
        ref = np.sort_complex(np.linalg.eigvals(a))
        np.testing.assert_allclose(ours, ref, rtol=1e-9, atol=1e-12)


def test_eigvals_of_a_triple_root_and_a_zero_root():
    jordan = [[-1.0, 1.0, 0.0], [0.0, -1.0, 1.0], [0.0, 0.0, -1.0]]
    assert px.eigvals(jordan).tolist() == [-1.0, -1.0, -1.0]
    pitch = dc.pitch_linear()
    ev = pitch.poles()
    assert 0.0 in ev.tolist()  # the z integrator, exactly
    assert np.all(ev.real <= 0.0)


# --- plant_server.exact_model against the numpy reference --------------------------------------

def test_exact_h_is_the_reference_h(params, rng):
    for _ in range(20):
        nu = rng.normal(scale=0.8, size=6)
        eta = np.concatenate([np.zeros(3), rng.uniform(-1.0, 1.0, size=3)])
        consts = [Poly.const(x) for x in nu]
        abs_ = [Poly.const(abs(x)) for x in nu]
        n = exact_model.gravity_direction(*(Poly.const(f(a)) for a in (eta[3], eta[4])
                                            for f in (math.sin, math.cos)))
        ours = np.array([float(c.value()) for c in exact_model.h(params, consts, abs_, n)])
        ref = dc.h_vector(params, nu, eta)
        np.testing.assert_allclose(ours, ref, rtol=1e-12, atol=1e-12)


def test_exact_M_is_the_reference_M(params):
    from plant_server import dynamics

    np.testing.assert_allclose(px.to_float(exact_model.M(params)), dynamics.M(params),
                               rtol=1e-15, atol=0)


# --- autopilot.exact and the exact designs -----------------------------------------------------

def test_poly_from_roots_needs_conjugate_pairs():
    assert ax.poly_from_roots([complex(-1, 2), complex(-1, -2), -3.0]) == [1, 5, 11, 15]
    with pytest.raises(ValueError):
        ax.poly_from_roots([complex(-1, 2)])


def test_null_vector_and_rref():
    a = lx.matrix([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [1.0, 0.0, 1.0]])
    x = lx.null_vector(a)
    assert lx.matvec(a, x) == [0, 0, 0] and x[2] == 1
    with pytest.raises(ValueError):
        lx.null_vector(lx.matrix(np.eye(3)))


def test_ln_is_libm_log_to_one_unit():
    for x in (0.05, 0.5, 1.5, 1e-300, 7.0, 1e300):
        ref = math.log(x)
        assert abs(ax.ln(x) - ref) <= math.ulp(ref)
    with pytest.raises(ValueError):
        ax.ln(0.0)


def test_ackermann_places_the_poles_exactly():
    """In exact arithmetic, eig(A - B K) are the requested poles: the characteristic
    polynomial of A - b K equals prod (s - p_i) coefficient for coefficient."""
    A, B = load_design_model("tables", 1.54).lateral_AB()
    poles = [0.0, complex(-1.0, 0.5), complex(-1.0, -0.5)]
    Ae, b = lx.matrix(A), lx.vector(B)
    K = design._ackermann_exact(Ae, b, poles)
    closed = [[Ae[i][j] - b[i] * K[j] for j in range(3)] for i in range(3)]
    assert px.charpoly(closed) == ax.poly_from_roots(poles)
    with pytest.raises(ValueError):
        design.ackermann(np.zeros((3, 3)), np.array([1.0, 0.0, 0.0]), [-1.0, -2.0, -3.0])


def test_depth_gain_puts_a_pole_at_the_target_and_refuses_an_unreachable_one():
    m = load_design_model("tables", 1.54)
    pl = m.pitch_linear
    g = design.pitch_pd_from_specs(pl.A32, pl.A33, pl.B3, 5.0, 0.7)
    kpz = design.depth_kpz_for_ratio(pl, g, 1.54, 5.0)
    A = np.array([[0.0, -1.54, 0.0], [0.0, 0.0, 1.0], [0.0, pl.A32, pl.A33]])
    B = np.array([0.0, 0.0, pl.B3])
    c = px.charpoly(lx.matrix(design.depth_cascade_matrix(A, B, g.K_theta_p, g.K_theta_d, kpz,
                                                          1.54, derivative_on_error=False)))
    rho = g.omega_n / 5.0

    def p(s: float) -> Fraction:
        x = Fraction(s)
        return ((x + c[1]) * x + c[2]) * x + c[3]

    assert p(-rho * (1 + 1e-12)) * p(-rho * (1 - 1e-12)) < 0  # a root within 1e-12 of -rho
    with pytest.raises(ValueError):
        design.depth_kpz_for_ratio(pl, g, 1.54, 0.5)  # twice omega_n: beyond the pitch loop


def test_designs_use_no_lapack(monkeypatch):
    """The start-up design of every controller and alternative runs with numpy.linalg and
    np.poly removed."""
    from pathlib import Path

    from hil import cbinding as c_binding
    from hil.files import load_autopilot_config

    def refuse(*a, **k):
        raise AssertionError("numpy.linalg called by a design")

    for name in ("solve", "inv", "eig", "eigvals", "lstsq", "matrix_power", "matrix_rank"):
        monkeypatch.setattr(np.linalg, name, refuse)
    monkeypatch.setattr(np, "poly", refuse)
    scenario = Path(__file__).resolve().parents[1] / "hil" / "scenarios" / "table_7_2.toml"
    cfg, _ = load_autopilot_config(scenario)
    params = c_binding.design_all(cfg, load_design_model(cfg.design_model,
                                                         cfg.design_speed_m_s))
    assert {"heading_sims", "depth_cascaded"} <= set(params)


def test_decoupling_is_exact_rational_arithmetic():
    """A coefficient rounded once from its exact value: f_sin_phi of (4.12) is
    (-m z_G (W - B) - (I_x - K_pdot) c_z) / ((I_x - K_pdot)^2 + (m z_G)^2), c_z = W z_G - B z_B
    (the pseudo-inverse of the column M[:, p] applied to the restoring moment)."""
    from plant_server.params import default_params

    p = default_params()
    F = Fraction
    jx = F(p.I_x) - F(p.K_pdot)
    mz = F(p.m) * F(p.z_G)
    cz = F(p.W) * F(p.z_G) - F(p.B) * F(p.z_B)
    wb = F(p.W) - F(p.B)
    want = float((-mz * wb - jx * cz) / (jx * jx + mz * mz))
    assert dc.roll_coefficients(p)["f_p"]["sin_phi"] == want
