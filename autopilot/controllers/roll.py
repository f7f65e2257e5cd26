"""Roll backstepping, Sec. 4.2, eqs. (4.13)-(4.20).

Model (4.12): phi_dot = p, p_dot = f_p(phi, p) + b_p K_prop, with
f_p = f_sin_phi sin(phi) + f_pp p|p| (the tables' REMUS; (4.12) with y_G = 0, W = B).
Virtual control p -> u_c = -lambda phi; y_p = p + lambda phi; choosing
K_prop = (1/b_p) (-lambda p - f_p - alpha y_p) gives y_p_dot = -alpha y_p and
V2 = (phi^2 + y_p^2)/2 with V2_dot = -lambda phi^2 - alpha y_p^2 < 0: (4.20), derived and
printed alike.

Saturation: |K_prop| <= k_prop_max_nm. Non-finite input: last output held and counted.
"""

from __future__ import annotations

from dataclasses import dataclass

from autopilot.controllers.common import finite, sat_sym
from autopilot.controllers.detmath import sin


@dataclass(frozen=True, slots=True)
class RollParams:
    lam: float  # 1/s, lambda of (4.14)
    alpha: float  # 1/s, alpha of (4.19)
    f_sin_phi: float  # 1/s^2
    f_pp: float  # 1/rad, coefficient of p|p|
    b_p: float  # 1/(kg m^2)
    k_prop_max_nm: float


@dataclass(frozen=True, slots=True)
class RollInput:
    phi: float  # rad
    p: float  # rad/s


@dataclass(frozen=True, slots=True)
class RollOutput:
    k_prop_nm: float
    saturated: bool


@dataclass(slots=True)
class RollState:
    last_k_prop_nm: float = 0.0
    nan_count: int = 0


def init(params: RollParams) -> RollState:
    return RollState()


def reset(state: RollState) -> None:
    state.last_k_prop_nm = 0.0


def step(params: RollParams, state: RollState, inp: RollInput, dt: float) -> RollOutput:
    if not finite(inp.phi, inp.p, dt):
        state.nan_count += 1
        return RollOutput(state.last_k_prop_nm, False)
    phi, p = inp.phi, inp.p
    f_p = params.f_sin_phi * sin(phi) + params.f_pp * p * abs(p)
    y_p = p + params.lam * phi
    raw = (-params.lam * p - f_p - params.alpha * y_p) / params.b_p
    out = sat_sym(raw, params.k_prop_max_nm)
    state.last_k_prop_nm = out
    return RollOutput(out, out != raw)
