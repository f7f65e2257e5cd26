"""One campaign run and one batch of runs: what a Dask task computes (pure but for the C build
it loads; no sockets, no files but a temporary scenario).

    rows, series = run_batch(spec, first, stop)     # runs [first, stop), every variant each

Run ``i`` draws its vehicle (:meth:`Uncertainty.draw`), writes the drawn scenario out as TOML
(:func:`drawn_scenario_text`, what ``hil run`` replays) and flies exactly what that text
parses to, once per variant (the base controllers and each paired alternative), with the SIL
fast path (``engine = "sil"``, hil/sil) or the in-process Python loop (``"python"``,
hil/inproc.py). A row holds the draws, pass/fail per criterion, the per-segment errors, the
maxima, the IAE of depth and heading and a severity ``score`` (the largest value / limit of
any check); ``series`` the run's depth, heading, roll, speed and fins every ``series_dt_s``.
"""

from __future__ import annotations

import math
import os
import tempfile
import time
import tomllib
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from hil.montecarlo.uncertainty import Uncertainty, apply_draw
from hil.scenario import Scenario, dump_scenario, load_scenario
from plant_server.scenario import parse_plant_sections, plant_sections_toml

CRITERIA = ("depth_end", "heading_end", "roll_end", "surge_end", "fin_limit", "roll_max",
            "finite", "completed")
SERIES = ("depth_m", "heading_deg", "roll_deg", "speed_m_s", "delta_s_deg", "delta_r_deg",
          "depth_ref_m", "heading_ref_deg")
ENGINES = ("sil", "python")


def criterion_of(check_name: str) -> str:
    """The criterion an acceptance check (hil.summary.acceptance) belongs to."""
    n = check_name
    for key, crit in (("|depth error|", "depth_end"), ("|heading error|", "heading_end"),
                      ("|roll| at end", "roll_end"), ("|u - u_ref|", "surge_end"),
                      ("max |fin|", "fin_limit"), ("max |roll|", "roll_max"),
                      ("finite", "finite"), ("completed", "completed")):
        if key in n:
            return crit
    return "other"


@dataclass(frozen=True)
class CampaignSpec:
    """Everything a worker needs, picklable: the base scenario (CLI choices applied), the
    uncertainty, the implementation, the engine and the variants ``(label, choices)``."""

    scenario: Scenario
    uncertainty: Uncertainty
    controllers: str = "c-double"
    engine: str = "sil"
    variants: tuple[tuple[str, tuple[tuple[str, str], ...]], ...] = (("base", ()),)
    series_dt_s: float = 1.0
    extra: dict = field(default_factory=dict, compare=False)

    def variant_scenario(self, base: Scenario, label: str) -> Scenario:
        return base.with_controllers(**dict(dict(self.variants)[label]))


def _drawn_base(spec: CampaignSpec, run: int, draw: dict[str, float]) -> tuple[Scenario, Scenario]:
    """(pre, flown): run ``run``'s base scenario with the draw applied, and the same with its
    plant sections read back through their TOML text (degrees and all)."""
    pre = apply_draw(spec.scenario, draw)
    lines = plant_sections_toml(pre.initial_state, pre.plant)
    doc = tomllib.loads("\n".join(lines))
    doc["scenario"] = {"duration_s": pre.duration_s}
    doc["autopilot"] = {"rate_hz": pre.autopilot.rate_hz}
    ps = parse_plant_sections(doc, f"run {run}")
    return pre, replace(pre, initial_state=ps.initial_state, plant=ps.plant)


def drawn_scenario(spec: CampaignSpec, run: int, label: str = "base",
                   draw: dict[str, float] | None = None) -> tuple[Scenario, str]:
    """Run ``run``'s scenario (variant ``label``) and its TOML (what ``hil run`` replays).
    The scenario returned is what that text parses to: its plant sections (the only ones a
    draw changes) go through the text (degrees and all); the others are the base's, which
    :func:`check_roundtrip` shows the text reproduces."""
    d = spec.uncertainty.draw(run, spec.scenario) if draw is None else draw
    pre, flown = _drawn_base(spec, run, d)
    head = (f"# Monte Carlo run {run} ({label}) of {spec.scenario.path}, uncertainty "
            f"{spec.uncertainty.path} seed {spec.uncertainty.seed}\n")
    return (spec.variant_scenario(flown, label),
            head + dump_scenario(spec.variant_scenario(pre, label)))


def drawn_scenario_text(spec: CampaignSpec, run: int, label: str = "base") -> str:
    return drawn_scenario(spec, run, label)[1]


def scenario_from_text(text: str, name: str = "drawn") -> Scenario:
    fd, path = tempfile.mkstemp(prefix=f"mc-{name}-", suffix=".toml")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        return load_scenario(path)
    finally:
        os.unlink(path)


def check_roundtrip(spec: CampaignSpec) -> None:
    """Raise ValueError unless run 0's text parses back to the scenario the campaign flies
    (every variant): the guarantee behind the worst runs' replay commands."""
    for label, _ in spec.variants:
        sc, text = drawn_scenario(spec, 0, label)
        back = scenario_from_text(text)
        for f in ("duration_s", "autopilot", "schedule", "initial_state", "plant",
                  "acceptance_base", "acceptance_when"):
            if getattr(back, f) != getattr(sc, f):
                raise ValueError(f"the drawn scenario's TOML does not read back equal ({f}, "
                                 f"variant {label}): replay commands would fly another run")


def fly(scenario: Scenario, controllers: str, engine: str):
    if engine == "sil":
        from hil.sil import fly as sil_fly

        return sil_fly(scenario, controllers)
    if engine == "python":
        from hil.inproc import run_inproc

        return run_inproc(scenario, controllers=controllers)
    raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")


