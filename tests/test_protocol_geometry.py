"""protocol/geometry.py against scipy.spatial.transform.Rotation: J1 is the intrinsic ZYX
rotation Rz(psi) Ry(theta) Rx(phi), the quaternion its (w, x, y, z), and the Euler angles back."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from protocol import geometry as g
from protocol import mavlink_codec as mc
from protocol.messages import Attitude, BodyVelocity

PHI = st.floats(-math.pi, math.pi)
THETA = st.floats(-1.5, 1.5)  # away from the gimbal lock at +-90 deg
PSI = st.floats(-math.pi, math.pi)
SPEED = st.floats(-20.0, 20.0)


def _scipy(phi: float, theta: float, psi: float) -> Rotation:
    return Rotation.from_euler("ZYX", [psi, theta, phi])  # intrinsic: Rz Ry Rx


def test_zero_is_the_identity():
    assert np.array_equal(np.array(g.j1(0.0, 0.0, 0.0)), np.eye(3))
    assert g.euler_to_quaternion(0.0, 0.0, 0.0) == (1.0, 0.0, 0.0, 0.0)
    assert g.ned_velocity(0.0, 0.0, 0.0, 1.0, 2.0, 3.0) == (1.0, 2.0, 3.0)


@given(PHI, THETA, PSI)
def test_j1_is_scipys_zyx_rotation(phi, theta, psi):
    np.testing.assert_allclose(np.array(g.j1(phi, theta, psi)),
                               _scipy(phi, theta, psi).as_matrix(), atol=1e-12)


@given(PHI, THETA, PSI, SPEED, SPEED, SPEED)
def test_body_to_ned_is_the_rotation_of_the_body_velocity(phi, theta, psi, u, v, w):
    want = _scipy(phi, theta, psi).apply([u, v, w])
    np.testing.assert_allclose(g.ned_velocity(phi, theta, psi, u, v, w), want, atol=1e-10)
    assert g.body_to_ned(Attitude(phi, theta, psi), BodyVelocity(u, v, w)) == g.ned_velocity(
        phi, theta, psi, u, v, w)


@given(PHI, THETA, PSI)
def test_quaternion_is_scipys_up_to_sign(phi, theta, psi):
    w, x, y, z = g.euler_to_quaternion(phi, theta, psi)
    sx, sy, sz, sw = _scipy(phi, theta, psi).as_quat()  # scipy: scalar last
    sign = 1.0 if w * sw + x * sx + y * sy + z * sz >= 0 else -1.0
    np.testing.assert_allclose([w, x, y, z], [sign * sw, sign * sx, sign * sy, sign * sz],
                               atol=1e-12)
    assert math.isclose(w * w + x * x + y * y + z * z, 1.0, rel_tol=1e-12)


@given(PHI, THETA, PSI)
def test_quaternion_to_euler_is_scipys(phi, theta, psi):
    w, x, y, z = g.euler_to_quaternion(phi, theta, psi)
    got = g.quaternion_to_euler((w, x, y, z))
    psi_s, theta_s, phi_s = Rotation.from_quat([x, y, z, w]).as_euler("ZYX")
    # angles equal as rotations (phi, psi may come back as -pi for +pi)
    for a, b in zip(got, (phi_s, theta_s, psi_s), strict=True):
        assert math.isclose(math.remainder(a - b, 2.0 * math.pi), 0.0, abs_tol=1e-9)
    np.testing.assert_allclose(np.array(g.j1(*got)), _scipy(phi, theta, psi).as_matrix(),
                               atol=1e-9)


@pytest.mark.parametrize("a,want", [(0.0, 0.0), (math.pi, -math.pi), (-math.pi, -math.pi),
                                    (3 * math.pi / 2, -math.pi / 2), (-7.0, -7.0 + 2 * math.pi)])
def test_wrap_pi(a, want):
    assert math.isclose(g.wrap_pi(a), want, abs_tol=1e-12)
    assert -math.pi <= g.wrap_pi(a) < math.pi


def test_the_mavlink_face_uses_these_functions():
    assert mc.body_to_ned is g.body_to_ned
    assert mc.euler_to_quaternion is g.euler_to_quaternion
    assert mc.quaternion_to_euler is g.quaternion_to_euler
