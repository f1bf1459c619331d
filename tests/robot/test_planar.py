"""The planar teaching arm: closed-form forward kinematics in the x-z plane."""
import numpy as np

from labkit.robot import planar


def test_planar_fk_closed_form():
    arm, rng = planar(), np.random.default_rng(1)
    lengths = np.array([0.5, 0.4, 0.3])
    for _ in range(30):
        q = arm.random_q(rng)
        angles = np.cumsum(q)
        x, z = lengths @ np.cos(angles), lengths @ np.sin(angles)
        pose = arm.ee_pose(q)
        assert np.allclose(pose[:3, 3], [x, 0.0, z], atol=1e-12)
        # Every joint axis is world -y; the Jacobian has no y rows.
        jac = arm.jacobian(q)
        assert np.allclose(jac[[1, 3, 5]], 0.0) and np.allclose(jac[4], -1.0)