def _wrap_deg(a: np.ndarray) -> np.ndarray:
    return (a + 180.0) % 360.0 - 180.0


def step_references(scenario: Scenario, n: int, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The schedule's depth and heading (rad) per tick (the commanded steps)."""
    t = np.arange(n) * dt
    z = np.zeros(n)
    psi = np.zeros(n)
    for s in scenario.schedule.segments:
        m = t >= s.t0_s - 1e-9
        z[m], psi[m] = s.depth_m, s.heading_rad
    return z, psi


def row_of(tr, scenario: Scenario, summary: dict[str, Any]) -> dict[str, Any]:
    acc = summary["acceptance"]
    row: dict[str, Any] = {"passed": bool(acc["passed"])}
    per: dict[str, bool] = dict.fromkeys(CRITERIA, True)
    score = 0.0
    for c in acc["checks"]:
        crit = criterion_of(c["name"])
        per[crit] = per.get(crit, True) and bool(c["passed"])
        v, lim = c["value"], c["limit"]
        if crit in ("finite", "completed"):
            r = 0.0 if c["passed"] else 100.0
        else:
            r = abs(v) / lim if lim > 0 and math.isfinite(v) else 100.0
        score = max(score, r)
    row.update({f"pass.{k}": v for k, v in per.items()})
    row["score"] = float(score)
    for i, seg in enumerate(summary["segments"]):
        for k in ("depth_error_end_m", "heading_error_end_deg", "roll_abs_end_deg",
                  "surge_error_end_m_s", "depth_overshoot_m"):
            row[f"seg{i + 1}.{k}"] = float(seg[k])
    st = tr.state
    row["max.roll_deg"] = math.degrees(float(np.max(np.abs(st[:, 3]))))
    row["max.pitch_deg"] = math.degrees(float(np.max(np.abs(st[:, 4]))))
    row["max.fin_deg"] = float(summary["fin_max_abs_deg"])
    row["max.depth_overshoot_m"] = max([float(s["depth_overshoot_m"])
                                        for s in summary["segments"]] or [math.nan])
    n = tr.n
    z_ref, psi_ref = step_references(scenario, n, tr.dt)
    row["iae.depth_m_s"] = float(np.sum(np.abs(st[:n, 2] - z_ref)) * tr.dt)
    row["iae.heading_deg_s"] = float(np.sum(np.abs(_wrap_deg(np.degrees(
        st[:n, 5] - psi_ref)))) * tr.dt)
    row["error"] = str(tr.meta.get("error", ""))
    return row


def series_of(tr, scenario: Scenario, dt_s: float) -> np.ndarray:
    """(len(SERIES), m) float32 every ``dt_s`` of sim time, NaN past an early end."""
    m = int(round(scenario.duration_s / dt_s)) + 1
    stride = max(1, int(round(dt_s / tr.dt)))
    out = np.full((len(SERIES), m), np.nan, dtype=np.float32)
    k = np.arange(m) * stride
    ok = k <= tr.n if tr.n else k < 1
    kk = k[ok]
    kg = np.minimum(kk, max(tr.n - 1, 0))  # the last state has no command after it
    z_ref, psi_ref = step_references(scenario, tr.n + 1, tr.dt)
    st = tr.state[kk]
    gam = tr.gamma[kg] if tr.n else np.zeros((len(kk), 4))
    cols = (st[:, 2], np.degrees(st[:, 5]), np.degrees(st[:, 3]), st[:, 6],
            np.degrees(gam[:, 2]), np.degrees(gam[:, 3]), z_ref[kk], np.degrees(psi_ref[kk]))
    for j, c in enumerate(cols):
        out[j, ok] = c
    return out


def light_summary(tr, scenario: Scenario) -> dict[str, Any]:
    """What :func:`row_of` reads of :func:`hil.summary.build_summary` (the segment table,
    the acceptance, the largest fin command), computed the same way, without the rest (the
    trajectory's SHA-256 alone is a third of a SIL mission's Python time)."""
    from hil.summary import acceptance, segment_table

    rows = segment_table(tr, scenario)
    return {"segments": rows, "acceptance": acceptance(tr, scenario, rows),
            "fin_max_abs_deg": math.degrees(float(np.max(np.abs(tr.cmd[:, 2:]))))
            if tr.n else 0.0}


def run_one(spec: CampaignSpec, run: int) -> tuple[list[dict[str, Any]], list[np.ndarray]]:
    """Run ``run`` in every variant: rows (draws included) and series. The draw and its
    plant sections' TOML round trip are made once for all variants (a variant changes the
    controllers only: :meth:`CampaignSpec.variant_scenario`)."""
    draw = spec.uncertainty.draw(run, spec.scenario)
    _, flown = _drawn_base(spec, run, draw)
    draws = {f"draw.{k}": float(v) for k, v in draw.items()}
    rows, series = [], []
    for label, _ in spec.variants:
        sc = spec.variant_scenario(flown, label)
        t0 = time.perf_counter()
        tr = fly(sc, spec.controllers, spec.engine)
        row = {"run": run, "variant": label, **row_of(tr, sc, light_summary(tr, sc)),
               "wall_s": time.perf_counter() - t0}
        row.update(draws)
        rows.append(row)
        series.append(series_of(tr, sc, spec.series_dt_s))
    return rows, series


def run_batch(spec: CampaignSpec, first: int, stop: int) -> dict[str, Any]:
    """Runs [first, stop): ``{"rows": [...], "series": (rows, len(SERIES), m) float32}``."""
    rows, series = [], []
    for i in range(first, stop):
        r, s = run_one(spec, i)
        rows += r
        series += s
    return {"first": first, "stop": stop, "rows": rows,
            "series": np.stack(series) if series else np.zeros((0, len(SERIES), 0))}
