"""Anti-windup from the measured actuators (issue 13 step 6): ``Autopilot.step_values(t_s, state,
measured)`` and its C twin hold the integrators while the measured thrust or stern plane cannot
follow (PX4's saturation status, ArduPilot's limit flags, from FIN_/THR_Feedback).

Zero case (no feedback: bit for bit the autopilot from before, on both golden missions), the
flag table of ``actuator_limited``, a measured actuator at its limit and one that lags, each
holding the surge and the cascaded depth integrator, only in the direction it cannot follow;
Python against C (double bit for bit, every build's flags exact) with feedback; and what the
feedback changes in Table 7.2 (the figure in the commit that introduced it).
"""

from __future__ import annotations

import hashlib
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "firmware_c" / "tools"))

import gen_vectors  # noqa: E402

from autopilot import Autopilot  # noqa: E402
from autopilot.config import parameters  # noqa: E402
from autopilot.controllers.common import actuator_limited  # noqa: E402
from hil.cbinding import CAutopilot  # noqa: E402
from hil.files import load_autopilot_config  # noqa: E402
from hil.scenario import load_scenario  # noqa: E402

NAN = math.nan
TABLE_7_2 = ROOT / "hil" / "scenarios" / "table_7_2.toml"
#: sha256 of the X_prop K_prop delta_s delta_r columns of the golden vectors as they were
#: before the feedback existed (format ap-vectors 1, commit 9932746): the autopilot's commands
#: over the CAN link without feedback must stay these, bit for bit
PRE_FEEDBACK_COMMANDS = {
    "table_7_2": "05863b56bd31f45c93f3f454349d934dc37f5bf0c65e2a414ce155f24599860f",
    "table_7_2_alternatives": "0deca41825b6dd1cba2e285a7d6fdf22052527bb47d6bfbe7a587c479bdaa8db",
}


def _sha(cmds: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(cmds, dtype="<f8").tobytes()).hexdigest()


_FLOWN: dict = {}


def _fly(name: str, feedback: bool):
    """gen_vectors.fly of set ``name``, once per module: the zero case and the Table 7.2
    comparison below fly the same mission without feedback."""
    if (name, feedback) not in _FLOWN:
        _FLOWN[(name, feedback)] = gen_vectors.fly(gen_vectors.scenario_for(name), feedback)
    return _FLOWN[(name, feedback)]


@pytest.mark.parametrize("name", sorted(PRE_FEEDBACK_COMMANDS))
def test_without_feedback_the_commands_are_those_from_before(name):
    """Zero case: Table 7.2 (and the alternatives) flown over the CAN link with
    ``measured=None`` give the pre-feedback golden commands bit for bit."""
    _, cmds, _ = _fly(name, False)
    assert _sha(cmds) == PRE_FEEDBACK_COMMANDS[name]


def test_none_nan_and_no_argument_are_the_same_tick():
    """None, four NaNs and no argument: the same outputs and telemetry, nothing limited."""
    head, data = gen_vectors.load("table_7_2")
    c_x = head["cols"].index("x")
    aps = [Autopilot(*load_autopilot_config(TABLE_7_2)) for _ in range(3)]
    for row in data[:3000]:
        t, s = float(row[0]), row[c_x:c_x + 12].tolist()
        outs = [aps[0].step_values(t, s), aps[1].step_values(t, s, None),
                aps[2].step_values(t, s, [NAN] * 4)]
        assert outs[0] == outs[1] == outs[2]
        assert aps[0].telemetry == aps[1].telemetry == aps[2].telemetry
        assert not any(aps[2].telemetry.limited.values())


@pytest.mark.parametrize("measured, commanded, want", [
    (5.0, 5.0, (False, False)),  # following, room both ways
    (5.0, 5.9, (False, False)),  # behind by less than the threshold
    (5.0, 6.5, (True, False)),  # behind a command above it: cannot rise
    (5.0, 3.5, (False, True)),  # behind a command below it: cannot fall
    (19.0, 19.0, (True, False)),  # within the threshold of the upper limit
    (18.9, 18.9, (False, False)),
    (-4.0, -4.0, (False, True)),  # within the threshold of the lower limit
    (20.0, 15.0, (True, True)),  # at the limit, far above its command
    (NAN, 5.0, (False, False)),  # no feedback
])
def test_actuator_limited_table(measured, commanded, want):
    assert actuator_limited(measured, commanded, -5.0, 20.0, 1.0) == want


