"""A fast scalar right-hand side of eq. (3.75): one term program, emitted as Python and as C.

The readable model is :mod:`plant_server.dynamics` (numpy matrices from their block forms). A
mission evaluates the right-hand side hundreds of thousands of times, and numpy's per-call cost
dominates at 6x6, so this module writes the same equation out as straight-line code on floats:

* the momentum h = M v, then C(v) v from the Kirchhoff form of (3.39)/(3.52):
  C(v) v = [w x h1 ; v1 x h1 + w x h2] with h1 = (M v)[0:3], h2 = (M v)[3:6], w = (p, q, r);
* D(v) v (3.48), L(v) v (3.69), T(u) Gamma (3.73) and g(eta) (3.44) term by term;
* v_dot = M^-1 (...) with M^-1 inverted block by block on M's sparsity pattern, exactly
  (rational arithmetic, each entry rounded once: CPU-independent, docs/numerics.md);
* eta_dot = J(eta) v with (2.5) and (2.8).

With an ocean current (Fossen 2011, Sec. 10.3; ``rhs_current``), the water's velocity
v_c = J1^T [c_N, c_E, c_D] in the body frame (irrotational, constant in NED over a step) gives
the relative velocity v_r = v - [v_c, 0]: the rigid-body terms stay on v (h_RB = M_RB v), the
hydrodynamic ones take v_r (h_A = M_A v_r in C_A(v_r) v_r, D(v_r) v_r, L(v_r) v_r and u_r in
the fins' T(u_r)), and M_A v_c_dot with v_c_dot = v_c x w (the NED current seen from a turning
body) moves to the right-hand side: (M_RB + M_A) v_dot = T Gamma - C_RB(v) v - C_A(v_r) v_r
- D(v_r) v_r - L(v_r) v_r - g(eta) + M_A v_c_dot.

:func:`program` is the single description of these terms, with every coefficient named; two
emitters read it. :func:`generate_source` writes Python with the coefficients of one parameter
set as literals (exactly-zero ones left out, nothing else simplified); :func:`c_source` writes
C11 with the coefficients read at run time from an array (:func:`coefficients` fills it in
:data:`COEF_KEYS` order; only the entries zero for every parameter set are left out), so one
compiled kernel serves every parameter set (hil/sil/). ``tests/test_model.py`` checks the
Python against ``dynamics.derivatives_reference`` to 1e-12, ``tests/test_sil.py`` the C
against the Python.
"""

from __future__ import annotations

import math
import types
from collections.abc import Callable, Sequence
from functools import cache

import numpy as np

from plant_server import dynamics, exact
from plant_server.params import GROUPS, VehicleParams
from protocol.exact import inverse, matrix

#: |cos(theta)| below this is refused: (2.8) is singular at theta = +-90 deg (here: +-89 deg).
COS_THETA_MIN = math.cos(math.radians(89.0))


class SingularAttitudeError(ArithmeticError):
    """The Euler-angle kinematics (2.8) are singular: |theta| reached 89 deg."""


Rhs = Callable[[Sequence[float], Sequence[float]], tuple[float, ...]]
RhsCurrent = Callable[[Sequence[float], Sequence[float], Sequence[float]], tuple[float, ...]]

_VEL = ("u", "v", "w", "p", "q", "r")
_REL = ("ur", "vr", "wr", "p", "q", "r")  # relative velocities (angular: the body's own)

# A statement of the program: ("raw", python, c) | ("let", name, expr) | ("sum", name, terms);
# terms are (coefficient, expr), the coefficient a float (structural: 1.0, -1.0) or the name
# of a parameter-dependent value (see coefficient_values).
Stmt = tuple


def _fmt(c: float) -> str:
    return repr(float(c))


def _term(c: float, expr: str) -> str:
    """``c*(expr)``, written ``(expr)`` or ``-(expr)`` for c = 1 or -1."""
    if c == 1.0:
        return f"({expr})"
    if c == -1.0:
        return f"-({expr})"
    return f"{_fmt(c)}*({expr})"


def _sum(terms: list[tuple[float, str]]) -> str:
    """Sum of coefficient*expression terms, zero coefficients dropped."""
    parts = [_term(c, expr) for c, expr in terms if c != 0.0]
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


# --- the coefficients ------------------------------------------------------------------------


def _matrices(p) -> dict[str, np.ndarray]:
    return {"M": dynamics.M(p), "MRB": dynamics.M_RB(p), "MA": dynamics.M_A(p),
            "Dl": -dynamics.D_linear(p), "Dq": dynamics.D_quadratic_coeffs(p)}


