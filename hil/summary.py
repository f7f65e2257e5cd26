"""Run summary: the per-segment table of Table 7.2, the acceptance checks, summary.json/.md.

Per segment [t0, t1): errors at t1 (the state at t1, against the segment's references),
and ``depth_overshoot_m``: after a depth step, how far the vehicle went past the new depth
(in the step's direction); in a segment without a depth step, the largest |depth error|.
What it needs of the whole run it asks the trajectory (``state_row``, ``depth_excursion``,
``abs_max``, ``all_finite``, ``sha256``): a long run collected in chunks answers from figures
gathered on the way (:mod:`hil.orchestration.streamed`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from hil.lossreport import loss_summary
from hil.scenario import Scenario
from hil.trajectory import Trajectory
from plant_server.params import default_params

#: functions (summary, trajectory) -> None run last by :func:`build_summary`, each adding its
#: block (hil.pil adds ``target`` to a processor-in-the-loop run)
SUMMARY_HOOKS: list[Callable[[dict[str, Any], Trajectory], None]] = [loss_summary]


def _wrap_deg(a: float) -> float:
    return (a + 180.0) % 360.0 - 180.0


def segment_table(tr: Trajectory, scenario: Scenario) -> list[dict[str, float]]:
    rows = []
    segs = scenario.schedule.segments
    dt = tr.dt
    for i, s in enumerate(segs):
        k0 = int(round(s.t0_s / dt))
        k1 = int(round(min(s.t1_s, scenario.duration_s) / dt))
        if k1 > tr.n or k0 >= k1:
            break
        x = tr.state_row(k1)
        prev_depth = segs[i - 1].depth_m if i > 0 else float(tr.state_row(0)[2])
        step = s.depth_m - prev_depth
        over = tr.depth_excursion(k0, k1, s.depth_m, step)
        rows.append({
            "t0": s.t0_s, "t1": s.t1_s, "depth_ref_m": s.depth_m,
            "heading_ref_deg": math.degrees(s.heading_rad),
            "depth_error_end_m": float(x[2] - s.depth_m),
            "heading_error_end_deg": _wrap_deg(math.degrees(x[5] - s.heading_rad)),
            "roll_abs_end_deg": abs(math.degrees(x[3])),
            "surge_error_end_m_s": float(x[6] - s.u_m_s),
            "depth_overshoot_m": over,
        })
    return rows


def acceptance(tr: Trajectory, scenario: Scenario, rows: list[dict]) -> dict[str, Any]:
    acc = scenario.acceptance
    fin_max_deg = math.degrees(default_params().fin_max_rad)
    checks = []

    def check(name: str, value: float, limit: float) -> None:
        ok = bool(math.isfinite(value) and abs(value) <= limit)
        # the names say |x|: the value is the magnitude (the signed errors: "segments")
        checks.append({"name": name, "value": float(abs(value)), "limit": float(limit),
                       "passed": ok})

    n_segments = len(scenario.schedule.segments)
    for i, r in enumerate(rows):
        tag = f"segment {i + 1} ({r['t0']:g}-{r['t1']:g} s)"
        check(f"{tag}: |depth error| at end (m)", r["depth_error_end_m"], acc.depth_error_end_m)
        check(f"{tag}: |heading error| at end (deg)", r["heading_error_end_deg"],
              acc.heading_error_end_deg)
        check(f"{tag}: |roll| at end (deg)", r["roll_abs_end_deg"], acc.roll_end_deg)
        if i >= acc.surge_from_segment:
            check(f"{tag}: |u - u_ref| at end (m/s)", r["surge_error_end_m_s"],
                  acc.surge_error_end_m_s)
    fins = (float(np.max([tr.abs_max("cmd_fins"), tr.abs_max("gamma_fins")])) if tr.n
            else 0.0)
    check("max |fin| commanded and delivered (deg)", math.degrees(fins), fin_max_deg + 1e-6)
    check("max |roll| throughout (deg)", math.degrees(tr.abs_max("roll")), acc.roll_max_deg)
    finite = tr.all_finite()
    checks.append({"name": "every value finite", "value": float(finite), "limit": 1.0,
                   "passed": finite})
    complete = len(rows) == n_segments and "error" not in tr.meta
    checks.append({"name": "mission completed", "value": float(len(rows)),
                   "limit": float(n_segments), "passed": complete})
    return {"passed": all(c["passed"] for c in checks), "checks": checks}


def build_summary(tr: Trajectory, scenario: Scenario, transport: str,
                  extra: dict[str, Any] | None = None) -> dict[str, Any]:
    rows = segment_table(tr, scenario)
    sim_time = tr.n * tr.dt
    wall = float(tr.meta.get("wall_time_s", float("nan")))
    out: dict[str, Any] = {
        "scenario": scenario.name,
        "scenario_path": scenario.path,
        "transport": transport,
        "controllers": scenario.controller_names(),
        "implementation": tr.meta.get("controllers", "py"),
        "design_model": scenario.autopilot.design_model,
        "sim_time_s": sim_time,
        "wall_time_s": wall,
        "real_time_factor": sim_time / wall if wall > 0 else None,
        "control_rate_hz": scenario.autopilot.rate_hz,
        "fin_max_abs_deg": math.degrees(tr.abs_max("cmd_fins")) if tr.n else 0.0,
        "roll_max_abs_deg": math.degrees(tr.abs_max("roll")),
        "nan_count": int(tr.meta.get("nan_count", 0)),
        "trajectory_sha256": tr.sha256(),
        "segments": rows,
        "acceptance": acceptance(tr, scenario, rows),
    }
    if "error" in tr.meta:
        out["error"] = tr.meta["error"]
    if extra:
        out.update(extra)
    for hook in SUMMARY_HOOKS:
        hook(out, tr)
    return out


def target_line(t: dict[str, Any]) -> str:
    """The ``target`` block of a PIL run (hil/pil/stats.py) in one line: machine, variant,
    image sha256, instructions per ap_step mean / p99 / max against the budget, and the time
    per step at the clock for the CPI range."""
    per, us = t["instructions_per_step"], t["time_per_step_us"]
    cpi_lo, cpi_hi = t["cpi_range"]
    budget = t.get("instruction_budget_max")
    verdict = (f"budget {budget}: {'within' if t.get('within_budget') else 'OVER'}"
               if budget is not None else "no budget")
    return (f"target {t['machine']} ({t.get('cpu', 'Cortex-M4')}), {t['variant']} image "
            f"sha256 {t['image_sha256'][:16]}...: instructions per ap_step mean "
            f"{per['mean']:.0f} / p99 {per['p99']:.0f} / max {per['max']} over {t['steps']} "
            f"steps ({verdict}); at {t['clock_hz'] / 1e6:g} MHz, CPI {cpi_lo:g}-{cpi_hi:g}: "
            f"mean {us['mean'][0]:.1f}-{us['mean'][1]:.1f} us, "
            f"max {us['max'][0]:.1f}-{us['max'][1]:.1f} us")


def summary_markdown(s: dict[str, Any]) -> str:
    acc = s["acceptance"]
    lines = [
        f"# Run `{s['scenario']}` over `{s['transport']}`",
        "",
        f"Controllers: {', '.join(f'{k} = {v}' for k, v in s['controllers'].items())} "
        f"({s['implementation']}, design model `{s['design_model']}`)  ",
        f"Sim {s['sim_time_s']:.1f} s in {s['wall_time_s']:.2f} s wall "
        f"(real-time factor {s['real_time_factor'] or float('nan'):.0f}x) at "
        f"{s['control_rate_hz']:g} Hz. Max |fin| {s['fin_max_abs_deg']:.2f} deg, "
        f"max |roll| {s['roll_max_abs_deg']:.2f} deg.  ",
        f"Acceptance: **{'PASSED' if acc['passed'] else 'FAILED'}**  ",
        f"Trajectory sha256 `{s['trajectory_sha256']}`",
        "",
        "| segment | depth ref (m) | heading ref (deg) | depth err (m) | heading err (deg) | "
        "\\|roll\\| (deg) | u err (m/s) | depth overshoot (m) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in s["segments"]:
        lines.append(
            f"| {r['t0']:g}-{r['t1']:g} s | {r['depth_ref_m']:g} | {r['heading_ref_deg']:g} | "
            f"{r['depth_error_end_m']:+.4f} | {r['heading_error_end_deg']:+.4f} | "
            f"{r['roll_abs_end_deg']:.4f} | {r['surge_error_end_m_s']:+.4f} | "
            f"{r['depth_overshoot_m']:.3f} |")
    lines += ["", "| check | value | limit | passed |", "|---|---:|---:|---|"]
    for c in acc["checks"]:
        name = c["name"].replace("|", "\\|")  # |x| inside a table cell
        lines.append(f"| {name} | {c['value']:.4g} | {c['limit']:.4g} | "
                     f"{'yes' if c['passed'] else '**no**'} |")
    if "error" in s:
        lines += ["", f"Run ended early: {s['error']}"]
    if "link_loss" in s:
        lines += ["", f"Link loss: {s['link_loss']['effect']}."]
    if "target" in s:
        lines += ["", "T" + target_line(s["target"])[1:] + "."]
    if "failsafe" in s:
        lines += ["", f"Failsafe: {s['failsafe']['text']}."]
    for key in ("processes", "bus", "loop"):
        if key in s:
            lines += ["", f"`{key}`: `{s[key]}`"]
    return "\n".join(lines) + "\n"


def format_console(s: dict[str, Any]) -> str:
    """The short summary `hil run` prints."""
    acc = s["acceptance"]
    out = [f"{s['scenario']} over {s['transport']} ({s['implementation']}): "
           f"{s['sim_time_s']:.0f} s sim in {s['wall_time_s']:.2f} s "
           f"(x{s['real_time_factor'] or 0:.0f}), acceptance "
           f"{'PASSED' if acc['passed'] else 'FAILED'}",
           f"{'segment (s)':>12s} {'z_ref m':>8s} {'psi_ref deg':>11s} {'dz_end m':>9s} "
           f"{'dpsi_end deg':>12s} {'|roll| deg':>10s} {'du_end m/s':>10s} "
           f"{'overshoot m':>11s}"]
    for r in s["segments"]:
        out.append(f"{r['t0']:5g}-{r['t1']:<5g}s {r['depth_ref_m']:8g} "
                   f"{r['heading_ref_deg']:11g} {r['depth_error_end_m']:+9.4f} "
                   f"{r['heading_error_end_deg']:+12.4f} {r['roll_abs_end_deg']:10.4f} "
                   f"{r['surge_error_end_m_s']:+10.4f} {r['depth_overshoot_m']:11.3f}")
    for c in acc["checks"]:
        if not c["passed"]:
            out.append(f"  FAILED: {c['name']}: {c['value']:.4g} (limit {c['limit']:.4g})")
    if "failsafe" in s:
        out.append(f"  failsafe: {s['failsafe']['text']}")
    if "link_loss" in s:
        out.append(f"  link loss: {s['link_loss']['effect']}")
    if "target" in s:
        out.append(f"  {target_line(s['target'])}")
    return "\n".join(out)
