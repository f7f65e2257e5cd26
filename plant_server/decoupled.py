"""The thesis's decoupled subsystems, computed exactly from the full model.

Each subsystem of Chapters 4-6 keeps a few body velocities s (a subset of v), fixes the others
at the operating point (u = u0 or 0, the rest 0), and writes the six rows of (3.75) as

    M_s s_dot + h(s) = T_s gamma           (4.2), (4.11), (5.2), (6.2)

where M_s holds the columns of M for s (6x1 or 6x2), h(s) = C(v) v + D(v) v + L(v) v + g(eta)
and T_s is the column of T for the subsystem's input. The thesis then takes the left
pseudo-inverse (M_s^T M_s)^-1 M_s^T of the tall M_s:

    s_dot = f(s) + b gamma,  f = pinv(M_s) (-h(s)),  b = pinv(M_s) T_s
                                                     (4.3), (4.12), (5.3), (6.3)

This module does exactly that, in exact rational arithmetic (:mod:`plant_server.exact_model`):
h is a polynomial in the kept velocities, their absolute values, sin and cos of the kept angle
and the design speed u0, so f is one too, and its coefficients are read off term by term (no
fit, no LAPACK; each rounded to a float once, the same bits on every CPU: docs/numerics.md).
A term outside the basis a subsystem names is reported as its ``residual`` (0 when the basis
holds the model). Surge (4.1)-(4.3), roll (4.10)-(4.12), longitudinal (5.2)-(5.4) and lateral
(6.2)-(6.5), at any u0 or as polynomials in u0 (:func:`speed_polynomials`), and their
linearized forms (5.6)-(5.7) and (6.8). :meth:`Subsystem.f` evaluates the same f in floats
with numpy (the reference the exact coefficients are tested against).

Note what the pseudo-inverse does: the extra rows of a tall M_s (the sway row -m z_G for roll,
the surge row m z_G for pitch) enter the least-squares solution, so b_p is not M^-1[p, p]. See
docs/reproduction.md.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from plant_server import dynamics, exact_model
from plant_server.exact import Monomial, Poly, eigvals, to_float
from plant_server.params import VehicleParams, default_params
from protocol.exact import frac, inverse

#: Indices into v = [u v w p q r] of the velocities each subsystem keeps, and its input column
#: of Gamma = [X_prop K_prop delta_s delta_r].
SUBSYSTEMS: dict[str, tuple[tuple[int, ...], int]] = {
    "surge": ((0,), 0),
    "roll": ((3,), 1),
    "lon": ((2, 4), 2),
    "lat": ((1, 5), 3),
}

U0_CRUISE = 1.54  # m/s, the thesis's cruise speed (Sec. 4.2, Table 7.2)


def h_vector(p: VehicleParams, nu: np.ndarray, eta: np.ndarray) -> np.ndarray:
    """h = C(v) v + D(v) v + L(v) v + g(eta): every term of (3.75) but M v_dot and T Gamma
    (numpy, the float reference)."""
    return (
        dynamics.C(p, nu) @ nu + dynamics.D(p, nu) @ nu + dynamics.L(p, nu) @ nu
        + dynamics.g(p, eta)
    )


@dataclass(frozen=True)
class Subsystem:
    """One decoupled subsystem: s_dot = f(s) + b gamma, by the thesis's pseudo-inverse."""

    name: str
    idx: tuple[int, ...]
    input_col: int
    u0: float
    M_s: np.ndarray  # 6 x k
    pinv: np.ndarray  # k x 6, (M_s^T M_s)^-1 M_s^T, each entry rounded once from the exact one
    b: np.ndarray  # k
    params: VehicleParams
    tau_fixed: np.ndarray  # 6, forces held at the operating point (trim thrust), else zero

    def f(self, s: Sequence[float], eta: Sequence[float] | None = None) -> np.ndarray:
        """f(s) at the kept velocities ``s`` (others at the operating point) and attitude
        ``eta`` (6-vector; default zero), in floats with numpy: the reference for tests."""
        nu = operating_velocity(self.name, self.u0)
        for k, i in enumerate(self.idx):
            nu[i] = s[k]
        eta_v = np.zeros(6) if eta is None else np.asarray(eta, dtype=float)
        return self.pinv @ (self.tau_fixed - h_vector(self.params, nu, eta_v))


def operating_velocity(name: str, u0: float) -> np.ndarray:
    """v at the operating point: u = u0 for every subsystem but roll, which the thesis writes
    with p alone (4.10); (surge sets u itself)."""
    nu = np.zeros(6)
    if name in ("lon", "lat"):
        nu[0] = u0
    return nu


