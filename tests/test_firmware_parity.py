"""The C autopilot against its Python mirror (STYLE.md habit 8).

* golden vectors (tests/vectors/, recorded from the Python mirror over the Table 7.2 mission
  and the alternatives, with the actuator feedback) replayed open loop through every C
  variant: outputs, fins and telemetry within firmware_c/tests/ap_tolerances.h, discrete
  telemetry (segment, depth mode, the measured-actuator limits) exact;
* the double build is bit-identical to the Python mirror on the same machine (both replay the
  stored inputs; both call this machine's libm for sin, cos and tanh);
* the vectors are current: regenerated in process they give the same bytes, and the Python
  Autopilot fed the stored inputs gives the stored outputs. No LAPACK or BLAS enters them, so
  this holds under every OpenBLAS kernel; the plant and controllers call libm at run time, so
  it holds where libm gives the results of the machine that wrote them (docs/numerics.md);
* closed loop: Table 7.2 (and the three alternatives together) flown in process with each C
  variant passes the same acceptance as Python; c-double gives Python's trajectory bit for bit.
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "firmware_c" / "tools"))

import fixed_bounds  # noqa: E402
import fwbuild  # noqa: E402
import gen_vectors  # noqa: E402

from hil import cbinding as cb  # noqa: E402
from hil import generated  # noqa: E402
from hil.cbinding import CAutopilot  # noqa: E402
from hil.inproc import run_inproc  # noqa: E402
from hil.summary import build_summary  # noqa: E402

#: one xdist worker for the module: its fixtures (replays, python_replays, stale_vectors,
#: python_runs) are computed once, not once per worker that runs one of their tests
pytestmark = pytest.mark.xdist_group("firmware-parity")
VARIANTS = ("c-double", "c-float", "c-fixed")
SETS = tuple(gen_vectors.SETS)
OUTPUTS = {"x_prop": "X_PROP", "k_prop": "K_PROP", "delta_s": "DELTA_S", "delta_r": "DELTA_R"}
TELEMETRY = {"u_ref": "U_REF", "u_ref_dot": "U_REF_DOT", "depth_ref": "DEPTH_REF",
             "psi_ref": "PSI_REF", "theta_d": "THETA_D", "sigma": "SIGMA"}
#: tm index of ap_host_telemetry for each telemetry column
TM_INDEX = {"u_ref": 1, "u_ref_dot": 2, "depth_ref": 3, "psi_ref": 4, "theta_d": 6, "sigma": 8}
N_TM = len(cb.TELEMETRY_FIELDS)
LIMITS = ("lim_x_prop_up", "lim_x_prop_down", "lim_delta_s_up", "lim_delta_s_down")


@pytest.fixture(scope="module")
def vectors():
    return {name: gen_vectors.load(name) for name in SETS}


def replay(variant: str, name: str, data: np.ndarray) -> dict[str, np.ndarray]:
    """Every recorded tick through a fresh CAutopilot; its outputs, fins and telemetry."""
    sc = gen_vectors.scenario_for(name)
    ap = CAutopilot(sc.autopilot, sc.schedule, variant)
    ffi, lib = ap.ffi, ap.lib
    cols = gen_vectors.COLUMNS
    c_t, c_x, c_fb = cols.index("t_s"), cols.index("x"), cols.index("fb_x_prop")
    n = len(data)
    out = np.empty((n, 8))
    tm = np.empty((n, N_TM))
    st, o, t = ffi.new("double[12]"), ffi.new("double[8]"), ffi.new(f"double[{N_TM}]")
    fb = ffi.new("double[4]")
    for k in range(n):
        st[0:12] = data[k, c_x:c_x + 12].tolist()
        fb[0:4] = data[k, c_fb:c_fb + 4].tolist()
        lib.ap_host_step(ap.params, ap.state, float(data[k, c_t]), st, fb, o)
        lib.ap_host_telemetry(ap.state, t)
        out[k] = ffi.unpack(o, 8)
        tm[k] = ffi.unpack(t, N_TM)
    assert ap.nan_count == 0 and ap.ticks == n and ap.restarts == 0
    return {"out": out, "tm": tm}


@pytest.fixture(scope="module")
def replays(vectors):
    return {(v, name): replay(v, name, vectors[name][1]) for v in VARIANTS for name in SETS}


@pytest.mark.parametrize("name", SETS)
@pytest.mark.parametrize("variant", VARIANTS)
def test_outputs_and_telemetry_within_tolerance(variant, name, vectors, replays):
    head, data = vectors[name]
    r = replays[(variant, name)]
    cols = head["cols"]
    worst = {}
    for j, (col, key) in enumerate(OUTPUTS.items()):
        err = np.abs(r["out"][:, j] - data[:, cols.index(col)])
        worst[col] = float(err.max())
        assert err.max() <= fwbuild.tolerance(variant, key), (col, int(err.argmax()))
    for col, key in TELEMETRY.items():
        err = np.abs(r["tm"][:, TM_INDEX[col]] - data[:, cols.index(col)])
        worst[col] = float(err.max())
        assert err.max() <= fwbuild.tolerance(variant, key), (col, int(err.argmax()))
    print(variant, name, {k: f"{v:.3g}" for k, v in worst.items()})


@pytest.mark.parametrize("name", SETS)
@pytest.mark.parametrize("variant", VARIANTS)
def test_discrete_telemetry_and_fins(variant, name, vectors, replays):
    head, data = vectors[name]
    r = replays[(variant, name)]
    flags = gen_vectors.unpack_flags(data[:, head["cols"].index("flags")])
    tm = r["tm"]
    assert np.array_equal(tm[:, 5], flags["segment"])
    assert np.array_equal(tm[:, 7], flags["depth_mode"])
    for name in LIMITS:  # the integrators' holds from the feedback: exact in every build
        j = cb.TELEMETRY_FIELDS.index(name)
        assert np.array_equal(tm[:, j], flags[name]), name
    assert sum(int(flags[name].sum()) for name in LIMITS) > 100  # the path is exercised
    # the mixer: upper = lower = delta_r, port = stbd = delta_s, exactly
    out = r["out"]
    assert np.array_equal(out[:, 4], out[:, 3]) and np.array_equal(out[:, 5], out[:, 3])
    assert np.array_equal(out[:, 6], out[:, 2]) and np.array_equal(out[:, 7], out[:, 2])
    # saturation flags: equal, except (not in double) where Python's output sits at its limit
    # within the tolerance, where the build's rounding decides the side
    limits = {"sat_roll": (1, 2.0, "K_PROP"), "sat_depth": (2, 0.2617993877991494, "DELTA_S"),
              "sat_heading": (3, 0.2617993877991494, "DELTA_R")}
    for flag, (j, limit, key) in limits.items():
        differ = tm[:, 9 + j] != flags[flag]
        if variant == "c-double":
            assert not differ.any(), flag
        else:
            py = data[differ, head["cols"].index(list(OUTPUTS)[j])]
            assert np.all(np.abs(np.abs(py) - limit) <= fwbuild.tolerance(variant, key)), flag
    differ = tm[:, 9] != flags["sat_surge"]
    py = data[differ, head["cols"].index("x_prop")]
    assert variant != "c-double" or not differ.any()
    assert np.all(np.minimum(np.abs(py - 20.0), np.abs(py + 5.0))
                  <= fwbuild.tolerance(variant, "X_PROP"))


@pytest.mark.parametrize("name", SETS)
def test_fixed_error_within_the_derived_bound_at_every_tick(name, vectors, replays):
    """The running-error analysis of firmware_c/tools/fixed_bounds.py holds tick by tick."""
    head, data = vectors[name]
    r = replays[("c-fixed", name)]
    bounds = fixed_bounds.tick_bounds(name)
    for j, (col, key) in enumerate(OUTPUTS.items()):
        err = np.abs(r["out"][:, j] - data[:, head["cols"].index(col)])
        over = err > bounds[key] * (1 + 1e-9)
        assert not over.any(), (col, np.flatnonzero(over)[:5], err[over][:5])
        print(name, col, f"measured max {err.max():.3g}, bound max {bounds[key].max():.3g}, "
              f"mean use of the bound {np.mean(err / bounds[key]):.2f}")
    for col, key in TELEMETRY.items():
        err = np.abs(r["tm"][:, TM_INDEX[col]] - data[:, head["cols"].index(col)])
        assert np.all(err <= bounds[key] * (1 + 1e-9)), col


def test_fixed_tolerances_are_the_derived_bounds():
    """ap_tolerances.h's AP_FIXED_* are the analysis' bounds rounded up (not loosened)."""
    derived = fixed_bounds.derived_bounds()
    stated = fwbuild.tolerances()["FIXED"]
    assert set(stated) == set(derived)
    for k, b in derived.items():
        assert b <= stated[k] <= 1.1 * b, (k, b, stated[k])


@pytest.fixture(scope="module")
def python_replays(vectors):
    """The stored inputs through a fresh Python Autopilot on this machine."""
    out = {}
    for name, (head, data) in vectors.items():
        c_x, c_fb = head["cols"].index("x"), head["cols"].index("fb_x_prop")
        seen = [(float(row[0]), row[c_x:c_x + 12].tolist(), row[c_fb:c_fb + 4].tolist())
                for row in data]
        out[name] = gen_vectors.replay(gen_vectors.scenario_for(name), seen)
    return out


@pytest.mark.parametrize("name", SETS)
def test_double_build_is_bit_identical_to_python(name, vectors, replays, python_replays):
    """C double and the Python mirror, fed the same inputs on the same machine."""
    head, _ = vectors[name]
    py = python_replays[name]
    r = replays[("c-double", name)]
    c_out = head["cols"].index("x_prop")
    assert np.array_equal(r["out"][:, :4], py[:, c_out:c_out + 4])
    for col in TELEMETRY:
        assert np.array_equal(r["tm"][:, TM_INDEX[col]], py[:, head["cols"].index(col)]), col


def test_the_fixed_build_is_not_the_double_build(replays, vectors):
    """Negative control: the tolerances are tight enough to see the fixed build's error."""
    head, data = vectors["table_7_2"]
    out = replays[("c-fixed", "table_7_2")]["out"]
    err = np.abs(out[:, 0] - data[:, head["cols"].index("x_prop")]).max()
    assert err > fwbuild.tolerance("c-float", "X_PROP")
    assert err > 100 * fwbuild.tolerance("c-double", "X_PROP")


