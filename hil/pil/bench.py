"""`hil bench`'s target rows: instructions per ``ap_step`` of the PIL images on QEMU (the Table
7.2 mission flown closed loop in process, ``--controllers pil-<variant>``), against the target
budgets (max over the mission: fixed <= 3000, float <= 1200; hil/pil/stats.py BUDGETS), with
the time per step at 168 MHz for the CPI range."""

from __future__ import annotations

from pathlib import Path

from hil.pil.stats import BUDGETS

Row = tuple[str, float, str, str]
SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "table_7_2.toml"


def target_rows(quick: bool = False) -> list[Row]:
    from hil.pil.target import tool_reason

    reason = tool_reason()
    rows: list[Row] = []
    if reason is not None:
        for v in ("float", "fixed"):
            rows.append((f"ap_step instructions on the Cortex-M4, {v} (QEMU: {reason})",
                         float("nan"), "instr", f"<= {BUDGETS[v]} max"))
        return rows
    from dataclasses import replace

    from hil.inproc import run_inproc
    from hil.scenario import load_scenario
    from hil.summary import build_summary

    sc = load_scenario(str(SCENARIO))
    if quick:
        sc = replace(sc, duration_s=30.0)
    for v in ("float", "fixed"):
        s = build_summary(run_inproc(sc, controllers=f"pil-{v}"), sc, "inproc")
        t = s["target"]
        per, us = t["instructions_per_step"], t["time_per_step_us"]
        label = f"ap_step instructions on the Cortex-M4, {v} (QEMU, {sc.name} closed loop)"
        rows.append((f"{label}, max", per["max"], "instr", f"<= {BUDGETS[v]}"))
        rows.append((f"{label}, mean", per["mean"], "instr", ""))
        rows.append((f"{label}, p99", per["p99"], "instr", ""))
        rows.append((f"  max at 168 MHz, CPI {t['cpi_range'][0]:g}-{t['cpi_range'][1]:g}: "
                     f"{us['max'][0]:.1f}-{us['max'][1]:.1f} us", us["max"][1], "us",
                     "<= 10000 (the 100 Hz tick)"))
    return rows
