"""`hil.cbinding.CAutopilot`: the API the runners use, the names mirrored between Python
and C, the conversions, and the build cache."""

from __future__ import annotations

import math
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from autopilot import Autopilot, FailsafeCause, Mode
from autopilot.controllers import (
    depth_cascaded,
    depth_switched,
    heading_cascaded,
    heading_sims,
    roll,
    surge,
)
from autopilot.core import Telemetry
from autopilot.reference import Segment
from hil import cbinding as cb
from hil.files import load_autopilot_config

ROOT = Path(__file__).resolve().parents[1]
TABLE_7_2 = ROOT / "hil" / "scenarios" / "table_7_2.toml"
VARIANTS = tuple(cb.VARIANTS)
#: Python unit -> (its Params, State classes, the C struct prefix)
UNITS = {
    "surge_fl": (surge.SurgeFLParams, surge.SurgeFLState, "ap_surge_fl"),
    "surge_p": (surge.SurgePParams, surge.SurgePState, "ap_surge_p"),
    "roll_backstepping": (roll.RollParams, roll.RollState, "ap_roll"),
    "depth_switched": (depth_switched.DepthSwitchedParams, depth_switched.DepthSwitchedState,
                       "ap_depth_switched"),
    "depth_cascaded": (depth_cascaded.DepthCascadedParams, depth_cascaded.DepthCascadedState,
                       "ap_depth_cascaded"),
    "heading_sims": (heading_sims.HeadingSIMSParams, heading_sims.HeadingSIMSState,
                     "ap_heading_sims"),
    "heading_cascaded": (heading_cascaded.HeadingCascadedParams,
                         heading_cascaded.HeadingCascadedState, "ap_heading_cascaded"),
}
IO = {"ap_surge_input_t": surge.SurgeInput, "ap_surge_output_t": surge.SurgeOutput,
      "ap_roll_input_t": roll.RollInput, "ap_roll_output_t": roll.RollOutput,
      "ap_depth_input_t": depth_cascaded.DepthInput,
      "ap_depth_output_t": depth_cascaded.DepthOutput,
      "ap_heading_input_t": heading_cascaded.HeadingInput,
      "ap_heading_output_t": heading_cascaded.HeadingOutput, "ap_segment_t": Segment}


@pytest.fixture(scope="module")
def scenario():
    return load_autopilot_config(TABLE_7_2)


@pytest.fixture(params=VARIANTS)
def cap(request, scenario):
    return cb.CAutopilot(*scenario, variant=request.param)


def _c_fields(ffi, ctype: str) -> list[str]:
    return [name for name, _ in ffi.typeof(ctype).fields]


@pytest.mark.parametrize("unit", list(UNITS))
def test_params_and_state_names_are_mirrored(unit):
    ffi = cb.load("c-double").ffi
    params, state, prefix = UNITS[unit]
    assert [cb.c_field_name(f.name) for f in fields(params)] == _c_fields(
        ffi, f"{prefix}_params_t")
    assert [f.name for f in fields(state)] == _c_fields(ffi, f"{prefix}_state_t")


def test_inputs_outputs_and_models_are_mirrored():
    from autopilot.controllers.models import LateralModel, PitchModel

    ffi = cb.load("c-double").ffi
    for ctype, cls in IO.items():
        assert [f.name for f in fields(cls)] == _c_fields(ffi, ctype), ctype
    assert [cb.c_field_name(f.name) for f in fields(PitchModel)] == _c_fields(
        ffi, "ap_pitch_model_t")
    assert [f.name for f in fields(LateralModel)] == _c_fields(ffi, "ap_lateral_model_t")
    tm = [f.name for f in fields(Telemetry)]
    c_tm = _c_fields(ffi, "ap_telemetry_t")
    flags = ("saturated", "limited")  # Python's dicts, C's bools
    assert [n for n in tm if n not in flags] == [n for n in c_tm
                                                 if not n.startswith(("sat", "limited_"))]
    assert [f"saturated_{k}" for k in ("surge", "roll", "depth", "heading")] == [
        n for n in c_tm if n.startswith("sat")]
    assert [f"limited_{k}" for k in ("x_prop_up", "x_prop_down", "delta_s_up",
                                     "delta_s_down")] == [n for n in c_tm
                                                          if n.startswith("limited_")]


