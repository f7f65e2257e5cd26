"""Each controller alone: zero case, golden values from its law, closed loop on its decoupled
model, limits and anti-windup, non-finite input. The laws are re-derived in the module
docstrings; these tests hold them to it."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from autopilot import design
from autopilot.controllers import (
    depth_cascaded,
    depth_switched,
    heading_cascaded,
    heading_sims,
    roll,
    surge,
)
from autopilot.controllers.depth_cascaded import DepthInput
from autopilot.controllers.heading_cascaded import HeadingInput
from autopilot.controllers.models import f_q, f_r
from autopilot.controllers.roll import RollInput
from autopilot.controllers.surge import SurgeInput
from autopilot.vehicle_model import load_design_model

DT = 0.01
NAN = math.nan


@pytest.fixture(scope="module")
def model():
    return load_design_model("tables", 1.54)


# --- surge -------------------------------------------------------------------------------------

def test_surge_fl_zero_case(model):
    p = design.surge_fl_params(model, 1.0, 0.5)
    st = surge.fl_init(p)
    out = surge.fl_step(p, st, SurgeInput(0.0, 0.0, 0.0), DT)
    assert out.x_prop_n == 0.0 and not out.saturated and st.integ_e_u == 0.0


def test_surge_fl_golden(model):
    """(4.8) by hand: X = (1/b)(-f(u) + ud_dot - Kp e - Ki I)."""
    p = design.surge_fl_params(model, 0.8, 0.6)
    assert (p.K_p_u, p.K_i_u) == pytest.approx((2 * 0.8 * 0.6, 0.36))
    st = surge.fl_init(p)
    st.integ_e_u = -0.3
    u, ud, udd = 1.4, 1.5, 0.05
    out = surge.fl_step(p, st, SurgeInput(ud, udd, u), DT)
    e = u - ud
    expect = (-(p.f_uu * u * u + p.f_u0) + udd - p.K_p_u * e - p.K_i_u * -0.3) / p.b_u
    assert out.x_prop_n == pytest.approx(expect, rel=1e-14)
    assert st.integ_e_u == pytest.approx(-0.3 + e * DT)


def test_surge_fl_holds_trim_thrust_at_the_reference(model):
    p = design.surge_fl_params(model, 1.0, 0.5)
    out = surge.fl_step(p, surge.fl_init(p), SurgeInput(1.54, 0.0, 1.54), DT)
    assert out.x_prop_n == pytest.approx(-model.surge.f_uu * 1.54**2 / model.surge.b_u)


def test_surge_fl_closed_loop_on_its_model(model):
    p = design.surge_fl_params(model, 1.0, 0.5)
    st, u = surge.fl_init(p), 0.5
    for _ in range(4000):
        x = surge.fl_step(p, st, SurgeInput(1.54, 0.0, u), DT).x_prop_n
        u += DT * (model.surge.f_uu * u * abs(u) + model.surge.b_u * x)
    assert u == pytest.approx(1.54, abs=1e-4)


def test_surge_fl_saturates_without_windup(model):
    p = design.surge_fl_params(model, 1.0, 0.5)
    st = surge.fl_init(p)
    for _ in range(500):  # 5 s stuck at rest far below the reference: saturated high
        out = surge.fl_step(p, st, SurgeInput(1.54, 0.0, 0.0), DT)
        assert out.saturated and out.x_prop_n == p.x_prop_max_n
    assert st.integ_e_u == 0.0  # held: the error would push further into saturation


def test_surge_p_steady_state_error_is_what_the_design_says(model):
    p = design.surge_p_params(model, 60.0)
    st, u = surge.p_init(p), 0.0
    for _ in range(20000):
        x = surge.p_step(p, st, SurgeInput(1.54, 0.0, u), DT).x_prop_n
        u += DT * (model.surge.f_uu * u * abs(u) + model.surge.b_u * x)
    e_ss = design.surge_p_steady_state_error(model, 60.0, 1.54)
    measured_error = 1.54 - u
    assert measured_error == pytest.approx(e_ss, rel=1e-6)
    assert 0.05 < e_ss < 0.07


@pytest.mark.parametrize("bad", ["u", "u_d", "dt"])
def test_surge_nan_holds_the_last_output(model, bad):
    p = design.surge_fl_params(model, 1.0, 0.5)
    st = surge.fl_init(p)
    good = surge.fl_step(p, st, SurgeInput(1.54, 0.0, 1.0), DT)
    integ = st.integ_e_u
    args = {"u": 1.0, "u_d": 1.54, "dt": DT}
    args[bad] = NAN
    out = surge.fl_step(p, st, SurgeInput(args["u_d"], 0.0, args["u"]), args["dt"])
    assert out.x_prop_n == good.x_prop_n and st.nan_count == 1 and st.integ_e_u == integ


# --- roll --------------------------------------------------------------------------------------

def test_roll_zero_and_golden(model):
    p = design.roll_params(model, 2.0, 4.0)
    st = roll.init(p)
    assert roll.step(p, st, RollInput(0.0, 0.0), DT).k_prop_nm == 0.0
    phi, pr = 0.05, -0.02
    fp = p.f_sin_phi * math.sin(phi) + p.f_pp * pr * abs(pr)
    expect = (-2.0 * pr - fp - 4.0 * (pr + 2.0 * phi)) / p.b_p
    out = roll.step(p, st, RollInput(phi, pr), DT)
    assert out.k_prop_nm == pytest.approx(max(-2.0, min(2.0, expect)))


def test_roll_closed_loop_on_its_model_gives_the_designed_error_dynamics(model):
    """With the model's own f_p, b_p, y_p = p + lambda phi decays at exactly alpha (4.19)."""
    p = replace(design.roll_params(model, 2.0, 4.0), k_prop_max_nm=1e9)  # no saturation
    st = roll.init(p)
    phi, pr = math.radians(30.0), 0.0  # Fig 4.5
    y0 = pr + 2.0 * phi
    h = 1e-4
    for _ in range(10000):  # 1 s in small Euler steps
        k = roll.step(p, st, RollInput(phi, pr), h).k_prop_nm
        acc = p.f_sin_phi * math.sin(phi) + p.f_pp * pr * abs(pr) + p.b_p * k
        phi, pr = phi + h * pr, pr + h * acc
    assert pr + 2.0 * phi == pytest.approx(y0 * math.exp(-4.0), rel=1e-3)
    assert abs(phi) < math.radians(30.0) * 0.5


