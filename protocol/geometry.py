"""Kinematics written once for the protocol: Fossen's J1 (body -> NED velocity), ZYX Euler
angles <-> unit quaternion (w, x, y, z), and the angle wrap to [-pi, pi).

Euler ZYX (phi roll, theta pitch, psi yaw) give the attitude of the body frame (forward,
starboard, down) with respect to NED: v_ned = J1(phi, theta, psi) v_body with
J1 = Rz(psi) Ry(theta) Rx(phi), the thesis's (2.5). Pure functions on floats.
"""

from __future__ import annotations

import math

__all__ = ["body_to_ned", "euler_to_quaternion", "j1", "ned_velocity", "quaternion_to_euler",
           "wrap_pi"]


def wrap_pi(a: float) -> float:
    """``a`` wrapped into [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _j1(phi: float, theta: float, psi: float) -> tuple[float, ...]:
    """J1(phi, theta, psi) = Rz(psi) Ry(theta) Rx(phi), row by row, as one flat 9-tuple."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return (cp * ct, cp * st * sf - sp * cf, sp * sf + cp * cf * st,
            sp * ct, cf * cp + sf * st * sp, st * sp * cf - cp * sf,
            -st, ct * sf, ct * cf)


def j1(phi: float, theta: float, psi: float) -> tuple[tuple[float, float, float], ...]:
    """The rows of J1(phi, theta, psi) = Rz(psi) Ry(theta) Rx(phi), body -> NED."""
    m = _j1(phi, theta, psi)
    return m[0:3], m[3:6], m[6:9]


def ned_velocity(phi: float, theta: float, psi: float, u: float, v: float,
                 w: float) -> tuple[float, float, float]:
    """NED velocity (north, east, down) of body velocity (u, v, w): J1 (u, v, w)."""
    a, b, c, d, e, f, g, h, i = _j1(phi, theta, psi)
    return a * u + b * v + c * w, d * u + e * v + f * w, g * u + h * v + i * w


def body_to_ned(att, vel) -> tuple[float, float, float]:
    """:func:`ned_velocity` of an ``Attitude`` and a ``BodyVelocity`` (protocol.messages)."""
    return ned_velocity(att.phi_rad, att.theta_rad, att.psi_rad, vel.u_m_s, vel.v_m_s,
                        vel.w_m_s)


def euler_to_quaternion(phi: float, theta: float, psi: float) -> tuple[float, float, float, float]:
    """(w, x, y, z) of the ZYX Euler angles (body w.r.t. NED), unit norm, w >= 0 not enforced."""
    cr, sr = math.cos(0.5 * phi), math.sin(0.5 * phi)
    cp, sp = math.cos(0.5 * theta), math.sin(0.5 * theta)
    cy, sy = math.cos(0.5 * psi), math.sin(0.5 * psi)
    return (cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy)


def quaternion_to_euler(q: tuple[float, float, float, float]) -> tuple[float, float, float]:
    """ZYX Euler (phi, theta, psi) of a unit quaternion (w, x, y, z); phi, psi in [-pi, pi]."""
    w, x, y, z = q
    phi = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    theta = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    psi = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return phi, theta, psi