def subsystem(name: str, u0: float = U0_CRUISE, p: VehicleParams | None = None,
              trim_thrust: bool = False) -> Subsystem:
    """Build the decoupled subsystem ``name`` (surge, roll, lon, lat) at surge speed ``u0``.

    ``trim_thrust``: hold X_prop at the value that balances the drag at u0 (what the surge loop
    does in flight). The thesis leaves it out (Gamma_lon = delta_s only), so the surge row's
    drag enters the pitch equation through the m z_G entry of M_lon as a constant pitch
    acceleration that the flying vehicle never feels (docs/reproduction.md)."""
    p = p or default_params()
    idx, col = SUBSYSTEMS[name]
    ex = _exact(name, p, trim_thrust)
    at = _at_speed(u0)
    b = [float(bk.subs(at).value()) for bk in ex.b]
    tau = np.zeros(6)
    if trim_thrust:
        tau[0] = float(_trim_thrust(p, Poly.var("u0"), Poly.var("|u0|")).subs(at).value())
    return Subsystem(name, idx, col, u0, dynamics.M(p)[:, list(idx)], to_float(ex.pinv),
                     np.array(b), p, tau)


# --- the exact decoupling -------------------------------------------------------------------

#: The kept velocities' variable names, and the angle each subsystem keeps in eta.
_VELOCITY_NAMES = {"surge": ("u",), "roll": ("p",), "lon": ("w", "q"), "lat": ("v", "r")}
_ANGLE = {"roll": "phi", "lon": "theta"}
_SPEED = ("u0", "|u0|")  # the design speed and its absolute value (the outer variables)


@dataclass(frozen=True)
class _Exact:
    pinv: list[list[Fraction]]  # k x 6
    f: list[Poly]  # k polynomials in the kept variables and u0, |u0|
    b: list[Poly]  # k polynomials in u0


def _trim_thrust(p: VehicleParams, u0: Poly, u0_abs: Poly) -> Poly:
    """X_prop balancing the surge drag at u0: -(X_uu u0 |u0| + X_u u0)."""
    return -(u0 * u0_abs * frac(p.X_uu) + u0 * frac(p.X_u))


@functools.lru_cache(maxsize=64)
def _exact(name: str, p: VehicleParams, trim_thrust: bool) -> _Exact:
    idx, col = SUBSYSTEMS[name]
    names = _VELOCITY_NAMES[name]
    u0, u0_abs = Poly.var("u0"), Poly.var("|u0|")
    nu = [Poly() for _ in range(6)]
    nu_abs = [Poly() for _ in range(6)]
    if name in ("lon", "lat"):
        nu[0], nu_abs[0] = u0, u0_abs
    for i, s in zip(idx, names):
        nu[i], nu_abs[i] = Poly.var(s), Poly.var(f"|{s}|")
    one, zero = Poly.const(1), Poly()
    ang = _ANGLE.get(name)
    sph, cph = (Poly.var("sin_phi"), Poly.var("cos_phi")) if ang == "phi" else (zero, one)
    sth, cth = (Poly.var("sin_theta"), Poly.var("cos_theta")) if ang == "theta" else (zero, one)
    h = exact_model.h(p, nu, nu_abs, exact_model.gravity_direction(sph, cph, sth, cth))
    tau = [zero] * 6
    if trim_thrust:
        tau[0] = _trim_thrust(p, u0, u0_abs)
    Mx = exact_model.M(p)
    Ms = [[Mx[i][j] for j in idx] for i in range(6)]
    k = len(idx)
    gram = [[sum(Ms[r][a] * Ms[r][c] for r in range(6)) for c in range(k)] for a in range(k)]
    gi = inverse(gram)
    pinv = [[sum(gi[a][c] * Ms[r][c] for c in range(k)) for r in range(6)] for a in range(k)]
    # the roll subsystem is written at u = 0 (4.10): its T column does not depend on u
    u_in = u0 if name in ("lon", "lat") else Poly.const(0)
    tcol = exact_model.input_column(p, col, u_in)
    f, b = [], []
    for a in range(k):
        fa, ba = Poly(), Poly()
        for r in range(6):
            if pinv[a][r]:
                fa = fa + (tau[r] - h[r]) * pinv[a][r]
                ba = ba + tcol[r] * pinv[a][r]
        f.append(fa)
        b.append(ba)
    return _Exact(pinv, f, b)


def _at_speed(u0: float) -> dict[str, Fraction]:
    x = frac(u0)
    return {"u0": x, "|u0|": abs(x)}


def _mono(*names: str) -> Monomial:
    return tuple(sorted(names))


