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


def _rims(shape, m=48):
    """Both end circles of a cylinder shape of labkit.robot.shapes, in its link's coordinates (2m, 3)."""
    radius, length = shape.size
    phi = np.linspace(0, 2 * np.pi, m, endpoint=False)
    circle = np.stack([radius * np.cos(phi), radius * np.sin(phi), np.zeros(m)], axis=1)
    local = np.vstack([circle + [0, 0, -length / 2], circle + [0, 0, length / 2]])
    return local @ shape.pose[:3, :3].T + shape.pose[:3, 3]


def _link_geometry(q):
    """World points of every moving collision cylinder of the arm (segments, hand body, palm): their rims."""
    from labkit.robot.shapes import link_shapes

    frames = independent_frames(q)
    out = []
    for shape in link_shapes():
        if not shape.collide or shape.kind != "cylinder" or shape.link in ("jaco_link_0", "jaco_body_1"):
            continue  # the base and the shoulder column turn about the vertical axis only
        if shape.link.startswith("jaco_body_"):  # body i = frame i-1 turned by theta_i about its z
            i = int(shape.link[-1])
            theta = (-q[0], q[1] - np.pi / 2, q[2] + np.pi / 2, q[3], q[4] - np.pi, q[5] + np.pi / 2)[i - 1]
            pose = frames[i - 1] @ rot_z(theta)
        else:  # jaco_link_6: DH frame 6
            pose = frames[6]
        out.append(_rims(shape) @ pose[:3, :3].T + pose[:3, 3])
    return np.vstack(out)


def test_control_points_hold_every_moving_link():
    """Each link cylinder's end circles lie in a control sphere (or in the still shoulder ball), so
    the spheres' convex hull holds the arm: a plane that every sphere clears, the whole arm clears."""
    arm, rng = jaco(), np.random.default_rng(4)
    shoulder = np.array([0.0, 0.0, 0.2755])  # frame 1's origin never moves
    radii = np.array([c.radius for c in arm.points] + [0.042 + 1e-9])
    for _ in range(200):
        q = arm.random_q(rng)
        rims = _link_geometry(q)
        centres = np.vstack([arm.point_positions(q), shoulder])
        inside = np.linalg.norm(rims[:, None] - centres[None], axis=2) <= radii
        assert inside.any(axis=1).all()
        normals = rng.normal(size=(50, 3))
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        # the plane property itself: the arm's lowest point along n is above the spheres' lowest
        assert np.all((rims @ normals.T).min(axis=0) >= (centres @ normals.T - radii[:, None]).min(axis=0) - 1e-12)


def test_the_spheres_are_no_bigger_than_needed():
    """No control sphere could be 2 mm smaller and still hold the links with the others."""
    arm, rng = jaco(), np.random.default_rng(5)
    shoulder = np.array([0.0, 0.0, 0.2755])
    radii = np.array([c.radius for c in arm.points] + [0.042 + 1e-9])
    samples = [(q, _link_geometry(q)) for q in (arm.random_q(rng) for _ in range(100))]
    for k, point in enumerate(arm.points):
        smaller = radii.copy()
        smaller[k] -= 0.002
        held = all((np.linalg.norm(rims[:, None] - np.vstack([arm.point_positions(q), shoulder])[None], axis=2)
                    <= smaller).any(axis=1).all() for q, rims in samples)
        assert not held, point.name
