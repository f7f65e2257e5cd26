"""Model terms the controllers evaluate: f_q of (5.4) and f_r of (6.5).

Plain coefficient records (no vehicle code): the numbers come from the design model
(``autopilot/data/remus100_design.toml``, see :mod:`autopilot.vehicle_model`).
"""

from __future__ import annotations

from dataclasses import dataclass

from autopilot.controllers.detmath import cos, sin


@dataclass(frozen=True, slots=True)
class PitchModel:
    """q_dot = f_q(theta, w, q) + b_q delta_s at the design speed (1/s^2, SI per term)."""

    sin_theta: float
    cos_theta: float
    w: float
    q: float
    w_abs_w: float
    q_abs_q: float
    w2: float
    q2: float
    wq: float
    const: float
    b_q: float


#: Power of the design speed u0 in each PitchModel term: the decoupled longitudinal model at
#: v = (u0, 0, w, 0, q, 0) has u0 times w or q (Coriolis, lift), w and q products alone
#: (Coriolis, drag), restoring terms alone, and u0^2 on the fins and the surge row's drag.
#: tests/test_design_model.py checks the design file against it.
PITCH_SPEED_POWERS = {"sin_theta": 0, "cos_theta": 0, "w": 1, "q": 1, "w_abs_w": 0,
                      "q_abs_q": 0, "w2": 0, "q2": 0, "wq": 0, "const": 2, "b_q": 2}


def pitch_model_at(m: PitchModel, ratio: float) -> PitchModel:
    """The model at speed ratio * u0 (gain scheduling on the measured speed)."""
    r2 = ratio * ratio
    return PitchModel(m.sin_theta, m.cos_theta, m.w * ratio, m.q * ratio, m.w_abs_w, m.q_abs_q,
                      m.w2, m.q2, m.wq, m.const * r2, m.b_q * r2)


def f_q(m: PitchModel, theta: float, w: float, q: float) -> float:
    return (m.sin_theta * sin(theta) + m.cos_theta * cos(theta) + m.w * w + m.q * q
            + m.w_abs_w * w * abs(w) + m.q_abs_q * q * abs(q) + m.w2 * w * w + m.q2 * q * q
            + m.wq * w * q + m.const)


@dataclass(frozen=True, slots=True)
class LateralModel:
    """v_dot = f_v + b_v delta_r, r_dot = f_r + b_r delta_r, (6.5), at the design speed."""

    fv_v: float
    fv_r: float
    fv_vv: float  # coefficient of v|v|
    fv_rr: float  # coefficient of r|r|
    fr_v: float
    fr_r: float
    fr_vv: float
    fr_rr: float
    b_v: float
    b_r: float


def f_r(m: LateralModel, v: float, r: float) -> float:
    return m.fr_v * v + m.fr_r * r + m.fr_vv * v * abs(v) + m.fr_rr * r * abs(r)