def coefficient_values(p: VehicleParams, with_inverse: bool = True) -> dict[str, float]:
    """Every named coefficient of :func:`program` for parameter set ``p``."""
    out: dict[str, float] = {}
    mats = _matrices(p)
    if with_inverse:
        mats["Minv"] = block_inverse(mats["M"])
    for name, a in mats.items():
        for i in range(6):
            for j in range(6):
                out[f"{name}_{i}{j}"] = float(a[i, j])
    for name in ("Y_uv", "Y_ur", "Z_uw", "Z_uq", "M_uw", "M_uq", "N_uv", "N_ur",
                 "Y_uudr", "Z_uuds", "M_uuds", "N_uudr"):
        out[name] = float(getattr(p, name))
    c_hs = p.W * dynamics.r_G(p) - p.B * dynamics.r_B(p)
    out["wb"] = float(p.W - p.B)
    for i in range(3):
        out[f"chs_{i}"] = float(c_hs[i])
        out[f"mchs_{i}"] = float(-c_hs[i])
    return out


@cache
def _generic_nonzero() -> frozenset[str]:
    """The coefficients that are non-zero for some parameter set: those of a stand-in with
    every parameter set to a distinct non-zero value (and all of M^-1, which follows M's
    pattern, itself parameter-dependent)."""
    names = [n for group in GROUPS.values() for n in group]
    stand_in = types.SimpleNamespace(**{n: 1.0 + 0.01 * i for i, n in enumerate(names)})
    vals = coefficient_values(stand_in, with_inverse=False)  # type: ignore[arg-type]
    keep = {k for k, v in vals.items() if v != 0.0}
    keep |= {f"Minv_{i}{j}" for i in range(6) for j in range(6)}
    return frozenset(keep)


# --- the program -----------------------------------------------------------------------------


def _abs_lines(names: Sequence[str]) -> list[Stmt]:
    return [("raw", f"    {n}a = {n}*abs({n})", f"    const double {n}a = {n}*fabs({n});")
            for n in names]