def _basis(name: str) -> dict[Monomial, str]:
    """The terms the thesis's f carry, by monomial in the kept variables."""
    if name == "surge":
        return {_mono("u", "|u|"): "u|u|", _mono("u"): "u", (): "const"}
    if name == "roll":
        return {_mono("sin_phi"): "sin_phi", _mono("cos_phi"): "cos_phi", _mono("p"): "p",
                _mono("p", "|p|"): "p|p|", _mono("p", "p"): "p^2", (): "const"}
    a, b = _VELOCITY_NAMES[name]
    out = {}
    if name == "lon":
        out = {_mono("sin_theta"): "sin_theta", _mono("cos_theta"): "cos_theta"}
    out.update({_mono(a): a, _mono(b): b, _mono(a, f"|{a}|"): f"{a}|{a}|",
                _mono(b, f"|{b}|"): f"{b}|{b}|", _mono(a, a): f"{a}^2", _mono(b, b): f"{b}^2",
                _mono(a, b): a + b, (): "const"})
    return out


def _split(fk: Poly, name: str) -> tuple[dict[str, Poly], list[Poly]]:
    """{basis term: its coefficient, a polynomial in u0 and |u0|}, and the terms outside."""
    basis = _basis(name)
    coef = {term: Poly() for term in basis.values()}
    outside = []
    for mono, c in fk.split(_SPEED).items():
        if mono in basis:
            coef[basis[mono]] = c
        else:
            outside.append(c)
    return coef, outside


def _coefficients(name: str, u0: float, p: VehicleParams | None, trim_thrust: bool = False,
                  keys: tuple[str, ...] = ()) -> dict:
    p = p or default_params()
    ex = _exact(name, p, trim_thrust)
    at = _at_speed(u0)
    out: dict = {}
    resid = 0.0
    for k, (fk, bk) in enumerate(zip(ex.f, ex.b)):
        coef, outside = _split(fk, name)
        out[f"f_{keys[k]}"] = {t: float(c.subs(at).value()) for t, c in coef.items()}
        out[f"b_{keys[k]}"] = float(bk.subs(at).value())
        for c in outside:
            resid = max(resid, abs(float(c.subs(at).value())))
    out["residual"] = resid
    return out


def surge_coefficients(u0: float = U0_CRUISE, p: VehicleParams | None = None) -> dict:
    """f_u = c_uu u|u| + c_u u + c_0 and b_u of (4.3)."""
    return _coefficients("surge", u0, p, keys=("u",))


def roll_coefficients(p: VehicleParams | None = None) -> dict:
    """f_p = c_pp p|p| + c_s sin(phi) + c_c cos(phi) + ... and b_p of (4.12)."""
    return _coefficients("roll", 0.0, p, keys=("p",))


def lon_coefficients(u0: float = U0_CRUISE, p: VehicleParams | None = None,
                     trim_thrust: bool = False) -> dict:
    """f_w, f_q of (5.4) on (theta, w, q) and b_w, b_q. The constant term is reported as
    ``const``. ``trim_thrust``: see :func:`subsystem`."""
    return _coefficients("lon", u0, p, trim_thrust, keys=("w", "q"))


def lat_coefficients(u0: float = U0_CRUISE, p: VehicleParams | None = None) -> dict:
    """f_v, f_r of (6.4)-(6.5) on (v, r) and b_v, b_r."""
    return _coefficients("lat", u0, p, keys=("v", "r"))


def speed_polynomials(name: str, p: VehicleParams | None = None,
                      trim_thrust: bool = False) -> dict[str, dict[str, list[float]] | list[float]]:
    """The lon or lat coefficients as exact polynomials in the design speed u0 > 0, each
    [a0, a1, a2] with value a0 + a1 u0 + a2 u0^2 (every coefficient rounded once):
    {"f_q": {term: [a0, a1, a2]}, "b_q": [a0, a1, a2], ...}. ArithmeticError if a term has
    another power of u0 or lies outside the basis."""
    if name not in ("lon", "lat"):
        raise ValueError(f"speed polynomials are for lon and lat, not {name!r}")
    p = p or default_params()
    ex = _exact(name, p, trim_thrust)
    keys = _VELOCITY_NAMES[name]

    def in_u0(c: Poly) -> list[float]:
        try:  # u0 > 0: |u0| = u0
            return [float(a) for a in c.rename({"|u0|": "u0"}).coefficients_in("u0", 2)]
        except ValueError as exc:
            raise ArithmeticError(f"{name}: coefficient not quadratic in u0: {exc}") from exc

    out: dict = {}
    for k, (fk, bk) in enumerate(zip(ex.f, ex.b)):
        coef, outside = _split(fk, name)
        if outside:
            raise ArithmeticError(f"{name}: f_{keys[k]} has terms outside its basis")
        out[f"f_{keys[k]}"] = {t: in_u0(c) for t, c in coef.items()}
        out[f"b_{keys[k]}"] = in_u0(bk)
    return out


# --- the float cross-check ------------------------------------------------------------------