def test_roll_saturates_and_holds_on_nan(model):
    p = design.roll_params(model, 2.0, 4.0)
    st = roll.init(p)
    out = roll.step(p, st, RollInput(1.0, 0.0), DT)
    assert out.saturated and abs(out.k_prop_nm) == p.k_prop_max_nm
    again = roll.step(p, st, RollInput(NAN, 0.0), DT)
    assert again.k_prop_nm == out.k_prop_nm and st.nan_count == 1


# --- depth: switched -----------------------------------------------------------------------------

def _switched(model, **kw):
    return design.depth_switched_params(model, (0.4, 1.2, 2.0), (1.0, 2.0),
                                        math.radians(20.0), **kw)


def test_switched_design_rules(model):
    p = _switched(model)
    assert p.z_s == pytest.approx(1.54 * math.radians(20.0) / 0.4)
    with pytest.raises(ValueError, match="5.21"):
        design.depth_switched_params(model, (0.3, 0.5, 1.0), (1.0, 2.0), 0.3)


def test_switched_near_law_golden(model):
    """(5.18) multiplied out: [m1m2m3 x1 - S2 u theta - S1 u q - u f_q] / (b_q u)."""
    p = _switched(model)
    st = depth_switched.init(p)
    z, zd, th, q, w, u = 4.5, 5.0, -0.05, 0.01, 0.02, 1.5
    out = depth_switched.step(p, st, DepthInput(z, zd, th, q, w, u), DT)
    assert st.mode == depth_switched.MODE_NEAR
    m1, m2, m3 = 0.4, 1.2, 2.0
    fq = f_q(model.pitch, th, w, q)
    num = m1 * m2 * m3 * (z - zd) - (m1 * m2 + m1 * m3 + m2 * m3) * u * th \
        - (m1 + m2 + m3) * u * q - u * fq
    assert out.delta_s == pytest.approx(num / (model.pitch.b_q * u), rel=1e-12)


