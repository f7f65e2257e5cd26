"""The matrices of eq. (3.75), built from their block definitions (the readable reference).

    eta_dot = J(eta) v                                         (2.9) with (2.5), (2.8)
    M v_dot + C(v) v + D(v) v + L(v) v + g(eta) = T(v) Gamma   (3.75)

Everything here is plain numpy and follows the thesis's symbols one to one; it is the model's
specification. :mod:`plant_server.model` evaluates the same equation fast (scalar code generated
from these matrices) and is tested against :func:`derivatives_reference`.

Conventions, written down once: NED earth frame (z down); body frame forward-starboard-down;
Euler angles ZYX (psi, then theta, then phi), radians; SNAME coefficient names (3.48)-(3.74).
C(v) is assembled from the general block forms (3.39) and (3.52), not from the printed expanded
matrices (3.40), (3.56), (3.67), (3.68), which carry typos (see docs/reproduction.md).
"""

from __future__ import annotations

import numpy as np

from plant_server.params import VehicleParams

# Index names for the 12-element state and the 4-element input, in the public order.
X, Y, Z, PHI, THETA, PSI, U, V, W, P, Q, R = range(12)
X_PROP, K_PROP, DELTA_S, DELTA_R = range(4)
STATE_NAMES = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
STATE_UNITS = ("m", "m", "m", "rad", "rad", "rad", "m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s")
INPUT_NAMES = ("X_prop", "K_prop", "delta_s", "delta_r")
INPUT_UNITS = ("N", "N m", "rad", "rad")


def S(lam: np.ndarray) -> np.ndarray:
    """Skew-symmetric cross-product matrix (3.37): S(a) b = a x b."""
    l1, l2, l3 = lam
    return np.array([[0.0, -l3, l2], [l3, 0.0, -l1], [-l2, l1, 0.0]])


def J1(phi: float, theta: float, psi: float) -> np.ndarray:
    """Linear velocity transformation body -> earth (2.3), expanded as (2.5)."""
    cph, sph = np.cos(phi), np.sin(phi)
    cth, sth = np.cos(theta), np.sin(theta)
    cps, sps = np.cos(psi), np.sin(psi)
    return np.array(
        [
            [cps * cth, -sps * cph + cps * sth * sph, sps * sph + cps * cph * sth],
            [sps * cth, cps * cph + sph * sth * sps, -cps * sph + sth * sps * cph],
            [-sth, cth * sph, cth * cph],
        ]
    )


def J1_from_rotations(phi: float, theta: float, psi: float) -> np.ndarray:
    """J1 = C_z^T C_y^T C_x^T from the elementary rotations (2.2), to check (2.5) against."""
    cph, sph = np.cos(phi), np.sin(phi)
    cth, sth = np.cos(theta), np.sin(theta)
    cps, sps = np.cos(psi), np.sin(psi)
    Cx = np.array([[1, 0, 0], [0, cph, sph], [0, -sph, cph]])
    Cy = np.array([[cth, 0, -sth], [0, 1, 0], [sth, 0, cth]])
    Cz = np.array([[cps, sps, 0], [-sps, cps, 0], [0, 0, 1]])
    return Cz.T @ Cy.T @ Cx.T


def J2(phi: float, theta: float) -> np.ndarray:
    """Euler-rate transformation (2.8); singular at theta = +-90 deg."""
    cph, sph = np.cos(phi), np.sin(phi)
    cth, tth = np.cos(theta), np.tan(theta)
    return np.array(
        [[1.0, sph * tth, cph * tth], [0.0, cph, -sph], [0.0, sph / cth, cph / cth]]
    )


def J(eta: np.ndarray) -> np.ndarray:
    """The 6x6 kinematic transformation (2.9)."""
    out = np.zeros((6, 6))
    out[:3, :3] = J1(eta[3], eta[4], eta[5])
    out[3:, 3:] = J2(eta[3], eta[4])
    return out


def r_G(p: VehicleParams) -> np.ndarray:
    return np.array([p.x_G, p.y_G, p.z_G])


def r_B(p: VehicleParams) -> np.ndarray:
    return np.array([p.x_B, p.y_B, p.z_B])


def I_0(p: VehicleParams) -> np.ndarray:
    """Inertia tensor about the body origin (3.5)."""
    return np.array(
        [[p.I_x, -p.I_xy, -p.I_xz], [-p.I_xy, p.I_y, -p.I_yz], [-p.I_xz, -p.I_yz, p.I_z]]
    )


