"""The ocean current (Fossen 2011, Sec. 10.3; issue 11 part 1): relative-velocity kernel, its
energy in the water frame, the drift with the water, the Gauss-Markov process, the scenario
keys, and that no current leaves the plant exactly as it was."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from plant_server import current as cur
from plant_server import dynamics as d
from plant_server import model
from plant_server.plant import Plant, PlantOptions
from plant_server.scenario import ScenarioError, parse_plant_sections, plant_sections_toml
from tests.test_model import conservative, general_params, random_state


def _rel_energy(p, s, c):
    """0.5 v_r^T M v_r + U(eta): the energy of the motion relative to the water."""
    nu_r = s[6:] - d.current_body(s[:6], c)
    return 0.5 * float(nu_r @ d.M(p) @ nu_r) + d.potential_energy(p, s[:6])


@pytest.mark.parametrize("general", [False, True])
def test_kernel_with_current_matches_the_matrix_form(params, rng, general):
    p = general_params(params) if general else params
    for _ in range(100):
        s, g, c = random_state(rng), rng.normal(size=4), rng.normal(scale=0.7, size=3)
        ref = d.derivatives_reference(s, g, p, c)
        got = model.derivatives(s, g, p, current_ned=c)
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12)


def test_zero_current_form_equals_the_plain_model(params, rng):
    for p in (params, general_params(params)):
        for _ in range(50):
            s, g = random_state(rng), rng.normal(size=4)
            np.testing.assert_allclose(model.derivatives(s, g, p, current_ned=[0, 0, 0]),
                                       model.derivatives(s, g, p), rtol=1e-13, atol=1e-13)


def test_current_changes_only_the_hydrodynamics(params):
    """A uniform current on a vehicle moving with the water: v = v_c gives v_r = 0, so no
    damping, lift or added-mass force acts; with W = B, r_G below r_B and level attitude the
    vehicle keeps moving with the water (zero acceleration)."""
    c = np.array([0.3, -0.4, 0.0])
    s = np.zeros(12)
    s[5] = 0.7  # heading: v_c in the body frame is rotated
    s[6:9] = d.current_body(s[:6], c)[:3]
    sd = model.derivatives(s, np.zeros(4), params, current_ned=c)
    np.testing.assert_allclose(sd[6:], 0.0, atol=1e-14)
    np.testing.assert_allclose(sd[:3], c, atol=1e-14)  # over ground: the water's velocity


def test_rigid_body_terms_are_the_same_in_the_water_frame(params, rng):
    """Fossen (2011) Property 10.1 for a current constant in NED, here with r_G != 0 and the
    Kirchhoff form (3.39): M_RB v_dot + C_RB(v) v = M_RB v_r_dot + C_RB(v_r) v_r, with
    v_r_dot = v_dot - nu_c_dot, nu_c_dot = [-S(w) v_c ; 0]. This is why the model may keep the
    rigid-body terms on v (docs/current.md)."""
    p = general_params(params)
    for _ in range(50):
        eta, nu, nu_dot = random_state(rng)[:6], rng.normal(size=6), rng.normal(size=6)
        nu_c = d.current_body(eta, rng.normal(scale=0.5, size=3))
        nu_r = nu - nu_c
        nu_c_dot = np.concatenate([-d.S(nu[3:]) @ nu_c[:3], np.zeros(3)])
        lhs = d.M_RB(p) @ nu_dot + d.C_RB(p, nu) @ nu
        rhs = d.M_RB(p) @ (nu_dot - nu_c_dot) + d.C_RB(p, nu_r) @ nu_r
        np.testing.assert_allclose(lhs, rhs, rtol=1e-12, atol=1e-12)
        assert not np.allclose(d.C_RB(p, nu) @ nu, d.C_RB(p, nu_r) @ nu_r)


@pytest.mark.parametrize("general", [False, True])
def test_relative_energy_rate_is_zero_without_damping_lift_and_inputs(params, rng, general):
    """d/dt (0.5 v_r^T M v_r + U) = 0 along the field with the current (water frame is
    inertial): fails without the M_A v_c_dot term or with C_RB on v_r."""
    p = conservative(general_params(params) if general else params)
    for _ in range(50):
        s, c = random_state(rng, 0.4), rng.normal(scale=0.5, size=3)
        c[2] = 0.0
        sd = model.derivatives(s, np.zeros(4), p, current_ned=c)
        h = 1e-6
        rate = (_rel_energy(p, s + h * sd, c) - _rel_energy(p, s - h * sd, c)) / (2 * h)
        assert abs(rate) < 1e-6 * (1.0 + _rel_energy(p, s, c) - d.potential_energy(p, s[:6]))


def test_energy_in_the_plain_ground_frame_is_not_conserved_with_current(params, rng):
    """The check above measures something: the ground-frame energy does change."""
    p = conservative(params)
    s, c = random_state(rng, 0.4), np.array([0.5, 0.2, 0.0])
    sd = model.derivatives(s, np.zeros(4), p, current_ned=c)
    h = 1e-6
    e = lambda x: d.kinetic_energy(p, x[6:]) + d.potential_energy(p, x[:6])  # noqa: E731
    assert abs((e(s + h * sd) - e(s - h * sd)) / (2 * h)) > 1e-3


def test_without_control_the_vehicle_drifts_with_the_water(params):
    """From rest in a 0.5 m/s current toward 30 deg, no input: the relative velocity decays
    (quadratic damping: like 1/t), the relative energy never grows, and the vehicle ends up
    moving over ground with the water."""
    c = list(cur.ned(0.5, math.radians(30.0)))
    f = model.rhs_current_for(params)

    def rhs(a, g):
        return f(a, g, c)

    s, dt = [0.0] * 12, 0.05
    e_prev = _rel_energy(params, np.array(s), c)
    vr0 = np.linalg.norm(np.array(s[6:]) - d.current_body(np.array(s[:6]), c))
    vr_half = math.nan
    for k in range(4000):  # 200 s
        s = model.rk4_step(rhs, s, [0.0] * 4, dt)
        e = _rel_energy(params, np.array(s), c)
        assert e <= e_prev + 1e-12
        e_prev = e
        if k == 1999:
            vr_half = np.linalg.norm(np.array(s[6:]) - d.current_body(np.array(s[:6]), c))
    x = np.array(s)
    vr = np.linalg.norm(x[6:] - d.current_body(x[:6], c))
    assert vr < 0.15 * vr0  # measured 0.13 (0.065 m/s of 0.5)
    assert vr < 0.6 * vr_half  # still decaying (1/t: about half from 100 s to 200 s)
    ground = d.J1(*x[3:6]) @ x[6:9]
    np.testing.assert_allclose(ground[:2], c[:2], atol=0.08)
    assert math.hypot(x[0], x[1]) > 0.8 * 0.5 * 200.0 * 0.8  # carried downstream
    assert math.atan2(x[1], x[0]) == pytest.approx(math.radians(30.0), abs=0.1)


def test_gauss_markov_statistics_and_reproducibility():
    o = cur.CurrentOptions(0.4, math.radians(45.0), gm_tau_s=2.0, gm_sigma_speed_m_s=0.1,
                           gm_sigma_direction_rad=math.radians(10.0), seed=3)
    dt, n = 0.1, 60000
    proc = cur.CurrentProcess(o)
    sp, di = np.empty(n), np.empty(n)
    for k in range(n):
        sp[k], di[k] = proc.speed_m_s, proc.direction_rad
        proc.step(dt)
    assert np.std(sp) == pytest.approx(0.1, rel=0.1)
    assert np.std(di) == pytest.approx(math.radians(10.0), rel=0.1)
    assert np.mean(sp) == pytest.approx(0.4, abs=0.02)
    lag = int(2.0 / dt)  # one time constant: correlation e^-1
    dev = sp - 0.4
    rho = float(np.mean(dev[:-lag] * dev[lag:]) / np.mean(dev * dev))
    assert rho == pytest.approx(math.exp(-1.0), abs=0.06)
    # the block of draws hil/sil uses is the stream the process consumed
    z = cur.draws(o, 5)
    a, b_s, b_d = o.gm_coefficients(dt)
    p2 = cur.CurrentProcess(o)
    ds = 0.0
    for k in range(5):
        p2.step(dt)
        ds = a * ds + b_s * z[k, 0]
        assert p2.d_speed == ds
    again = cur.CurrentProcess(o)
    again.step(dt)
    assert again.d_speed == cur.CurrentProcess(o).d_speed + b_s * z[0, 0]


def test_constant_current_is_constant_and_zero_current_inactive():
    o = cur.CurrentOptions(0.3, 1.0)
    assert o.active and not o.varying
    proc = cur.CurrentProcess(o)
    first = proc.ned()
    for _ in range(10):
        proc.step(0.01)
    assert proc.ned() == first == pytest.approx((0.3 * math.cos(1.0), 0.3 * math.sin(1.0), 0))
    assert not cur.CurrentOptions().active
    assert Plant(options=PlantOptions()).current is None


def test_plant_without_current_is_unchanged_and_with_one_drifts(params):
    """The plant with the default options integrates the plain rhs (no current object);
    with a current it records what it held and the vehicle is carried."""
    base = Plant(params=params)
    moved = Plant(params=params, options=PlantOptions(current=cur.CurrentOptions(0.5, 0.0)))
    for _ in range(500):
        base.advance(0.01)
        moved.advance(0.01)
    assert base.state == [0.0] * 12 and base.current_history() is None
    hist = moved.current_history()
    assert hist.shape == (500, 3) and np.all(hist[:, 0] == 0.5)
    assert moved.state[0] > 0.1  # pushed north


DOC = {"scenario": {"duration_s": 10.0}}


def test_scenario_keys_parse_with_units_and_round_trip():
    doc = dict(DOC, plant={"current": {"speed_m_s": 0.3, "direction_deg": 250.5,
                                       "gm_tau_s": 120.0, "gm_sigma_speed_m_s": 0.05,
                                       "gm_sigma_direction_deg": 7.5, "seed": 11}})
    ps = parse_plant_sections(doc)
    c = ps.plant.current
    assert c == cur.CurrentOptions(0.3, math.radians(250.5), 120.0, 0.05, math.radians(7.5), 11)
    import tomllib

    text = "\n".join(["[scenario]", "duration_s = 10.0", "",
                      *plant_sections_toml(ps.initial_state, ps.plant)])
    assert parse_plant_sections(tomllib.loads(text)).plant.current == c
    assert parse_plant_sections(DOC).plant.current == cur.CurrentOptions()


@pytest.mark.parametrize("table, match", [
    ({"speed": 1.0}, "unknown key 'speed'"),
    ({"speed_m_s": "fast"}, "speed_m_s: must be a finite number"),
    ({"gm_sigma_speed_m_s": 0.1}, "needs gm_tau_s > 0"),
    ({"gm_tau_s": -1.0}, "gm_tau_s must be >= 0"),
    ({"seed": 1.5}, "seed must be an integer"),
])
def test_scenario_current_errors_name_the_key(table, match):
    with pytest.raises(ScenarioError, match=match):
        parse_plant_sections(dict(DOC, plant={"current": table}))


def test_current_options_replace_keeps_other_plant_options():
    o = PlantOptions(substeps=2)
    o2 = replace(o, current=cur.CurrentOptions(0.2))
    assert o2.substeps == 2 and o2.current.speed_m_s == 0.2
