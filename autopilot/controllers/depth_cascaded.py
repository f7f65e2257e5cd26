"""Cascaded depth control, Sec. 5.2.2: outer P(I) depth loop, inner PD pitch loop.

    theta_d = sat(K_pz (z_d - z) + K_iz int(z_d - z), +-theta_max)     (5.13), Fig 5.4
    delta_s = sat(K_theta_p (theta_d - theta) - K_theta_d q, +-delta_max)  (5.12)

The derivative acts on the measured pitch rate, not on the error: for a constant theta_d it is
the thesis's K_theta_d d/dt(theta_d - theta), without the kick a depth step would give. Gains
come from ``autopilot.design.depth_cascaded_params`` (%OS and Tp of Sec 5.2.2), never typed in.
The depth integrator (K_iz, zero in the thesis) is held while theta_d or delta_s is saturated,
or while the measured stern plane cannot follow (``limited_up`` or ``limited_down``, computed by
the autopilot from the actuator feedback; both False without feedback).
"""

from __future__ import annotations

from dataclasses import dataclass

from autopilot.controllers.common import finite, sat_sym


@dataclass(frozen=True, slots=True)
class DepthCascadedParams:
    K_pz: float  # rad/m (negative: deeper target -> nose down)
    K_iz: float  # rad/(m s)
    theta_max: float  # rad
    K_theta_p: float  # rad/rad
    K_theta_d: float  # rad/(rad/s)
    delta_max: float  # rad


@dataclass(frozen=True, slots=True)
class DepthInput:
    z: float  # m, depth (down positive)
    z_d: float  # m
    theta: float  # rad
    q: float  # rad/s
    w: float  # m/s
    u: float  # m/s
    limited_up: bool = False  # the measured delta_s cannot rise further (common.actuator_limited)
    limited_down: bool = False  # ... cannot fall further


@dataclass(frozen=True, slots=True)
class DepthOutput:
    delta_s: float  # rad
    theta_d: float  # rad, the pitch the controller asks for (for logs)
    saturated: bool
    mode: int  # 0 near/linear, 1 far (switched only)


@dataclass(slots=True)
class DepthCascadedState:
    integ_ez: float = 0.0  # m s, integral of z_d - z
    last_delta_s: float = 0.0
    last_theta_d: float = 0.0
    nan_count: int = 0


def init(params: DepthCascadedParams) -> DepthCascadedState:
    return DepthCascadedState()


def reset(state: DepthCascadedState) -> None:
    state.integ_ez = 0.0
    state.last_delta_s = 0.0
    state.last_theta_d = 0.0


def step(params: DepthCascadedParams, state: DepthCascadedState, inp: DepthInput,
         dt: float) -> DepthOutput:
    if not finite(inp.z, inp.z_d, inp.theta, inp.q, dt):
        state.nan_count += 1
        return DepthOutput(state.last_delta_s, state.last_theta_d, False, 0)
    e_z = inp.z_d - inp.z
    theta_raw = params.K_pz * e_z + params.K_iz * state.integ_ez
    theta_d = sat_sym(theta_raw, params.theta_max)
    raw = params.K_theta_p * (theta_d - inp.theta) - params.K_theta_d * inp.q
    out = sat_sym(raw, params.delta_max)
    saturated = out != raw or theta_d != theta_raw
    if not (saturated or inp.limited_up or inp.limited_down):
        # anti-windup: the integrator moves only while both stages are linear and the
        # measured fin follows
        state.integ_ez += e_z * dt
    state.last_delta_s = out
    state.last_theta_d = theta_d
    return DepthOutput(out, theta_d, saturated, 0)
