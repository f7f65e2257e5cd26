"""A fast scalar right-hand side of eq. (3.75), generated for one parameter set.

The readable model is :mod:`plant_server.dynamics` (numpy matrices from their block forms). A
mission evaluates the right-hand side hundreds of thousands of times, and numpy's per-call cost
dominates at 6x6, so this module writes the same equation out as straight-line Python on floats:

* the momentum h = M v, then C(v) v from the Kirchhoff form of (3.39)/(3.52):
  C(v) v = [w x h1 ; v1 x h1 + w x h2] with h1 = (M v)[0:3], h2 = (M v)[3:6], w = (p, q, r);
* D(v) v (3.48), L(v) v (3.69), T(u) Gamma (3.73) and g(eta) (3.44) term by term;
* v_dot = M^-1 (...) with M^-1 inverted block by block on M's sparsity pattern, exactly
  (rational arithmetic, each entry rounded once: CPU-independent, docs/numerics.md);
* eta_dot = J(eta) v with (2.5) and (2.8).

Coefficients that are exactly zero for the given parameters are left out of the generated code;
nothing else is simplified. ``tests/test_model.py`` checks the result against
``dynamics.derivatives_reference`` to 1e-12.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from plant_server import dynamics, exact
from plant_server.params import VehicleParams
from protocol.exact import inverse, matrix

#: |cos(theta)| below this is refused: (2.8) is singular at theta = +-90 deg (here: +-89 deg).
COS_THETA_MIN = math.cos(math.radians(89.0))


class SingularAttitudeError(ArithmeticError):
    """The Euler-angle kinematics (2.8) are singular: |theta| reached 89 deg."""


Rhs = Callable[[Sequence[float], Sequence[float]], tuple[float, ...]]

_VEL = ("u", "v", "w", "p", "q", "r")


def _fmt(c: float) -> str:
    return repr(float(c))


def _sum(terms: list[tuple[float, str]]) -> str:
    """Sum of coefficient*expression terms, zero coefficients dropped."""
    parts = []
    for c, expr in terms:
        if c == 0.0:
            continue
        if c == 1.0:
            parts.append(f"({expr})")
        elif c == -1.0:
            parts.append(f"-({expr})")
        else:
            parts.append(f"{_fmt(c)}*({expr})")
    return " + ".join(parts) if parts else "0.0"


def block_inverse(Mx: np.ndarray) -> np.ndarray:
    """Inverse of M computed on each connected block of its sparsity pattern, so that entries
    that are structurally zero stay exactly zero. Each block is inverted in exact rational
    arithmetic and each entry rounded once (:func:`protocol.exact.inverse`): the same bits
    on every CPU, where LAPACK's inverse differs in the last bits between OpenBLAS kernels."""
    n = Mx.shape[0]
    parent = list(range(n))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i in range(n):
        for j in range(n):
            if Mx[i, j] != 0.0 or Mx[j, i] != 0.0:
                parent[find(i)] = find(j)
    out = np.zeros_like(Mx)
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(find(i), []).append(i)
    for idx in groups.values():
        ix = np.ix_(idx, idx)
        out[ix] = exact.to_float(inverse(matrix(Mx[ix])))
    return out


