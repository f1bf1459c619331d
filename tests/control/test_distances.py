"""Each distance Jacobian against central finite differences of the distance along q."""
import numpy as np
import pytest

from labkit.control.distances import (axis_alignment, point_line_distance, point_plane_distance,
                                      point_point_distance)
from labkit.robot import jaco, planar

RNG = np.random.default_rng(11)
ARMS = {"jaco": jaco(), "planar": planar()}


def check(arm, distance, h=1e-6):
    """max |J_D - central differences| over random q, for distance(p, J_t) -> (D, J_D)."""
    worst = 0.0
    for _ in range(20):
        q = arm.random_q(RNG)
        pose, jac = arm.kinematics(q)
        D, J = distance(pose[:3, 3], jac[:3])
        fd = []
        for e in np.eye(arm.n):
            plus = distance(arm.ee_pose(q + h * e)[:3, 3], jac[:3])[0]
            minus = distance(arm.ee_pose(q - h * e)[:3, 3], jac[:3])[0]
            fd.append((plus - minus) / (2 * h))
        worst = max(worst, np.abs(np.asarray(J) - np.array(fd).T).max())
    return worst


@pytest.mark.parametrize("arm", ARMS)
def test_plane_distance_jacobian(arm):
    normal = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    assert check(ARMS[arm], lambda p, J: point_plane_distance(p, J, normal, 0.2)) <= 1e-6


@pytest.mark.parametrize("arm", ARMS)
def test_line_distance_jacobian(arm):
    l = np.array([0.2, 0.1, 1.0]) / np.linalg.norm([0.2, 0.1, 1.0])
    assert check(ARMS[arm], lambda p, J: point_line_distance(p, J, [0.3, -0.2, 0.0], l)) <= 1e-6


@pytest.mark.parametrize("arm", ARMS)
def test_point_distance_jacobian(arm):
    assert check(ARMS[arm], lambda p, J: point_point_distance(p, J, [0.1, 0.4, 0.5])) <= 1e-6


def test_stacked_forms_equal_one_at_a_time():
    p, J = np.array([0.3, 0.1, 0.9]), RNG.normal(size=(3, 6))
    normals = RNG.normal(size=(4, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    d, Jd = point_plane_distance(p, J, normals, np.arange(4.0))
    for i in range(4):
        di, Ji = point_plane_distance(p, J, normals[i], float(i))
        assert np.isclose(d[i], di) and np.allclose(Jd[i], Ji)
    D, JD = point_line_distance(p, J, normals, normals[::-1])
    for i in range(4):
        Di, Ji = point_line_distance(p, J, normals[i], normals[3 - i])
        assert np.isclose(D[i], Di) and np.allclose(JD[i], Ji)


def test_squared_line_distance_value():
    D, _ = point_line_distance([1.0, 2.0, 5.0], np.eye(3), [1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    assert D == pytest.approx(4.0)


def test_axis_alignment_jacobian():
    arm, h = jaco(), 1e-6
    for _ in range(10):
        q = arm.random_q(RNG)
        pose, jac = arm.kinematics(q)
        _, J = axis_alignment(pose[:3, :3], jac[3:])
        fd = np.column_stack([(axis_alignment(arm.ee_pose(q + h * e)[:3, :3], jac[3:])[0]
                               - axis_alignment(arm.ee_pose(q - h * e)[:3, :3], jac[3:])[0]) / (2 * h)
                              for e in np.eye(arm.n)])
        assert np.abs(J - fd).max() <= 1e-6
