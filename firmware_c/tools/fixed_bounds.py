"""The error bound of the Q16.16 build, derived from its resolution (firmware_c/README.md,
"Fixed-point error bounds"); the AP_FIXED_* tolerances of firmware_c/tests/ap_tolerances.h are
these numbers rounded up.

    .venv/bin/python firmware_c/tools/fixed_bounds.py

A running (first-order forward) error analysis of the C fixed-point code, operation by
operation in the C code's order, along each recorded mission of tests/vectors/: every quantity
carries its exact value v (the Python mirror's double) and a bound e on |fixed - exact|:

    conversion of an input, reference, parameter x  e = |Q(x) - x| (<= 0.5 LSB; 0 if exact)
    a +- b (exact in fixed point)                   e = ea + eb
    a * b (rounded)                                 e = |a| eb + |b| ea + ea eb + 0.5 LSB
    a / b (rounded)                                 e = (ea + |a/b| eb) / (|b| - eb) + 0.5 LSB
    sin, cos, tanh (slope <= 1, ap_fix.h bound)     e = ea + 0.51 LSB
    sat, min, max (1-Lipschitz in every argument)   e = max of the arguments' e
    wrap_pi (identity on [-pi, pi), period 2 pi_Q)  e = ea + turns |2 pi - 2 pi_Q|
    integrators (Q32.32, exact products)            e_I(k+1) = e_I(k) + |err| e_dt + dt e_err
                                                               + e_err e_dt; read-out + 0.5 LSB
    surge ramp (Q32.32)                             e_uref(k+1) = max(e_ud, e_uref(k) + e_step)

It assumes the fixed build takes the same branches as Python (depth mode, which saturation
bound, the cascaded heading's rate limit, the measured actuators' limits that hold the
integrators), which the parity tests check tick by tick (mode and the measured-actuator limits
exact; saturation flags equal except within the tolerance of the limit), and it refuses a tick
where a wrap lies within the error of the branch cut. The bound of an output is the largest
per-tick bound over the mission. Vectorised over the ticks with numpy.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import fwbuild  # noqa: E402
import gen_vectors  # noqa: E402

LSB = 2.0**-16
HALF = LSB / 2
FN = 0.51 * LSB  # ap_fix_sin, ap_fix_cos, ap_fix_tanh (tests/test_fix.c)
PI_Q = 205887 * LSB


def _q_err(x) -> np.ndarray:
    """|Q16.16(x) - x| for the conversion rule of ap_host_from_double (ties away)."""
    x = np.asarray(x, dtype=float)
    v = x * 65536.0
    r = np.where(v >= 0, np.floor(v + 0.5), -np.floor(-v + 0.5))
    return np.abs(r / 65536.0 - x)


class E:
    """Exact value(s) and a bound on the fixed build's absolute error."""

    __slots__ = ("e", "v")

    def __init__(self, v, e=0.0) -> None:
        self.v = np.asarray(v, dtype=float)
        self.e = np.broadcast_to(np.asarray(e, dtype=float), self.v.shape).copy()


def q(x) -> E:
    """An input, reference or parameter converted to Q16.16."""
    return E(x, _q_err(x))


def add(a: E, b: E) -> E:
    return E(a.v + b.v, a.e + b.e)


def sub(a: E, b: E) -> E:
    return E(a.v - b.v, a.e + b.e)


def neg(a: E) -> E:
    return E(-a.v, a.e)


def absv(a: E) -> E:
    return E(np.abs(a.v), a.e)


def mul(a: E, b: E) -> E:
    return E(a.v * b.v, np.abs(a.v) * b.e + np.abs(b.v) * a.e + a.e * b.e + HALF)


def div(a: E, b: E) -> E:
    margin = np.abs(b.v) - b.e
    if np.any(margin <= 0):
        raise ValueError("division by a quantity whose error reaches zero")
    return E(a.v / b.v, (a.e + np.abs(a.v / b.v) * b.e) / margin + HALF)


def fn(f, a: E) -> E:
    return E(f(a.v), a.e + FN)


def sat(x: E, lo: E, hi: E) -> E:
    return E(np.clip(x.v, lo.v, hi.v), np.maximum(np.maximum(x.e, lo.e), hi.e))


def sat_sym(x: E, limit: E) -> E:
    return sat(x, neg(limit), limit)