def generate_source(p: VehicleParams) -> str:
    """Python source of ``rhs(state, inputs) -> tuple`` for parameter set ``p``."""
    Mx = dynamics.M(p)
    Minv = block_inverse(Mx)
    Dl = -dynamics.D_linear(p)  # raw linear coefficients X_u, ... (D = -[..])
    Dq = dynamics.D_quadratic_coeffs(p)
    c_hs = p.W * dynamics.r_G(p) - p.B * dynamics.r_B(p)
    wb = p.W - p.B

    used_abs = sorted({j for i in range(6) for j in range(6) if Dq[i, j] != 0.0})
    lines = [
        "def rhs(s, g_in):",
        "    x, y, z, phi, theta, psi, u, v, w, p, q, r = s",
        "    X_prop, K_prop, delta_s, delta_r = g_in",
        "    sph = sin(phi); cph = cos(phi)",
        "    sth = sin(theta); cth = cos(theta)",
        "    sps = sin(psi); cps = cos(psi)",
        "    if -COS_THETA_MIN < cth < COS_THETA_MIN:",
        "        raise SingularAttitudeError(",
        "            f'theta = {theta!r} rad: Euler kinematics (2.8) singular near +-90 deg')",
        "    u2 = u*u",
    ]
    for j in used_abs:
        lines.append(f"    {_VEL[j]}a = {_VEL[j]}*abs({_VEL[j]})")
    # momentum h = M v
    for i in range(6):
        lines.append(f"    h{i} = " + _sum([(Mx[i, j], _VEL[j]) for j in range(6)]))
    # C(v) v, Kirchhoff form: top = w x h1, bottom = v1 x h1 + w x h2
    lines += [
        "    c0 = q*h2 - r*h1",
        "    c1 = r*h0 - p*h2",
        "    c2 = p*h1 - q*h0",
        "    c3 = v*h2 - w*h1 + q*h5 - r*h4",
        "    c4 = w*h0 - u*h2 + r*h3 - p*h5",
        "    c5 = u*h1 - v*h0 + p*h4 - q*h3",
        "    n0 = -sth; n1 = cth*sph; n2 = cth*cph",
    ]
    lift = [
        [],
        [(p.Y_uv, "u*v"), (p.Y_ur, "u*r")],
        [(p.Z_uw, "u*w"), (p.Z_uq, "u*q")],
        [],
        [(p.M_uw, "u*w"), (p.M_uq, "u*q")],
        [(p.N_uv, "u*v"), (p.N_ur, "u*r")],
    ]
    inputs = [
        [(1.0, "X_prop")],
        [(p.Y_uudr, "u2*delta_r")],
        [(p.Z_uuds, "u2*delta_s")],
        [(1.0, "K_prop")],
        [(p.M_uuds, "u2*delta_s")],
        [(p.N_uudr, "u2*delta_r")],
    ]
    # -g(eta): top (W - B) n, bottom c x n with c = W r_G - B r_B
    restoring = [
        [(wb, "n0")],
        [(wb, "n1")],
        [(wb, "n2")],
        [(c_hs[1], "n2"), (-c_hs[2], "n1")],
        [(c_hs[2], "n0"), (-c_hs[0], "n2")],
        [(c_hs[0], "n1"), (-c_hs[1], "n0")],
    ]
    for i in range(6):
        terms = list(inputs[i])
        terms += [(Dl[i, j], _VEL[j]) for j in range(6)]
        terms += [(Dq[i, j], f"{_VEL[j]}a") for j in range(6)]
        terms += lift[i]
        terms += restoring[i]
        terms.append((-1.0, f"c{i}"))
        lines.append(f"    F{i} = " + _sum(terms))
    for i in range(6):
        lines.append(f"    acc_{_VEL[i]} = " + _sum([(Minv[i, j], f"F{j}") for j in range(6)]))
    lines += [
        "    tth = sth/cth",
        "    sq_cr = sph*q + cph*r",
        "    return (",
        "        cps*cth*u + (cps*sth*sph - sps*cph)*v + (sps*sph + cps*cph*sth)*w,",
        "        sps*cth*u + (cps*cph + sph*sth*sps)*v + (sth*sps*cph - cps*sph)*w,",
        "        -sth*u + cth*sph*v + cth*cph*w,",
        "        p + sq_cr*tth,",
        "        cph*q - sph*r,",
        "        sq_cr/cth,",
        "        acc_u, acc_v, acc_w, acc_p, acc_q, acc_r,",
        "    )",
    ]
    return "\n".join(lines) + "\n"


def compile_rhs(p: VehicleParams) -> Rhs:
    """Generate and compile the scalar right-hand side for ``p``."""
    src = generate_source(p)
    namespace: dict[str, object] = {
        "sin": math.sin,
        "cos": math.cos,
        "COS_THETA_MIN": COS_THETA_MIN,
        "SingularAttitudeError": SingularAttitudeError,
    }
    exec(compile(src, f"<rhs for {p.path or 'params'}>", "exec"), namespace)
    return namespace["rhs"]  # type: ignore[return-value]
