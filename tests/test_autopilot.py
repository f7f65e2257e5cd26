"""`autopilot.Autopilot`: the public API, its contracts, and its configuration."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from autopilot import Autopilot, FailsafeCause, Mode
from autopilot.config import ConfigError
from hil.files import load_autopilot_config

ROOT = Path(__file__).resolve().parents[1]
TABLE_7_2 = ROOT / "hil" / "scenarios" / "table_7_2.toml"


@pytest.fixture
def ap():
    return Autopilot.from_toml(TABLE_7_2.read_text(encoding="utf-8"), str(TABLE_7_2))


def test_from_toml_and_step_shapes(ap):
    assert ap.config == load_autopilot_config(TABLE_7_2)[0]
    out = ap.step(0.0, np.zeros(12))
    assert isinstance(out, np.ndarray) and out.shape == (4,)
    assert ap.rate_hz == 100 and ap.mode == Mode.RUNNING
    # at rest: the ramped reference asks for a gentle push forward, nothing else
    p = ap.units["surge"].params
    assert out[0] == pytest.approx((0.25 + p.K_p_u * 0.0025) / p.b_u)
    assert np.all(out[1:] == 0.0)
    with pytest.raises(ValueError, match="shape"):
        ap.step(0.01, np.zeros(11))


def test_the_autopilot_does_not_import_the_plant():
    code = ("import sys, numpy as np\n"
            "from autopilot import Autopilot\n"
            "import hil.processes.autopilot  # the process, its node, faults and recording\n"
            "from hil.files import load_autopilot_config\n"
            f"ap = Autopilot(*load_autopilot_config({str(TABLE_7_2)!r}))\n"
            "ap.step(0.0, np.zeros(12))\n"
            "print([m for m in sys.modules if m.split('.')[0] == 'plant_server'])\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    assert out.stdout.strip() == "[]"


def test_table_7_1_is_the_default(ap):
    assert {k: u.name for k, u in ap.units.items()} == {
        "surge": "surge_fl", "roll": "roll_backstepping", "depth": "depth_switched",
        "heading": "heading_sims"}


def test_non_finite_state_holds_outputs_and_counts(ap):
    s = np.zeros(12)
    s[6] = 1.0
    first = ap.step(0.0, s)
    s[5] = math.nan
    second = ap.step(0.01, s)
    assert second[3] == first[3]  # heading held
    assert ap.nan_count == 1
    assert np.all(np.isfinite(second))


def test_time_going_backwards_resets(ap):
    s = np.zeros(12)
    s[6] = 1.0
    for k in range(10):
        ap.step(k * 0.01, s)
    assert ap.units["surge"].state.integ_e_u != 0.0
    ap.step(0.0, s)
    assert ap.restarts == 1
    # integrator restarted: one step of e_u = u - u_ref = -(ramp step) since the reset
    assert ap.units["surge"].state.integ_e_u == pytest.approx(-0.25 * 0.01 * 0.01)


def test_failsafe_gives_the_safe_setting(ap):
    s = np.zeros(12)
    s[[2, 6]] = [3.0, 1.5]
    assert np.any(ap.step(0.0, s) != 0.0)
    ap.enter_failsafe(FailsafeCause.SENSOR_TIMEOUT)
    assert np.all(ap.step(0.01, s) == 0.0) and ap.mode == Mode.FAILSAFE
    ap.clear_failsafe()
    assert ap.mode == Mode.INIT and ap.failsafe_cause == FailsafeCause.NONE


finite = st.floats(-50, 50, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(st.lists(finite, min_size=12, max_size=12), st.floats(0, 200))
def test_outputs_always_within_limits(state, t):
    ap = Autopilot(*load_autopilot_config(TABLE_7_2))
    state[4] = max(-1.4, min(1.4, state[4]))
    out = ap.step(t, np.array(state))
    lim = ap.model.limits
    assert lim.x_prop_min_n <= out[0] <= lim.x_prop_max_n
    assert abs(out[1]) <= lim.k_prop_max_nm
    assert abs(out[2]) <= lim.fin_max_rad and abs(out[3]) <= lim.fin_max_rad


@pytest.mark.parametrize(("edit", "message"), [
    (("depth = \"switched\"", "depth = \"pid\""), "autopilot.depth: must be one of"),
    (("rate_hz = 100", "rate_hz = 0"), r"autopilot.rate_hz: must be in \[1, 1000\] Hz, got 0"),
    (("lam = 2.0", "lam = \"fast\""), "autopilot.roll_backstepping.lam: must be a number"),
    (("eta = 0.2", "eta = 0.2\nbogus = 1"), "heading_sims\\] unknown key 'bogus'"),
    (("t1_s = 10.0", "t1_s = 9.0"), "starts at 10.0, previous ends at 9.0"),
    (("heading_deg = 60.0", "heading_deg = nan"), "must be finite"),
    (("[autopilot]", "[autopilot]\nfoo = 1"), "\\[autopilot\\] unknown key 'foo'"),
])
def test_broken_scenarios_are_rejected_naming_the_key(tmp_path, edit, message):
    text = TABLE_7_2.read_text()
    assert edit[0] in text
    path = tmp_path / "broken.toml"
    path.write_text(text.replace(edit[0], edit[1], 1))
    with pytest.raises(ConfigError, match=message) as err:
        load_autopilot_config(path)
    assert str(path) in str(err.value)


def test_mode_and_failsafe_cause_are_the_dbc_value_tables():
    """One definition: the autopilot's Mode and FailsafeCause are the protocol's enums (which
    the codec checks against AP_Status's value tables in the DBC)."""
    from autopilot import FailsafeCause, Mode
    from protocol import can_codec as cc
    from protocol import messages

    assert Mode is messages.ApMode is cc.ApMode
    assert FailsafeCause is messages.FailsafeCause is cc.FailsafeCause
