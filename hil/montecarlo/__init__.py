"""Monte Carlo robustness campaigns (issue 11; docs/montecarlo.md).

    hil montecarlo SCENARIO --uncertainty FILE --runs N [--scheduler tcp://HOST:PORT]

:mod:`.uncertainty` parses the uncertainty file and draws run i's vehicle; :mod:`.mission`
flies one batch of runs (a Dask task); :mod:`.campaign` schedules the batches on Dask and
resumes; :mod:`.stats` and :mod:`.report` turn the table into report.md and its plots. This
module is the command's entry (``main_montecarlo``).
"""

from __future__ import annotations

import json
import shlex
import sys
import time
from pathlib import Path


def default_variants(scenario, pairs: list[str] | None, no_pairs: bool):
    """(("base", ()), (label, ((axis, choice),)), ...): the paired alternatives to fly on
    the same draws; by default depth cascaded_pid and heading cascaded (Figs 5.7, 6.6)."""
    from autopilot import registry

    out = [("base", ())]
    if no_pairs:
        return tuple(out)
    names = scenario.controller_names()
    if pairs is None:
        pairs = [f"{a}={c}" for a, c in (("depth", "cascaded_pid"), ("heading", "cascaded"))
                 if names.get(a) != c]
    for p in pairs:
        axis, _, choice = p.partition("=")
        if axis not in registry.selector_axes() or choice not in registry.choices(axis):
            raise ValueError(f"--pair {p!r}: AXIS=CHOICE with AXIS in "
                             f"{list(registry.selector_axes())} and a choice of that axis")
        out.append((p, ((axis, choice),)))
    return tuple(out)


def main_montecarlo(args) -> int:
    import numpy as np

    from hil.montecarlo.campaign import CampaignError, run_campaign
    from hil.montecarlo.mission import CampaignSpec
    from hil.montecarlo.report import write_report
    from hil.montecarlo.uncertainty import UncertaintyError, load_uncertainty
    from hil.scenario import load_scenario

    try:
        scenario = load_scenario(args.scenario).with_controllers(
            surge=args.surge, depth=args.depth, heading=args.heading)
        unc = load_uncertainty(args.uncertainty)
        variants = default_variants(scenario, args.pair, args.no_pairs)
    except (UncertaintyError, ValueError) as exc:
        print(f"hil montecarlo: {exc}", file=sys.stderr)
        return 2
    engine = args.engine
    if engine == "auto":
        engine = "python"
        if args.controllers != "py":
            try:
                import hil.sil  # noqa: F401  the C mission fast path (issue 11 part 3)

                engine = "sil"
            except ImportError:
                pass
    if engine == "sil" and args.controllers == "py":
        print("hil montecarlo: --engine sil flies the C controllers: use --controllers "
              "c-double (or c-float, c-fixed)", file=sys.stderr)
        return 2
    spec = CampaignSpec(scenario, unc, args.controllers, engine, variants)
    out = Path(args.out) if args.out else Path("runs") / f"mc-{scenario.name}"
    t0 = time.perf_counter()
    try:
        table = run_campaign(spec, args.runs, out, args.scheduler, args.workers,
                             args.batch_size, not args.no_progress)
    except (CampaignError, UncertaintyError) as exc:
        print(f"hil montecarlo: {exc}", file=sys.stderr)
        return 2
    wall = time.perf_counter() - t0
    series = np.load(out / "series.npy")
    command = "hil montecarlo " + " ".join(shlex.quote(a) for a in sys.argv[2:]) \
        if len(sys.argv) > 2 and sys.argv[1] == "montecarlo" else ""
    key = write_report(out, spec, table, series, wall, command)
    (out / "report.json").write_text(json.dumps(key, indent=1) + "\n", encoding="utf-8")
    lo, hi = key["interval"]
    print(f"montecarlo {scenario.name}: {key['passed']}/{key['runs']} passed, "
          f"{100 * key['pass_rate']:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}] (Wilson 95 %), "
          f"{len(variants)} variant(s), engine {engine}, {wall:.1f} s wall")
    for w in key["worst"][:3]:
        print(f"  worst run {w['run']}: severity {w['score']:.3g} "
              f"({', '.join(w['failed']) or 'passed'}): {w['command']}")
    print(f"output folder: {out} (report.md, results.parquet)")
    return 0
