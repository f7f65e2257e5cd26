"""autopilot/design.py and hil/reports/compare.step_metrics against python-control (issue 12,
"hand-written where a library does it"): Ackermann pole placement (``control.acker``,
``control.place``), the pitch PD placement of Sec. 5.2.2, and the step metrics (%OS, peak
time, 2 % settling time) against ``control.step_info`` (MATLAB's definitions). The
quaternion/Euler oracle (scipy Rotation) is tests/test_protocol_geometry.py, the E2E CRC
(crccheck) tests/test_arxml_e2e.py, the tlog (pymavlink's reader) tests/test_capture_tools.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot import design
from autopilot.vehicle_model import load_design_model
from hil.reports.compare import step_metrics


@pytest.fixture(scope="module")
def control():
    """python-control, imported by the tests that use it (its import costs ~4 s of CPU, which
    pytest's collection would otherwise pay in every xdist worker and in the serial pass)."""
    return pytest.importorskip("control", reason="pip install -e '.[dev]' (python-control)")


@pytest.fixture(scope="module")
def model():
    return load_design_model("tables", 1.54)


@pytest.mark.parametrize("poles", [(-1.0, -1.5), (-0.4, -2.0), (-0.8, -0.9)])
def test_sims_placement_equals_acker_and_place(model, poles, control):
    A, B = model.lateral_AB()
    A, B = np.array(A), np.array(B).reshape(3, 1)
    wanted = [0.0, *poles]
    K = design.sims_design(A, B, poles).K
    np.testing.assert_allclose(K, np.asarray(control.acker(A, B, wanted)).ravel(),
                               rtol=1e-9, atol=1e-12)
    K_place = np.asarray(control.place(A, B, wanted)).ravel()
    np.testing.assert_allclose(K, K_place, rtol=1e-6, atol=1e-9)


def test_ackermann_complex_pair_equals_acker(model, control):
    A, B = model.lateral_AB()
    A, B = np.array(A), np.array(B).reshape(3, 1)
    p = design.second_order_poles(0.7, 0.9)
    poles = [p, p.conjugate(), -1.2]
    K = design.ackermann(A, B, poles)
    np.testing.assert_allclose(K, np.asarray(control.acker(A, B, poles)).ravel(), rtol=1e-9)
    np.testing.assert_allclose(sorted(np.linalg.eigvals(A - B @ K[None, :]).real),
                               sorted(q.real for q in poles), atol=1e-9)


def test_pitch_pd_placement_equals_acker(model, control):
    pl = model.pitch_linear
    g = design.pitch_pd_from_specs(pl.A32, pl.A33, pl.B3, 5.0, 3.0)
    A = np.array([[0.0, 1.0], [pl.A32, pl.A33]])  # x = [theta, q]
    B = np.array([[0.0], [pl.B3]])
    p = design.second_order_poles(g.zeta, g.omega_n)
    K = np.asarray(control.acker(A, B, [p, p.conjugate()])).ravel()
    # delta_s = K_p (theta_d - theta) - K_d q: state feedback u = -K x with K = [K_p, K_d]
    assert K[0] == pytest.approx(g.K_theta_p, rel=1e-9)
    assert K[1] == pytest.approx(g.K_theta_d, rel=1e-9)


@pytest.mark.parametrize("os_percent,tp_s", [(5.0, 3.0), (20.0, 1.5), (1.0, 8.0)])
def test_overshoot_and_peak_time_formulas_against_step_info(os_percent, tp_s, control):
    zeta = design.zeta_from_overshoot(os_percent)
    wn = design.omega_n_from_peak_time(tp_s, zeta)
    sys2 = control.tf([wn * wn], [1.0, 2.0 * zeta * wn, wn * wn])
    t = np.linspace(0.0, 12.0 * tp_s, 20001)
    info = control.step_info(sys2, T=t)
    assert info["Overshoot"] == pytest.approx(os_percent, rel=1e-4)
    assert info["PeakTime"] == pytest.approx(tp_s, abs=2 * (t[1] - t[0]))


@pytest.mark.parametrize("zeta,wn,y0,ref", [(0.6901, 1.2, 0.0, 10.0), (0.3, 0.8, 5.0, -5.0),
                                            (1.2, 0.9, 0.0, 1.0)])
def test_compare_step_metrics_against_step_info(zeta, wn, y0, ref, control):
    sys2 = control.tf([wn * wn], [1.0, 2.0 * zeta * wn, wn * wn])
    t = np.linspace(0.0, 60.0, 12001)
    _, y = control.step_response(sys2, T=t)
    y = y0 + (ref - y0) * np.asarray(y)
    ours = step_metrics(t, y, y0, ref)
    # step_info measures from 0 to yfinal: the response normalised to a unit step
    info = control.step_info((y - y0) / (ref - y0), T=t, yfinal=1.0,
                             SettlingTimeThreshold=0.02)
    assert ours["overshoot_percent"] == pytest.approx(info["Overshoot"], abs=1e-6)
    assert ours["settling_time_s"] == pytest.approx(info["SettlingTime"], abs=2 * (t[1] - t[0]))
    assert math.isfinite(ours["iae"]) and ours["iae"] > 0
