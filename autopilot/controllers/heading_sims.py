"""SIMS sliding-mode heading control, Sec. 6.3, eqs. (6.8)-(6.16).

Linear model (6.8)-(6.9): x = [v, r, psi], x_dot = A x + B delta_r + f(x). With
u_hat = -K x and A_c = A - B K (K by pole placement with one pole at 0), the sliding surface
sigma = h^T x~ (x~ = x - x_d) uses h, the eigenvector of A_c^T for the eigenvalue 0, so that
h^T A_c = 0 and

    sigma_dot = h^T B u_bar + h^T (f - f_hat) - h^T x_d_dot.

Choosing u_bar = (h^T B)^-1 (h^T x_d_dot - h^T f_hat - eta tanh(sigma/phi)) gives
sigma_dot = -eta tanh(sigma/phi) + h^T f~ (6.14): (6.16). f_hat is the nonlinear part of (6.5)
(the v|v| and r|r| terms). x~_psi is wrapped to [-pi, pi). K_psi is 0 by construction (the
pole at 0 stays at the psi integrator), so -K x = -K x~.
"""

from __future__ import annotations

from dataclasses import dataclass

from autopilot.controllers.common import finite, sat_sym, wrap_pi
from autopilot.controllers.detmath import tanh
from autopilot.controllers.heading_cascaded import HeadingInput, HeadingOutput
from autopilot.controllers.models import LateralModel


@dataclass(frozen=True, slots=True)
class HeadingSIMSParams:
    k_v: float  # rad/(m/s), K of (6.11)
    k_r: float  # rad/(rad/s)
    k_psi: float  # rad/rad (0 when designed with a pole at 0)
    h_v: float  # sliding surface (6.10)
    h_r: float
    h_psi: float
    h_B: float  # h^T B
    eta: float  # reaching gain, 1/s in sigma units
    phi: float  # boundary layer thickness (sigma units)
    delta_max: float  # rad
    model: LateralModel  # for f_hat


@dataclass(slots=True)
class HeadingSIMSState:
    last_delta_r: float = 0.0
    nan_count: int = 0


def init(params: HeadingSIMSParams) -> HeadingSIMSState:
    return HeadingSIMSState()


def reset(state: HeadingSIMSState) -> None:
    state.last_delta_r = 0.0


def step(params: HeadingSIMSParams, state: HeadingSIMSState, inp: HeadingInput,
         dt: float) -> HeadingOutput:
    if not finite(inp.psi, inp.psi_d, inp.psi_d_dot, inp.v, inp.r, dt):
        state.nan_count += 1
        return HeadingOutput(state.last_delta_r, False, 0.0)
    v, r = inp.v, inp.r
    e_psi = wrap_pi(inp.psi - inp.psi_d)
    sigma = params.h_v * v + params.h_r * r + params.h_psi * e_psi
    m = params.model
    fv_hat = m.fv_vv * v * abs(v) + m.fv_rr * r * abs(r)
    fr_hat = m.fr_vv * v * abs(v) + m.fr_rr * r * abs(r)
    h_f = params.h_v * fv_hat + params.h_r * fr_hat
    h_xd_dot = params.h_psi * inp.psi_d_dot
    u_hat = -(params.k_v * v + params.k_r * r + params.k_psi * e_psi)
    u_bar = (h_xd_dot - h_f - params.eta * tanh(sigma / params.phi)) / params.h_B
    raw = u_hat + u_bar
    out = sat_sym(raw, params.delta_max)
    state.last_delta_r = out
    return HeadingOutput(out, out != raw, sigma)
