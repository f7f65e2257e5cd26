"""The SIL fast path (issue 11 part 3, hil/sil/): the generated C hull kernel against the
Python kernel, per derivative, with run-time coefficients; whole missions in C against the
in-process runner with the same C autopilot (trajectory, record, summary)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from hil.inproc import run_inproc
from hil.scenario import load_scenario
from hil.sil import build, fly, run_mission
from hil.summary import build_summary
from plant_server import kernel, model
from plant_server.current import CurrentOptions
from plant_server.plant import SensorNoise
from tests.test_model import general_params, random_state

TABLE_7_2 = "hil/scenarios/table_7_2.toml"


@pytest.fixture(scope="module")
def sil():
    return build.load("c-double")


def _c_rhs(sil, coefs, s, g, c=None):
    ffi, lib = sil.ffi, sil.lib
    out = ffi.new("double[12]")
    if c is None:
        status = lib.tork_rhs(coefs, list(s), list(g), out)
    else:
        status = lib.tork_rhs_current(coefs, list(s), list(g), list(c), out)
    return status, np.array(list(out))


@pytest.mark.parametrize("with_current", [False, True])
def test_c_kernel_equals_python_per_derivative(sil, params, rng, with_current):
    """One C build, two parameter sets passed at run time: every derivative within 1e-12
    relative of the Python kernel generated for that set."""
    worst = 0.0
    for p in (params, general_params(params)):
        coefs = sil.ffi.new("double[]", kernel.coefficients(p))
        for _ in range(200):
            s, g = random_state(rng), rng.normal(size=4)
            c = rng.normal(scale=0.5, size=3) if with_current else None
            status, got = _c_rhs(sil, coefs, s, g, c)
            want = model.derivatives(s, g, p, current_ned=c)
            assert status == 0
            rel = np.abs(got - want) / np.maximum(np.abs(want), 1e-300)
            rel[(got == 0) & (want == 0)] = 0.0
            worst = max(worst, float(np.max(rel)))
    assert worst <= 1e-12


def test_c_kernel_refuses_the_singular_attitude(sil, params):
    coefs = sil.ffi.new("double[]", kernel.coefficients(params))
    s = np.zeros(12)
    s[4] = np.radians(89.5)
    status, out = _c_rhs(sil, coefs, s, np.zeros(4))
    assert status == 1 and out[0] == s[4]
    with pytest.raises(model.SingularAttitudeError):
        model.derivatives(s, np.zeros(4), params)


def test_coefficients_are_run_time_parameters(sil, params):
    """The same build with another parameter set's array gives that set's model."""
    p2 = params.replace(X_uu=params.X_uu * 1.2, Z_wdot=params.Z_wdot * 0.9)
    s, g = np.array([0, 0, 0, 0.1, 0.2, 0.3, 1.5, 0.1, -0.1, 0.05, 0.02, -0.03]), np.ones(4)
    a = _c_rhs(sil, sil.ffi.new("double[]", kernel.coefficients(params)), s, g)[1]
    b = _c_rhs(sil, sil.ffi.new("double[]", kernel.coefficients(p2)), s, g)[1]
    assert not np.allclose(a[6:], b[6:])
    np.testing.assert_allclose(b, model.derivatives(s, g, p2), rtol=1e-12)


def _compare(a, b, rtol=1e-9):
    assert a.state.shape == b.state.shape
    for name in ("state", "cmd", "gamma", "ref", "sigma"):
        x, y = getattr(a, name), getattr(b, name)
        np.testing.assert_allclose(y, x, rtol=rtol, atol=rtol, err_msg=name)
    np.testing.assert_array_equal(a.depth_mode, b.depth_mode)


def test_table_7_2_in_c_equals_the_in_process_run():
    """The whole mission (180 s at 100 Hz) in one C call against run_inproc with the same C
    autopilot: trajectory within 1e-9 (measured: bit for bit), the same summary."""
    sc = load_scenario(TABLE_7_2)
    ref = run_inproc(sc, controllers="c-double")
    res = run_mission(sc, controllers="c-double")
    _compare(ref, res.trajectory)
    assert res.trajectory.sha256() == ref.sha256()
    want = build_summary(ref, sc, "sil", {"mode": "lockstep"})
    for key in ("segments", "acceptance", "trajectory_sha256", "nan_count", "fin_max_abs_deg",
                "roll_max_abs_deg"):
        assert res.summary[key] == want[key], key
    assert res.summary["acceptance"]["passed"]
    assert res.trajectory.meta["controllers"] == "c-double"


@pytest.mark.parametrize("variant", ["options", "current", "vehicle"])
def test_plant_options_in_c_equal_python(variant, params):
    """Noise, bias, rudder disturbance, fin bias, ideal actuators, substeps; a varying
    current; a drawn vehicle ([plant.vehicle] overrides, as a campaign sets them): 30 s of
    Table 7.2 in C against run_inproc."""
    sc = load_scenario(TABLE_7_2)
    sc = replace(sc, duration_s=30.0)
    if variant == "options":
        std = (0.01,) * 3 + (0.002,) * 3 + (0.005,) * 6
        plant = replace(sc.plant, substeps=2, rudder_disturbance_amp_rad=0.05,
                        noise=SensorNoise(std, (0.001,) * 12, seed=4), fin_bias_rad=(0.01, 0.0),
                        actuator_dynamics=False)
    elif variant == "current":
        plant = replace(sc.plant, current=CurrentOptions(0.3, 1.2, 20.0, 0.1, 0.3, seed=9))
    else:
        drawn = {"X_uu": 1.15, "Z_ww": 0.85, "M_qq": 1.2, "Z_wdot": 0.92, "M_uuds": 0.9,
                 "N_uv": 1.1}
        plant = replace(sc.plant, vehicle=tuple((k, getattr(params, k) * f)
                                                for k, f in drawn.items()))
    sc = replace(sc, plant=plant)
    ref = run_inproc(sc, controllers="c-double")
    got = fly(sc, "c-double")
    _compare(ref, got)
    if variant == "current":
        np.testing.assert_array_equal(got.current, ref.current)
        assert np.ptp(got.current[:, 0]) > 0.01  # it varied
    if variant == "vehicle":  # the drawn coefficients reached the C hull
        base = fly(replace(sc, plant=replace(sc.plant, vehicle=())), "c-double")
        assert np.max(np.abs(base.state - got.state)) > 1e-3


def test_a_run_ending_early_ends_the_same_way():
    """A mission that pitches through 89 deg: the C run stops at the same tick with the
    same message as the Python plant's SingularAttitudeError."""
    sc = load_scenario(TABLE_7_2)
    init = list(sc.initial_state)
    init[4], init[10] = np.radians(85.0), 1.0  # theta, q: rotating fast toward 90 deg
    sc = replace(sc, duration_s=5.0, initial_state=tuple(init))
    ref = run_inproc(sc, controllers="c-double")
    got = fly(sc, "c-double")
    assert "error" in ref.meta
    assert got.meta["error"] == ref.meta["error"]
    _compare(ref, got)


