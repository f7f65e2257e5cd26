"""The controllers' design inputs: one spec dataclass per controller, each field a parameter.

This is the parameter table of the controllers (with ``AutopilotConfig``'s own fields in
:mod:`autopilot.config`): every field declares, once, its ground-station name, unit, range,
default, source and description (:func:`autopilot.params.param`). A spec is checked when it
is made (:func:`autopilot.params.check_fields`: types, ranges, then ``check()``, the
cross-parameter constraints, which live with the design equations in :mod:`autopilot.design`);
the registry (:mod:`autopilot.registry`) says which controller each spec designs and under
which scenario table (``[autopilot.depth_switched]``) it is read.

Gains are never parameters: they are designed from these specs on the design model. Angles
are degrees here (the scenario's edge, keys ``*_deg``); the design converts them.
``c_field`` names the field of the unit's Params (and its C twin) that carries the value
unchanged, for the generated range checks of ``ap_params_check``.
"""

from __future__ import annotations

from autopilot import design
from autopilot.params import param, spec

_GAIN = "implementation choice"


@spec("surge_fl")
class SurgeFLSpec:
    zeta: float = param(
        1.0, "SURGE_ZETA", "", 0.1, 5.0,
        f"(4.8): K_p_u = 2 zeta omega_n; value: {_GAIN} (critically damped: no speed "
        "overshoot)", "damping ratio of the surge error dynamics")
    omega_n: float = param(
        0.5, "SURGE_WN", "rad/s", 0.05, 5.0,
        f"(4.8): K_i_u = omega_n^2; value: {_GAIN} (a 2 s time constant, five times the "
        "0.4 s thrust lag)", "natural frequency of the surge error dynamics")


@spec("surge_p")
class SurgePSpec:
    K_P_u: float = param(
        60.0, "SURGE_P_KP", "N/(m/s)", 1.0, 1000.0,
        f"(4.6); value: {_GAIN} (type 0: 0.059 m/s slow at 1.54 m/s, "
        "design.surge_p_steady_state_error)", "proportional surge gain", c_field="K_P_u")


@spec("roll_backstepping")
class RollSpec:
    lam: float = param(
        2.0, "ROLL_LAMBDA", "1/s", 0.05, 50.0,
        f"(4.14); value: {_GAIN} (half of alpha: the inner error settles first)",
        "roll backstepping: rate of the first error z1 = phi", c_field="lam")
    alpha: float = param(
        4.0, "ROLL_ALPHA", "1/s", 0.05, 50.0,
        f"(4.19); value: {_GAIN} (twice lambda: the inner error settles first)",
        "roll backstepping: rate of the second error z2 = p + lambda phi", c_field="alpha")


_MU = f"value: {_GAIN} (z_s = 1.54 m/s 20 deg / mu1 = 1.34 m); (5.21) must hold"


@spec("depth_switched")
class DepthSwitchedSpec:
    mu1: float = param(0.4, "DEPTH_MU1", "1/s", 0.01, 10.0, f"(5.18), (5.20); {_MU}",
                       "near law: pole of x1 = z - z_d (also sets z_s = u0 theta_bar / mu1)",
                       c_field="mu1")
    mu2: float = param(1.2, "DEPTH_MU2", "1/s", 0.01, 10.0, f"(5.18), (5.20); {_MU}",
                       "near law: pole of x2", c_field="mu2")
    mu3: float = param(2.0, "DEPTH_MU3", "1/s", 0.01, 10.0, f"(5.18), (5.20); {_MU}",
                       "near law: pole of x3", c_field="mu3")
    mu1_t: float = param(1.0, "DEPTH_MU1_T", "1/s", 0.01, 10.0,
                         f"(5.24); value: {_GAIN} (mu1~ mu2~ = 2 > 0.25)",
                         "far law: pole of the pitch error x1~", c_field="mu1_t")
    mu2_t: float = param(2.0, "DEPTH_MU2_T", "1/s", 0.01, 10.0,
                         f"(5.24); value: {_GAIN} (mu1~ mu2~ = 2 > 0.25)",
                         "far law: pole of x2~ = q + mu1~ x1~", c_field="mu2_t")
    theta_bar_deg: float = param(20.0, "DEPTH_THETA_BAR", "deg", 1.0, 45.0,
                                 "Sec 5.3: the pitch limit against stall (20 deg)",
                                 "far law: dive pitch angle, the near law's pitch bound",
                                 si="deg", c_field="theta_bar")
    z_hyst_m: float = param(0.25, "DEPTH_Z_HYST", "m", 0.0, 5.0,
                            f"{_GAIN}: hysteresis of the near -> far switch, against chatter "
                            "at z_s", "switching hysteresis beyond z_s", c_field="z_hyst")
    u_min_m_s: float = param(0.3, "DEPTH_U_MIN", "m/s", 0.05, 2.0,
                             f"{_GAIN}: the near law divides by max(u, u_min) (fin authority "
                             "vanishes with u^2)", "speed floor of the divisions by u",
                             c_field="u_min")
    schedule: bool = param(False, "DEPTH_SCHED", "", None, None,
                           f"{_GAIN}: off = the thesis's Sec 5.3 constants at the design "
                           "speed; on = the model at the measured speed (Fig 5.7)",
                           "evaluate the pitch model at the measured speed", in_flight=False)
    fq_w_terms: bool = param(True, "DEPTH_FQ_W", "", None, None,
                             f"{_GAIN}: Sec 5.3's f_q has no w terms; the tables' pitch row has "
                             "4.59 w + 0.84 w|w| - 0.65 w q at 1.54 m/s; without them Table 7.2 "
                             "passes but theta reaches 36.6 deg (docs/reproduction.md)",
                             "f_q with the pitch model's w terms (off: Sec 5.3's f_q)",
                             in_flight=False)

    def check(self) -> None:
        design.check_switched_mu(self.mu1, self.mu2, self.mu3)
        design.check_far_gains(self.mu1_t, self.mu2_t)