def program(current: bool = False) -> list[Stmt]:
    """The right-hand side as statements (see the module docstring); ``current``: the
    ocean-current form (inputs s, g_in, c = NED current)."""
    vel = _REL if current else _VEL
    st: list[Stmt] = [
        ("raw", "    x, y, z, phi, theta, psi, u, v, w, p, q, r = s",
         "    const double phi = s[3], theta = s[4], psi = s[5], u = s[6], v = s[7],"
         " w = s[8], p = s[9], q = s[10], r = s[11];"),
        ("raw", "    X_prop, K_prop, delta_s, delta_r = g_in",
         "    const double X_prop = g_in[0], K_prop = g_in[1], delta_s = g_in[2],"
         " delta_r = g_in[3];"),
        ("raw", "    sph = sin(phi); cph = cos(phi)",
         "    const double sph = sin(phi), cph = cos(phi);"),
        ("raw", "    sth = sin(theta); cth = cos(theta)",
         "    const double sth = sin(theta), cth = cos(theta);"),
        ("raw", "    sps = sin(psi); cps = cos(psi)",
         "    const double sps = sin(psi), cps = cos(psi);"),
        ("raw", "    if -COS_THETA_MIN < cth < COS_THETA_MIN:\n"
         "        raise SingularAttitudeError(\n"
         "            f'theta = {theta!r} rad: Euler kinematics (2.8) singular near +-90 deg')",
         "    if (-TORK_COS_THETA_MIN < cth && cth < TORK_COS_THETA_MIN) {\n"
         "        out[0] = theta;\n        return 1;\n    }"),
    ]
    if current:
        st += [
            ("raw", "    cN, cE, cD = c", "    const double cN = c[0], cE = c[1], cD = c[2];"),
            # v_c = J1^T c (the columns of (2.5) as rows)
            ("let", "ucb", "cps*cth*cN + sps*cth*cE + -sth*cD"),
            ("let", "vcb", "(cps*sth*sph - sps*cph)*cN + (cps*cph + sph*sth*sps)*cE"
             " + cth*sph*cD"),
            ("let", "wcb", "(sps*sph + cps*cph*sth)*cN + (sth*sps*cph - cps*sph)*cE"
             " + cth*cph*cD"),
            ("let", "ur", "u - ucb"), ("let", "vr", "v - vcb"), ("let", "wr", "w - wcb"),
            # v_c_dot = v_c x w (constant NED current seen from the turning body)
            ("let", "vd0", "vcb*r - wcb*q"), ("let", "vd1", "wcb*p - ucb*r"),
            ("let", "vd2", "ucb*q - vcb*p"),
        ]
    st.append(("let", "u2", f"{vel[0]}*{vel[0]}"))
    st += _abs_lines(vel)
    if current:
        for i in range(6):
            st.append(("sum", f"hR{i}", [(f"MRB_{i}{j}", _VEL[j]) for j in range(6)]))
        for i in range(6):
            st.append(("sum", f"hA{i}", [(f"MA_{i}{j}", _REL[j]) for j in range(6)]))
        for i in range(6):
            st.append(("let", f"h{i}", f"hR{i} + hA{i}"))
        st += [
            ("let", "c0", "q*h2 - r*h1"),
            ("let", "c1", "r*h0 - p*h2"),
            ("let", "c2", "p*h1 - q*h0"),
            ("let", "c3", "v*hR2 - w*hR1 + vr*hA2 - wr*hA1 + q*h5 - r*h4"),
            ("let", "c4", "w*hR0 - u*hR2 + wr*hA0 - ur*hA2 + r*h3 - p*h5"),
            ("let", "c5", "u*hR1 - v*hR0 + ur*hA1 - vr*hA0 + p*h4 - q*h3"),
        ]
    else:
        for i in range(6):
            st.append(("sum", f"h{i}", [(f"M_{i}{j}", _VEL[j]) for j in range(6)]))
        st += [
            ("let", "c0", "q*h2 - r*h1"),
            ("let", "c1", "r*h0 - p*h2"),
            ("let", "c2", "p*h1 - q*h0"),
            ("let", "c3", "v*h2 - w*h1 + q*h5 - r*h4"),
            ("let", "c4", "w*h0 - u*h2 + r*h3 - p*h5"),
            ("let", "c5", "u*h1 - v*h0 + p*h4 - q*h3"),
        ]
    st.append(("raw", "    n0 = -sth; n1 = cth*sph; n2 = cth*cph",
               "    const double n0 = -sth, n1 = cth*sph, n2 = cth*cph;"))
    u_ = vel[0]
    lift = [
        [],
        [("Y_uv", f"{u_}*{vel[1]}"), ("Y_ur", f"{u_}*r")],
        [("Z_uw", f"{u_}*{vel[2]}"), ("Z_uq", f"{u_}*q")],
        [],
        [("M_uw", f"{u_}*{vel[2]}"), ("M_uq", f"{u_}*q")],
        [("N_uv", f"{u_}*{vel[1]}"), ("N_ur", f"{u_}*r")],
    ]
    inputs = [
        [(1.0, "X_prop")],
        [("Y_uudr", "u2*delta_r")],
        [("Z_uuds", "u2*delta_s")],
        [(1.0, "K_prop")],
        [("M_uuds", "u2*delta_s")],
        [("N_uudr", "u2*delta_r")],
    ]
    # -g(eta): top (W - B) n, bottom c x n with c = W r_G - B r_B
    restoring = [
        [("wb", "n0")],
        [("wb", "n1")],
        [("wb", "n2")],
        [("chs_1", "n2"), ("mchs_2", "n1")],
        [("chs_2", "n0"), ("mchs_0", "n2")],
        [("chs_0", "n1"), ("mchs_1", "n0")],
    ]
    for i in range(6):
        terms = list(inputs[i])
        terms += [(f"Dl_{i}{j}", vel[j]) for j in range(6)]
        terms += [(f"Dq_{i}{j}", f"{vel[j]}a") for j in range(6)]
        terms += lift[i]
        terms += restoring[i]
        terms.append((-1.0, f"c{i}"))
        if current:
            terms += [(f"MA_{i}{j}", f"vd{j}") for j in range(3)]
        st.append(("sum", f"F{i}", terms))
    for i in range(6):
        st.append(("sum", f"acc_{_VEL[i]}", [(f"Minv_{i}{j}", f"F{j}") for j in range(6)]))
    kin = [
        "cps*cth*u + (cps*sth*sph - sps*cph)*v + (sps*sph + cps*cph*sth)*w",
        "sps*cth*u + (cps*cph + sph*sth*sps)*v + (sth*sps*cph - cps*sph)*w",
        "-sth*u + cth*sph*v + cth*cph*w",
        "p + sq_cr*tth",
        "cph*q - sph*r",
        "sq_cr/cth",
    ] + [f"acc_{n}" for n in _VEL]
    st += [("let", "tth", "sth/cth"), ("let", "sq_cr", "sph*q + cph*r"),
           ("raw", "    return (\n" + "".join(f"        {e},\n" for e in kin[:6])
            + "        acc_u, acc_v, acc_w, acc_p, acc_q, acc_r,\n    )",
            "".join(f"    out[{i}] = {e};\n" for i, e in enumerate(kin)) + "    return 0;")]
    return st