def test_bad_input_is_refused_as_the_python_plant_refuses_it():
    sc = load_scenario(TABLE_7_2)
    bad = replace(sc, initial_state=(float("nan"),) + sc.initial_state[1:])
    with pytest.raises(ValueError, match="initial state must be 12 finite values"):
        fly(bad)
    with pytest.raises(ValueError, match="controllers must be one of"):
        fly(sc, "c-quad")


def test_the_sway_is_sensed_through_the_water():
    """In a current the plant reports the sway relative to the water (Plant.sensors; the C
    loop the same, test_plant_options_in_c_equal_python): a vehicle drifting with the water
    at 30 deg of heading senses v = 0, its true v being the current's body-frame sway."""
    import math

    from plant_server.plant import Plant, PlantOptions, current_sway

    cur = CurrentOptions(0.2, math.radians(120.0))
    p = Plant(options=PlantOptions(current=cur))
    psi = math.radians(30.0)
    v_c = current_sway([0.0, 0.0, 0.0, 0.0, 0.0, psi], p.current_ned())
    assert v_c == pytest.approx(0.2 * math.sin(math.radians(90.0)))
    p.state = [0.0] * 5 + [psi, 0.0, v_c] + [0.0] * 4
    assert p.state[7] != 0.0 and p.sensors()[7] == pytest.approx(0.0, abs=1e-15)
    assert Plant().sensors()[7] == 0.0  # no current: v as is


@pytest.mark.parametrize("heading", ["sims", "cascaded"])
def test_heading_holds_in_a_cross_current(heading):
    """Table 7.2 in a 0.1 m/s current from the side: both heading laws end every segment
    within 0.5 deg (fed the sway over ground they settled 10-180 deg off, docs/montecarlo.md)."""
    import math

    sc = load_scenario(TABLE_7_2).with_controllers(heading=heading)
    sc = replace(sc, plant=replace(sc.plant, current=CurrentOptions(0.1, math.radians(90.0))))
    res = run_mission(sc, "c-double")
    errs = [abs(s["heading_error_end_deg"]) for s in res.summary["segments"]]
    assert len(errs) == 5 and max(errs) <= 0.5, errs
    calm = fly(load_scenario(TABLE_7_2).with_controllers(heading=heading), "c-double")
    assert res.trajectory.state[-1, 1] - calm.state[-1, 1] > 10.0  # the water carried it east