def test_the_thresholds_are_parameters_with_metadata():
    by_name = {p.name: p for p in parameters()}
    fin, thr = by_name["AP_FB_FIN_LAG"], by_name["AP_FB_THR_LAG"]
    assert (fin.key, fin.unit, fin.default, fin.c_field) == (
        "fin_lag_max_deg", "deg", 1.0, "fin_lag_max_rad")
    assert (thr.key, thr.unit, thr.default, thr.c_field) == (
        "thrust_lag_max_n", "N", 1.0, "thrust_lag_max_n")
    assert fin.source.startswith("implementation choice") and thr.source.startswith(
        "implementation choice")


# --- the holds, tick by tick ---------------------------------------------------------------

def _surge_run(measured_of, ticks: int = 20):
    """Ticks at 0.5 m/s held while the ramped reference climbs (the error pushes the thrust
    up); ``measured_of(last command)`` is the feedback. Returns the FL integrator's values."""
    ap = Autopilot(*load_autopilot_config(TABLE_7_2))
    s = [0.0] * 12
    s[6] = 0.5
    last, integ = None, []
    for k in range(ticks):
        m = None if last is None else measured_of(last)
        last = ap.step_values(0.01 * k, s, m)
        integ.append(ap.units["surge"].state.integ_e_u)
    return integ, ap


def test_a_saturated_measured_thrust_holds_the_surge_integrator():
    free, _ = _surge_run(lambda c: None)
    assert free[-1] < free[1] < 0.0  # winding: e_u = u - u_ref < 0
    at_max, ap = _surge_run(lambda c: (20.0, c[1], c[2], c[3]))  # the thruster at its limit
    assert at_max[1:] == [at_max[1]] * (len(at_max) - 1)  # held from the first feedback on
    assert ap.telemetry.limited["x_prop_up"] and not ap.telemetry.saturated["surge"]
    with_room, _ = _surge_run(lambda c: (c[0], c[1], c[2], c[3]))  # following exactly
    assert with_room == free  # bit for bit the run without feedback


def test_a_lagging_measured_thrust_holds_the_surge_integrator():
    free, _ = _surge_run(lambda c: None)
    lagging, ap = _surge_run(lambda c: (c[0] - 2.0, c[1], c[2], c[3]))  # 2 N behind
    assert lagging[1:] == [lagging[1]] * (len(lagging) - 1)
    assert ap.telemetry.limited["x_prop_up"]
    small, _ = _surge_run(lambda c: (c[0] - 0.5, c[1], c[2], c[3]))  # 0.5 N: within 1 N
    assert small == free
    ahead, _ = _surge_run(lambda c: (c[0] + 2.0, c[1], c[2], c[3]))  # above: cannot fall
    assert ahead == free  # the error pushes up: nothing to hold


def _cascade_run(delta_measured_of, ticks: int = 20):
    sc = load_scenario(TABLE_7_2).with_controllers(depth="cascaded_pid")
    cfg = replace(sc.autopilot, depth_cascaded=replace(sc.autopilot.depth_cascaded, K_iz=-0.05))
    ap = Autopilot(cfg, sc.schedule)
    s = [0.0] * 12
    s[2], s[6] = 4.95, 1.54  # 5 cm above the 5 m of the second segment, at cruise
    last, integ = None, []
    for k in range(ticks):
        m = None if last is None else (last[0], last[1], delta_measured_of(last[2]), last[3])
        last = ap.step_values(20.0 + 0.01 * k, s, m)
        integ.append(ap.units["depth"].state.integ_ez)
    return integ, ap


def test_measured_stern_plane_holds_the_cascaded_depth_integrator():
    free, ap = _cascade_run(lambda d: d)
    assert not ap.telemetry.saturated["depth"] and free[-1] > free[0] > 0.0
    fin_max = ap.units["depth"].params.delta_max
    for measured in (lambda d: fin_max, lambda d: -fin_max,  # at a limit (either)
                     lambda d: d + math.radians(2.0), lambda d: d - math.radians(2.0)):  # lag
        held, _ = _cascade_run(measured)
        assert held[1:] == [held[0]] * (len(held) - 1)
    near, _ = _cascade_run(lambda d: d + math.radians(0.5))  # within 1 deg: integrates
    assert near == free