def vmax(a: E, b: E) -> E:
    return E(np.maximum(a.v, b.v), np.maximum(a.e, b.e))


def wrap(a: E) -> E:
    turns = np.floor((a.v + math.pi) / (2 * math.pi))
    w = a.v - 2 * math.pi * turns
    near_cut = np.abs(np.abs(w) - math.pi) <= a.e + 2 * LSB
    if np.any(near_cut & (np.abs(a.v) > 1.0)):
        raise ValueError("a wrapped angle lies within its error of the branch cut")
    return E(w, a.e + np.abs(turns) * abs(2 * math.pi - 2 * PI_Q))


def where(cond, a: E, b: E) -> E:
    return E(np.where(cond, a.v, b.v), np.where(cond, a.e, b.e))


def integrator(err: E, dt: E, active: np.ndarray) -> E:
    """integ(k) before tick k's update: sum of err*dt over the earlier active ticks, exact in
    Q32.32 for the represented err and dt; read out with one rounding."""
    inc_v = np.where(active, err.v * dt.v, 0.0)
    inc_e = np.where(active, np.abs(err.v) * dt.e + dt.v * err.e + err.e * dt.e, 0.0)
    v = np.concatenate([[0.0], np.cumsum(inc_v)[:-1]])
    e = np.concatenate([[0.0], np.cumsum(inc_e)[:-1]])
    return E(v, e + HALF)


def _col(head, data, name):
    return data[:, head["cols"].index(name)]


def mission_bounds(name: str) -> dict[str, float]:
    """Per output and telemetry value: the largest per-tick bound over vector set ``name``."""
    return {k: float(e.max()) for k, e in tick_bounds(name).items()}


