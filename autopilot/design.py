"""Controller design: gains from specifications and linear models (no simulation, no I/O).

Every function here takes a linear model or numbers and returns gains; the step functions of the
controllers never call into this module. A design runs on either linear model: the one the
thesis printed (``plant_server``-independent numbers passed in) or the one derived from the
tables (see :mod:`plant_server.decoupled`), which the caller hands over as arrays.

Equations: %OS/Tp to (zeta, omega_n) and the cascaded depth PD/P design of Sec. 5.2.2; surge PI
error dynamics (4.8); SIMS sliding surface (6.10)-(6.16).

Numerics: a design runs at every autopilot start, so its numbers must be the same on every CPU
(docs/numerics.md). Nothing here calls LAPACK, BLAS or libm's transcendental functions: the
pole placement, the SIMS null vector and the depth gain are exact rational arithmetic
(:mod:`protocol.exact`, :mod:`autopilot.exact`) rounded once; the rest is IEEE + - * / and
sqrt (squares are x * x, not x ** 2, which is libm's pow), and ln comes from decimal
arithmetic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from autopilot import exact
from protocol import exact as linalg


def zeta_from_overshoot(os_percent: float) -> float:
    """Damping ratio of a second-order system with percent overshoot ``os_percent`` (Sec 5.2.2):

    zeta = -ln(OS/100) / sqrt(pi^2 + ln^2(OS/100)).

    (The thesis prints ln(5) where ln(5/100) is meant; its value 0.6901 is the right one.)"""
    if not 0.0 < os_percent < 100.0:
        raise ValueError(f"overshoot must be in (0, 100) %, got {os_percent}")
    lo = exact.ln(os_percent / 100.0)
    return -lo / math.sqrt(math.pi * math.pi + lo * lo)


def omega_n_from_peak_time(tp_s: float, zeta: float) -> float:
    """Natural frequency for peak time ``tp_s``: omega_n = pi / (Tp sqrt(1 - zeta^2))."""
    if not math.isfinite(tp_s):
        raise ValueError(f"need a finite Tp, got {tp_s}")
    if tp_s <= 0.0 or not 0.0 <= zeta < 1.0:
        raise ValueError(f"need Tp > 0 and 0 <= zeta < 1, got Tp={tp_s}, zeta={zeta}")
    return math.pi / (tp_s * math.sqrt(1.0 - zeta * zeta))


def second_order_poles(zeta: float, omega_n: float) -> complex:
    """The upper pole -zeta omega_n + j omega_n sqrt(1 - zeta^2)."""
    return complex(-zeta * omega_n, omega_n * math.sqrt(max(0.0, 1.0 - zeta * zeta)))


@dataclass(frozen=True, slots=True)
class PitchPDGains:
    """Inner pitch loop delta_s = K_theta_p (theta_d - theta) + K_theta_d d/dt(theta_d - theta)."""

    K_theta_p: float  # rad/rad
    K_theta_d: float  # rad/(rad/s)
    zeta: float
    omega_n: float


def pitch_pd_gains(A32: float, A33: float, B3: float, zeta: float, omega_n: float) -> PitchPDGains:
    """Place the pitch-loop poles of (5.7) at s^2 + 2 zeta omega_n s + omega_n^2 (Sec. 5.2.2).

    Plant q_dot = A32 theta + A33 q + B3 delta_s, so with the PD law the characteristic
    polynomial is s^2 + (B3 K_d - A33) s + (B3 K_p - A32)."""
    if B3 == 0.0:
        raise ValueError("B3 = 0: the pitch loop has no control authority")
    return PitchPDGains(
        K_theta_p=float((omega_n * omega_n + A32) / B3),
        K_theta_d=float((2.0 * zeta * omega_n + A33) / B3),
        zeta=zeta,
        omega_n=omega_n,
    )


def pitch_pd_from_specs(A32: float, A33: float, B3: float, os_percent: float,
                        tp_s: float) -> PitchPDGains:
    """The whole 5.2.2 design: %OS and Tp -> zeta, omega_n -> K_theta_p, K_theta_d."""
    zeta = zeta_from_overshoot(os_percent)
    return pitch_pd_gains(A32, A33, B3, zeta, omega_n_from_peak_time(tp_s, zeta))


def depth_cascade_matrix(A: np.ndarray, B: np.ndarray, K_theta_p: float, K_theta_d: float,
                         K_pz: float, u0: float, derivative_on_error: bool = True) -> np.ndarray:
    """Closed-loop matrix of the depth cascade on x = [z, theta, q] (5.7), (5.12), (5.13).

    theta_d = K_pz (z_d - z); delta_s = K_p (theta_d - theta) + K_d d/dt(theta_d - theta).
    With the derivative on the error, d theta_d/dt = -K_pz z_dot = K_pz u0 theta (linearized);
    with ``derivative_on_error=False`` the derivative acts on -q only."""
    # delta_s = k . x for z_d = 0
    k = np.array([-K_theta_p * K_pz, -K_theta_p, -K_theta_d])
    if derivative_on_error:
        k = k + np.array([0.0, K_theta_d * K_pz * u0, 0.0])
    # np.outer is elementwise (one rounding per entry); a matrix product would go through BLAS
    return np.asarray(A, dtype=float) + np.outer(np.asarray(B, dtype=float).ravel(), k)


def surge_pi_gains(zeta: float, omega_n: float) -> tuple[float, float]:
    """(K_p_u, K_i_u) of (4.8) from e_ddot + K_p e_dot + K_i e = 0: K_p = 2 zeta omega_n,
    K_i = omega_n^2."""
    if not (0.0 < zeta < math.inf and 0.0 < omega_n < math.inf):
        raise ValueError(f"zeta and omega_n must be finite and > 0, got {zeta}, {omega_n}")
    K_p, K_i = 2.0 * zeta * omega_n, omega_n * omega_n
    if not (math.isfinite(K_p) and math.isfinite(K_i)):
        raise ValueError(f"zeta = {zeta}, omega_n = {omega_n}: gains overflow ({K_p}, {K_i})")
    return K_p, K_i


# --- from the design model to controller parameters ------------------------------------------
# Each function takes the design model (autopilot.vehicle_model.DesignModel) and the design
# specifications, and returns the Params of one controller unit. The ranges of the specs are
# the parameter table's (autopilot/specs.py, checked when a spec is made); what is checked
# here is what the design equations need beyond them: (5.21), the far-mode pair, a
# controllable model, a reachable depth-loop speed.


def surge_p_params(model, K_P_u: float):
    from autopilot.controllers.surge import SurgePParams

    return SurgePParams(K_P_u, model.limits.x_prop_min_n, model.limits.x_prop_max_n)


def surge_p_steady_state_error(model, K_P_u: float, u_d: float) -> float:
    """u_d - u at the equilibrium of the nonlinear surge model (4.3) under X_prop = K (u_d - u):
    f_uu u^2 + f_u0 + b_u K (u_d - u) = 0 (u > 0). The linearized estimate (4.5) is
    u_d / (1 + K G(0)); the nonlinear one is smaller because the drag is quadratic."""
    s = model.surge
    a, b, c = s.f_uu, -s.b_u * K_P_u, s.f_u0 + s.b_u * K_P_u * u_d
    disc = b * b - 4 * a * c
    u = (-b - math.sqrt(disc)) / (2 * a)
    return u_d - u


def surge_fl_params(model, zeta: float, omega_n: float):
    from autopilot.controllers.surge import SurgeFLParams

    K_p, K_i = surge_pi_gains(zeta, omega_n)
    s = model.surge
    return SurgeFLParams(s.f_uu, s.f_u0, s.b_u, K_p, K_i, model.limits.x_prop_min_n,
                         model.limits.x_prop_max_n)


def roll_params(model, lam: float, alpha: float):
    from autopilot.controllers.roll import RollParams

    r = model.roll
    return RollParams(lam, alpha, r.f_sin_phi, r.f_pp, r.b_p, model.limits.k_prop_max_nm)


def check_switched_mu(mu1: float, mu2: float, mu3: float) -> None:
    """(5.21): the Lyapunov matrix of (5.20) is positive definite."""
    if not (mu1 > 0 and mu1 * mu2 - 0.25 > 0 and mu1 * mu2 * mu3 - 0.25 * mu1 - 0.25 * mu3 > 0):
        raise ValueError(f"mu = ({mu1}, {mu2}, {mu3}) violates (5.21)")


def check_far_gains(mu1_t: float, mu2_t: float) -> None:
    """Sec 5.3, (5.24): the far mode's pitch loop needs mu1~ > 0, mu2~ > 0, mu1~ mu2~ > 0.25."""
    if not (mu1_t > 0 and mu2_t > 0 and mu1_t * mu2_t > 0.25):
        raise ValueError(f"mu~ = ({mu1_t}, {mu2_t}): the far mode needs mu1~ > 0, mu2~ > 0 "
                         "and mu1~ mu2~ > 0.25 (Sec 5.3)")