@pytest.fixture(scope="module")
def stale_vectors():
    return generated.stale_files(["vectors"])


@pytest.mark.parametrize("name", SETS)
def test_vectors_are_current(name, stale_vectors):
    """Regenerated in process (the plant, the Python controllers), byte for byte, by the
    comparison of `make check-generated`; run `.venv/bin/python firmware_c/tools/gen_vectors.py`
    after changing either."""
    mine = [s for s in stale_vectors if Path(s.path).stem == name]
    assert not mine, "\n".join(line for s in mine for line in s.report())
    assert (gen_vectors.VECTORS_DIR / f"{name}.txt").exists()


@pytest.mark.parametrize("name", SETS)
def test_vectors_are_the_python_mirrors_outputs(name, vectors, python_replays):
    """A fresh Python Autopilot fed the stored inputs (``python_replays``: every tick's
    step_values on the stored t, states and feedback) gives the stored outputs, telemetry and
    flags, every tick bit for bit."""
    head, data = vectors[name]
    cols = head["cols"]
    c_out = cols.index("x_prop")
    py = python_replays[name]
    differ = np.flatnonzero(np.any(py[:, c_out:c_out + 4] != data[:, c_out:c_out + 4], axis=1))
    assert differ.size == 0, ("outputs differ from tick", differ[:5])
    assert np.array_equal(py, data)  # telemetry and flags too
    assert head["nrows"] == len(data) and len(cols) == len(gen_vectors.COLUMNS)
    assert len(data) * len(cols) * 8 < 5_000_000  # a few MB per set at most (4.0 MB with feedback)


