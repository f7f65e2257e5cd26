"""Nonlinear switched depth control, Sec. 5.3, eqs. (5.14)-(5.25), derived again here.

Model: z_dot = -u theta, theta_dot = q, q_dot = f_q(theta, w, q) + b_q delta_s.

Near the target (|z - z_d| <= z_s), backstepping in three steps with x1 = z - z_d,
x2 = mu1 x1 - u theta, x3 = (mu1 + mu2) x2 - mu1^2 x1 - u q, so that
x1_dot = -mu1 x1 + x2, x2_dot = -mu2 x2 + x3 and, with (5.18),
x3_dot = -mu3 x3. Expanded:

    delta_s = [mu1 mu2 mu3 (z - z_d) - (mu1 mu2 + mu1 mu3 + mu2 mu3) u theta
               - (mu1 + mu2 + mu3) u q - u f_q] / (b_q u)

This is (5.18) multiplied out. The printed (5.22) has the opposite sign of the whole numerator
(an erratum: with it the loop is unstable; tests/test_controllers.py shows both).

Far from it (|z - z_d| > z_s), a pitch-limited dive: drive theta to theta_ref = -sign(z_d - z)
theta_bar (nose down to go deeper, since z_dot = -u theta; the printed "sign(z_dot(0)) theta_d"
would pitch the wrong way from rest), by backstepping on x1~ = theta - theta_ref,
x2~ = q + mu1~ x1~ (5.24):

    delta_s = (-mu1~ mu2~ x1~ - f_q - (mu1~ + mu2~) q) / b_q

Switching: far -> near when |z - z_d| <= z_s; near -> far when |z - z_d| > z_s + z_hyst. With
z_s = u0 theta_bar / mu1 (``autopilot.design.depth_switched_params``) the near law's x2 is
zero at the switch point for a vehicle arriving at theta_bar: the switch is bumpless.
Division by u uses max(u, u_min): fin authority vanishes with u^2 and the kinematics with u.
With ``schedule`` the model terms are evaluated at the measured speed (each term scales with a
known power of u, ``models.PITCH_SPEED_POWERS``); without it they stay at the design speed, as
the thesis's constants of Sec 5.3 do.

f_q: the decoupled pitch row of the tables has w terms that Sec 5.3's f_q does not (at
1.54 m/s about 4.59 w + 0.84 w|w| - 0.65 w q, 1/s^2); they are kept by default
(``fq_w_terms``, DEPTH_FQ_W): without them Table 7.2 still passes, but the pitch reaches
36.6 deg against the 20 deg stall limit (docs/reproduction.md). ``fq_w_terms`` False evaluates
f_q at w = 0, which drops exactly those terms (each carries a factor w; w is still checked
finite).
"""

from __future__ import annotations

from dataclasses import dataclass

from autopilot.controllers.common import finite, sat_sym
from autopilot.controllers.depth_cascaded import DepthInput, DepthOutput
from autopilot.controllers.models import PitchModel, f_q, pitch_model_at

MODE_NEAR = 0
MODE_FAR = 1
MODE_UNSET = -1


@dataclass(frozen=True, slots=True)
class DepthSwitchedParams:
    mu1: float  # 1/s
    mu2: float  # 1/s
    mu3: float  # 1/s
    mu1_t: float  # 1/s, far-mode pitch backstepping (5.24)
    mu2_t: float  # 1/s
    theta_bar: float  # rad, pitch limit against stall (20 deg)
    z_s: float  # m, switch distance
    z_hyst: float  # m, switching hysteresis
    u_min: float  # m/s, floor for the divisions by u
    delta_max: float  # rad
    model: PitchModel  # at the design speed u0
    u0: float  # m/s, design speed of ``model``
    schedule: bool  # evaluate the model at the measured speed (else at u0, as the thesis)
    fq_w_terms: bool = True  # f_q with the model's w terms (else Sec 5.3's f_q, without them)


@dataclass(slots=True)
class DepthSwitchedState:
    mode: int = MODE_UNSET
    last_delta_s: float = 0.0
    last_theta_d: float = 0.0
    switch_count: int = 0
    nan_count: int = 0


def init(params: DepthSwitchedParams) -> DepthSwitchedState:
    return DepthSwitchedState()


def reset(state: DepthSwitchedState) -> None:
    state.mode = MODE_UNSET
    state.last_delta_s = 0.0
    state.last_theta_d = 0.0


def step(params: DepthSwitchedParams, state: DepthSwitchedState, inp: DepthInput,
         dt: float) -> DepthOutput:
    if not finite(inp.z, inp.z_d, inp.theta, inp.q, inp.w, inp.u, dt):
        state.nan_count += 1
        return DepthOutput(state.last_delta_s, state.last_theta_d, False, max(state.mode, 0))
    e = inp.z - inp.z_d  # x1
    dist = abs(e)
    mode = state.mode
    if mode == MODE_UNSET:
        mode = MODE_FAR if dist > params.z_s else MODE_NEAR
    elif mode == MODE_NEAR and dist > params.z_s + params.z_hyst:
        mode = MODE_FAR
    elif mode == MODE_FAR and dist <= params.z_s:
        mode = MODE_NEAR
    if mode != state.mode and state.mode != MODE_UNSET:
        state.switch_count += 1
    state.mode = mode

    m = params.model
    if params.schedule:
        m = pitch_model_at(m, max(inp.u, params.u_min) / params.u0)
    fq = f_q(m, inp.theta, inp.w if params.fq_w_terms else 0.0, inp.q)
    if mode == MODE_NEAR:
        u = max(inp.u, params.u_min)
        mu1, mu2, mu3 = params.mu1, params.mu2, params.mu3
        s1 = mu1 + mu2 + mu3
        s2 = mu1 * mu2 + mu1 * mu3 + mu2 * mu3
        s3 = mu1 * mu2 * mu3
        raw = (s3 * e / u - s2 * inp.theta - s1 * inp.q - fq) / m.b_q
        theta_d = mu1 * e / u  # the pitch for which x2 = 0
    else:
        theta_d = -params.theta_bar if e < 0.0 else params.theta_bar
        x1t = inp.theta - theta_d
        a, b = params.mu1_t, params.mu2_t
        raw = (-a * b * x1t - fq - (a + b) * inp.q) / m.b_q
    out = sat_sym(raw, params.delta_max)
    state.last_delta_s = out
    state.last_theta_d = theta_d
    return DepthOutput(out, theta_d, out != raw, mode)