@pytest.mark.parametrize("mode_z", [4.5, 0.0])  # near, far
def test_switched_without_the_w_terms_is_the_thesis_f_q(model, mode_z):
    """fq_w_terms False drops exactly the w, w|w|, w^2 and w q terms of f_q: the output is the
    law on a pitch model with those coefficients zero, bit for bit, and does not depend on w;
    with them (the default) it does."""
    thesis = _switched(model, fq_w_terms=False)
    zeroed = replace(thesis, fq_w_terms=True,
                     model=replace(model.pitch, w=0.0, w_abs_w=0.0, w2=0.0, wq=0.0))
    full = _switched(model)
    assert full.fq_w_terms and not thesis.fq_w_terms
    rng = np.random.default_rng(5)
    for _ in range(200):
        th, q, w, u = rng.uniform(-0.4, 0.4), rng.uniform(-0.2, 0.2), rng.uniform(-0.3, 0.3), \
            rng.uniform(0.5, 2.0)
        outs = []
        for p, ww in ((thesis, w), (thesis, 0.0), (zeroed, w), (full, w), (full, 0.0)):
            st = depth_switched.init(p)
            outs.append(depth_switched.step(p, st, DepthInput(mode_z, 5.0, th, q, ww, u), DT))
        assert outs[0] == outs[1] == outs[2]
        assert outs[3] != outs[4] or outs[3].saturated
    st = depth_switched.init(thesis)
    depth_switched.step(thesis, st, DepthInput(4.5, 5.0, 0.0, 0.0, NAN, 1.5), DT)
    assert st.nan_count == 1  # w is still an input: checked finite


def test_switched_far_mode_pitches_the_right_way(model):
    p = _switched(model)
    st = depth_switched.init(p)
    out = depth_switched.step(p, st, DepthInput(0.0, 30.0, 0.0, 0.0, 0.0, 1.54), DT)
    assert st.mode == depth_switched.MODE_FAR
    assert out.theta_d == pytest.approx(-math.radians(20.0))  # nose down to go deeper
    assert out.delta_s > 0.0  # delta_s > 0 gives a nose-down moment (M_uuds < 0)


def _lon_sim(model, law, z0, zd, T=120.0, u=1.54):
    """The decoupled depth model of Sec 5.3: z_dot = -u theta, theta_dot = q,
    q_dot = f_q + b_q delta (w = 0)."""
    z, th, q = z0, 0.0, 0.0
    zs = []
    for _ in range(int(T / DT)):
        if max(abs(z), abs(th), abs(q)) > 1e6:  # diverged
            zs.append(math.inf)
            break
        d = law(z, zd, th, q)
        acc = f_q(model.pitch, th, 0.0, q) + model.pitch.b_q * d
        z, th, q = z + DT * (-u * th), th + DT * q, q + DT * acc
        zs.append(z)
    return np.array(zs)


def test_switched_closes_the_loop_on_its_model_and_the_printed_5_22_does_not(model):
    p = _switched(model)
    p_lin = replace(p, delta_max=1e9)
    st = depth_switched.init(p_lin)

    def derived(z, zd, th, q):
        return depth_switched.step(p_lin, st, DepthInput(z, zd, th, q, 0.0, 1.54), DT).delta_s

    zs = _lon_sim(model, derived, 4.0, 5.0)
    assert abs(zs[-1] - 5.0) < 1e-3

    m1, m2, m3 = p.mu1, p.mu2, p.mu3

    def printed_5_22(z, zd, th, q):  # the numerator's sign as printed
        u = 1.54
        num = (m1 * m2 + m2 * m3 + m1 * m3) * u * th - m1 * m2 * m3 * (z - zd) \
            + (m1 + m2 + m3) * u * q + f_q(model.pitch, th, 0.0, q) * u
        return num / (model.pitch.b_q * u)

    zs = _lon_sim(model, printed_5_22, 4.0, 5.0, T=30.0)
    assert not np.isfinite(zs[-1])


def test_switched_full_step_switches_once_and_settles(model):
    p = _switched(model)
    st = depth_switched.init(p)

    def law(z, zd, th, q):
        return depth_switched.step(p, st, DepthInput(z, zd, th, q, 0.0, 1.54), DT).delta_s

    zs = _lon_sim(model, law, 0.0, 30.0, T=150.0)
    assert abs(zs[-1] - 30.0) < 0.01
    assert st.switch_count == 1


def test_switched_nan_and_low_speed(model):
    p = _switched(model)
    st = depth_switched.init(p)
    a = depth_switched.step(p, st, DepthInput(4.9, 5.0, 0.0, 0.0, 0.0, 0.0), DT)
    assert math.isfinite(a.delta_s)  # u = 0 is floored at u_min, no division by zero
    b = depth_switched.step(p, st, DepthInput(4.9, 5.0, NAN, 0.0, 0.0, 1.0), DT)
    assert b.delta_s == a.delta_s and st.nan_count == 1


