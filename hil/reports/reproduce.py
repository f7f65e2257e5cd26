"""`hil reproduce`: the thesis's printed numbers, recomputed from the tables and compared.

Every record computes its value from the model (:mod:`plant_server.decoupled`,
:mod:`autopilot.design`), never copies it. Three kinds of record:

``number``   a number the thesis printed. Tolerance = the change the tables' rounding can cause
             (each Table 3.1-3.5 value is printed to three significant digits, so it is known to
             +-half a unit in its last digit: the tolerance is the sum over all table values of
             |d computed / d value| * that half unit, by central differences) plus half a unit in
             the last printed digit of the thesis's own number.
``formula``  a symbolic expression the thesis printed (e.g. b_u of (4.3)): the printed formula is
             evaluated with the table values and compared with the numerical pseudo-inverse of the
             full model; they must agree to round-off (1e-9 relative).
``printed``  a number the thesis derived from other printed numbers (gains from the printed pitch
             model): recomputed from those printed numbers; tolerance from their printed digits.

A record whose difference exceeds its tolerance is a ``mismatch``, and its note says why.

Every number here comes from exact or IEEE-deterministic code (the exact decoupling, the exact
trim, eigenvalues from the exact characteristic polynomial: :mod:`plant_server.exact`), so the
generated tables of docs/reproduction.md are the same on every CPU (docs/numerics.md).

This module owns the records (:class:`Record`, :func:`build_records`) and the report's output
(console table, JSON, the generated section of docs/reproduction.md); the values come from
:mod:`hil.reports.values`, the list of records from :mod:`hil.reports.specs`, the eigenvalue
table from :mod:`hil.reports.eigen` and the Tp = 0.7 s table from
:mod:`hil.reports.limit_cycle`.
"""

from __future__ import annotations

import functools
import json
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

from autopilot import design
from hil.reports import docsplice, eigen, limit_cycle
from hil.reports.specs import EXPECTED_MISMATCH, SPECS, Spec
from hil.reports.values import (
    PITCH_OS_PERCENT,
    PITCH_TP_S,
    U0,
    computed_values,
    half_unit,
    note_values,
    printed_formulas,
    printed_model_values,
    rounding_tolerances,
    table_half_unit,
)
from plant_server.model import trim_surge
from plant_server.params import VehicleParams, default_params

DOC_PATH = Path(__file__).resolve().parents[2] / "docs" / "reproduction.md"
BEGIN, END = "<!-- BEGIN GENERATED: hil reproduce -->", "<!-- END GENERATED -->"


@dataclass(frozen=True)
class Record:
    id: str
    equation: str
    thesis: float | None
    computed: float
    rel_error: float | None
    tolerance: float
    verdict: str
    note: str
    kind: str
    thesis_text: str


def build_records(p: VehicleParams | None = None, with_tolerance: bool = True) -> list[Record]:
    """All records of the report, computed now from ``p`` (default: the tables)."""
    p = p or default_params()
    comp = computed_values(p)
    formulas = printed_formulas(p)
    printed_vals, printed_tol, extras = printed_model_values()
    number_ids = [s.id for s in SPECS if s.kind == "number" and s.id in comp]
    rtol = rounding_tolerances(p, number_ids) if with_tolerance else dict.fromkeys(number_ids, 0)

    tables_g = design.pitch_pd_from_specs(
        comp["pitch.A32"], comp["pitch.A33"], comp["pitch.B3"], PITCH_OS_PERCENT, PITCH_TP_S)
    fmt = dict(note_values(p, comp), tables_kp=tables_g.K_theta_p,
               tables_kd=tables_g.K_theta_d, im=comp["pitch.poles_im"], **extras)
    records = []
    for s in SPECS:
        if s.kind == "formula":
            thesis, computed = formulas[s.id], comp[s.id]
            tol = 1e-9 * max(1.0, abs(thesis))
        elif s.kind == "printed":
            thesis, computed = float(s.thesis_text), printed_vals[s.id]
            tol = printed_tol[s.id]
        else:
            thesis = float(s.thesis_text)
            if s.id in comp:
                computed, tol = comp[s.id], rtol[s.id] + half_unit(s.thesis_text)
            else:  # zeta, omega_n: design formulas, exact given the specs
                computed = printed_vals[s.id]
                tol = half_unit(s.thesis_text)
        err = abs(computed - thesis)
        verdict = "match" if err <= tol else "mismatch"
        ctx = dict(fmt, c=computed)
        if s.id.startswith("depth.closed_loop_poles"):
            ctx.update(c=printed_vals["depth.closed_loop_poles_re"],
                       im=printed_vals["depth.closed_loop_poles_im"])
        note = s.note.format(**ctx)
        records.append(Record(
            id=s.id, equation=s.equation, thesis=thesis, computed=computed,
            rel_error=err / abs(thesis) if thesis else None, tolerance=tol, verdict=verdict,
            note=note, kind=s.kind, thesis_text=s.thesis_text or f"{thesis:.6g}",
        ))
    return records


