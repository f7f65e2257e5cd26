"""Plausibility of the sensed state (issue 14): a value that moved further between two ticks
than the vehicle's physics allow (autopilot.core.PLAUSIBLE_RATE / PLAUSIBLE_TOL) enters the
failsafe with SENSOR_IMPLAUSIBLE, in Python and in every C build alike; sensor noise, the
heading's wrap and restarts do not."""

from __future__ import annotations

import math
import random
from pathlib import Path

import pytest

from autopilot import Autopilot, FailsafeCause, Mode
from autopilot.core import PLAUSIBLE_RATE, PLAUSIBLE_TOL, STATE_NAMES, implausible_state
from hil import cbinding as cb
from hil.files import load_autopilot_config
from protocol.can.dbc import DBC_PATH
from protocol.messages import ApErrorFlags

ROOT = Path(__file__).resolve().parents[1]
TABLE_7_2 = ROOT / "hil" / "scenarios" / "table_7_2.toml"
VARIANTS = ("py", *cb.VARIANTS)
DT = 0.01


@pytest.fixture(scope="module")
def scenario():
    return load_autopilot_config(TABLE_7_2)


def _make(variant, scenario):
    return Autopilot(*scenario) if variant == "py" else cb.CAutopilot(*scenario, variant)


def _state(**kw) -> list[float]:
    s = dict.fromkeys(STATE_NAMES, 0.0) | {"z": 5.0, "u": 1.5}
    s.update(kw)
    return [s[n] for n in STATE_NAMES]


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("name,jump", [("z", 25.0), ("x", 10.0), ("theta", 0.6),
                                       ("phi", -0.6), ("u", 2.5), ("r", 3.0)])
def test_a_jump_beyond_the_physics_fails_safe(scenario, variant, name, jump):
    ap = _make(variant, scenario)
    ap.step_values(0.0, _state())
    before = _state()
    after = _state(**{name: before[STATE_NAMES.index(name)] + jump})
    if name in ("theta", "phi"):  # inside the envelope's pitch limit
        assert abs(after[STATE_NAMES.index(name)]) < math.radians(45.0)
    out = ap.step_values(DT, after)
    assert ap.mode == Mode.FAILSAFE and ap.failsafe_cause == FailsafeCause.SENSOR_IMPLAUSIBLE
    assert tuple(out) == (0.0, 0.0, 0.0, 0.0)
    assert ap.implausible_count == 1 and ap.implausible == name


@pytest.mark.parametrize("variant", VARIANTS)
def test_the_depth_forgery_of_the_red_team_is_caught_on_its_first_tick(scenario, variant):
    """5 m to 80 m (inside FS_DEPTH_MAX) in one tick."""
    ap = _make(variant, scenario)
    for k in range(50):
        ap.step_values(k * DT, _state(z=5.0 + 0.001 * k))
    ap.step_values(50 * DT, _state(z=80.0))
    assert ap.failsafe_cause == FailsafeCause.SENSOR_IMPLAUSIBLE and ap.implausible == "z"


@pytest.mark.parametrize("variant", VARIANTS)
def test_noise_wrap_and_restart_are_plausible(scenario, variant):
    rng = random.Random(14)
    ap = _make(variant, scenario)
    for k in range(300):  # noisy sensors (0.05 m, 0.02 rad, 0.05 m/s, 0.02 rad/s)
        s = _state(z=5.0 + rng.gauss(0, 0.05), theta=rng.gauss(0, 0.02),
                   psi=math.pi - 0.001 if k % 2 else -math.pi + 0.001,  # across the wrap
                   u=1.5 + rng.gauss(0, 0.05), q=rng.gauss(0, 0.02))
        ap.step_values(k * DT, s)
    assert ap.mode == Mode.RUNNING and ap.implausible_count == 0
    ap.step_values(0.0, _state(z=40.0, x=500.0))  # time went back: a restart, no previous
    assert ap.mode == Mode.RUNNING and ap.restarts == 1
    ap.step_values(10.0, _state(z=40.0 + 4.0 * 10.0, x=500.0))  # far, but 10 s later
    assert ap.mode == Mode.RUNNING


def test_the_limits_scale_with_time_and_skip_non_finite_values():
    prev = _state()
    assert implausible_state(prev, _state(z=5.0 + PLAUSIBLE_TOL[2] + 0.9 * 5.0), 1.0) == -1
    assert implausible_state(prev, _state(z=5.0 + PLAUSIBLE_TOL[2] + 1.1 * 5.0), 1.0) == 2
    assert implausible_state(prev, _state(z=math.nan), DT) == -1
    assert implausible_state(prev, _state(z=math.inf), DT) == -1
    assert implausible_state(prev, _state(z=500.0), math.nan) == -1
    assert implausible_state(prev, _state(z=500.0), -1.0) == -1
    assert len(PLAUSIBLE_RATE) == len(PLAUSIBLE_TOL) == 12


def test_the_error_flag_is_the_dbc_s():
    assert ApErrorFlags.SENSOR_IMPLAUSIBLE == 1 << 6
    assert "bit6 SENSOR_IMPLAUSIBLE" in DBC_PATH.read_text()


def test_the_c_tables_are_the_python_ones():
    text = (ROOT / "firmware_c" / "src" / "ap_autopilot.c").read_text()
    for name, values in (("plausible_rate", PLAUSIBLE_RATE), ("plausible_tol", PLAUSIBLE_TOL)):
        block = text.split(f"{name}[AP_N_STATES] = {{", 1)[1].split("};", 1)[0]
        got = [float(v.strip().removeprefix("AP_C(").removesuffix(")"))
               for v in block.replace("\n", " ").split(",") if v.strip()]
        assert got == list(values), name