def test_modes_causes_and_selectors_are_the_registry_s_and_the_protocol_s():
    """As compiled (firmware_c/generated/ap_registry.h): every mode and cause of the protocol's
    enums, every controller's selector value, and nothing else under those prefixes."""
    from autopilot import registry

    lib = cb.load("c-fixed").lib
    for m in Mode:
        assert getattr(lib, f"AP_MODE_{m.name}") == m.value
    for c in FailsafeCause:
        assert getattr(lib, f"AP_FAILSAFE_{c.name}") == c.value
    for c in registry.CONTROLLERS:
        assert getattr(lib, c.c_name) == c.c_value
    prefixes = tuple(f"AP_{a.upper()}_" for a in registry.AXES)
    compiled = {n for n in dir(lib) if n.startswith(prefixes) and not n.startswith(
        "AP_DEPTH_MODE_")}
    assert compiled == {c.c_name for c in registry.CONTROLLERS}
    assert {n for n in dir(lib) if n.startswith("AP_MODE_")} == {f"AP_MODE_{m.name}" for m in Mode}
    ffi = cb.load("c-double").ffi  # (in Q16.16 the scalars are int32_t too)
    selectors = [n for n, f in ffi.typeof("ap_params_t").fields if f.type.cname == "int32_t"]
    assert selectors == list(registry.selector_axes()) == ["surge", "depth", "heading"]
    units = [n for n, _ in ffi.typeof("ap_params_t").fields if n.endswith(
        tuple(c.c_field for c in registry.CONTROLLERS))]
    assert units == [c.c_field for c in registry.CONTROLLERS]


def test_the_struct_layouts_match_the_compiler():
    for v in VARIANTS:
        mod = cb.load(v)
        assert mod.ffi.sizeof("ap_params_t") == mod.lib.ap_host_sizeof_params()
        assert mod.ffi.sizeof("ap_state_t") == mod.lib.ap_host_sizeof_state()
        assert mod.ffi.string(mod.lib.ap_host_scalar_name()).decode() == v[2:]


def test_it_duck_types_the_python_autopilot(cap, scenario):
    py = Autopilot(*scenario)
    assert cap.rate_hz == py.rate_hz == 100 and cap.dt == py.dt
    assert cap.mode == Mode.INIT and cap.ticks == 0 and cap.restarts == 0
    assert cap.model == py.model and set(cap.units) == set(py.units)
    assert {k: u.params for k, u in cap.units.items()} == {k: u.params for k, u in py.units.items()}
    out = cap.step(0.0, np.zeros(12))
    assert isinstance(out, np.ndarray) and out.shape == (4,)
    assert cap.mode == Mode.RUNNING and cap.ticks == 1
    assert out[0] == pytest.approx(py.step(0.0, np.zeros(12))[0], abs=0.01)
    assert np.all(out[1:] == 0.0)
    tm = cap.telemetry
    assert isinstance(tm, Telemetry) and tm.gamma == tuple(out)
    assert set(tm.saturated) == {"surge", "roll", "depth", "heading"}
    assert tm.segment == 0 and tm.u_ref == pytest.approx(0.0025, abs=1e-4)
    with pytest.raises(ValueError, match="shape"):
        cap.step(0.01, np.zeros(11))
    with pytest.raises(ValueError, match="12 values"):
        cap.step_values(0.01, [0.0] * 13)