# --- depth: cascaded ----------------------------------------------------------------------------

def test_cascaded_gains_are_designed_from_specs(model):
    p = design.depth_cascaded_params(model, 5.0, 0.7, math.radians(20.0))
    pl = model.pitch_linear
    zeta = design.zeta_from_overshoot(5.0)
    wn = design.omega_n_from_peak_time(0.7, zeta)
    # closed pitch loop has the specified poles
    char = np.poly1d([1.0, pl.B3 * p.K_theta_d - pl.A33, pl.B3 * p.K_theta_p - pl.A32])
    np.testing.assert_allclose(sorted(char.roots.imag), [-wn * math.sqrt(1 - zeta**2),
                                                         wn * math.sqrt(1 - zeta**2)])
    # the depth gain puts the slowest pole at omega_n / 5
    A = np.array([[0, -1.54, 0], [0, 0, 1], [0, pl.A32, pl.A33]])
    B = np.array([[0], [0], [pl.B3]])
    ev = np.linalg.eigvals(design.depth_cascade_matrix(A, B, p.K_theta_p, p.K_theta_d, p.K_pz,
                                                       1.54, derivative_on_error=False))
    assert np.min(np.abs(ev)) == pytest.approx(wn / 5.0, rel=1e-6)
    assert np.all(ev.real < 0) and p.K_pz < 0


def test_cascaded_golden_and_limits(model):
    p = design.depth_cascaded_params(model, 5.0, 1.2, math.radians(20.0))
    st = depth_cascaded.init(p)
    out = depth_cascaded.step(p, st, DepthInput(4.99, 5.0, 0.001, 0.002, 0.0, 1.54), DT)
    th_d = p.K_pz * 0.01
    assert out.theta_d == pytest.approx(th_d)
    raw = p.K_theta_p * (th_d - 0.001) - p.K_theta_d * 0.002
    assert out.delta_s == pytest.approx(max(-p.delta_max, min(p.delta_max, raw)))
    far = depth_cascaded.step(p, st, DepthInput(0.0, 30.0, 0.0, 0.0, 0.0, 1.54), DT)
    assert far.theta_d == pytest.approx(-math.radians(20.0)) and far.saturated


def test_cascaded_integrator_is_held_while_saturated(model):
    p = design.depth_cascaded_params(model, 5.0, 1.2, math.radians(20.0), K_iz=-0.05)
    st = depth_cascaded.init(p)
    for _ in range(100):
        depth_cascaded.step(p, st, DepthInput(0.0, 30.0, 0.0, 0.0, 0.0, 1.54), DT)
    assert st.integ_ez == 0.0
    depth_cascaded.step(p, st, DepthInput(29.999, 30.0, 0.0, 0.0, 0.0, 1.54), DT)
    assert st.integ_ez == pytest.approx(0.001 * DT)


def test_cascaded_closes_the_loop_on_its_model(model):
    p = design.depth_cascaded_params(model, 5.0, 1.2, math.radians(20.0))
    st = depth_cascaded.init(p)

    def law(z, zd, th, q):
        return depth_cascaded.step(p, st, DepthInput(z, zd, th, q, 0.0, 1.54), DT).delta_s

    zs = _lon_sim(model, law, 0.0, 5.0, T=60.0)
    assert abs(zs[-1] - 5.0) < 1e-3


# --- heading -----------------------------------------------------------------------------------

def _f_v(m, v, r):
    """The sway row of (6.5): the test's plant (the controllers need only f_r)."""
    return m.fv_v * v + m.fv_r * r + m.fv_vv * v * abs(v) + m.fv_rr * r * abs(r)


def _lat_sim(model, law, psi_d, T=60.0, u_scale=1.0, disturbance=None):
    m = model.lateral
    v = r = psi = 0.0
    psis = []
    for k in range(int(T / DT)):
        d = law(psi, psi_d, v, r)
        if disturbance:
            d += disturbance(k * DT)
        v, r, psi = (v + DT * (_f_v(m, v, r) + m.b_v * d),
                     r + DT * (f_r(m, v, r) + m.b_r * d), psi + DT * r)
        psis.append(psi)
    return np.array(psis)


def test_sims_design_properties(model):
    A, B = model.lateral_AB()
    d = design.sims_design(A, B, (-1.0, -1.5))
    np.testing.assert_allclose(sorted(np.linalg.eigvals(d.A_c).real), [-1.5, -1.0, 0.0],
                               atol=1e-9)
    np.testing.assert_allclose(d.h @ d.A_c, 0.0, atol=1e-12)  # h^T A_c = 0
    assert d.K[2] == pytest.approx(0.0, abs=1e-12)  # the pole at 0 stays on psi
    assert d.h[2] == 1.0


