"""SerialArm: the fast kinematics path against the reference forms and finite differences."""
import numpy as np
import pytest

from labkit.robot import jaco, planar
from labkit.robot.dh import SerialArm, DHJoint

RNG = np.random.default_rng(7)
TOOL = np.array([[0.0, -1.0, 0.0, 0.01], [1.0, 0.0, 0.0, -0.02], [0.0, 0.0, 1.0, 0.16], [0, 0, 0, 1.0]])
BASE = np.array([[0.0, -1.0, 0.0, 0.3], [1.0, 0.0, 0.0, -0.1], [0.0, 0.0, 1.0, 0.7], [0, 0, 0, 1.0]])
ARMS = {"jaco": jaco(), "jaco-placed": jaco(base=BASE, tool=TOOL), "planar": planar()}


def fd_jacobian(arm, q, h=1e-6):
    """Central differences of the tool position and of the tool rotation (as omega)."""
    jac = np.empty((6, arm.n))
    for i in range(arm.n):
        dq = np.zeros(arm.n)
        dq[i] = h
        tp, tm = arm.ee_pose(q + dq), arm.ee_pose(q - dq)
        jac[:3, i] = (tp[:3, 3] - tm[:3, 3]) / (2 * h)
        rdot = (tp[:3, :3] - tm[:3, :3]) / (2 * h)
        skew = rdot @ arm.ee_pose(q)[:3, :3].T  # = [omega]x
        jac[3:, i] = (skew[2, 1], skew[0, 2], skew[1, 0])
    return jac


@pytest.mark.parametrize("name", ARMS)
def test_jacobian_matches_central_differences(name):
    arm = ARMS[name]
    worst = 0.0
    for _ in range(25):
        q = arm.random_q(RNG)
        worst = max(worst, np.abs(arm.jacobian(q) - fd_jacobian(arm, q)).max())
    assert worst <= 1e-6, worst


@pytest.mark.parametrize("name", ARMS)
def test_jacobian_of_an_other_point_on_the_last_link(name):
    arm = ARMS[name]
    q = arm.random_q(RNG)
    offset = np.array([0.03, -0.02, 0.05])  # in the tool frame
    point = lambda q: arm.ee_pose(q)[:3, :3] @ offset + arm.ee_pose(q)[:3, 3]
    h = 1e-6
    fd = np.column_stack([(point(q + h * e) - point(q - h * e)) / (2 * h) for e in np.eye(arm.n)])
    assert np.abs(arm.jacobian(q, point=point(q))[:3] - fd).max() <= 1e-6


@pytest.mark.parametrize("name", ARMS)
def test_fast_kinematics_equals_reference_forms(name):
    arm = ARMS[name]
    for _ in range(20):
        q = arm.random_q(RNG)
        pose, jac = arm.kinematics(q)
        assert np.allclose(pose, arm.ee_pose(q), atol=1e-12)
        assert np.allclose(jac, arm.jacobian(q), atol=1e-12)
        frames = arm.frames(q)
        assert np.allclose(frames[0], arm.base)
        assert np.allclose(frames[-1] @ arm.tool, pose, atol=1e-12)
        assert np.allclose(frames[:, 3], [0, 0, 0, 1])


def test_bad_shapes_are_rejected():
    with pytest.raises(ValueError, match="q_max"):
        SerialArm("bad", (DHJoint(1.0, 0.0, 0.0),), q_min=[0.0], q_max=[0.0, 1.0], qd_max=[1.0])
    with pytest.raises(ValueError, match="4x4"):
        jaco(base=np.eye(3))


def test_random_q_respects_limits_and_limits_check():
    arm = jaco()
    for _ in range(100):
        q = arm.random_q(RNG, margin=0.1)
        assert arm.within_limits(q)
        assert np.all(q[1:3] >= arm.q_min[1:3] + 0.1)
    assert not arm.within_limits(np.radians([0, 40, 180, 0, 0, 0]))