# --- output ------------------------------------------------------------------------------------


def render_table(records: list[Record]) -> str:
    head = (f"{'id':28s} {'eq':16s} {'thesis':>12s} {'computed':>12s} {'rel.err':>9s} "
            f"{'tol':>9s}  verdict")
    lines = [head, "-" * len(head)]
    for r in records:
        rel = f"{r.rel_error:9.2e}" if r.rel_error is not None else "      n/a"
        lines.append(f"{r.id:28s} {r.equation[:16]:16s} {r.thesis_text:>12s} "
                     f"{r.computed:12.6g} {rel} {r.tolerance:9.2e}  {r.verdict}")
    n_match = sum(r.verdict == "match" for r in records)
    lines.append(f"{n_match} match, {len(records) - n_match} mismatch (each mismatch is explained "
                 "in docs/reproduction.md)")
    return "\n".join(lines)


@functools.cache
def limit_cycles() -> tuple[dict, ...]:
    """The Tp = 0.7 s table's flights (about 20 s of simulation: computed once a process)."""
    return tuple(limit_cycle.measure())


def render_markdown(records: list[Record]) -> str:
    out = [BEGIN, "",
           f"Open-loop eigenvalues (1/s) linearized at the trim u0 = {U0} m/s "
           f"(X_prop = {trim_surge(U0)[0]:.4f} N): the full 6-DOF model's diagonal block of "
           "the mode's own states, the full model with every coupling (its Jacobian: "
           "`hil/reports/eigen.py`), and the thesis's decoupled model:", "",
           "| mode | full model, diagonal block | full model, all couplings | "
           "thesis's decoupled model |", "|---|---|---|---|"]
    out += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in eigen.eigen_rows()]
    out += ["", limit_cycle.render(list(limit_cycles()))]
    out += ["", "Reproduction records (`hil reproduce --json FILE` writes them as JSON):", "",
            "| id | equation | thesis | computed | rel. error | tolerance | verdict | note |",
            "|---|---|---:|---:|---:|---:|---|---|"]
    for r in records:
        rel = f"{r.rel_error:.2e}" if r.rel_error is not None else "n/a"
        thesis = r.thesis_text if r.kind != "formula" else f"{r.thesis:.6g} (formula)"
        cells = [f"`{r.id}`", r.equation, thesis, f"{r.computed:.6g}", rel,
                 f"{r.tolerance:.1e}", r.verdict, r.note]
        out.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    out += ["", END]
    return "\n".join(out)


def update_doc(records: list[Record], path: Path = DOC_PATH) -> bool:
    """Replace the generated section of docs/reproduction.md; return True if it changed."""
    section = render_markdown(records)  # the markers and what lies between them
    return docsplice.update_file(path, BEGIN, END,
                                 section.removeprefix(BEGIN).removesuffix(END),
                                 missing=f"# Reproduction\n\n{BEGIN}\n{END}\n")


def records_json(records: list[Record]) -> str:
    keys = ("id", "equation", "thesis", "computed", "rel_error", "verdict", "note")
    return json.dumps([{k: asdict(r)[k] for k in keys} for r in records], indent=2)


def main_reproduce(json_path: str | None, doc: bool = True,
                   printer: Callable[[str], None] = print,
                   records: list[Record] | None = None) -> int:
    records = records if records is not None else build_records()
    printer(render_table(records))
    if json_path:
        Path(json_path).write_text(records_json(records) + "\n", encoding="utf-8")
        printer(f"wrote {json_path}")
    if doc:
        update_doc(records)
        printer(f"wrote {DOC_PATH}")
    unexpected = [r.id for r in records
                  if (r.verdict == "mismatch") != (r.id in EXPECTED_MISMATCH)]
    if unexpected:
        printer(f"UNEXPECTED verdicts: {unexpected}")
        return 1
    return 0


__all__ = ["BEGIN", "DOC_PATH", "END", "EXPECTED_MISMATCH", "SPECS", "Record", "Spec",
           "build_records", "computed_values", "half_unit", "main_reproduce", "records_json",
           "render_markdown", "render_table", "rounding_tolerances", "table_half_unit",
           "update_doc"]