def test_sims_golden(model):
    p = design.heading_sims_params(model, (-1.0, -1.5), 0.2, 0.1)
    st = heading_sims.init(p)
    assert heading_sims.step(p, st, HeadingInput(0.0, 0.0, 0.0, 0.0, 0.0), DT).delta_r == 0.0
    psi, psi_d, v, r = 0.1, 0.3, 0.01, 0.02
    out = heading_sims.step(p, st, HeadingInput(psi, psi_d, 0.0, v, r), DT)
    m = model.lateral
    sigma = p.h_v * v + p.h_r * r + p.h_psi * (psi - psi_d)
    hf = p.h_v * (m.fv_vv * v * abs(v) + m.fv_rr * r * abs(r)) + p.h_r * (
        m.fr_vv * v * abs(v) + m.fr_rr * r * abs(r))
    expect = -(p.k_v * v + p.k_r * r) + (-hf - 0.2 * math.tanh(sigma / 0.1)) / p.h_B
    assert out.sigma == pytest.approx(sigma) and out.delta_r == pytest.approx(expect)


def test_sims_wraps_the_heading_error(model):
    p = design.heading_sims_params(model, (-1.0, -1.5), 0.2, 0.1)
    a = heading_sims.step(p, heading_sims.init(p),
                          HeadingInput(math.radians(179), math.radians(-179), 0, 0, 0), DT)
    b = heading_sims.step(p, heading_sims.init(p),
                          HeadingInput(math.radians(-1), math.radians(1), 0, 0, 0), DT)
    assert a.delta_r == pytest.approx(b.delta_r)


def _heading(model, which):
    """Params, fresh state and step function of one heading controller, as the mission's."""
    if which == "sims":
        p = design.heading_sims_params(model, (-1.0, -1.5), 0.2, 0.1)
        return p, heading_sims.init(p), heading_sims.step
    p = design.heading_cascaded_params(model, 0.5, 2.0, math.radians(10.0))
    return p, heading_cascaded.init(p), heading_cascaded.step


@pytest.mark.parametrize("which", ["sims", "cascaded"])
def test_heading_closes_the_loop_on_its_model(model, which):
    p, st, step = _heading(model, which)

    def law(psi, psi_d, v, r):
        return step(p, st, HeadingInput(psi, psi_d, 0.0, v, r), DT).delta_r

    psis = _lat_sim(model, law, math.radians(30.0))
    assert abs(math.degrees(psis[-1]) - 30.0) < 0.01
    assert st.nan_count == 0


def test_heading_cascaded_golden(model):
    p = design.heading_cascaded_params(model, 0.5, 2.0, math.radians(10.0))
    st = heading_cascaded.init(p)
    psi, psi_d, v, r = 0.0, 0.1, 0.01, 0.02
    out = heading_cascaded.step(p, st, HeadingInput(psi, psi_d, 0.0, v, r), DT)
    r_d = 0.5 * 0.1
    expect = (-f_r(model.lateral, v, r) - 0.5 * r - 2.0 * (r - r_d)) / model.lateral.b_r
    assert out.delta_r == pytest.approx(max(-p.delta_max, min(p.delta_max, expect)))


@pytest.mark.parametrize("which", ["sims", "cascaded"])
def test_heading_nan_is_held_and_counted(model, which):
    p, st, step = _heading(model, which)
    a = step(p, st, HeadingInput(0.0, 0.5, 0.0, 0.0, 0.0), DT)
    b = step(p, st, HeadingInput(0.0, 0.5, 0.0, NAN, 0.0), DT)
    c = step(p, st, HeadingInput(math.inf, 0.5, 0.0, 0.0, 0.0), DT)
    assert a.delta_r == b.delta_r == c.delta_r and st.nan_count == 2
    assert abs(a.delta_r) <= p.delta_max


def test_design_runs_on_either_model():
    for src in ("tables", "thesis"):
        m = load_design_model(src, 1.54)
        design.depth_cascaded_params(m, 5.0, 0.7, math.radians(20.0))
        design.heading_sims_params(m, (-1.0, -1.5), 0.2, 0.1)
    with pytest.raises(ValueError, match="1.54"):
        load_design_model("thesis", 2.5)
