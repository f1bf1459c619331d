"""The JACO against its DH table written out independently (elementary transforms)."""
import numpy as np
from scipy.optimize import minimize

from labkit.robot import jaco
from labkit.robot.jaco import DH_TABLE, Q_HOME


def rot_z(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def rot_x(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def trans(x=0.0, z=0.0):
    t = np.eye(4)
    t[0, 3], t[2, 3] = x, z
    return t


def independent_frames(q):
    """Kinova's published j2n6s300 DH table typed in again: Rz(theta) Tz(d) Tx(a) Rx(alpha)."""
    aa = np.radians(30.0)
    d4b = 0.2073 + np.sin(aa) / np.sin(2 * aa) * 0.0741
    d5b = np.sin(aa) / np.sin(2 * aa) * (0.0741 + 0.0741)
    d6b = np.sin(aa) / np.sin(2 * aa) * 0.0741 + 0.1600
    rows = [  # a, d, alpha, theta
        (0.0, 0.2755, np.pi / 2, -q[0]),
        (0.41, 0.0, np.pi, q[1] - np.pi / 2),
        (0.0, -0.0098, np.pi / 2, q[2] + np.pi / 2),
        (0.0, -d4b, np.pi / 3, q[3]),
        (0.0, -d5b, np.pi / 3, q[4] - np.pi),
        (0.0, -d6b, np.pi, q[5] + np.pi / 2),
    ]
    out = [np.eye(4)]
    for a, d, alpha, theta in rows:
        out.append(out[-1] @ rot_z(theta) @ trans(z=d) @ trans(x=a) @ rot_x(alpha))
    return np.array(out)


def test_effective_offsets_of_the_table():
    assert abs(-DH_TABLE[3].d - 0.25008) < 1e-5
    assert abs(-DH_TABLE[4].d - 0.08556) < 1e-5
    assert abs(-DH_TABLE[5].d - 0.20278) < 1e-5


def test_home_pose_against_independent_table_and_kinova():
    arm = jaco()
    assert np.allclose(arm.frames(Q_HOME), independent_frames(Q_HOME), atol=1e-12)
    p = arm.ee_pose(Q_HOME)[:3, 3]
    # Kinova publishes the home position of the j2n6s300 hand as about (0.21, -0.26, 0.51) m.
    assert np.allclose(p, [0.2142, -0.2576, 0.5109], atol=5e-4), p
    assert np.allclose(p, [0.21, -0.26, 0.51], atol=0.01)


def test_random_poses_against_independent_table():
    arm, rng = jaco(), np.random.default_rng(3)
    for _ in range(50):
        q = arm.random_q(rng)
        assert np.allclose(arm.frames(q), independent_frames(q), atol=1e-12)


def test_base_and_tool_compose():
    base = trans(x=0.5, z=0.7) @ rot_z(0.3)
    tool = trans(z=0.16)
    q = Q_HOME + 0.2
    placed = jaco(base=base, tool=tool)
    assert np.allclose(placed.ee_pose(q), base @ independent_frames(q)[-1] @ tool, atol=1e-12)


def test_reach_from_the_shoulder():
    """Kinova quotes ~0.9 m of reach; maximise the hand's distance from the shoulder."""
    arm, rng = jaco(), np.random.default_rng(0)
    shoulder = np.array([0.0, 0.0, 0.2755])
    bounds = [(lo, hi) if np.isfinite(lo) else (-4.0, 4.0) for lo, hi in zip(arm.q_min, arm.q_max)]
    dist = lambda q: np.linalg.norm(independent_frames(q)[-1][:3, 3] - shoulder)
    best = max(-minimize(lambda q: -dist(q), arm.random_q(rng), bounds=bounds).fun for _ in range(6))
    # Upper bound from the triangle inequality over the link offsets after the shoulder.
    bound = 0.41 + 0.0098 + 0.25008 + 0.08556 + 0.20278
    assert 0.90 <= best <= 0.92 < bound
    samples = [np.linalg.norm(arm.ee_pose(arm.random_q(rng))[:3, 3] - shoulder) for _ in range(2000)]
    assert max(samples) <= best + 1e-9


def test_limits_in_degrees():
    arm = jaco()
    assert np.allclose(np.degrees(arm.q_min[1:3]), [47, 19])
    assert np.allclose(np.degrees(arm.q_max[1:3]), [313, 341])
    assert np.all(np.isinf(arm.q_min[[0, 3, 4, 5]]))
    assert np.allclose(np.degrees(arm.qd_max), [36, 36, 36, 48, 48, 48])
