"""The REMUS 6-DOF model of Yalman (2017), eq. (3.75): the public API users script against.

    state  = [x, y, z, phi, theta, psi, u, v, w, p, q, r]   NED (z down), m, rad, m/s, rad/s
    inputs = [X_prop (N), K_prop (N m), delta_s (rad), delta_r (rad)]   Gamma of (3.72)

``derivatives`` is the bare eq. (3.75): Gamma is applied as given, with no actuator limits or
dynamics (those are :mod:`plant_server.actuators`). ``step`` is one fixed-step RK4 step.

Attitude: the public state is in the thesis's ZYX Euler angles and is integrated as such. The
Euler-rate matrix (2.8) is singular at theta = +-90 deg; the model refuses to evaluate when
|theta| >= 89 deg and raises :class:`SingularAttitudeError` (an ``ArithmeticError``) instead of
returning huge rates. The thesis's controllers keep |theta| <= 20 deg, far from it.

Bad input raises ``ValueError`` (wrong length, non-finite value) and computes nothing.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from plant_server import dynamics
from plant_server.kernel import (
    COS_THETA_MIN,
    Rhs,
    RhsCurrent,
    SingularAttitudeError,
    compile_rhs,
    compile_rhs_current,
)
from plant_server.params import ParamsError, VehicleParams, default_params, parse_params

__all__ = [
    "COS_THETA_MIN",
    "INPUT_NAMES",
    "STATE_NAMES",
    "ParamsError",
    "SingularAttitudeError",
    "VehicleParams",
    "default_params",
    "derivatives",
    "parse_params",
    "step",
    "trim_surge",
]

STATE_NAMES = dynamics.STATE_NAMES
INPUT_NAMES = dynamics.INPUT_NAMES

_isfinite = math.isfinite

# compiled right-hand sides, keyed by id(params); the params object is kept to pin the id
_KERNELS: dict[int, tuple[VehicleParams, Rhs]] = {}


def rhs_for(params: VehicleParams | None = None) -> Rhs:
    """The compiled scalar right-hand side ``f(state, inputs) -> tuple`` for ``params``.

    It does no argument checking; :func:`derivatives` and :func:`step` do."""
    if params is None:
        params = default_params()
    hit = _KERNELS.get(id(params))
    if hit is not None and hit[0] is params:
        return hit[1]
    if not isinstance(params, VehicleParams):
        raise TypeError(f"params must be VehicleParams, got {type(params).__name__}")
    fn = compile_rhs(params)
    if len(_KERNELS) > 64:
        _KERNELS.clear()
    _KERNELS[id(params)] = (params, fn)
    return fn


_KERNELS_CURRENT: dict[int, tuple[VehicleParams, RhsCurrent]] = {}


def rhs_current_for(params: VehicleParams | None = None) -> RhsCurrent:
    """The compiled right-hand side with an ocean current, ``f(state, inputs, c)`` with c the
    NED current (m/s): the relative-velocity form of :mod:`plant_server.kernel`."""
    if params is None:
        params = default_params()
    hit = _KERNELS_CURRENT.get(id(params))
    if hit is not None and hit[0] is params:
        return hit[1]
    if not isinstance(params, VehicleParams):
        raise TypeError(f"params must be VehicleParams, got {type(params).__name__}")
    fn = compile_rhs_current(params)
    if len(_KERNELS_CURRENT) > 64:
        _KERNELS_CURRENT.clear()
    _KERNELS_CURRENT[id(params)] = (params, fn)
    return fn


def _as_floats(values: Sequence[float] | np.ndarray, n: int, what: str) -> list[float]:
    if isinstance(values, np.ndarray):
        if values.shape != (n,):
            raise ValueError(f"{what} must have shape ({n},), got {values.shape}")
        out = values.tolist()
    else:
        out = [float(x) for x in values]
        if len(out) != n:
            raise ValueError(f"{what} must have {n} elements, got {len(out)}")
    if not all(map(_isfinite, out)):
        bad = [i for i, x in enumerate(out) if not _isfinite(x)]
        raise ValueError(f"{what} has non-finite values at indices {bad}")
    return out


def derivatives(
    state: Sequence[float] | np.ndarray,
    inputs: Sequence[float] | np.ndarray,
    params: VehicleParams | None = None,
    current_ned: Sequence[float] | np.ndarray | None = None,
) -> np.ndarray:
    """d(state)/dt of eq. (3.75) at ``state`` with control ``inputs`` (Gamma, as given);
    ``current_ned``: an ocean current [N, E, D] (m/s), the hydrodynamic terms then on the
    relative velocity (Fossen 2011, Sec. 10.3; :mod:`plant_server.kernel`)."""
    if current_ned is not None:
        fc = rhs_current_for(params)
        s = _as_floats(state, 12, "state")
        g = _as_floats(inputs, 4, "inputs")
        return np.array(fc(s, g, _as_floats(current_ned, 3, "current_ned")))
    f = rhs_for(params)
    s = _as_floats(state, 12, "state")
    g = _as_floats(inputs, 4, "inputs")
    return np.array(f(s, g))


def rk4_step(f: Rhs, s: list[float], g: list[float], dt: float) -> list[float]:
    """One classical RK4 step of ``f`` on plain float lists (no checks)."""
    h2 = 0.5 * dt
    k1 = f(s, g)
    k2 = f([a + h2 * b for a, b in zip(s, k1)], g)
    k3 = f([a + h2 * b for a, b in zip(s, k2)], g)
    k4 = f([a + dt * b for a, b in zip(s, k3)], g)
    h6 = dt / 6.0
    return [
        a + h6 * (b1 + 2.0 * (b2 + b3) + b4)
        for a, b1, b2, b3, b4 in zip(s, k1, k2, k3, k4)
    ]


def step(
    state: Sequence[float] | np.ndarray,
    inputs: Sequence[float] | np.ndarray,
    dt: float,
    params: VehicleParams | None = None,
) -> np.ndarray:
    """Advance ``state`` by ``dt`` seconds with ``inputs`` held constant (fixed-step RK4)."""
    if not (isinstance(dt, int | float) and _isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be a finite number > 0, got {dt!r}")
    f = rhs_for(params)
    out = rk4_step(f, _as_floats(state, 12, "state"), _as_floats(inputs, 4, "inputs"), dt)
    return np.array(out)


def trim_surge(u0: float, params: VehicleParams | None = None) -> np.ndarray:
    """Inputs that hold straight and level flight at surge speed ``u0`` (m/s).

    Solved on the full model: the Gamma that makes v_dot = M^-1 (T Gamma - h) least in the
    squares at v = (u0, 0, 0, 0, 0, 0), eta = 0, in exact rational arithmetic (the inputs with
    no effect at this speed stay 0; each result rounded once: the same bits on every CPU,
    docs/numerics.md). With W = B and r_B = 0 only X_prop is non-zero."""
    from plant_server import exact_model
    from plant_server.exact import Poly
    from protocol.exact import frac, inverse

    p = params or default_params()
    x = frac(u0)
    zero, one = Poly(), Poly.const(1)
    nu = [Poly.const(x)] + [zero] * 5
    nu_abs = [Poly.const(abs(x))] + [zero] * 5
    h = [c.value() for c in exact_model.h(p, nu, nu_abs,
                                          exact_model.gravity_direction(zero, one, zero, one))]
    m_inv = inverse(exact_model.M(p))
    cols = [[c.value() for c in exact_model.input_column(p, j, Poly.const(x))] for j in range(4)]
    acc = [[sum(m_inv[i][k] * col[k] for k in range(6)) for i in range(6)] for col in cols]
    y = [sum(m_inv[i][k] * h[k] for k in range(6)) for i in range(6)]
    used = [j for j in range(4) if any(acc[j])]
    gram = [[sum(a * b for a, b in zip(acc[i], acc[j])) for j in used] for i in used]
    rhs = [sum(a * b for a, b in zip(acc[i], y)) for i in used]
    g_inv = inverse(gram)
    gam = [0.0] * 4
    sol = [sum(g_inv[i][k] * rhs[k] for k in range(len(used))) for i in range(len(used))]
    for j, v in zip(used, sol):
        gam[j] = v
    resid = max(abs(sum(acc[j][i] * gam[j] for j in used) - y[i]) for i in range(6))
    if resid > 1e-9:
        raise ArithmeticError(f"no trim found at u0 = {u0} m/s (residual {float(resid):.3g})")
    return np.array([float(v) for v in gam])
