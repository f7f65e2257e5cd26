"""Eq. (3.75) in exact arithmetic: M, h(v, eta) and T(u) with Fraction coefficients.

The same terms as :mod:`plant_server.dynamics` (which stays the readable, numpy reference),
written for :class:`plant_server.exact.Poly` operands so that the decoupled models of
:mod:`plant_server.decoupled` come out as exact polynomials in the velocities, |velocities|,
sin and cos of an angle, and the design speed u0:

* M = M_RB + M_A (3.36), (3.51) from the table values, exactly;
* C(v) v in the Kirchhoff form of (3.39)/(3.52): [w x h1 ; v1 x h1 + w x h2], h = M v
  (the same identity ``plant_server.kernel`` uses);
* D(v) v (3.48) with |v_j| as its own variable, L(v) v (3.69), g(eta) (3.42)-(3.45) from the
  direction n = R^T e_z = [-sin theta, cos theta sin phi, cos theta cos phi] of gravity in the
  body frame, linear in n;
* T(u) Gamma (3.73).

``tests/test_decoupled.py`` checks these polynomials against ``dynamics`` at random points.
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction

from plant_server import dynamics
from plant_server.exact import Poly
from plant_server.params import VehicleParams
from protocol.exact import frac, matrix

Vec = list[Poly]


def _skew(a: Sequence[Fraction]) -> list[list[Fraction]]:
    """S(a) of (3.37), exactly."""
    z = Fraction(0)
    return [[z, -a[2], a[1]], [a[2], z, -a[0]], [-a[1], a[0], z]]


def M(p: VehicleParams) -> list[list[Fraction]]:
    """M = M_RB + M_A, each entry the exact value of its expression in the table values."""
    m = frac(p.m)
    s = _skew([frac(p.x_G), frac(p.y_G), frac(p.z_G)])
    i0 = matrix(dynamics.I_0(p))  # entries are +-parameters: exact as floats
    ma = matrix(dynamics.M_A(p))  # entries are -parameters: exact as floats
    out = [[Fraction(0)] * 6 for _ in range(6)]
    for i in range(3):
        out[i][i] = m
        for j in range(3):
            out[i][3 + j] = -m * s[i][j]
            out[3 + i][j] = m * s[i][j]
            out[3 + i][3 + j] = i0[i][j]
    return [[out[i][j] + ma[i][j] for j in range(6)] for i in range(6)]


def _cross(a: Vec, b: Vec) -> Vec:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _matvec(a: Sequence[Sequence[Fraction]], x: Vec) -> Vec:
    out = []
    for row in a:
        acc = Poly()
        for c, xj in zip(row, x):
            if c:
                acc = acc + xj * c
        out.append(acc)
    return out


def h(p: VehicleParams, nu: Vec, nu_abs: Vec, n: Vec) -> Vec:
    """h = C(v) v + D(v) v + L(v) v + g(eta), every term of (3.75) but M v_dot and T Gamma.

    ``nu``: the six body velocities; ``nu_abs``: |nu_j| (a variable of its own for a
    symbolic velocity); ``n``: gravity's direction in the body frame (see the module doc)."""
    mom = _matvec(M(p), nu)
    w, v1 = nu[3:], nu[:3]
    top = _cross(w, mom[:3])
    bottom = [a + b for a, b in zip(_cross(v1, mom[:3]), _cross(w, mom[3:]))]
    cv = top + bottom
    dlin = _matvec(matrix(dynamics.D_linear(p)), nu)
    dq = matrix(dynamics.D_quadratic_coeffs(p))
    lift = _matvec(matrix(dynamics.L(p, [1.0, 0, 0, 0, 0, 0])), nu)  # L(v) = u L(e_u)
    wb = frac(p.W) - frac(p.B)
    c_hs = [frac(p.W) * frac(g) - frac(p.B) * frac(b)
            for g, b in zip(dynamics.r_G(p), dynamics.r_B(p))]
    c_vec = [Poly.const(c) for c in c_hs]
    restoring = [n[i] * (-wb) for i in range(3)] + [-x for x in _cross(c_vec, n)]
    out = []
    for i in range(6):
        d = dlin[i]
        for j in range(6):
            if dq[i][j]:
                d = d - nu_abs[j] * nu[j] * dq[i][j]
        out.append(cv[i] + d + nu[0] * lift[i] + restoring[i])
    return out


def input_column(p: VehicleParams, col: int, u: Poly) -> Vec:
    """Column ``col`` of T(u) (3.73), u symbolic or constant."""
    u2 = u * u
    zero, one = Poly(), Poly.const(1)
    cols = {
        0: [one, zero, zero, zero, zero, zero],
        1: [zero, zero, zero, one, zero, zero],
        2: [zero, zero, u2 * frac(p.Z_uuds), zero, u2 * frac(p.M_uuds), zero],
        3: [zero, u2 * frac(p.Y_uudr), zero, zero, zero, u2 * frac(p.N_uudr)],
    }
    return cols[col]


def gravity_direction(sin_phi: Poly, cos_phi: Poly, sin_theta: Poly, cos_theta: Poly) -> Vec:
    """n = R^T e_z (the third row of J1 (2.5)), in which g(eta) is linear."""
    return [-sin_theta, cos_theta * sin_phi, cos_theta * cos_phi]