Basis = dict[str, Callable[[np.ndarray], np.ndarray]]


def fit_coefficients(
    fn: Callable[[np.ndarray], np.ndarray], basis: Basis, samples: np.ndarray
) -> tuple[dict[str, np.ndarray], float]:
    """Least-squares coefficients of ``fn`` (vector valued) on ``basis`` over ``samples``
    (numpy, LAPACK): the independent float check of the exact coefficients in the tests.

    Returns ({basis name: coefficient vector}, max abs residual)."""
    Phi = np.column_stack([g(samples) for g in basis.values()])
    Y = np.array([fn(x) for x in samples])
    coef, *_ = np.linalg.lstsq(Phi, Y, rcond=None)
    resid = float(np.max(np.abs(Phi @ coef - Y)))
    return {name: coef[i] for i, name in enumerate(basis)}, resid


LON_BASIS: Basis = {
    "sin_theta": lambda x: np.sin(x[:, 0]), "cos_theta": lambda x: np.cos(x[:, 0]),
    "w": lambda x: x[:, 1], "q": lambda x: x[:, 2],
    "w|w|": lambda x: x[:, 1] * np.abs(x[:, 1]), "q|q|": lambda x: x[:, 2] * np.abs(x[:, 2]),
    "w^2": lambda x: x[:, 1] ** 2, "q^2": lambda x: x[:, 2] ** 2, "wq": lambda x: x[:, 1] * x[:, 2],
}
LAT_BASIS: Basis = {
    "v": lambda x: x[:, 0], "r": lambda x: x[:, 1],
    "v|v|": lambda x: x[:, 0] * np.abs(x[:, 0]), "r|r|": lambda x: x[:, 1] * np.abs(x[:, 1]),
    "v^2": lambda x: x[:, 0] ** 2, "r^2": lambda x: x[:, 1] ** 2, "vr": lambda x: x[:, 0] * x[:, 1],
}


# --- linearized forms -----------------------------------------------------------------------


@dataclass(frozen=True)
class LinearModel:
    """x_dot = A x + B u, with state and input names."""

    A: np.ndarray
    B: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    source: str

    def poles(self) -> np.ndarray:
        """Eigenvalues of A, the same bits on every CPU (:func:`plant_server.exact.eigvals`)."""
        return eigvals(self.A)


def pitch_linear(u0: float = U0_CRUISE, p: VehicleParams | None = None) -> LinearModel:
    """(5.6)-(5.7) from the decoupled longitudinal model: x = [z, theta, q], u = delta_s.

    Following (5.5), w is set to zero; theta and q enter through the linearization of f_q at
    the origin (d f_q/d theta, d f_q/d q) and b_q is the input gain."""
    c = lon_coefficients(u0, p)
    fq = c["f_q"]
    A = np.array(
        [[0.0, -u0, 0.0], [0.0, 0.0, 1.0], [0.0, fq["sin_theta"], fq["q"]]]
    )
    B = np.array([[0.0], [0.0], [c["b_q"]]])
    return LinearModel(A, B, ("z", "theta", "q"), ("delta_s",), "tables (decoupled lon, pinv)")


def lateral_linear(u0: float = U0_CRUISE, p: VehicleParams | None = None) -> LinearModel:
    """(6.8): x = [v, r, psi], u = delta_r, the linear part of (6.5)."""
    c = lat_coefficients(u0, p)
    fv, fr = c["f_v"], c["f_r"]
    A = np.array([[fv["v"], fv["r"], 0.0], [fr["v"], fr["r"], 0.0], [0.0, 1.0, 0.0]])
    B = np.array([[c["b_v"]], [c["b_r"]], [0.0]])
    return LinearModel(A, B, ("v", "r", "psi"), ("delta_r",), "tables (decoupled lat, pinv)")


def linearize_full(
    state0: Sequence[float], inputs0: Sequence[float], p: VehicleParams | None = None,
    eps: float = 1e-6,
) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians (A, B) of the full 12-state model at (state0, inputs0), central differences."""
    from plant_server.model import rhs_for

    f = rhs_for(p)
    x0 = list(map(float, state0))
    g0 = list(map(float, inputs0))
    A = np.zeros((12, 12))
    B = np.zeros((12, 4))
    for j in range(12):
        xp, xm = list(x0), list(x0)
        xp[j] += eps
        xm[j] -= eps
        A[:, j] = (np.array(f(xp, g0)) - np.array(f(xm, g0))) / (2 * eps)
    for j in range(4):
        gp, gm = list(g0), list(g0)
        gp[j] += eps
        gm[j] -= eps
        B[:, j] = (np.array(f(x0, gp)) - np.array(f(x0, gm))) / (2 * eps)
    return A, B
