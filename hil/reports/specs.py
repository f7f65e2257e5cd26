"""The records of the reproduction, one :class:`Spec` each: id, equation, kind, the printed
text, and the note that explains a mismatch (its numbers filled in from
:func:`hil.reports.values.note_values`, never typed in).

Owns the list of what is compared (:data:`SPECS`) and which records are expected to mismatch
(:data:`EXPECTED_MISMATCH`, each for the reason its note gives).
"""

from __future__ import annotations

from dataclasses import dataclass

from hil.reports.thesis import PRINTED as P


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