def depth_switched_params(model, mu: tuple[float, float, float], mu_t: tuple[float, float],
                          theta_bar_rad: float, z_hyst_m: float = 0.25, u_min_m_s: float = 0.3,
                          schedule: bool = False, fq_w_terms: bool = True):
    """Near-target backstepping gains ``mu``, far-mode pitch gains ``mu_t`` and the pitch limit;
    the switch distance z_s = u0 theta_bar / mu1 makes the switch bumpless (see
    autopilot/controllers/depth_switched.py). ``fq_w_terms`` False: the f_q of Sec 5.3,
    without the pitch model's w terms."""
    from autopilot.controllers.depth_switched import DepthSwitchedParams

    check_switched_mu(*mu)
    check_far_gains(*mu_t)
    z_s = model.u0 * theta_bar_rad / mu[0]
    return DepthSwitchedParams(mu[0], mu[1], mu[2], mu_t[0], mu_t[1], theta_bar_rad, z_s,
                               z_hyst_m, u_min_m_s, model.limits.fin_max_rad, model.pitch,
                               model.u0, schedule, fq_w_terms)


def depth_kpz_for_ratio(pl, gains: PitchPDGains, u0: float, ratio: float = 5.0) -> float:
    """K_pz (< 0) of the outer depth loop such that the slowest closed-loop pole is ``ratio``
    times closer to the origin than the pitch loop's omega_n (Sec 5.2.2: "at least five
    times"), on the cascade of (5.7) with the PD law on the measured rate.

    Exact, no eigenvalue solver: the closed loop's characteristic polynomial
    s^3 + c1 s^2 + c2 s + c3 has c1, c2 from the pitch loop and c3 linear in K_pz, so
    "a real pole at -rho" (rho = omega_n / ratio) is one linear equation for K_pz. The other
    two poles, the roots of the exactly deflated quadratic, are then checked to be stable and
    at least rho from the origin (Routh-Hurwitz and the quadratic's roots, in exact
    arithmetic): then -rho is the slowest pole and no smaller |K_pz| reaches it (c3 -> 0 moves
    the real pole to the origin). ValueError if that does not hold, or |K_pz| > 20."""
    A = np.array([[0.0, -u0, 0.0], [0.0, 0.0, 1.0], [0.0, pl.A32, pl.A33]])
    B = np.array([0.0, 0.0, pl.B3])

    def coeffs(kpz: float) -> list[Fraction]:
        return _charpoly3(linalg.matrix(depth_cascade_matrix(
            A, B, gains.K_theta_p, gains.K_theta_d, kpz, u0, derivative_on_error=False)))

    rho = linalg.frac(gains.omega_n / ratio)
    c0, c1 = coeffs(0.0), coeffs(1.0)
    slope = c1[3] - c0[3]  # c3 = c0[3] + slope K_pz (the other coefficients do not move)
    if slope == 0 or c0[1] != c1[1] or c0[2] != c1[2]:
        raise ValueError("K_pz does not act on the depth loop's constant term alone")
    # p(-rho) = -rho^3 + c1 rho^2 - c2 rho + c3 = 0
    kpz = (rho * rho * rho - c0[1] * rho * rho + c0[2] * rho - c0[3]) / slope
    d1 = c0[1] - rho  # p(s) = (s + rho)(s^2 + d1 s + d0)
    d0 = c0[2] - rho * d1
    stable = d1 > 0 and d0 > 0
    if d1 * d1 < 4 * d0:  # a complex pair: |s|^2 = d0
        fast = d0 >= rho * rho
    else:  # two real roots, both <= -rho
        fast = d1 >= 2 * rho and rho * rho - d1 * rho + d0 >= 0
    if not (kpz < 0 and stable and fast and -kpz <= 20):
        raise ValueError("no K_pz reaches the requested depth-loop speed")
    return float(kpz)