@spec("depth_cascaded")
class DepthCascadedSpec:
    overshoot_percent: float = param(5.0, "DEPTH_PID_OS", "%", 0.1, 50.0,
                                     "Sec 5.2.2 (%OS = 5)",
                                     "pitch loop percent overshoot -> zeta")
    # The thesis's Tp = 0.7 s limit-cycles against the 40 deg/s fin servo; every scenario flew
    # 1.2 s while the default said 0.7 s. The default is now what is flown.
    peak_time_s: float = param(1.2, "DEPTH_PID_TP", "s", 0.1, 30.0,
                               f"Sec 5.2.2 prints 0.7 s; 1.2 s is an {_GAIN}: with the "
                               "40 deg/s fin servo 0.7 s limit-cycles (docs/reproduction.md)",
                               "pitch loop peak time -> omega_n")
    pole_ratio: float = param(5.0, "DEPTH_PID_RATIO", "", 2.0, 20.0,
                              "Sec 5.2.2: the depth loop at least five times slower than the "
                              "pitch loop", "pitch omega_n over the slowest depth pole -> K_pz")
    theta_max_deg: float = param(20.0, "DEPTH_PID_THMAX", "deg", 1.0, 45.0,
                                 "Sec 5.3: the pitch limit against stall (20 deg)",
                                 "limit of the pitch the depth loop asks for", si="deg",
                                 c_field="theta_max")
    K_iz: float = param(0.0, "DEPTH_PID_KI", "rad/(m s)", -1.0, 1.0,
                        f"{_GAIN}: no integral (the thesis's cascade is PD/P); negative "
                        "like K_pz", "integral gain of the depth loop", c_field="K_iz")


@spec("heading_cascaded")
class HeadingCascadedSpec:
    K_psi: float = param(0.5, "HDG_PID_K_PSI", "1/s", 0.01, 10.0,
                         f"(6.7); value: {_GAIN} (a quarter of K_r: the rate loop is inner)",
                         "outer loop: yaw rate asked per heading error", c_field="K_psi")
    K_r: float = param(2.0, "HDG_PID_K_R", "1/s", 0.01, 50.0,
                       f"(6.7); value: {_GAIN} (four times K_psi: the rate loop is inner)",
                       "inner loop: yaw-rate error gain", c_field="K_r")
    r_max_deg_s: float = param(10.0, "HDG_PID_R_MAX", "deg/s", 0.5, 90.0,
                               f"{_GAIN}: a turn rate the rudder holds at the design speed",
                               "limit of the yaw rate the outer loop asks for", si="deg",
                               c_field="r_max")


@spec("heading_sims")
class HeadingSIMSSpec:
    pole1: float = param(-1.0, "HDG_POLE1", "1/s", -20.0, -0.01,
                         f"(6.12): K places (0, pole1, pole2); value: {_GAIN} (1 s)",
                         "closed-loop pole of the sway-yaw model")
    pole2: float = param(-1.5, "HDG_POLE2", "1/s", -20.0, -0.01,
                         f"(6.12): K places (0, pole1, pole2); value: {_GAIN} "
                         "(0.67 s, apart from pole1)", "closed-loop pole of the sway-yaw model")
    eta: float = param(0.2, "HDG_ETA", "rad/s", 0.001, 10.0,
                       f"(6.16); value: {_GAIN}; (6.15) asks eta > |h^T f~| (HDG_DIST_MAX)",
                       "reaching gain of the sliding surface")
    phi: float = param(0.1, "HDG_PHI", "rad", 0.001, 10.0,
                       f"(6.16); value: {_GAIN} (tanh for sign: no rudder chatter)",
                       "boundary layer thickness of tanh(sigma / phi)", c_field="phi")
    disturbance_bound_rad: float = param(
        0.0, "HDG_DIST_MAX", "rad", 0.0, 0.5,
        "(6.15): eta is raised to the bound of this rudder disturbance (0: off)",
        "rudder disturbance bound eta must reject")
    max_speed_m_s: float = param(
        0.0, "HDG_SPD_MAX", "m/s", 0.0, 3.0,
        "(6.15): B grows as u^2; the bound holds up to this speed (0: the design speed)",
        "top speed of the (6.15) bound")