def _mission(choices: dict[str, str]):
    sc = gen_vectors.scenario_for("table_7_2")
    return sc.with_controllers(**choices) if choices else sc


@pytest.fixture(scope="module")
def python_runs():
    return {alt: build_summary(run_inproc(_mission(c)), _mission(c), "inproc")
            for alt, c in (("t71", {}), ("alt", gen_vectors.ALTERNATIVES))}


@pytest.mark.parametrize("alt", ["t71", "alt"])
@pytest.mark.parametrize("variant", VARIANTS)
def test_closed_loop_mission_passes_the_acceptance(variant, alt, python_runs):
    choices = {} if alt == "t71" else gen_vectors.ALTERNATIVES
    sc = _mission(choices)
    tr = run_inproc(sc, controllers=variant)
    s = build_summary(tr, sc, "inproc")
    assert s["implementation"] == variant and s["nan_count"] == 0
    assert s["acceptance"]["passed"], [c for c in s["acceptance"]["checks"] if not c["passed"]]
    py = python_runs[alt]
    assert py["acceptance"]["passed"]
    if variant == "c-double":  # the same trajectory, bit for bit
        assert s["trajectory_sha256"] == py["trajectory_sha256"]
    else:  # close to Python's at the end of every segment
        for a, b in zip(s["segments"], py["segments"], strict=True):
            assert abs(a["depth_error_end_m"] - b["depth_error_end_m"]) < 5e-3
            assert abs(a["heading_error_end_deg"] - b["heading_error_end_deg"]) < 0.05
            assert abs(a["surge_error_end_m_s"] - b["surge_error_end_m_s"]) < 2e-3


def test_closed_loop_with_a_shorter_scenario_uses_its_schedule():
    """The binding hands the scenario's own schedule to C (not the generated Table 7.2)."""
    sc = gen_vectors.scenario_for("table_7_2")
    segs = sc.schedule.segments[:2]
    sc = replace(sc, duration_s=40.0, schedule=replace(sc.schedule, segments=segs))
    tr = run_inproc(sc, controllers="c-fixed")
    assert tr.n == 4000 and abs(tr.state[-1, 2] - 5.0) < 0.05