def M_RB(p: VehicleParams) -> np.ndarray:
    """Rigid-body inertia (3.36): [[m I, -m S(r_G)], [m S(r_G), I_0]]."""
    out = np.zeros((6, 6))
    out[:3, :3] = p.m * np.eye(3)
    out[:3, 3:] = -p.m * S(r_G(p))
    out[3:, :3] = p.m * S(r_G(p))
    out[3:, 3:] = I_0(p)
    return out


def M_A(p: VehicleParams) -> np.ndarray:
    """Added inertia (3.51) reduced by the xy and xz symmetry (3.55)."""
    return -np.array(
        [
            [p.X_udot, 0, 0, 0, 0, 0],
            [0, p.Y_vdot, 0, 0, 0, p.Y_rdot],
            [0, 0, p.Z_wdot, 0, p.Z_qdot, 0],
            [0, 0, 0, p.K_pdot, 0, 0],
            [0, 0, p.M_wdot, 0, p.M_qdot, 0],
            [0, p.N_vdot, 0, 0, 0, p.N_rdot],
        ],
        dtype=float,
    )


def M(p: VehicleParams) -> np.ndarray:
    """Total inertia M = M_RB + M_A (3.66)."""
    return M_RB(p) + M_A(p)


def coriolis_from_blocks(Mx: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """The general block form shared by (3.39) and (3.52) for a 6x6 inertia ``Mx``:

        C(v) = [[0, -S(M11 v1 + M12 v2)], [-S(M11 v1 + M12 v2), -S(M21 v1 + M22 v2)]]
    """
    v1, v2 = nu[:3], nu[3:]
    a = Mx[:3, :3] @ v1 + Mx[:3, 3:] @ v2
    b = Mx[3:, :3] @ v1 + Mx[3:, 3:] @ v2
    out = np.zeros((6, 6))
    out[:3, 3:] = -S(a)
    out[3:, :3] = -S(a)
    out[3:, 3:] = -S(b)
    return out


def C_RB(p: VehicleParams, nu: np.ndarray) -> np.ndarray:
    """Rigid-body Coriolis and centripetal matrix (3.39)."""
    return coriolis_from_blocks(M_RB(p), nu)


def C_A(p: VehicleParams, nu: np.ndarray) -> np.ndarray:
    """Hydrodynamic (added-mass) Coriolis and centripetal matrix (3.52)."""
    return coriolis_from_blocks(M_A(p), nu)


def C(p: VehicleParams, nu: np.ndarray) -> np.ndarray:
    """C(v) = C_RB(v) + C_A(v)."""
    return C_RB(p, nu) + C_A(p, nu)


def D_linear(p: VehicleParams) -> np.ndarray:
    """The linear part of D(v) (3.48); zero for the tables' REMUS (no linear terms given)."""
    return -np.array(
        [
            [p.X_u, 0, 0, 0, 0, 0],
            [0, p.Y_v, 0, 0, 0, p.Y_r],
            [0, 0, p.Z_w, 0, p.Z_q, 0],
            [0, 0, 0, p.K_p, 0, 0],
            [0, 0, p.M_w, 0, p.M_q, 0],
            [0, p.N_v, 0, 0, 0, p.N_r],
        ],
        dtype=float,
    )


def D_quadratic_coeffs(p: VehicleParams) -> np.ndarray:
    """The quadratic coefficients of D(v) (3.48), before multiplying column j by |v_j|."""
    return np.array(
        [
            [p.X_uu, 0, 0, 0, 0, 0],
            [0, p.Y_vv, 0, 0, 0, p.Y_rr],
            [0, 0, p.Z_ww, 0, p.Z_qq, 0],
            [0, 0, 0, p.K_pp, 0, 0],
            [0, 0, p.M_ww, 0, p.M_qq, 0],
            [0, p.N_vv, 0, 0, 0, p.N_rr],
        ],
        dtype=float,
    )


def D(p: VehicleParams, nu: np.ndarray) -> np.ndarray:
    """Hydrodynamic damping matrix (3.48): D(v) = -[linear] - [quadratic * |v_j|]."""
    return D_linear(p) - D_quadratic_coeffs(p) * np.abs(nu)[None, :]


def L(p: VehicleParams, nu: np.ndarray) -> np.ndarray:
    """Body and fin lift matrix (3.69), the Table 3.5 coefficients times u."""
    u = nu[0]
    return -u * np.array(
        [
            [0, 0, 0, 0, 0, 0],
            [0, p.Y_uv, 0, 0, 0, p.Y_ur],
            [0, 0, p.Z_uw, 0, p.Z_uq, 0],
            [0, 0, 0, 0, 0, 0],
            [0, 0, p.M_uw, 0, p.M_uq, 0],
            [0, p.N_uv, 0, 0, 0, p.N_ur],
        ],
        dtype=float,
    )


def g(p: VehicleParams, eta: np.ndarray) -> np.ndarray:
    """Restoring forces and moments g(eta) = -tau_HS from (3.42)-(3.45), general r_G and r_B."""
    phi, theta = eta[3], eta[4]
    R = J1(phi, theta, eta[5])
    f_G = R.T @ np.array([0.0, 0.0, p.W])
    f_B = R.T @ np.array([0.0, 0.0, p.B])
    tau_hs = np.concatenate([f_G - f_B, np.cross(r_G(p), f_G) - np.cross(r_B(p), f_B)])
    return -tau_hs


def T(p: VehicleParams, u: float) -> np.ndarray:
    """Input matrix (3.73): tau_fin + tau_P = T(u) Gamma with Gamma = [X_prop K_prop ds dr]."""
    u2 = u * u
    return np.array(
        [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, p.Y_uudr * u2],
            [0.0, 0.0, p.Z_uuds * u2, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, p.M_uuds * u2, 0.0],
            [0.0, 0.0, 0.0, p.N_uudr * u2],
        ]
    )