def _charpoly3(a: list[list[Fraction]]) -> list[Fraction]:
    """[1, c1, c2, c3] of det(sI - A) for a 3x3 A, exactly."""
    tr = a[0][0] + a[1][1] + a[2][2]
    minors = sum(a[i][i] * a[j][j] - a[i][j] * a[j][i] for i in range(3) for j in range(i + 1, 3))
    det = (a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
           - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
           + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]))
    return [Fraction(1), -tr, minors, -det]


def depth_cascaded_params(model, os_percent: float, tp_s: float, theta_max_rad: float,
                          ratio: float = 5.0, K_iz: float = 0.0):
    """Sec 5.2.2 by code: pitch PD from %OS and Tp on the model's (5.7); depth gain from the
    pole-ratio rule."""
    from autopilot.controllers.depth_cascaded import DepthCascadedParams

    pl = model.pitch_linear
    g = pitch_pd_from_specs(pl.A32, pl.A33, pl.B3, os_percent, tp_s)
    kpz = depth_kpz_for_ratio(pl, g, model.u0, ratio)
    return DepthCascadedParams(kpz, K_iz, theta_max_rad, g.K_theta_p, g.K_theta_d,
                               model.limits.fin_max_rad)


def heading_cascaded_params(model, K_psi: float, K_r: float, r_max_rad_s: float):
    from autopilot.controllers.heading_cascaded import HeadingCascadedParams

    return HeadingCascadedParams(K_psi, r_max_rad_s, K_r, model.limits.fin_max_rad,
                                 model.lateral)


