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


def test_planar_control_points_cover_every_link():
    """Every point of every link (a line) lies in a sphere of a control point on that link."""
    arm, rng = planar(), np.random.default_rng(2)
    s = np.linspace(0.0, 1.0, 101)[:, None]
    for _ in range(30):
        q = arm.random_q(rng)
        origins, centres = arm.frames(q)[:, :3, 3], arm.point_positions(q)
        for link in range(1, arm.n + 1):
            mine = [k for k, c in enumerate(arm.points) if c.link == link]
            line = origins[link - 1] + s * (origins[link] - origins[link - 1])
            gap = np.linalg.norm(line[:, None] - centres[mine][None], axis=2) - [arm.points[k].radius for k in mine]
            assert gap.min(axis=1).max() <= 1e-12
    assert max(c.radius for c in arm.points) <= 0.05
