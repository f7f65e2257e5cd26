"""The reproduction's numbers: what the model gives, what the printed formulas and the printed
pitch model give, and the rounding tolerances (the kinds of record: :mod:`hil.reports.reproduce`).

Owns every computed value of the records: :func:`computed_values` (the tables' model:
:mod:`plant_server.decoupled`, the exact trim), :func:`printed_formulas` (a printed expression
evaluated with the table values), :func:`printed_model_values` (gains and poles from the printed
pitch model (5.7)), :func:`note_values` (the numbers the notes quote) and the tolerances
(:func:`rounding_tolerances`: the change the tables' three printed digits can cause, by central
differences; :func:`half_unit`: half a unit in a printed number's last digit). Every number is
exact or IEEE-deterministic (:mod:`plant_server.exact`): the same on every CPU.
"""

from __future__ import annotations

import math

import numpy as np

from autopilot import design
from hil.reports import thesis
from hil.reports.thesis import PRINTED as P
from plant_server import decoupled as dc
from plant_server import exact
from plant_server.model import trim_surge
from plant_server.params import VehicleParams

U0 = thesis.U0
PITCH_OS_PERCENT = thesis.PITCH_OS_PERCENT
PITCH_TP_S = thesis.PITCH_TP_S
K_PZ = thesis.K_PZ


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


def printed_formulas(p: VehicleParams) -> dict[str, float]:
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

def printed_model_values() -> tuple[dict[str, float], dict[str, float], dict[str, float]]:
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


def note_values(p: VehicleParams, comp: dict[str, float]) -> dict[str, float]:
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