def current_body(eta: np.ndarray, current_ned: np.ndarray) -> np.ndarray:
    """nu_c = [J1(eta)^T v_c^n ; 0]: an irrotational current v_c^n (NED, m/s) in the body
    frame (Fossen 2011, Sec. 10.3)."""
    out = np.zeros(6)
    out[:3] = J1(eta[3], eta[4], eta[5]).T @ np.asarray(current_ned, dtype=float)
    return out


def generalized_force(p: VehicleParams, state: np.ndarray, inputs: np.ndarray,
                      current_ned: np.ndarray | None = None) -> np.ndarray:
    """Right-hand side of M v_dot = T Gamma - C v - D v - L v - g (3.75).

    With a current v_c^n (NED, constant; Fossen 2011, Sec. 10.3): the rigid-body terms on v,
    the hydrodynamic ones on v_r = v - nu_c, and M_A nu_c_dot (nu_c_dot = [-S(w) v_c ; 0],
    the constant NED current seen from the turning body) on the right-hand side:
    M v_dot = T(u_r) Gamma - C_RB(v) v - C_A(v_r) v_r - D(v_r) v_r - L(v_r) v_r - g
    + M_A nu_c_dot."""
    eta, nu = state[:6], state[6:]
    if current_ned is None:
        return (
            T(p, nu[0]) @ inputs
            - C(p, nu) @ nu
            - D(p, nu) @ nu
            - L(p, nu) @ nu
            - g(p, eta)
        )
    nu_c = current_body(eta, current_ned)
    nu_r = nu - nu_c
    nu_c_dot = np.concatenate([-S(nu[3:]) @ nu_c[:3], np.zeros(3)])
    return (
        T(p, nu_r[0]) @ inputs
        - C_RB(p, nu) @ nu
        - C_A(p, nu_r) @ nu_r
        - D(p, nu_r) @ nu_r
        - L(p, nu_r) @ nu_r
        - g(p, eta)
        + M_A(p) @ nu_c_dot
    )


def derivatives_reference(
    state: np.ndarray, inputs: np.ndarray, p: VehicleParams,
    current_ned: np.ndarray | None = None,
) -> np.ndarray:
    """eq. (3.75) in matrix form, solved with numpy: the specification of model.derivatives
    (``current_ned``: an ocean current, see :func:`generalized_force`; eta_dot = J(eta) v
    stays on the vehicle's velocity over ground)."""
    state = np.asarray(state, dtype=float)
    inputs = np.asarray(inputs, dtype=float)
    eta, nu = state[:6], state[6:]
    nu_dot = np.linalg.solve(M(p), generalized_force(p, state, inputs, current_ned))
    return np.concatenate([J(eta) @ nu, nu_dot])


def kinetic_energy(p: VehicleParams, nu: np.ndarray) -> float:
    """0.5 v^T M v: rigid body plus added-mass (fluid) kinetic energy."""
    return 0.5 * float(nu @ M(p) @ nu)


def potential_energy(p: VehicleParams, eta: np.ndarray) -> float:
    """Potential whose gradient gives g(eta): -(W - B) z - (W r_G - B r_B) . n_body, with
    n_body = J1^T e_z the body-frame direction of gravity (z is down: a heavy vehicle loses
    potential energy as it sinks)."""
    n_body = J1(eta[3], eta[4], eta[5]).T @ np.array([0.0, 0.0, 1.0])
    c = p.W * r_G(p) - p.B * r_B(p)
    return float(-(p.W - p.B) * eta[2] - c @ n_body)