def _ackermann_exact(A: linalg.Matrix, b: list[Fraction], poles) -> list[Fraction]:
    n = len(A)
    cols = [b]
    for _ in range(n - 1):
        cols.append(linalg.matvec(A, cols[-1]))
    ctrb = [[cols[j][i] for j in range(n)] for i in range(n)]
    try:
        ctrb_inv = linalg.inverse(ctrb)
    except ZeroDivisionError:
        raise ValueError("(A, B) is not controllable") from None
    coeffs = exact.poly_from_roots(poles)  # s^n + c1 s^(n-1) + ... + cn
    if len(coeffs) != n + 1:
        raise ValueError(f"{len(coeffs) - 1} poles for a system of order {n}")
    phi = [[Fraction(0)] * n for _ in range(n)]  # phi(A) by Horner: ((A + c1) A + c2) A ...
    for c in coeffs:
        phi = linalg.matmul(phi, A) if any(any(r) for r in phi) else phi
        for i in range(n):
            phi[i][i] += c
    # K = e_n^T ctrb^-1 phi(A): the last row of ctrb^-1 times phi(A)
    return [sum((ctrb_inv[-1][k] * phi[k][j] for k in range(n)), Fraction(0)) for j in range(n)]


def ackermann(A: np.ndarray, B: np.ndarray, poles: list[complex]) -> np.ndarray:
    """Single-input pole placement: K with eig(A - B K) = poles (Ackermann's formula),
    K = e_n^T ctrb(A, B)^-1 phi(A), in exact arithmetic; each gain rounded once. The poles
    must come in exact conjugate pairs."""
    K = _ackermann_exact(linalg.matrix(np.asarray(A, dtype=float)),
                         linalg.vector(np.asarray(B, dtype=float).ravel()), poles)
    return np.array([float(k) for k in K])