def test_failsafe_restart_and_reset_as_python(cap, scenario):
    py = Autopilot(*scenario)
    s = [0.0] * 12
    s[2], s[6] = 3.0, 1.5
    for ap in (cap, py):
        assert any(v != 0.0 for v in ap.step_values(0.0, s))
        ap.enter_failsafe(FailsafeCause.SENSOR_TIMEOUT)
        assert ap.step_values(0.01, s) == (0.0, 0.0, 0.0, 0.0)
        assert ap.mode == Mode.FAILSAFE and ap.failsafe_cause == FailsafeCause.SENSOR_TIMEOUT
        assert ap.telemetry.gamma == (0.0, 0.0, 0.0, 0.0)
        ap.clear_failsafe()
        assert ap.mode == Mode.INIT and ap.failsafe_cause == FailsafeCause.NONE
        for k in range(5):
            ap.step_values(k * 0.01, s)
        ap.step_values(0.0, s)  # time went backwards: the plant restarted
        assert ap.restarts == 1
        ap.reset()
        assert ap.mode == Mode.INIT
    assert cap.ticks == py.ticks


def test_nonfinite_state_is_counted_as_python(cap, scenario):
    py = Autopilot(*scenario)
    s = [0.0] * 12
    s[6] = 1.0
    bad = list(s)
    bad[5] = math.nan  # psi: heading only
    bad2 = list(s)
    bad2[6] = math.inf  # u: surge and depth
    for ap in (cap, py):
        first = ap.step_values(0.0, s)
        second = ap.step_values(0.01, bad)
        assert second[3] == first[3] and all(map(math.isfinite, second))
        ap.step_values(0.02, bad2)
    assert cap.nan_count == py.nan_count == 3


def test_bad_arguments_are_refused(scenario):
    with pytest.raises(ValueError, match="variant"):
        cb.CAutopilot(*scenario, variant="c-int8")
    with pytest.raises(ValueError, match="variant"):
        cb.load("python")
    cfg, schedule = scenario
    from dataclasses import replace

    from autopilot.reference import Schedule

    many = Schedule(tuple(Segment(float(i), float(i + 1), 1.0, 1.0, 0.0) for i in range(17)))
    with pytest.raises(ValueError, match="16"):
        cb.CAutopilot(cfg, many, "c-double")
    from autopilot.config import ConfigError

    with pytest.raises(ConfigError, match=r"surge_p.K_P_u: must be in \[1, 1000\]"):
        replace(cfg, surge_p=replace(cfg.surge_p, K_P_u=40000.0))  # the table refuses it
    conv = cb.Converter("c-fixed", cb.load("c-fixed").lib)
    with pytest.raises(ValueError, match="Q16.16"):
        conv(40000.0, "K_P_u")
    assert conv(1000.0) == 1000 * 65536  # every table value fits (test_params_table.py)


def _py_fixed(x: float) -> int:
    """The documented conversion to Q16.16 (ap_host_from_double), written again in Python."""
    if not math.isfinite(x):
        return -2**31
    v = x * 65536.0
    if v >= 2**31 - 1:
        return 2**31 - 1
    if v <= -(2**31 - 1):
        return -(2**31 - 1)
    return int(v + 0.5) if v >= 0 else -int(-v + 0.5)


@settings(max_examples=300, deadline=None)
@given(st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                 st.floats(-40000, 40000), st.integers(-2**31, 2**31).map(lambda i: i / 65536),
                 st.integers(-2**32, 2**32).map(lambda i: (i + 0.5) / 65536)))
def test_conversion_to_fixed_is_the_documented_rule(x):
    lib = cb.load("c-fixed").lib
    assert lib.ap_host_from_double(x) == _py_fixed(x)
    if math.isfinite(x) and abs(x) < 32767:
        assert abs(lib.ap_host_to_double(lib.ap_host_from_double(x)) - x) <= 2**-17


def test_the_build_is_cached_by_content(tmp_path):
    mod = cb.load("c-fixed")
    digest = cb.content_hash("c-fixed")
    target = cb.BUILD_DIR / f"c-fixed-{digest}"
    assert target.is_dir() and list(target.glob("*.so"))
    assert Path(mod.__file__).parent == target
    assert cb.load("c-fixed") is mod
    assert digest != cb.content_hash("c-float")
