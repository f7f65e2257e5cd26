"""`hil compare`: the thesis's two comparisons, on the full 6-DOF model.

* Fig 5.7, linear (cascaded PD/P) against nonlinear (switched) depth control when the surge
  speed goes from the design speed 1.54 m/s to 2.5 m/s: a 30 m depth step (Figs 5.5, 5.6).
  The cascade's K_pz comes from the project's pole-ratio rule (Sec 5.2.2's "five times
  slower"), not the printed K_pz = -0.7; the printed-gain rows fly the same cascade with
  K_pz = -0.7 (:mod:`hil.reports.flights`).
* Fig 6.6, cascaded against SIMS heading control at u0 = 2.5 m/s with 0.2 sin(0.2 pi t) rad
  added at the rudder input (the thesis's "unmodelled dynamics"): a 30 deg heading step
  (Figs 6.3, 6.5).

Every controller is designed at 1.54 m/s (the thesis's design point) and flown at the speed of
the case. Metrics on the controlled variable e = y - y_ref after the step: IAE (integral of
|e|), overshoot past the reference in the step's direction, and the 2 % settling time (the last
time |e| leaves 2 % of the step; None when |e| is still outside at the end of the run). A run
that aborts (the model refuses |theta| >= 89 deg, a non-finite state) has ``completed`` False
and loses every comparison, whatever its IAE up to the abort. Each comparison writes a table
(markdown and JSON, where a number that is not finite is null) and an overlay plot.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from autopilot.reference import Schedule, Segment
from hil.inproc import run_inproc
from hil.reports import docsplice
from hil.reports.flights import PRINTED_DEPTH_GAINS, autopilot_with_depth_gains
from hil.scenario import Scenario, load_scenario
from hil.trajectory import Trajectory

SCENARIO_DIR = Path(__file__).resolve().parents[1] / "scenarios"


PRINTED_K_PZ = PRINTED_DEPTH_GAINS["K_pz"]
PRINTED_1_54 = f"cascaded PD/P, printed K_pz = {PRINTED_K_PZ:g}, u0 = 1.54"
PRINTED_2_5 = f"cascaded PD/P, printed K_pz = {PRINTED_K_PZ:g}, u0 = 2.5"


@dataclass(frozen=True)
class Case:
    label: str
    controller: str  # depth or heading choice
    u0: float
    disturbance_rad: float
    spec: dict = field(default_factory=dict)  # overrides of the controller's design spec
    gains: dict = field(default_factory=dict)  # depth Params set after the design


def _scenario(base: Scenario, axis: str, case: Case, ref: float, duration: float) -> Scenario:
    seg = Segment(0.0, duration, case.u0, ref if axis == "depth" else 0.0,
                  math.radians(ref) if axis == "heading" else 0.0)
    init = list(base.initial_state)
    init[6] = case.u0
    ap = replace(base.autopilot, **{axis: case.controller})
    if case.spec:
        spec_field = {"switched": "depth_switched", "sims": "heading_sims"}[case.controller]
        ap = replace(ap, **{spec_field: replace(getattr(ap, spec_field), **case.spec)})
    plant = replace(base.plant, rudder_disturbance_amp_rad=case.disturbance_rad,
                    rudder_disturbance_freq_hz=0.1)
    return replace(base, name=f"{axis}-{case.controller}-u{case.u0:g}", duration_s=duration,
                   autopilot=ap, schedule=Schedule((seg,)), initial_state=tuple(init),
                   plant=plant)


def step_metrics(t: np.ndarray, y: np.ndarray, y0: float, ref: float
                 ) -> dict[str, float | None]:
    """IAE, overshoot and 2 % settling time (None: not settled within the run) of a step."""
    step = ref - y0
    e = y - ref
    iae = float(np.trapezoid(np.abs(e), t))
    over = float(max(0.0, np.max(np.sign(step) * (y - ref))))
    band = 0.02 * abs(step)
    outside = np.nonzero(np.abs(e) > band)[0]
    settle: float | None
    if len(outside) == 0:
        settle = 0.0
    elif outside[-1] == len(t) - 1:
        settle = None  # never settled (within the run)
    else:
        settle = float(t[outside[-1] + 1])
    return {"iae": iae, "overshoot": over, "overshoot_percent": 100.0 * over / abs(step),
            "settling_time_s": settle, "final_error": float(e[-1])}


def _run_cases(axis: str, cases: list[Case], ref: float, duration: float) -> list[dict]:
    base = load_scenario(SCENARIO_DIR / "table_7_2.toml")
    rows = []
    for c in cases:
        sc = _scenario(base, axis, c, ref, duration)
        ap, depth = autopilot_with_depth_gains(sc, **c.gains) if c.gains else (None, None)
        tr = run_inproc(sc, autopilot=ap)
        if axis == "depth":
            y = tr.state[:, 2]
        else:
            y = np.degrees(np.unwrap(tr.state[:, 5]))
        m = step_metrics(tr.t, y, float(y[0]), ref)
        m.update(label=c.label, controller=c.controller, u0_m_s=c.u0,
                 disturbance_rad=c.disturbance_rad,
                 fin_max_abs_deg=math.degrees(float(np.max(np.abs(tr.cmd[:, 2:])))),
                 completed=("error" not in tr.meta),
                 aborted_at_s=None if "error" not in tr.meta else tr.n * tr.dt)
        if axis == "depth" and c.controller == "cascaded_pid":
            if depth is None:
                from autopilot.core import Autopilot

                depth = Autopilot(sc.autopilot, sc.schedule).units["depth"].params
            m.update(K_pz=depth.K_pz, K_theta_p=depth.K_theta_p, K_theta_d=depth.K_theta_d)
        rows.append({"metrics": m, "trajectory": tr})
    return rows


FIG_5_7 = (Case("cascaded PD/P, u0 = 1.54", "cascaded_pid", 1.54, 0.0),
           Case("switched, u0 = 1.54", "switched", 1.54, 0.0),
           Case("cascaded PD/P, u0 = 2.5", "cascaded_pid", 2.5, 0.0),
           Case("switched, u0 = 2.5", "switched", 2.5, 0.0),
           Case("switched, model at measured u, u0 = 2.5", "switched", 2.5, 0.0,
                {"schedule": True}),
           Case(PRINTED_1_54, "cascaded_pid", 1.54, 0.0, gains={"K_pz": PRINTED_K_PZ}),
           Case(PRINTED_2_5, "cascaded_pid", 2.5, 0.0, gains={"K_pz": PRINTED_K_PZ}))


def fig_5_7(duration: float = 120.0) -> list[dict]:
    return _run_cases("depth", list(FIG_5_7), 30.0, duration)


def fig_6_6(duration: float = 60.0) -> list[dict]:
    cases = [Case("cascaded, u0 = 1.54", "cascaded", 1.54, 0.0),
             Case("SIMS, u0 = 1.54", "sims", 1.54, 0.0),
             Case("cascaded, u0 = 2.5 + disturbance", "cascaded", 2.5, 0.2),
             Case("SIMS, u0 = 2.5 + disturbance", "sims", 2.5, 0.2),
             Case("SIMS, eta by (6.15), u0 = 2.5 + disturbance", "sims", 2.5, 0.2,
                  {"disturbance_bound_rad": 0.2, "max_speed_m_s": 2.5})]
    return _run_cases("heading", cases, 30.0, duration)


def _settle(t: float | None) -> str:
    """A settling time for the tables; None (or inf, from older JSON) is 'never'."""
    return "never (within the run)" if t is None or not math.isfinite(t) else f"{t:.1f} s"


def _json_safe(x):
    """``x`` with every float that is not finite (inf, nan) as None: JSON has no such
    numbers (``json.dumps`` would write the invalid ``Infinity`` / ``NaN``)."""
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_json_safe(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def metrics_json(r57: list[dict], r66: list[dict]) -> str:
    """compare.json: the metrics of both comparisons, valid JSON (no Infinity / NaN)."""
    return json.dumps(_json_safe({"fig_5_7": [r["metrics"] for r in r57],
                                  "fig_6_6": [r["metrics"] for r in r66]}),
                      indent=2, allow_nan=False) + "\n"


def _table(title: str, unit: str, rows: list[dict]) -> str:
    out = [f"### {title}", "",
           f"| case | IAE ({unit} s) | overshoot ({unit}) | overshoot (%) | settling 2 % (s) | "
           "final error | max fin (deg) |", "|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        m = r["metrics"]
        out.append(f"| {m['label']} | {m['iae']:.2f} | {m['overshoot']:.3f} | "
                   f"{m['overshoot_percent']:.1f} | {_settle(m['settling_time_s'])} | "
                   f"{m['final_error']:+.4f} | {m['fin_max_abs_deg']:.1f} |")
    return "\n".join(out) + "\n"


def _plot(rows: list[dict], axis: str, ref: float, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import re

    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(12, 6), dpi=120)  # as hil/plots.py: reads on a laptop
    for r in rows:
        tr: Trajectory = r["trajectory"]
        y = tr.state[:, 2] if axis == "depth" else np.degrees(np.unwrap(tr.state[:, 5]))
        # the unit in the legend ("u0 = 1.54 m/s"); the label itself stays the docs' key
        ax.plot(tr.t, y, label=re.sub(r"u0 = ([0-9.]+)", r"u0 = \1 m/s", r["metrics"]["label"]))
    ax.axhline(ref, color="k", ls="--", lw=0.8,
               label=f"reference ({'m' if axis == 'depth' else 'deg'})")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("z (m, down)" if axis == "depth" else "psi (deg)")
    if axis == "depth":
        ax.invert_yaxis()
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=9, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


#: relative IAE difference within which two controllers "draw level"
LEVEL = 0.05


def _aborted(x: dict) -> bool:
    return not x.get("completed", True)


def _better(a: dict, b: dict) -> bool:
    """``a`` does better than ``b``: it completed and ``b`` aborted, or both completed and its
    IAE is the smaller (an aborted run's IAE covers only the time before the abort)."""
    if _aborted(a):
        return False
    return _aborted(b) or a["iae"] < b["iae"]


def conclusions(r57: list[dict], r66: list[dict]) -> list[str]:
    """Whether the thesis's two conclusions hold here, stated from the numbers: every
    "better", "worse" and verdict is chosen by comparing the runs (:func:`_better`: an aborted
    run loses)."""
    m = {r["metrics"]["label"]: r["metrics"] for r in r57 + r66}

    def fmt(x: dict, unit: str) -> str:
        if _aborted(x):
            at = x.get("aborted_at_s")
            return (f"aborted{f' at {at:.1f} s' if at is not None else ''}, IAE "
                    f"{x['iae']:.1f} {unit} s until then")
        return (f"IAE {x['iae']:.1f} {unit} s, overshoot {x['overshoot']:.2f} {unit}, "
                f"settling {_settle(x['settling_time_s'])}")

    lin, non = m["cascaded PD/P, u0 = 2.5"], m["switched, u0 = 2.5"]
    sch = m["switched, model at measured u, u0 = 2.5"]
    cas, sims = m["cascaded, u0 = 2.5 + disturbance"], m["SIMS, u0 = 2.5 + disturbance"]
    rob = m["SIMS, eta by (6.15), u0 = 2.5 + disturbance"]
    # every comparative word below follows from these runs (IAE: the integrated error)
    holds_57 = _better(non, lin)  # the thesis's switched control (constant model)
    sims_beats = _better(sims, cas)  # SIMS with the mission's eta
    rob_beats = _better(rob, cas)  # SIMS with eta by (6.15)
    both = not (_aborted(sch) or _aborted(lin))
    sch_rel = sch["iae"] / lin["iae"] - 1.0 if both else None  # switched at the measured speed
    if holds_57:
        non_vs_lin = "is better than"
        why_57 = ""
        verdict_57 = "holds here."
    else:
        non_vs_lin = "is worse than"
        why_57 = (": it aborted" if _aborted(non)
                  else ": b_q grows as u^2 and its pitch loop rings")
        if _aborted(sch):
            sched = "aborts"
        elif sch_rel is None or sch_rel < -LEVEL:
            sched = "beats the cascade"
        elif sch_rel <= LEVEL:
            sched = "draws level with the cascade but does not beat it clearly"
        else:
            sched = "is still worse than the cascade"
        verdict_57 = f"does not hold here; scheduled, the switched control {sched}."
    rel_57 = f": IAE {sch_rel:+.0%} against the cascade" if sch_rel is not None else ""
    printed = m.get(PRINTED_2_5)
    printed_57 = ""
    if printed is not None:
        word = "better" if _better(non, printed) else "worse"
        printed_57 = (f" The cascade above takes K_pz from the pole-ratio rule; with the "
                      f"printed K_pz = {PRINTED_K_PZ:g} it gives {fmt(printed, 'm')}, and the "
                      f"switched control does {word} than that cascade too.")
    sims_vs_cas = "better" if sims_beats else "worse"
    why_66 = ("" if sims_beats else ", it aborted" if _aborted(sims)
              else ", because eta is below the bound of (6.15)")
    if rob_beats and not sims_beats:
        verdict_66 = "holds here when eta is designed as (6.15) requires."
    elif rob_beats:
        verdict_66 = "holds here, with the mission's eta and with eta by (6.15)."
    elif sims_beats:
        verdict_66 = "holds here with the mission's eta but not with eta by (6.15)."
    else:
        verdict_66 = "does not hold here."
    return [
        f"Fig 5.7 (the nonlinear depth control does better when u0 changes to 2.5 m/s): "
        f"with its model kept at the design speed, as the constants of Sec 5.3 are, the "
        f"switched control ({fmt(non, 'm')}) {non_vs_lin} the cascade ({fmt(lin, 'm')})"
        f"{why_57}. With the model evaluated at the measured speed it gives {fmt(sch, 'm')}"
        f"{rel_57}. For the thesis's controller (constant model) the conclusion {verdict_57}"
        f"{printed_57}",
        f"Fig 6.6 (SIMS does better than the cascade at 2.5 m/s with 0.2 sin(0.2 pi t) at the "
        f"rudder): with the mission's eta = 0.2 SIMS does {sims_vs_cas} ({fmt(sims, 'deg')}) "
        f"than the cascade ({fmt(cas, 'deg')}){why_66}; with eta chosen by (6.15) for that "
        f"disturbance it gives {fmt(rob, 'deg')}. The conclusion {verdict_66}",
    ]


BEGIN, END = "<!-- BEGIN GENERATED: hil compare -->", "<!-- END GENERATED: hil compare -->"


def update_doc(text: str, path: Path | None = None) -> bool:
    """Put the comparison tables into docs/reproduction.md (or ``path``) between their
    markers; True if the file changed."""
    if path is None:
        from hil.reports.reproduce import DOC_PATH

        path = DOC_PATH
    return docsplice.update_file(path, BEGIN, END, "\n" + text)


def _cascade_gains(rows: list[dict]) -> str:
    """The depth cascade's gains, as flown: K_pz from the pole-ratio rule unless printed."""
    seen = []
    for r in rows:
        m = r["metrics"]
        if "K_pz" in m:
            g = (m["K_theta_p"], m["K_theta_d"], m["K_pz"])
            how = "printed" if math.isclose(m["K_pz"], PRINTED_K_PZ) else "pole-ratio rule"
            if (g, how) not in seen:
                seen.append((g, how))
    parts = [f"K_theta_p = {kp:.4f}, K_theta_d = {kd:.4f}, K_pz = {kz:.4f} ({how})"
             for (kp, kd, kz), how in seen]
    return ("The cascade's gains (the pitch PD from Table 7.2's %OS and Tp on the design "
            f"model; K_pz by the pole-ratio rule, not the printed {PRINTED_K_PZ:g}, except in "
            "the printed-gain rows): " + "; ".join(parts) + ".\n")


def render(r57: list[dict], r66: list[dict]) -> str:
    md = []
    if r57:
        md.append(_table("Fig 5.7: depth step 0 -> 30 m, controllers designed at 1.54 m/s",
                         "m", r57))
        md.append(_cascade_gains(r57))
    if r66:
        md.append(_table("Fig 6.6: heading step 0 -> 30 deg, controllers designed at 1.54 m/s",
                         "deg", r66))
    if r57 and r66:
        md += ["Do the thesis's conclusions hold?", ""] + [f"- {c}" for c in
                                                           conclusions(r57, r66)]
    return "\n".join(md) + "\n"


def main_compare(out: str | None = None, which: str = "all", doc: bool = True) -> int:
    out_dir = Path(out or "runs/compare")
    out_dir.mkdir(parents=True, exist_ok=True)
    r57 = fig_5_7() if which in ("all", "fig5.7") else []
    r66 = fig_6_6() if which in ("all", "fig6.6") else []
    text = render(r57, r66)
    if r57:
        _plot(r57, "depth", 30.0, out_dir / "fig_5_7_depth.png",
              "Fig 5.7: linear vs nonlinear depth control")
    if r66:
        _plot(r66, "heading", 30.0, out_dir / "fig_6_6_heading.png",
              "Fig 6.6: cascaded vs SIMS heading control")
    if doc and r57 and r66:
        update_doc(text)
    (out_dir / "compare.md").write_text(text, encoding="utf-8")
    (out_dir / "compare.json").write_text(metrics_json(r57, r66), encoding="utf-8")
    print(text)
    print(f"wrote {out_dir}")
    return 0