def test_feedback_is_forgotten_on_reset():
    """The first tick after a reset has no previous command: only the limits count."""
    ap = Autopilot(*load_autopilot_config(TABLE_7_2))
    s = [0.0] * 12
    s[6] = 0.5
    ap.step_values(0.0, s)
    ap.step_values(0.01, s, (10.0, 0.0, 0.0, 0.0))
    assert ap.telemetry.limited["x_prop_down"]  # 10 N above a ~8 N command
    ap.reset()
    ap.step_values(0.0, s, (10.0, 0.0, 0.0, 0.0))
    assert not any(ap.telemetry.limited.values())


def test_measured_must_have_four_values():
    ap = Autopilot(*load_autopilot_config(TABLE_7_2))
    with pytest.raises(ValueError):
        ap.step_values(0.0, [0.0] * 12, [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="shape"):
        ap.step(0.0, np.zeros(12), np.zeros(3))


# --- C against Python ----------------------------------------------------------------------

@pytest.fixture(scope="module")
def python_ticks():
    """The first 4000 golden inputs (t, state, measured) and, per tick, the Python Autopilot's
    outputs and limits with that feedback and its outputs without: the same for every C build
    below, so computed once."""
    head, data = gen_vectors.load("table_7_2")
    cols = head["cols"]
    c_x, c_fb = cols.index("x"), cols.index("fb_x_prop")
    sc = gen_vectors.scenario_for("table_7_2")
    py, py_none = Autopilot(sc.autopilot, sc.schedule), Autopilot(sc.autopilot, sc.schedule)
    ticks = []
    for row in data[:4000]:
        t, s, m = float(row[0]), row[c_x:c_x + 12].tolist(), row[c_fb:c_fb + 4].tolist()
        a = py.step_values(t, s, m)
        ticks.append((t, s, m, a, dict(py.telemetry.limited), py_none.step_values(t, s)))
    return sc, ticks


@pytest.mark.parametrize("variant", ["c-double", "c-float", "c-fixed"])
def test_c_step_values_with_feedback(variant, python_ticks):
    """CAutopilot.step_values(t, s, measured) on the golden inputs: c-double gives Python's
    outputs and limits bit for bit, every build the same limits; None is no feedback."""
    sc, ticks = python_ticks
    c = CAutopilot(sc.autopilot, sc.schedule, variant)
    c_none = CAutopilot(sc.autopilot, sc.schedule, variant)
    n_limited = 0
    for t, s, m, a, limited, a0 in ticks:
        b = c.step_values(t, s, m)
        assert c.telemetry.limited == limited
        n_limited += sum(limited.values())
        b0 = c_none.step_values(t, s, None)
        assert not any(c_none.telemetry.limited.values())
        if variant == "c-double":
            assert a == b and a0 == b0
    assert n_limited > 100
    with pytest.raises(ValueError, match="4 values"):
        c.step_values(0.0, [0.0] * 12, [0.0])


# --- what the feedback changes in Table 7.2 ------------------------------------------------

def test_table_7_2_with_feedback_passes_and_moves_little():
    """With the feedback the golden mission records (the plant's actuators at their DBC cycle)
    the Table 7.2 trajectory changes by at most 5 cm in position, 1 cm in depth, 0.02 m/s and
    0.1 deg (figures in the commit), and still passes its acceptance."""
    from hil.summary import build_summary
    from hil.trajectory import Trajectory

    sc = gen_vectors.scenario_for("table_7_2")
    runs = {fb: _fly("table_7_2", fb) for fb in (False, True)}
    d = np.abs(runs[True][2] - runs[False][2]).max(axis=0)
    assert 0.0 < d[0] < 0.05 and d[2] < 0.01 and d[6] < 0.02 and d[4] < math.radians(0.1)
    _, cmds, states = runs[True]
    tr = Trajectory.allocate(len(cmds), 1.0 / sc.autopilot.rate_hz)
    tr.state[:], tr.cmd[:], tr.gamma[:] = states, cmds, cmds
    s = build_summary(tr, sc, "inproc")
    assert s["acceptance"]["passed"], [c for c in s["acceptance"]["checks"] if not c["passed"]]
