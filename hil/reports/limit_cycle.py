"""The Tp = 0.7 s claim of Sec 5.2.2, measured: which depth cascades limit-cycle on the full
model, and whether the fin's rate limit or its +-15 deg saturation makes the cycle.

Owns the limit-cycle table of docs/reproduction.md. Each case flies the depth step 0 -> 5 m of
Table 7.2 (its first two segments, the cascaded PD/P depth law, the other axes as the mission
flies them) for :data:`DURATION_S` on the full 6-DOF plant, and reports the peak-to-peak depth
over the last :data:`WINDOW_S` (a settled loop gives millimetres, a limit cycle decimetres or
more) and the linear closed loop's poles: the full model linearized at the trim, its (z, theta,
u, w, q) rows closed with the cascade's delta_s = K_theta_p (K_pz (z_d - z) - theta) -
K_theta_d q (no saturation, no servo), eigenvalues as in :mod:`hil.reports.eigen`.

The gains: the thesis's own (printed K_theta_p, K_theta_d and K_pz = -0.7) and the project's
Tp = 0.7 s design on the tables' model (K_pz from the pole-ratio rule). The servos: the
vehicle's 40 deg/s, and 20 rad/s (the largest the parameter table allows: the full +-15 deg in
three ticks of 10 ms, ideal at this rate). "fin limit 0.6 rad" widens the +-15 deg saturation
of the plant and of the controller to 0.6 rad (34 deg, the table's largest): the fins reach it
only in the step's first seconds, and a loop that then settles had its cycle from the
+-15 deg saturation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from hil.reports import thesis
from hil.reports.flights import PRINTED_DEPTH_GAINS, autopilot_with_depth_gains
from plant_server import decoupled as dc
from plant_server.model import trim_surge
from plant_server.params import default_params

TABLE_7_2 = Path(__file__).resolve().parents[1] / "scenarios" / "table_7_2.toml"
DURATION_S = 80.0
WINDOW_S = 20.0
IDEAL_RATE_RAD_S = 20.0
WIDE_FIN_RAD = 0.6


@dataclass(frozen=True)
class Case:
    label: str
    gains: str  # "thesis": the printed gains; "project": designed at peak_time_s
    fin_rate_rad_s: float | None  # None: the vehicle's servo
    fin_max_rad: float | None = None  # None: the vehicle's +-15 deg
    peak_time_s: float = thesis.PITCH_TP_S


CASES = (
    Case("thesis's gains, 40 deg/s servo", "thesis", None),
    Case("thesis's gains, ideal-rate servo", "thesis", IDEAL_RATE_RAD_S),
    Case("thesis's gains, ideal-rate servo, fin limit 0.6 rad", "thesis", IDEAL_RATE_RAD_S,
         WIDE_FIN_RAD),
    Case("project's Tp = 0.7 s design, 40 deg/s servo", "project", None),
    Case("project's Tp = 0.7 s design, ideal-rate servo", "project", IDEAL_RATE_RAD_S),
)


def scenario(peak_time_s: float, duration_s: float = DURATION_S):
    """Table 7.2's depth step with the cascade designed at ``peak_time_s``."""
    from hil.scenario import load_scenario

    sc = load_scenario(TABLE_7_2).with_controllers(depth="cascaded_pid")
    spec = replace(sc.autopilot.depth_cascaded, peak_time_s=peak_time_s)
    seg = replace(sc.schedule.segments[1], t1_s=duration_s)
    return replace(sc, autopilot=replace(sc.autopilot, depth_cascaded=spec),
                   duration_s=duration_s,
                   schedule=replace(sc.schedule, segments=(sc.schedule.segments[0], seg)))


def closed_loop_poles(K_theta_p: float, K_theta_d: float, K_pz: float) -> list[complex]:
    """Poles of the full linearized model's (z, theta, u, w, q) closed by the cascade."""
    from hil.reports import eigen

    p = default_params()
    s0 = np.zeros(12)
    s0[6] = thesis.U0
    A, B = dc.linearize_full(s0, trim_surge(thesis.U0, p), p)
    idx = [2, 4, 6, 8, 10]
    k = np.zeros(5)
    k[0], k[1], k[4] = -K_theta_p * K_pz, -K_theta_p, -K_theta_d
    # np.outer: one rounding per entry (a matrix product would go through BLAS)
    return eigen.eigvals(A[np.ix_(idx, idx)] + np.outer(B[idx, 2], k))


def fly(case: Case) -> dict:
    """One case: peak-to-peak depth over the last WINDOW_S, largest fin, the poles."""
    from hil.inproc import run_inproc

    sc = scenario(case.peak_time_s)
    gains: dict[str, float] = dict(PRINTED_DEPTH_GAINS) if case.gains == "thesis" else {}
    if case.fin_max_rad is not None:
        gains["delta_max"] = case.fin_max_rad
    ap, dp = autopilot_with_depth_gains(sc, **gains)
    p = default_params()
    if case.fin_rate_rad_s is not None:
        p = p.replace(fin_rate_max_rad_s=case.fin_rate_rad_s)
    if case.fin_max_rad is not None:
        p = p.replace(fin_max_rad=case.fin_max_rad)
    tr = run_inproc(sc, params=p, autopilot=ap)
    last = int(round(WINDOW_S / tr.dt))
    z = tr.state[-last:, 2]
    return {"label": case.label, "K_theta_p": dp.K_theta_p, "K_theta_d": dp.K_theta_d,
            "K_pz": dp.K_pz, "completed": "error" not in tr.meta,
            "z_peak_to_peak_m": float(np.max(z) - np.min(z)),
            "fin_max_deg": math.degrees(float(np.max(np.abs(tr.gamma[:, 2])))),  # delta_s
            "fin_max_last_deg": math.degrees(float(np.max(np.abs(tr.gamma[-last:, 2])))),
            "poles": closed_loop_poles(dp.K_theta_p, dp.K_theta_d, dp.K_pz)}


def measure() -> list[dict]:
    return [fly(c) for c in CASES]


def render(rows: list[dict]) -> str:
    from hil.reports.eigen import fmt

    out = [f"Sec 5.2.2's Tp = 0.7 s on the full model: Table 7.2's depth step 0 -> 5 m with the "
           f"cascaded PD/P, {DURATION_S:.0f} s; peak to peak of z over the last {WINDOW_S:.0f} s "
           "(`hil/reports/limit_cycle.py`):", "",
           "| case | K_theta_p | K_theta_d | K_pz | linear closed loop (full model) | "
           "z peak to peak (m) | max \\|delta_s\\| (deg) | same, last "
           f"{WINDOW_S:.0f} s |", "|---|---:|---:|---:|---|---:|---:|---:|"]
    for r in rows:
        ptp = f"{r['z_peak_to_peak_m']:.3f}" if r["completed"] else "aborted"
        out.append(f"| {r['label']} | {r['K_theta_p']:.3f} | {r['K_theta_d']:.3f} | "
                   f"{r['K_pz']:.4f} | {fmt(r['poles'])} | {ptp} | {r['fin_max_deg']:.1f} | "
                   f"{r['fin_max_last_deg']:.1f} |")
    return "\n".join(out)
