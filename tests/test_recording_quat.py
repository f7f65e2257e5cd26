"""hil.recording.quaternions_zyx: the vehicle poses' quaternions equal scipy's intrinsic ZYX."""

import numpy as np
from scipy.spatial.transform import Rotation

from hil.recording import quaternions_zyx


def test_quaternions_equal_scipy_from_euler_zyx():
    rng = np.random.default_rng(7)
    rpy = rng.uniform(-3.5, 3.5, (5000, 3))
    rpy[:5] = 0.0
    rpy[5:10, 1] = np.pi / 2  # gimbal lock
    want = Rotation.from_euler("ZYX", rpy[:, ::-1]).as_quat()
    got = quaternions_zyx(rpy)
    assert got.shape == (5000, 4)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-15)