def tick_bounds(name: str) -> dict[str, np.ndarray]:
    """Per output and telemetry value: the bound at every tick of vector set ``name``."""
    from autopilot import Autopilot
    from hil.cbinding import design_all

    head, data = gen_vectors.load(name)
    sc = gen_vectors.scenario_for(name)
    cfg = sc.autopilot
    ap = Autopilot(cfg, sc.schedule)
    prm = design_all(cfg, ap.model)
    n = len(data)

    def P(unit: str, field: str) -> E:  # a parameter, broadcast over the ticks
        return q(np.full(n, float(getattr(prm[unit], field))))

    def M(unit: str, field: str) -> E:
        return q(np.full(n, float(getattr(prm[unit].model, field))))

    def S(col: str) -> E:  # a recorded input
        return q(_col(head, data, col))

    out: dict[str, np.ndarray] = {}
    dt = q(np.full(n, 1.0 / cfg.rate_hz))
    flags = gen_vectors.unpack_flags(_col(head, data, "flags"))

    # --- the references and the surge ramp (ap_step) ---------------------------------------
    seg = flags["segment"]
    segs = sc.schedule.segments
    u_d = q(np.array([segs[i].u_m_s for i in seg]))
    depth_d = q(np.array([segs[i].depth_m for i in seg]))
    psi_d = q(np.array([segs[i].heading_rad for i in seg]))
    u_ref_v = _col(head, data, "u_ref")
    step = cfg.surge_accel_max_m_s2 / cfg.rate_hz
    step_e = abs(round(step * 2**32) / 2**32 - step)
    prev_v = np.concatenate([[float(data[0, head["cols"].index("u")])], u_ref_v[:-1]])
    ur_e = np.empty(n)
    prev_e = float(_q_err(prev_v[0]))
    for k in range(n):  # u_ref = clamp(u_d, u_ref - step, u_ref + step), 1-Lipschitz
        ur_e[k] = max(u_d.e[k], prev_e + step_e)
        prev_e = ur_e[k]
    prev_ur_e = np.concatenate([[float(_q_err(prev_v[0]))], ur_e[:-1]])
    du_v = u_ref_v - prev_v
    safely_clamped = np.abs(u_d.v - prev_v) - step > u_d.e + prev_ur_e + step_e
    du = E(du_v, np.where(safely_clamped, step_e, ur_e + prev_ur_e))
    # du (Q32.32) / dt (Q16.16): one rounding
    u_ref_dot = E(du.v / dt.v, (du.e + np.abs(du.v / dt.v) * dt.e) / (dt.v - dt.e) + HALF)
    u_ref = E(u_ref_v, ur_e + HALF)  # ap_integ_value
    out["U_REF"], out["U_REF_DOT"] = u_ref.e, u_ref_dot.e
    out["DEPTH_REF"], out["PSI_REF"] = depth_d.e, psi_d.e

    # --- surge ---------------------------------------------------------------------------------
    u = S("u")
    if cfg.surge == "feedback_linearization":
        p = "surge_fl"
        e_u = sub(u, u_ref)
        sat_flag = flags["sat_surge"].astype(bool)
        x_py = _col(head, data, "x_prop")
        # Python integrates unless saturated, or the measured thrust limited, in the direction
        # the error pushes (push = -e_u)
        high = (sat_flag & (x_py > 0)) | flags["lim_x_prop_up"].astype(bool)
        low = (sat_flag & (x_py < 0)) | flags["lim_x_prop_down"].astype(bool)
        active = ~((high & (-e_u.v > 0)) | (low & (-e_u.v < 0)))
        integ = integrator(e_u, dt, active)
        f_u = add(mul(mul(P(p, "f_uu"), u), absv(u)), P(p, "f_u0"))
        num = add(neg(f_u), u_ref_dot)
        num = sub(num, mul(P(p, "K_p_u"), e_u))
        num = sub(num, mul(P(p, "K_i_u"), integ))
        x = sat(div(num, P(p, "b_u")), P(p, "x_prop_min_n"), P(p, "x_prop_max_n"))
    else:
        p = "surge_p"
        x = sat(mul(P(p, "K_P_u"), sub(u_ref, u)), P(p, "x_prop_min_n"), P(p, "x_prop_max_n"))
    out["X_PROP"] = x.e

    # --- roll ----------------------------------------------------------------------------------
    r_ = "roll_backstepping"
    phi, pr = S("phi"), S("p")
    f_p = add(mul(P(r_, "f_sin_phi"), fn(np.sin, phi)), mul(mul(P(r_, "f_pp"), pr), absv(pr)))
    y_p = add(pr, mul(P(r_, "lam"), phi))
    num = sub(mul(neg(P(r_, "lam")), pr), f_p)
    num = sub(num, mul(P(r_, "alpha"), y_p))
    k_prop = sat_sym(div(num, P(r_, "b_p")), P(r_, "k_prop_max_nm"))
    out["K_PROP"] = k_prop.e

    # --- depth ---------------------------------------------------------------------------------
    z, theta, qq, w = S("z"), S("theta"), S("q"), S("w")
    if cfg.depth == "switched":
        d = "depth_switched"
        if not prm[d].fq_w_terms:  # Sec 5.3's f_q: evaluated at w = 0 (exact zeros)
            w = E(np.zeros(n))
        fq = mul(M(d, "sin_theta"), fn(np.sin, theta))
        fq = add(fq, mul(M(d, "cos_theta"), fn(np.cos, theta)))
        fq = add(fq, mul(M(d, "w"), w))
        fq = add(fq, mul(M(d, "q"), qq))
        fq = add(fq, mul(mul(M(d, "w_abs_w"), w), absv(w)))
        fq = add(fq, mul(mul(M(d, "q_abs_q"), qq), absv(qq)))
        fq = add(fq, mul(mul(M(d, "w2"), w), w))
        fq = add(fq, mul(mul(M(d, "q2"), qq), qq))
        fq = add(fq, mul(mul(M(d, "wq"), w), qq))
        fq = add(fq, M(d, "const"))
        b_q = M(d, "b_q")
        e = sub(z, depth_d)
        mu1, mu2, mu3 = P(d, "mu1"), P(d, "mu2"), P(d, "mu3")
        uu = vmax(u, P(d, "u_min"))
        s1 = add(add(mu1, mu2), mu3)
        s2 = add(add(mul(mu1, mu2), mul(mu1, mu3)), mul(mu2, mu3))
        s3 = mul(mul(mu1, mu2), mu3)
        num = div(mul(s3, e), uu)
        num = sub(num, mul(s2, theta))
        num = sub(num, mul(s1, qq))
        near = div(sub(num, fq), b_q)
        th_near = div(mul(mu1, e), uu)
        tb = P(d, "theta_bar")
        th_far = where(e.v < 0, neg(tb), tb)
        a, b = P(d, "mu1_t"), P(d, "mu2_t")
        num = sub(mul(mul(neg(a), b), sub(theta, th_far)), fq)
        far = div(sub(num, mul(add(a, b), qq)), b_q)
        is_near = flags["depth_mode"] == 0
        delta_s = sat_sym(where(is_near, near, far), P(d, "delta_max"))
        theta_d = where(is_near, th_near, th_far)
    else:
        d = "depth_cascaded"
        e_z = sub(depth_d, z)
        held = (flags["sat_depth"] | flags["lim_delta_s_up"] | flags["lim_delta_s_down"])
        integ = integrator(e_z, dt, ~held.astype(bool))
        theta_raw = add(mul(P(d, "K_pz"), e_z), mul(P(d, "K_iz"), integ))
        theta_d = sat_sym(theta_raw, P(d, "theta_max"))
        raw = sub(mul(P(d, "K_theta_p"), sub(theta_d, theta)), mul(P(d, "K_theta_d"), qq))
        delta_s = sat_sym(raw, P(d, "delta_max"))
    out["DELTA_S"], out["THETA_D"] = delta_s.e, theta_d.e

    # --- heading -------------------------------------------------------------------------------
    psi, v, r = S("psi"), S("v"), S("r")
    zero = E(np.zeros(n))
    if cfg.heading == "sims":
        h = "heading_sims"
        e_psi = wrap(sub(psi, psi_d))
        sigma = add(add(mul(P(h, "h_v"), v), mul(P(h, "h_r"), r)), mul(P(h, "h_psi"), e_psi))
        vav, rar = absv(v), absv(r)
        fv = add(mul(mul(M(h, "fv_vv"), v), vav), mul(mul(M(h, "fv_rr"), r), rar))
        fr = add(mul(mul(M(h, "fr_vv"), v), vav), mul(mul(M(h, "fr_rr"), r), rar))
        h_f = add(mul(P(h, "h_v"), fv), mul(P(h, "h_r"), fr))
        u_hat = neg(add(add(mul(P(h, "k_v"), v), mul(P(h, "k_r"), r)),
                        mul(P(h, "k_psi"), e_psi)))
        num = sub(sub(mul(P(h, "h_psi"), zero), h_f),
                  mul(P(h, "eta"), fn(np.tanh, div(sigma, P(h, "phi")))))
        delta_r = sat_sym(add(u_hat, div(num, P(h, "h_B"))), P(h, "delta_max"))
    else:
        h = "heading_cascaded"
        r_cmd = mul(P(h, "K_psi"), wrap(sub(psi_d, psi)))
        r_d = sat_sym(r_cmd, P(h, "r_max"))
        rate_limited = np.abs(r_cmd.v) > P(h, "r_max").v
        r_d_dot = where(rate_limited, zero, mul(P(h, "K_psi"), sub(zero, r)))
        e_r = sub(r, r_d)
        f_r = add(add(mul(M(h, "fr_v"), v), mul(M(h, "fr_r"), r)),
                  mul(mul(M(h, "fr_vv"), v), absv(v)))
        f_r = add(f_r, mul(mul(M(h, "fr_rr"), r), absv(r)))
        num = sub(add(neg(f_r), r_d_dot), mul(P(h, "K_r"), e_r))
        delta_r = sat_sym(div(num, M(h, "b_r")), P(h, "delta_max"))
        sigma = e_r
    out["DELTA_R"], out["SIGMA"] = delta_r.e, sigma.e
    return out


def derived_bounds() -> dict[str, float]:
    """Per quantity: the larger of the two missions' bounds, and for the references at least
    the conversion bound of any value (0.5 LSB; the mission's depths happen to be exact)."""
    per = [mission_bounds(name) for name in gen_vectors.SETS]
    out = {k: max(p[k] for p in per) for k in per[0]}
    for k in ("DEPTH_REF", "PSI_REF"):
        out[k] = max(out[k], HALF)
    return out


def main() -> int:
    bounds = derived_bounds()
    header = fwbuild.tolerances()["FIXED"]
    print(f"{'quantity':12s} {'derived bound':>14s} {'ap_tolerances.h':>16s}")
    for k, b in bounds.items():
        print(f"{k:12s} {b:14.3e} {header.get(k, float('nan')):16.3e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
