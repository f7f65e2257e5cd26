"""Surge speed controllers, Sec. 4.1.

* :func:`p_step`: proportional control on the linearized surge model (4.4)-(4.6),
  X_prop = K_P_u (u_d - u). Type 0: it keeps a steady-state error
  (``autopilot.design.surge_p_steady_state_error`` computes it on the nonlinear model).
* :func:`fl_step`: feedback linearization with PI error dynamics (4.7)-(4.8),
  X_prop = (1/b_u) (-f_u(u) + u_d_dot - K_p_u e_u - K_i_u int e_u), e_u = u - u_d, which
  gives e_ddot + K_p_u e_dot + K_i_u e = 0; f_u(u) = f_uu u|u| + f_u0 from (4.3).

Saturation: X_prop in [x_prop_min_n, x_prop_max_n]; the FL integrator is held while the
output is saturated in the direction its error pushes, or while the measured thrust cannot
follow in that direction (``limited_up`` / ``limited_down``, computed by the autopilot from the
actuator feedback; both False without feedback). Non-finite input: last output held,
``nan_count`` incremented, state untouched.
"""

from __future__ import annotations

from dataclasses import dataclass

from autopilot.controllers.common import finite, integrate_clamped, sat


@dataclass(frozen=True, slots=True)
class SurgeInput:
    u_d: float  # m/s, desired surge speed
    u_d_dot: float  # m/s^2, its derivative (feedforward)
    u: float  # m/s, measured surge speed
    limited_up: bool = False  # the measured thrust cannot rise further (common.actuator_limited)
    limited_down: bool = False  # ... cannot fall further


@dataclass(frozen=True, slots=True)
class SurgeOutput:
    x_prop_n: float
    saturated: bool


# --- proportional --------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class SurgePParams:
    K_P_u: float  # N/(m/s)
    x_prop_min_n: float
    x_prop_max_n: float


@dataclass(slots=True)
class SurgePState:
    last_x_prop_n: float = 0.0
    nan_count: int = 0


def p_init(params: SurgePParams) -> SurgePState:
    return SurgePState()


def p_reset(state: SurgePState) -> None:
    state.last_x_prop_n = 0.0


def p_step(params: SurgePParams, state: SurgePState, inp: SurgeInput, dt: float) -> SurgeOutput:
    if not finite(inp.u_d, inp.u, dt):
        state.nan_count += 1
        return SurgeOutput(state.last_x_prop_n, False)
    raw = params.K_P_u * (inp.u_d - inp.u)
    out = sat(raw, params.x_prop_min_n, params.x_prop_max_n)
    state.last_x_prop_n = out
    return SurgeOutput(out, out != raw)


# --- feedback linearization with PI error dynamics -------------------------------------------


@dataclass(frozen=True, slots=True)
class SurgeFLParams:
    f_uu: float  # 1/m, coefficient of u|u| in f_u (4.3)
    f_u0: float  # m/s^2, constant part of f_u
    b_u: float  # 1/kg, input gain of (4.3)
    K_p_u: float  # 1/s, = 2 zeta omega_n
    K_i_u: float  # 1/s^2, = omega_n^2
    x_prop_min_n: float
    x_prop_max_n: float


@dataclass(slots=True)
class SurgeFLState:
    integ_e_u: float = 0.0  # m, integral of e_u = u - u_d
    last_x_prop_n: float = 0.0
    nan_count: int = 0


def fl_init(params: SurgeFLParams) -> SurgeFLState:
    return SurgeFLState()


def fl_reset(state: SurgeFLState) -> None:
    state.integ_e_u = 0.0
    state.last_x_prop_n = 0.0


def fl_step(params: SurgeFLParams, state: SurgeFLState, inp: SurgeInput,
            dt: float) -> SurgeOutput:
    if not finite(inp.u_d, inp.u_d_dot, inp.u, dt):
        state.nan_count += 1
        return SurgeOutput(state.last_x_prop_n, False)
    u = inp.u
    e_u = u - inp.u_d
    f_u = params.f_uu * u * abs(u) + params.f_u0
    raw = (-f_u + inp.u_d_dot - params.K_p_u * e_u - params.K_i_u * state.integ_e_u) / params.b_u
    out = sat(raw, params.x_prop_min_n, params.x_prop_max_n)
    # d(out)/d(integ) = -K_i_u / b_u < 0
    state.integ_e_u = integrate_clamped(state.integ_e_u, e_u, dt, out < raw or inp.limited_up,
                                        out > raw or inp.limited_down, -1.0)
    state.last_x_prop_n = out
    return SurgeOutput(out, out != raw)
