"""The envelope failsafe (issue 14): maximum depth, maximum pitch and minimum speed while
submerged (after a start-up grace), each a parameter (FS_DEPTH_MAX, FS_PITCH_MAX,
FS_SPEED_MIN, FS_GRACE), each tripping the safe setting with its own cause, in Python and in
every C build alike (autopilot/core.py, firmware_c/src/ap_autopilot.c)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import pytest

from autopilot import Autopilot, FailsafeCause, Mode
from autopilot.config import AutopilotConfig, parameters
from hil import cbinding as cb
from hil.files import load_autopilot_config

ROOT = Path(__file__).resolve().parents[1]
TABLE_7_2 = ROOT / "hil" / "scenarios" / "table_7_2.toml"
VARIANTS = ("py", *cb.VARIANTS)
SAFE = (0.0, 0.0, 0.0, 0.0)


@pytest.fixture(scope="module")
def scenario():
    return load_autopilot_config(TABLE_7_2)


def _make(variant: str, cfg: AutopilotConfig, schedule):
    return Autopilot(cfg, schedule) if variant == "py" else cb.CAutopilot(cfg, schedule, variant)


def _state(z=5.0, theta_deg=2.0, u=1.5) -> list[float]:
    return [0.0, 0.0, z, 0.0, math.radians(theta_deg), 0.0, u, 0.0, 0.0, 0.0, 0.0, 0.0]


def test_the_parameters_are_in_the_table_with_unit_and_range():
    by = {p.name: p for p in parameters()}
    for name, unit in (("FS_DEPTH_MAX", "m"), ("FS_PITCH_MAX", "deg"), ("FS_SPEED_MIN", "m/s"),
                       ("FS_GRACE", "s")):
        p = by[name]
        assert len(name) <= 16 and p.unit == unit and p.min is not None and p.max is not None
        assert p.min <= p.default <= p.max and p.c_field


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("state,t_s,cause", [
    (_state(z=100.5), 0.0, FailsafeCause.DEPTH_LIMIT),
    (_state(z=1000.0), 50.0, FailsafeCause.DEPTH_LIMIT),
    (_state(theta_deg=46.0), 0.0, FailsafeCause.PITCH_LIMIT),
    (_state(theta_deg=-50.0), 0.0, FailsafeCause.PITCH_LIMIT),
    (_state(u=0.1), 30.0, FailsafeCause.SPEED_LOW),       # the grace is over
    (_state(u=0.1), 29.9, FailsafeCause.NONE),            # still in the grace
    (_state(z=0.5, u=0.0), 100.0, FailsafeCause.NONE),    # at the surface: slow is allowed
    (_state(z=99.9, theta_deg=44.9), 0.0, FailsafeCause.NONE),
    (_state(z=math.nan), 0.0, FailsafeCause.NONE),        # non-finite: the controllers' job
    (_state(theta_deg=math.inf), 0.0, FailsafeCause.NONE),
])
def test_each_limit_trips_the_safe_setting_with_its_cause(scenario, variant, state, t_s, cause):
    ap = _make(variant, *scenario)
    # the first tick starts the grace at t = 0; near the tested state where nothing trips
    # (a jump to it would be implausible)
    near = [v if math.isfinite(v) else d for v, d in zip(state, _state(), strict=True)]
    ap.step_values(0.0, near if cause is FailsafeCause.NONE else _state())
    out = ap.step_values(t_s, state) if t_s > 0.0 else ap.step_values(0.01, state)
    if cause is FailsafeCause.NONE:
        assert ap.mode == Mode.RUNNING and ap.failsafe_cause == FailsafeCause.NONE
        assert ap.ticks == 2
    else:
        assert ap.mode == Mode.FAILSAFE and ap.failsafe_cause == cause
        assert tuple(out) == SAFE and ap.ticks == 1  # the tripping tick is not counted
        assert tuple(ap.step_values(t_s + 0.01, _state())) == SAFE  # it stays until cleared
        ap.clear_failsafe()
        assert ap.mode == Mode.INIT and ap.failsafe_cause == FailsafeCause.NONE


@pytest.mark.parametrize("variant", VARIANTS)
def test_the_limits_are_the_parameters(scenario, variant):
    cfg, schedule = scenario
    cfg = replace(cfg, fs_depth_max_m=20.0, fs_pitch_max_deg=10.0, fs_speed_min_m_s=0.0,
                  fs_grace_s=0.0)
    for state, cause in ((_state(z=20.5), FailsafeCause.DEPTH_LIMIT),
                         (_state(theta_deg=11.0), FailsafeCause.PITCH_LIMIT),
                         (_state(u=0.0), FailsafeCause.NONE)):  # FS_SPEED_MIN = 0: off
        ap = _make(variant, cfg, schedule)
        ap.step_values(0.0, state)
        assert ap.failsafe_cause == cause, (state, cause)


def test_a_restart_starts_the_grace_again(scenario):
    for variant in VARIANTS:
        ap = _make(variant, *scenario)
        ap.step_values(100.0, _state())
        ap.step_values(10.0, _state(u=0.1))  # time went back: a restart, the grace anew
        assert ap.mode == Mode.RUNNING and ap.restarts == 1
        ap.step_values(39.9, _state(u=0.1))
        assert ap.mode == Mode.RUNNING
        ap.step_values(40.0, _state(u=0.1))
        assert ap.failsafe_cause == FailsafeCause.SPEED_LOW, variant


def test_python_and_c_agree_tick_by_tick(scenario):
    """One sequence through every limit and back: mode, cause, ticks and outputs equal (to
    the build's precision) in Python and each C build."""
    seq = [(k * 0.5, _state(z=z, theta_deg=th, u=u))
           for k, (z, th, u) in enumerate([(0.0, 0.0, 0.0)] * 4 + [(5.0, 3.0, 1.0)] * 60
                                          + [(5.0, 3.0, 0.2)] * 4)]
    runs = {}
    for variant in VARIANTS:
        ap = _make(variant, *scenario)
        rows = []
        for t, s in seq:
            out = ap.step_values(t, s)
            rows.append((int(ap.mode), int(ap.failsafe_cause), ap.ticks, tuple(out)))
        runs[variant] = rows
    py = runs.pop("py")
    assert py[-1][:2] == (int(Mode.FAILSAFE), int(FailsafeCause.SPEED_LOW))
    for variant, rows in runs.items():
        assert [r[:3] for r in rows] == [r[:3] for r in py], variant
        tol = 1e-12 if variant == "c-double" else 2e-2
        for a, b in zip(rows, py, strict=True):
            assert all(abs(x - y) <= tol * max(1.0, abs(y)) for x, y in zip(a[3], b[3],
                                                                           strict=True))
