"""The campaign report: ``report.md`` and its PNGs in the output folder.

Pass rates with Wilson 95 % intervals, overall and per criterion (base variant); envelopes
of depth, heading, roll, speed and fins against time (median, 5-95 % band, the reference);
the ten worst runs (largest value / limit of any check), each written out as a scenario TOML
(``worst/run_NNNNNN.toml``) with the ``hil run`` command that replays it; the Spearman ranking
of the drawn parameters against each failing criterion, the top three plotted; the paired
comparisons (each alternative controller on the same draws as the base): the difference in
pass rate (Newcombe's interval) and in IAE (t interval).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from hil.montecarlo.mission import CRITERIA, SERIES, CampaignSpec, drawn_scenario_text
from hil.montecarlo.stats import (
    paired_mean_difference,
    paired_rate_difference,
    spearman_ranking,
    wilson,
)

PANELS = (("depth_m", "depth (m)", "depth_ref_m"), ("heading_deg", "heading (deg)",
                                                    "heading_ref_deg"),
          ("roll_deg", "roll (deg)", None), ("speed_m_s", "u (m/s)", None),
          ("delta_s_deg", "delta_s (deg)", None), ("delta_r_deg", "delta_r (deg)", None))
IAE_OF = {"depth": "iae.depth_m_s", "heading": "iae.heading_deg_s"}


def _pct(p: float, lo: float, hi: float) -> str:
    return f"{100 * p:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]"


def _cols(table: Any) -> dict[str, np.ndarray]:
    return {name: np.asarray(table.column(name).to_pylist()) for name in table.column_names}


def _plot_envelopes(series: np.ndarray, dt_s: float, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.arange(series.shape[2]) * dt_s
    fig, axes = plt.subplots(len(PANELS), 1, figsize=(9, 13), sharex=True)
    idx = {c: i for i, c in enumerate(SERIES)}
    for ax, (ch, label, ref) in zip(axes, PANELS, strict=True):
        x = series[:, idx[ch], :]
        with np.errstate(all="ignore"):
            import warnings

            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                lo, med, hi = np.nanpercentile(x, [5, 50, 95], axis=0)
        ax.fill_between(t, lo, hi, alpha=0.3, label="5-95 %")
        ax.plot(t, med, lw=1.2, label="median")
        if ref is not None:
            ax.plot(t, series[0, idx[ref], :], "k--", lw=0.8, label="reference")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[0].set_title(title)
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _plot_sensitivity(cols: dict, top: list[tuple[str, float, float]], crit: str,
                      path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    failed = ~cols[f"pass.{crit}"].astype(bool)
    fig, axes = plt.subplots(1, len(top), figsize=(4 * len(top), 3.4), squeeze=False)
    for ax, (name, rho, _) in zip(axes[0], top, strict=True):
        x = cols[f"draw.{name}"].astype(float)
        edges = np.unique(np.quantile(x, np.linspace(0.0, 1.0, 11)))
        which = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, len(edges) - 2)
        mids, rate, lo, hi = [], [], [], []
        for j in range(len(edges) - 1):
            m = which == j
            if m.any():
                p, plo, phi = wilson(int(failed[m].sum()), int(m.sum()))
                mids.append(float(np.median(x[m])))
                rate.append(p)
                lo.append(p - plo)
                hi.append(phi - p)
        ax.errorbar(mids, rate, yerr=[lo, hi], fmt="o-", ms=4, capsize=2)
        ax.set_xlabel(name)
        ax.set_ylim(-0.02, 1.02)
        ax.set_title(f"Spearman rho = {rho:+.2f}", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("failure rate per decile (Wilson 95 %)")
    fig.suptitle(f"{crit}: the three drawn parameters most correlated with failing")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def write_report(out: Path, spec: CampaignSpec, table: Any, series: np.ndarray,
                 wall_s: float | None = None, command: str = "") -> dict[str, Any]:
    """Write report.md, envelopes.png, sensitivity_*.png and worst/*.toml; return the key
    numbers (pass rate, interval, worst runs)."""
    cols = _cols(table)
    base_m = cols["variant"] == "base"
    b = {k: v[base_m] for k, v in cols.items()}
    n = int(base_m.sum())
    k = int(b["passed"].sum())
    p, lo, hi = wilson(k, n)
    lines = [f"# Monte Carlo campaign: `{spec.scenario.name}`", ""]
    if command:
        lines += [f"`{command}`", ""]
    lines += [f"{n} runs of `{spec.scenario.path}` under `{spec.uncertainty.path}` (seed "
              f"{spec.uncertainty.seed}), controllers {spec.scenario.controller_names()} "
              f"(`{spec.controllers}`, engine `{spec.engine}`)"
              + (f", {wall_s:.1f} s wall." if wall_s is not None else "."), "",
              f"**Pass rate {_pct(p, lo, hi)}** (Wilson 95 %), {k} of {n} passed.", "",
              "| criterion | passed | rate [95 %] |", "|---|---:|---|"]
    for c in CRITERIA:
        kc = int(b[f"pass.{c}"].sum())
        lines.append(f"| {c} | {kc} / {n} | {_pct(*wilson(kc, n))} |")

    dt_s = spec.series_dt_s
    _plot_envelopes(series[base_m], dt_s, out / "envelopes.png",
                    f"{spec.scenario.name}: {n} runs (median, 5-95 %)")
    lines += ["", "## Envelopes", "", "![envelopes](envelopes.png)", ""]

    worst_dir = out / "worst"
    worst_dir.mkdir(exist_ok=True)
    order = np.argsort(-b["score"], kind="stable")[:10]
    lines += ["## The ten worst runs", "",
              "Severity: the largest |value| / limit of any acceptance check. Each line "
              "replays the run (the scenario with its draws, `worst/`).", "",
              "| run | severity | failed | replay |", "|---:|---:|---|---|"]
    worst = []
    for i in order:
        run = int(b["run"][i])
        path = worst_dir / f"run_{run:06d}.toml"
        path.write_text(drawn_scenario_text(spec, run), encoding="utf-8")
        failed = [c for c in CRITERIA if not b[f"pass.{c}"][i]]
        cmd = (f"hil run {path} --controllers {spec.controllers} "
               f"--out runs/mc-replay-{run}")
        worst.append({"run": run, "score": float(b["score"][i]), "failed": failed,
                      "command": cmd})
        lines.append(f"| {run} | {b['score'][i]:.3g} | {', '.join(failed) or '-'} | "
                     f"`{cmd}` |")

    draws = {name[5:]: v for name, v in b.items() if name.startswith("draw.")
             and not name.endswith("_seed") and not name.endswith(".seed")}
    lines += ["", "## Sensitivity", "",
              "Spearman rank correlation of each drawn parameter with failing the criterion "
              "(positive: larger values fail more often); the five strongest per criterion.", ""]
    sens: dict[str, list] = {}
    for c in CRITERIA:
        failed = ~b[f"pass.{c}"].astype(bool)
        rank = spearman_ranking(draws, failed)
        if not rank:
            continue
        sens[c] = rank[:5]
        lines += [f"### {c} ({int(failed.sum())} failed)", "", "| parameter | rho | p |",
                  "|---|---:|---:|"]
        lines += [f"| {nm} | {r:+.3f} | {pv:.2g} |" for nm, r, pv in rank[:5]]
        png = f"sensitivity_{c}.png"
        _plot_sensitivity(b, rank[:3], c, out / png)
        lines += ["", f"![{c}]({png})", ""]
    if not sens:
        lines += ["No criterion has both passing and failing runs: nothing to rank.", ""]

    lines += ["## Paired comparisons", "",
              "The same draws flown by each alternative: difference alternative - base in "
              "pass rate (Newcombe 95 %) and in mean IAE (paired t 95 %).", "",
              "| alternative | pass rate base | pass rate alt | difference | IAE | "
              "IAE difference |", "|---|---|---|---|---|---|"]
    pairs = []
    for label, choices in spec.variants[1:]:
        m = cols["variant"] == label
        alt = {kk: v[m] for kk, v in cols.items()}
        common, ib, ia = np.intersect1d(b["run"], alt["run"], return_indices=True)
        if len(common) == 0:
            continue
        pb, pa = b["passed"][ib].astype(bool), alt["passed"][ia].astype(bool)
        d, dlo, dhi = paired_rate_difference(pb, pa)
        axis = choices[0][0] if choices else ""
        iae = IAE_OF.get(axis, "iae.depth_m_s")
        md, mlo, mhi = paired_mean_difference(b[iae][ib], alt[iae][ia])
        nn = len(common)
        pairs.append({"variant": label, "n": nn, "rate_base": float(pb.mean()),
                      "rate_alt": float(pa.mean()), "diff": d, "diff_ci": [dlo, dhi],
                      "iae": iae, "iae_diff": md, "iae_ci": [mlo, mhi]})
        lines.append(f"| {label} (n = {nn}) | {_pct(*wilson(int(pb.sum()), nn))} | "
                     f"{_pct(*wilson(int(pa.sum()), nn))} | {100 * d:+.1f} pp "
                     f"[{100 * dlo:+.1f}, {100 * dhi:+.1f}] | `{iae}` base "
                     f"{np.nanmean(b[iae][ib]):.3g} | {md:+.3g} [{mlo:+.3g}, {mhi:+.3g}] |")
    if not pairs:
        lines.append("| (no alternative flown) | | | | | |")
    errors = [e for e in b["error"] if e]
    if errors:
        lines += ["", f"{len(errors)} runs ended early, e.g. `{errors[0]}`."]
    (out / "report.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    return {"runs": n, "passed": k, "pass_rate": p, "interval": [lo, hi], "worst": worst,
            "sensitivity": {c: [list(x) for x in v] for c, v in sens.items()},
            "pairs": pairs, "wall_s": wall_s,
            "per_criterion": {c: int(b[f"pass.{c}"].sum()) for c in CRITERIA},
            "nan_runs": int(sum(1 for e in b["error"] if e)),
            "finite": bool(all(math.isfinite(x) for x in b["score"]))}