@dataclass(frozen=True, slots=True)
class SIMSDesign:
    K: np.ndarray
    h: np.ndarray
    A_c: np.ndarray
    hB: float = math.nan  # h^T B, from the exact h and B


def sims_design(A, B, poles: tuple[float, float]) -> SIMSDesign:
    """(6.12)-(6.13): K by pole placement with one pole at 0 (the psi integrator), and h the
    left null vector of A_c = A - B K (the eigenvector of A_c^T for the eigenvalue 0),
    scaled to h_psi = 1. Exact: the placed pole is exactly 0, so A_c^T is exactly singular
    and h is its null vector by elimination (no eigen solver)."""
    if not all(-math.inf < p < 0.0 for p in poles):
        raise ValueError(f"the SIMS poles must be finite and negative (stable), got {poles}")
    Ae = linalg.matrix(np.asarray(A, dtype=float))
    b = linalg.vector(np.asarray(B, dtype=float).ravel())
    n = len(Ae)
    K = _ackermann_exact(Ae, b, [0.0, *poles])
    A_c = [[Ae[i][j] - b[i] * K[j] for j in range(n)] for i in range(n)]
    try:
        h = linalg.null_vector([[A_c[j][i] for j in range(n)] for i in range(n)])
    except ValueError as exc:
        raise ValueError(f"the closed loop has no single zero mode: {exc}") from None
    if h[-1] == 0:
        raise ValueError("the sliding surface has no heading term")
    h = [x / h[-1] for x in h]
    hB = sum((hi * bi for hi, bi in zip(h, b)), Fraction(0))
    return SIMSDesign(np.array([float(k) for k in K]), np.array([float(x) for x in h]),
                      np.array([[float(x) for x in row] for row in A_c]), float(hB))


def sims_eta_for_bound(hB: float, d_max_rad: float, speed_ratio: float,
                       margin: float = 1.25) -> float:
    """(6.15): eta > |h^T f~|. A disturbance d(t) at the rudder input, |d| <= d_max, enters as
    f~ = B d with B growing as u^2, so |h^T f~| <= |h^T B| (u/u0)^2 d_max."""
    return margin * abs(hB) * (speed_ratio * speed_ratio) * d_max_rad


def heading_sims_params(model, poles: tuple[float, float], eta: float, phi: float,
                        disturbance_bound_rad: float = 0.0, max_speed_m_s: float | None = None):
    """K, h by (6.12)-(6.13); eta is the larger of ``eta`` and the (6.15) bound for a rudder
    disturbance of ``disturbance_bound_rad`` up to ``max_speed_m_s``."""
    from autopilot.controllers.heading_sims import HeadingSIMSParams

    A, B = model.lateral_AB()
    d = sims_design(A, B, poles)
    hB = d.hB
    if disturbance_bound_rad > 0.0:
        ratio = (max_speed_m_s or model.u0) / model.u0
        eta = max(eta, sims_eta_for_bound(hB, disturbance_bound_rad, ratio))
    return HeadingSIMSParams(float(d.K[0]), float(d.K[1]), float(d.K[2]), float(d.h[0]),
                             float(d.h[1]), float(d.h[2]), hB, eta, phi,
                             model.limits.fin_max_rad, model.lateral)