@cache
def coef_keys() -> tuple[str, ...]:
    """The C kernel's coefficient array layout: every named coefficient of both programs that
    is non-zero for some parameter set, in order of first use."""
    keep, out = _generic_nonzero(), []
    for cur in (False, True):
        for s in program(cur):
            if s[0] == "sum":
                for c, _ in s[2]:
                    if isinstance(c, str) and c in keep and c not in out:
                        out.append(c)
    return tuple(out)


def coefficients(p: VehicleParams) -> list[float]:
    """The C kernel's coefficient array for ``p`` (:func:`coef_keys` order)."""
    vals = coefficient_values(p)
    return [vals[k] for k in coef_keys()]


# --- the emitters ----------------------------------------------------------------------------


def generate_source(p: VehicleParams, current: bool = False) -> str:
    """Python source of ``rhs(state, inputs) -> tuple`` for parameter set ``p`` (``current``:
    ``rhs_current(state, inputs, c)`` with c the NED current, m/s)."""
    vals = coefficient_values(p)
    head = "def rhs_current(s, g_in, c):" if current else "def rhs(s, g_in):"
    lines = [head]
    for s in program(current):
        if s[0] == "raw":
            lines.append(s[1])
        elif s[0] == "let":
            lines.append(f"    {s[1]} = {s[2]}")
        else:
            terms = [(vals[c] if isinstance(c, str) else c, e) for c, e in s[2]]
            lines.append(f"    {s[1]} = " + _sum(terms))
    return "\n".join(lines) + "\n"


def _c_sum(terms: list, index: dict[str, int]) -> str:
    parts = []
    for c, expr in terms:
        if isinstance(c, str):
            if c in index:
                parts.append(f"k[{index[c]}]*({expr})")
        else:
            parts.append(_term(c, expr))
    return " + ".join(parts) if parts else "0.0"


def c_source() -> str:
    """C11 source of ``tork_rhs(k, s, g_in, out)`` and ``tork_rhs_current(k, s, g_in, c,
    out)``: 0 on success, 1 (out[0] = theta) at the singular attitude. One source for every
    parameter set: ``k`` is :func:`coefficients`."""
    index = {k: i for i, k in enumerate(coef_keys())}
    lines = ["/* Generated by plant_server/kernel.py (c_source): do not edit. */",
             "#include <math.h>", "",
             f"#define TORK_COS_THETA_MIN {_fmt(COS_THETA_MIN)}",
             f"#define TORK_N_COEF {len(index)}", ""]
    for cur in (False, True):
        sig = ("int tork_rhs_current(const double *k, const double *s, const double *g_in,"
               " const double *c, double *out)" if cur else
               "int tork_rhs(const double *k, const double *s, const double *g_in,"
               " double *out)")
        lines += [sig, "{"]
        for s in program(cur):
            if s[0] == "raw":
                lines.append(s[2])
            elif s[0] == "let":
                lines.append(f"    const double {s[1]} = {s[2]};")
            else:
                lines.append(f"    const double {s[1]} = " + _c_sum(s[2], index) + ";")
        lines += ["}", ""]
    return "\n".join(lines)


def _namespace() -> dict[str, object]:
    return {"sin": math.sin, "cos": math.cos, "COS_THETA_MIN": COS_THETA_MIN,
            "SingularAttitudeError": SingularAttitudeError}


def compile_rhs(p: VehicleParams) -> Rhs:
    """Generate and compile the scalar right-hand side for ``p``."""
    namespace = _namespace()
    exec(compile(generate_source(p), f"<rhs for {p.path or 'params'}>", "exec"), namespace)
    return namespace["rhs"]  # type: ignore[return-value]


def compile_rhs_current(p: VehicleParams) -> RhsCurrent:
    """Generate and compile the right-hand side with an ocean current for ``p``."""
    namespace = _namespace()
    exec(compile(generate_source(p, current=True), f"<rhs_current for {p.path or 'params'}>",
                 "exec"), namespace)
    return namespace["rhs_current"]  # type: ignore[return-value]
