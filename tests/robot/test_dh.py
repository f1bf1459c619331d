"""SerialArm: the fast kinematics path against the reference forms and finite differences."""
import numpy as np
import pytest

from labkit.errors import ControlError
from labkit.robot import jaco, planar
from labkit.robot.dh import ControlPoint, DHJoint, PointKinematics, SerialArm, segment_spheres
from labkit.robot.jaco import Q_HOME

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


@pytest.mark.parametrize("name", ARMS)
def test_frames_of_many_configurations_at_once(name):
    arm = ARMS[name]
    Q = np.array([arm.random_q(RNG) for _ in range(30)])
    many = arm.frames_many(Q)
    assert many.shape == (30, arm.n + 1, 4, 4)
    assert np.abs(many - np.array([arm.frames(q) for q in Q])).max() <= 1e-12
    assert np.array_equal(arm.frames_many(Q[3]), many[3:4])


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


# ----------------------------------------------------------------------------- control points
def points_on_every_link(arm, rng):
    return tuple(ControlPoint(f"p{i}", i, rng.normal(0.0, 0.05, 3), 0.01) for i in range(1, arm.n + 1))


@pytest.mark.parametrize("name", ARMS)
def test_point_kinematics_match_finite_differences(name):
    """Positions, translation Jacobians and the tool-axis Jacobian against central differences."""
    arm, h = ARMS[name], 1e-6
    points = points_on_every_link(arm, RNG)
    kin = PointKinematics(arm, points)

    def numbers(q):  # the reference forms: frames() and the tool pose
        pose = arm.ee_pose(q)
        return np.vstack([pose[:3, 3], arm.point_positions(q, points), pose[:3, 2]])

    worst_p = worst_j = 0.0
    for _ in range(15):
        q = arm.random_q(RNG)
        P, J, a, J_a = kin(q)
        ref = numbers(q)
        worst_p = max(worst_p, np.abs(np.vstack([P, a]) - ref).max())
        fd = np.stack([(numbers(q + h * e) - numbers(q - h * e)) / (2 * h) for e in np.eye(arm.n)], axis=-1)
        worst_j = max(worst_j, np.abs(np.concatenate([J, J_a[None]]) - fd).max())
        for k, point in enumerate(points, start=1):  # the reference Jacobian of a point on a link
            assert np.allclose(J[k], arm.jacobian(q, P[k], link=point.link)[:3], atol=1e-12)
        assert np.allclose(kin.pose_jacobian(q)[1], arm.jacobian(q), atol=1e-12)
        pose, jac = kin.pose_jacobian(q)
        x, J_w = kin.x_axis(q)  # the same numbers as the pose's x axis and the angular rows
        assert np.array_equal(x, pose[:3, 0]) and np.array_equal(J_w, jac[3:])
    assert worst_p <= 1e-12 and worst_j <= 1e-6, (worst_p, worst_j)


def test_a_point_does_not_move_with_the_joints_after_its_link():
    arm = jaco()
    P, J, _, _ = PointKinematics(arm, [ControlPoint("elbow", 2, (0.1, 0.0, 0.0))])(Q_HOME)
    assert np.all(J[1][:, 2:] == 0.0) and np.all(np.abs(J[1][:, :2]).sum(axis=0) > 0.01)


def test_segment_spheres_cover_a_link_cylinder():
    """Every point of a cylinder of radius r around the segment lies in one of the spheres."""
    rng = np.random.default_rng(3)
    for count, r in ((1, 0.0), (3, 0.02), (5, 0.04)):
        joint = DHJoint(a=rng.uniform(0.1, 0.5), d=rng.uniform(-0.3, 0.3), alpha=rng.uniform(-np.pi, np.pi))
        arm = SerialArm("one", (joint,), q_min=[-np.pi], q_max=[np.pi], qd_max=[1.0])
        spheres = segment_spheres(joint, 1, count, r)
        for _ in range(5):
            q = arm.random_q(rng)
            frames = arm.frames(q)
            o0, o1 = frames[0, :3, 3], frames[1, :3, 3]
            axis = (o1 - o0) / np.linalg.norm(o1 - o0)
            u = np.cross(axis, rng.normal(size=3))
            u /= np.linalg.norm(u)
            v = np.cross(axis, u)
            s, phi = rng.uniform(0, 1, 2000), rng.uniform(0, 2 * np.pi, 2000)
            surface = o0 + s[:, None] * (o1 - o0) + r * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v)
            centres = arm.point_positions(q, spheres)
            gap = np.linalg.norm(surface[:, None] - centres[None], axis=2) - [c.radius for c in spheres]
            assert gap.min(axis=1).max() <= 1e-12


@pytest.mark.parametrize("make, match", [
    (lambda: ControlPoint("x", 1, radius=-0.1), "radius"),
    (lambda: ControlPoint("x", 1, offset=(0.0, 1.0)), "offset"),
    (lambda: ControlPoint("x", 1, offset=(0.0, np.nan, 0.0)), "offset"),
    (lambda: ControlPoint("", 1), "name"),
    (lambda: ControlPoint("a:b", 1), "name"),
    (lambda: PointKinematics(jaco(), [ControlPoint("x", 7)]), "link 7"),
    (lambda: PointKinematics(jaco(), [ControlPoint("x", 0)]), "link 0"),
    (lambda: PointKinematics(jaco(), [ControlPoint("x", 1), ControlPoint("x", 2)]), "two control points"),
    (lambda: PointKinematics(jaco(), ["elbow"]), "ControlPoint"),
    (lambda: SerialArm("bad", (DHJoint(1.0, 0.0, 0.0),), [0.0], [1.0], [1.0], points=(ControlPoint("x", 2),)),
     "link 2"),
])
def test_bad_control_points_are_refused(make, match):
    with pytest.raises(ControlError, match=match):
        make()
