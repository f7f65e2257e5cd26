"""Reproduction report: the thesis's printed numbers, recomputed from the tables and compared.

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
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from autopilot import design
from hil import docsplice, thesis
from hil.thesis import PRINTED as P
from plant_server import decoupled as dc
from plant_server import exact
from plant_server.model import trim_surge
from plant_server.params import VehicleParams, default_params

U0 = thesis.U0
PITCH_OS_PERCENT = thesis.PITCH_OS_PERCENT
PITCH_TP_S = thesis.PITCH_TP_S
K_PZ = thesis.K_PZ

DOC_PATH = Path(__file__).resolve().parents[1] / "docs" / "reproduction.md"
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


def half_unit(text: str) -> float:
    """Half a unit in the last printed digit of a decimal number as printed ("-0.70465")."""
    t = text.strip().lstrip("+-")
    if "e" in t.lower():
        mant, exp = t.lower().split("e")
        decimals = len(mant.split(".")[1]) if "." in mant else 0
        return 0.5 * 10.0 ** (int(exp) - decimals)
    decimals = len(t.split(".")[1]) if "." in t else 0
    return 0.5 * 10.0 ** (-decimals)


def table_half_unit(value: float) -> float:
    """Half a unit in the third significant digit (Tables 3.1-3.5 print x.xxe+yyy)."""
    if value == 0.0:
        return 0.0  # printed as +0.00e+000: an exact zero (x_G, y_G)
    return 0.5 * 10.0 ** (math.floor(math.log10(abs(value))) - 2)


# --- the computed quantities, as functions of a parameter set --------------------------------


def computed_values(p: VehicleParams) -> dict[str, float]:
    """Every model-derived number of the report for parameter set ``p``."""
    s = dc.surge_coefficients(U0, p)
    r = dc.roll_coefficients(p)
    lon = dc.lon_coefficients(U0, p)
    lat = dc.lat_coefficients(U0, p)
    pitch = dc.pitch_linear(U0, p)
    poles = pitch.poles()
    upper = poles[np.argmax(poles.imag)]
    fuL = 2.0 * s["f_u"]["u|u|"] * abs(U0)  # d f_u / du at u0
    G0 = s["b_u"] / -fuL
    out = {
        "surge.b_u": s["b_u"],
        "surge.f_u.u|u|": s["f_u"]["u|u|"],
        "surge.e_ss": 1.0 / (1.0 + G0),
        "surge.G0": G0,
        "roll.b_p": r["b_p"],
        "lon.f_q.sin_theta": lon["f_q"]["sin_theta"],
        "lon.f_q.q": lon["f_q"]["q"],
        "lon.f_q.q|q|": lon["f_q"]["q|q|"],
        "lon.f_q.q^2": lon["f_q"]["q^2"],
        "lon.f_q.const": lon["f_q"]["const"],
        "lon.b_q": lon["b_q"],
        "lat.f_v.v": lat["f_v"]["v"],
        "lat.f_v.v|v|": lat["f_v"]["v|v|"],
        "lat.f_v.r": lat["f_v"]["r"],
        "lat.f_v.r|r|": lat["f_v"]["r|r|"],
        "lat.f_r.r": lat["f_r"]["r"],
        "lat.f_r.r|r|": lat["f_r"]["r|r|"],
        "lat.f_r.v": lat["f_r"]["v"],
        "lat.f_r.v|v|": lat["f_r"]["v|v|"],
        "lat.b_v": lat["b_v"],
        "lat.b_r": lat["b_r"],
        "pitch.A32": pitch.A[2, 1],
        "pitch.A33": pitch.A[2, 2],
        "pitch.B3": pitch.B[2, 0],
        "pitch.poles_re": upper.real,
        "pitch.poles_im": upper.imag,
        "trim.X_prop": float(trim_surge(U0, p)[0]),
    }
    return {k: float(v) for k, v in out.items()}


def rounding_tolerances(p: VehicleParams, ids: list[str]) -> dict[str, float]:
    """Sum over the table values of |d value/d param| * half unit, by central differences."""
    tol = dict.fromkeys(ids, 0.0)
    groups: list[tuple[str, ...]] = []
    for name, info in p.info.items():
        if not info.source.startswith("Table") or name == "B":
            continue
        groups.append(("W", "B") if name == "W" else (name,))  # W = B is one printed value
    for group in groups:
        value = getattr(p, group[0])
        dv = table_half_unit(value)
        if dv == 0.0:
            continue
        hi = computed_values(p.replace(**{k: value + dv for k in group}))
        lo = computed_values(p.replace(**{k: value - dv for k in group}))
        for k in ids:
            tol[k] += abs(hi[k] - lo[k]) / 2.0
    return tol


# --- the thesis side ---------------------------------------------------------------------------


def _printed_formulas(p: VehicleParams) -> dict[str, float]:
    """The symbolic expressions the thesis printed, evaluated with the table values."""
    den_u = (p.m - p.X_udot) ** 2 + p.m**2 * (p.y_G**2 + p.z_G**2)
    den_p = (p.I_x - p.K_pdot) ** 2 + p.m**2 * (p.y_G**2 + p.z_G**2)
    b_u = (p.m - p.X_udot) / den_u  # (4.3)
    f_uu = (p.m - p.X_udot) * p.X_uu / den_u  # (4.3), coefficient of u|u|
    f_u0 = -p.m * p.x_G * p.z_G * p.W / den_u  # (4.3), constant part
    return {
        "surge.b_u": b_u,
        "surge.f_u.u|u|": f_uu,
        "roll.b_p": (p.I_x - p.K_pdot) / den_p,  # (4.12)
        # steady state of (4.3): 0 = f_u(u0) + b_u X_prop
        "trim.X_prop": -(f_uu * U0 * abs(U0) + f_u0) / b_u,
    }


@dataclass(frozen=True)
class Spec:
    id: str
    equation: str
    kind: str  # number | formula | printed
    thesis_text: str  # as printed ("" for formula records)
    note: str


SPECS: list[Spec] = [
    Spec("surge.b_u", "(4.3)", "formula", "",
         "printed formula b_u = (m - X_udot)/((m - X_udot)^2 + m^2 (y_G^2 + z_G^2)) equals "
         "the pseudo-inverse of the 6x1 column M[:, u]"),
    Spec("surge.f_u.u|u|", "(4.3)", "formula", "",
         "coefficient of u|u| in f_u; (4.3) prints X_u|u| |u| where X_u|u| |u| u is meant"),
    Spec("surge.e_ss", "(4.5)-(4.6)", "number", P["surge.e_ss"],
         "not reproducible. The linear X_u that f_uL needs is not in the tables; linearizing "
         "X_uu|u|u at u0 = 1.54 m/s gives X_u = 2 X_uu u0 = {X_u:.3f} kg/s, "
         "G_u(0) = b_uL/(-f_uL) = "
         "{G0:.4f} m/s/N and 1/(1 + G_u(0)) = {c:.4f}. 0.0741 would need X_u = {X_u_a:.2f} kg/s "
         "(if e_ss = G_u(0)) or {X_u_b:.4f} kg/s (if e_ss = 1/(1 + G_u(0))); the printed line "
         "also equates "
         "1/(1 + G(0)) with b_uL/(-f_uL) = G(0), which is an erratum"),
    Spec("roll.b_p", "(4.12)", "formula", "",
         "printed formula equals the pseudo-inverse of the 6x1 column M[:, p]; note the sway row "
         "-m z_G makes b_p = 0.591 where the full model's K_prop -> p_dot gain is "
         "M^-1[p, p] = {minv_pp:.3f}"),
    Spec("lon.f_q.sin_theta", "(5.4), Sec 5.3", "number", P["lon.f_q.sin_theta"], ""),
    Spec("lon.f_q.q", "(5.4), Sec 5.3", "number", P["lon.f_q.q"], ""),
    Spec("lon.f_q.q|q|", "(5.4), Sec 5.3", "number", P["lon.f_q.q|q|"], ""),
    Spec("lon.f_q.q^2", "(5.4), Sec 5.3", "number", P["lon.f_q.q^2"],
         "comes from the surge row (Z_qdot q^2) through the m z_G entry of M_lon"),
    Spec("lon.f_q.const", "(5.4), Sec 5.3", "number", P["lon.f_q.const"],
         "comes from the surge row's drag X_uu u0^2 through the m z_G entry of M_lon"),
    Spec("lon.b_q", "(5.4), Sec 5.3", "number", P["lon.b_q"], ""),
    Spec("lat.f_v.v", "(6.5)", "number", P["lat.f_v.v"], ""),
    Spec("lat.f_v.v|v|", "(6.5)", "number", P["lat.f_v.v|v|"],
         "needs Y_vv = -1310 kg/m as Table 3.3 prints it (ten times Z_ww on an axisymmetric "
         "hull); with -131 it would be {fvv_131:.3f}"),
    Spec("lat.f_v.r", "(6.5)", "number", P["lat.f_v.r"], ""),
    Spec("lat.f_v.r|r|", "(6.5)", "number", P["lat.f_v.r|r|"], ""),
    Spec("lat.f_r.r", "(6.5)", "number", P["lat.f_r.r"], ""),
    Spec("lat.f_r.r|r|", "(6.5)", "number", P["lat.f_r.r|r|"], ""),
    Spec("lat.f_r.v", "(6.5)", "number", P["lat.f_r.v"], ""),
    Spec("lat.f_r.v|v|", "(6.5)", "number", P["lat.f_r.v|v|"], ""),
    Spec("lat.b_v", "(6.5)", "number", P["lat.b_v"], ""),
    Spec("lat.b_r", "(6.5)", "number", P["lat.b_r"], ""),
    Spec("pitch.A32", "(5.7)", "number", P["pitch.A32"],
         "not reproducible from the tables: (5.5)-(5.7) give -W z_G/(I_y - M_qdot) = {A32_55:.5f} "
         "and the decoupled model of Sec 5.3 (same thesis) gives {c:.5f}. With I_y - M_qdot = "
         "{Jq:.3f} the printed value implies W z_G = {Wz_impl:.3f} N m (tables: {Wz:.3f})"),
    Spec("pitch.A33", "(5.7)", "number", P["pitch.A33"],
         "not reproducible: M_q/(I_y - M_qdot) with M_q = M_uq u0 (Table 3.5) is {A33_55:.5f}, "
         "with the added-mass part of C_A (-Z_qdot u0) {A33_munk:.5f}, and the Sec 5.3 model "
         "gives {c:.5f}. Implied M_q = {Mq_impl:.3f} N m s (tables: M_uq u0 = {Mq:.3f})"),
    Spec("pitch.B3", "(5.7)", "number", P["pitch.B3"],
         "not reproducible: M_uuds u0^2/(I_y - M_qdot) = {B3_55:.5f} and the Sec 5.3 model gives "
         "b_q = {c:.5f} (the thesis's own Sec 5.3 prints -1.6733). Implied M_delta_s = "
         "{Md_impl:.2f} N m/rad, {Md_ratio:.3f} times M_uuds u0^2 (u0^2 = {u0sq:.3f}: as if u0^2 "
         "were applied twice)"),
    Spec("pitch.poles_re", "(5.10)", "number", P["pitch.poles_re"],
         "the printed poles are the roots of the printed polynomial s^2 + 0.8247 s + 0.6892 "
         "(self-consistent); from the tables' pitch model they are {c:.4f} +- {im:.4f}i"),
    Spec("pitch.poles_im", "(5.10)", "number", P["pitch.poles_im"], "see pitch.poles_re"),
    Spec("pitch.zeta", "Sec 5.2.2", "number", P["pitch.zeta"],
         "from %OS = 5; the printed expression shows ln(5) where ln(5/100) is meant (ln(5) would "
         "give a negative zeta)"),
    Spec("pitch.omega_n", "Sec 5.2.2", "number", P["pitch.omega_n"], "from Tp = 0.7 s and zeta"),
    Spec("pitch.K_theta_p", "Sec 5.2.2", "printed", P["pitch.K_theta_p"],
         "pole placement on the printed pitch model (5.7); the thesis's characteristic equation "
         "uses B3 rounded to 4.154 (and prints 1.154 for it in the constant term, a typo), which "
         "gives exactly -9.0920; with B3 = -4.1537 it is {c:.4f}. On the tables' pitch model "
         "the same specs give K_theta_p = {tables_kp:.3f}"),
    Spec("pitch.K_theta_d", "Sec 5.2.2", "printed", P["pitch.K_theta_d"],
         "as K_theta_p; on the tables' model K_theta_d = {tables_kd:.3f}. The printed "
         "C_theta(s) = -9.0601 - 1.8947 s = -9.0920(1 + 0.2091 s) contradicts both gains "
         "(K_d/K_p = 0.2048)"),
    Spec("depth.closed_loop_poles_re", "Sec 5.2.2", "printed", P["depth.closed_loop_poles_re"],
         "not the cascade: the closed loop of Fig 5.4 (z, theta, q with the PD pitch loop and "
         "K_pz = -0.7 on the printed model) has poles {p1:.4f} and {c:.4f} +- {im:.4f}i. The "
         "printed pair is the root of 1 + K_pz G_theta(s) = 0, i.e. s^2 + 0.8247 s + 0.6892 + "
         "0.7 * 4.1537 = 0 (roots {alt_re:.4f} +- {alt_im:.4f}i): the depth gain closed around "
         "the open-loop pitch plant, without the inner loop or the -u0/s depth kinematics"),
    Spec("depth.closed_loop_poles_im", "Sec 5.2.2", "printed", P["depth.closed_loop_poles_im"],
         "see depth.closed_loop_poles_re"),
    Spec("trim.X_prop", "(4.3) at u_dot = 0", "formula", "",
         "thrust for straight and level flight at u0 = 1.54 m/s: the full model's trim (least "
         "squares on all six accelerations) against the steady state of (4.3); the thesis prints "
         "no trim value"),
]

EXPECTED_MISMATCH = {
    "surge.e_ss", "pitch.A32", "pitch.A33", "pitch.B3", "pitch.poles_re", "pitch.poles_im",
    "depth.closed_loop_poles_re", "depth.closed_loop_poles_im",
}


def _printed_model_values() -> tuple[dict[str, float], dict[str, float], dict[str, float]]:
    """Gains and poles recomputed from the printed pitch model: (values, tolerances, extras)."""
    A_pr, B_pr = thesis.pitch_linear_printed()
    A32, A33, B3 = A_pr[2, 1], A_pr[2, 2], B_pr[2, 0]
    g = design.pitch_pd_from_specs(A32, A33, B3, PITCH_OS_PERCENT, PITCH_TP_S)
    # the thesis computed its gains with B3 to four significant digits ("4.154")
    dB3 = half_unit(P["pitch.B3_in_characteristic_equation"])
    g_hi = design.pitch_pd_from_specs(A32, A33, B3 + dB3, PITCH_OS_PERCENT, PITCH_TP_S)
    g_lo = design.pitch_pd_from_specs(A32, A33, B3 - dB3, PITCH_OS_PERCENT, PITCH_TP_S)
    Acl = design.depth_cascade_matrix(A_pr, B_pr, g.K_theta_p, g.K_theta_d, K_PZ, U0)
    ev = exact.eigvals(Acl)
    pair = ev[np.argmax(ev.imag)]
    real = ev[np.argmin(np.abs(ev.imag))]
    alt = np.array(exact.quadratic_roots(-A33, -A32 + K_PZ * B3))  # 1 + K_pz G_theta(s) = 0
    alt_up = alt[np.argmax(alt.imag)]
    values = {
        "pitch.K_theta_p": g.K_theta_p,
        "pitch.K_theta_d": g.K_theta_d,
        "depth.closed_loop_poles_re": float(pair.real),
        "depth.closed_loop_poles_im": float(pair.imag),
        "pitch.zeta": g.zeta,
        "pitch.omega_n": g.omega_n,
    }
    tol = {
        "pitch.K_theta_p": (abs(g_hi.K_theta_p - g_lo.K_theta_p) / 2
                            + half_unit(P["pitch.K_theta_p"])),
        "pitch.K_theta_d": (abs(g_hi.K_theta_d - g_lo.K_theta_d) / 2
                            + half_unit(P["pitch.K_theta_d"])),
        "depth.closed_loop_poles_re": half_unit(P["depth.closed_loop_poles_re"]) * 4,
        "depth.closed_loop_poles_im": half_unit(P["depth.closed_loop_poles_im"]) * 4,
        "pitch.zeta": 0.0,
        "pitch.omega_n": 0.0,
    }
    extras = {"p1": float(real.real), "alt_re": float(alt_up.real),
              "alt_im": float(alt_up.imag)}
    return values, tol, extras


def _note_values(p: VehicleParams, comp: dict[str, float]) -> dict[str, float]:
    """Numbers the notes quote, computed here so that no note carries a typed-in result."""
    from plant_server import dynamics
    from plant_server.kernel import block_inverse

    A_pr, B_pr = thesis.pitch_linear_printed()
    Jq = p.I_y - p.M_qdot
    X_u = 2.0 * p.X_uu * abs(U0)
    e_ss_printed = thesis.value("surge.e_ss")
    return {
        "G0": comp["surge.G0"],
        "X_u": X_u,
        "X_u_a": -1.0 / e_ss_printed,  # G(0) = 1/(-X_u) = e_ss
        "X_u_b": -1.0 / (1.0 / e_ss_printed - 1.0),  # 1/(1 + G(0)) = e_ss
        "minv_pp": float(block_inverse(dynamics.M(p))[3, 3]),
        "fvv_131": dc.lat_coefficients(U0, p.replace(Y_vv=-131.0))["f_v"]["v|v|"],
        "Jq": Jq,
        "A32_55": -p.W * p.z_G / Jq,
        "A33_55": p.M_uq * U0 / Jq,
        "A33_munk": (p.M_uq - p.Z_qdot) * U0 / Jq,
        "B3_55": p.M_uuds * U0**2 / Jq,
        "Wz": p.W * p.z_G,
        "Wz_impl": -A_pr[2, 1] * Jq,
        "Mq": p.M_uq * U0,
        "Mq_impl": A_pr[2, 2] * Jq,
        "Md_impl": B_pr[2, 0] * Jq,
        "Md_ratio": B_pr[2, 0] * Jq / (p.M_uuds * U0**2),
        "u0sq": U0**2,
    }


def build_records(p: VehicleParams | None = None, with_tolerance: bool = True) -> list[Record]:
    """All records of the report, computed now from ``p`` (default: the tables)."""
    p = p or default_params()
    comp = computed_values(p)
    formulas = _printed_formulas(p)
    printed_vals, printed_tol, extras = _printed_model_values()
    number_ids = [s.id for s in SPECS if s.kind == "number" and s.id in comp]
    rtol = rounding_tolerances(p, number_ids) if with_tolerance else dict.fromkeys(number_ids, 0)

    tables_g = design.pitch_pd_from_specs(
        comp["pitch.A32"], comp["pitch.A33"], comp["pitch.B3"], PITCH_OS_PERCENT, PITCH_TP_S)
    fmt = dict(_note_values(p, comp), tables_kp=tables_g.K_theta_p,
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


def eigen_rows(p: VehicleParams | None = None) -> list[tuple[str, str, str]]:
    """Open-loop eigenvalues at the cruise trim: the full model's blocks against the thesis's
    decoupled (pseudo-inverse) models."""
    from plant_server.model import trim_surge as _trim

    p = p or default_params()
    s0 = np.zeros(12)
    s0[6] = U0
    A, _ = dc.linearize_full(s0, _trim(U0, p), p)

    def eig(M: np.ndarray) -> str:
        ev = sorted(exact.eigvals(M), key=lambda z: (z.real, z.imag))
        return ", ".join(f"{round(z.real, 4) + 0.0:+.4f}"
                         + (f"{round(z.imag, 4) + 0.0:+.4f}i" if abs(z.imag) > 1e-9 else "")
                         for z in ev)

    s = dc.surge_coefficients(U0, p)
    r = dc.roll_coefficients(p)
    c = dc.lon_coefficients(U0, p)
    lat = dc.lateral_linear(U0, p)
    A_lon = np.array([[0, 0, 1],
                      [c["f_w"]["sin_theta"], c["f_w"]["w"], c["f_w"]["q"]],
                      [c["f_q"]["sin_theta"], c["f_q"]["w"], c["f_q"]["q"]]])
    A_roll = np.array([[0.0, 1.0], [r["f_p"]["sin_phi"], r["f_p"]["p"]]])
    pitch = dc.pitch_linear(U0, p)
    return [
        ("surge u", eig(A[np.ix_([6], [6])]), eig(np.array([[2 * s["f_u"]["u|u|"] * U0]]))),
        ("roll (phi, p)", eig(A[np.ix_([3, 9], [3, 9])]), eig(A_roll)),
        ("heave-pitch (theta, w, q)", eig(A[np.ix_([4, 8, 10], [4, 8, 10])]), eig(A_lon)),
        ("pitch only (theta, q), w = 0 as (5.5)", "n/a", eig(pitch.A[1:, 1:])),
        ("sway-yaw (v, r)", eig(A[np.ix_([7, 11], [7, 11])]), eig(lat.A[:2, :2])),
    ]


def render_markdown(records: list[Record]) -> str:
    out = [BEGIN, "",
           f"Open-loop eigenvalues (1/s) linearized at the trim u0 = {U0} m/s "
           f"(X_prop = {trim_surge(U0)[0]:.4f} N):", "",
           "| mode | full 6-DOF model | thesis's decoupled model |", "|---|---|---|"]
    out += [f"| {a} | {b} | {c} |" for a, b, c in eigen_rows()]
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
