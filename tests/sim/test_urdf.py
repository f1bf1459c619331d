"""The generated JACO URDF: fresh, and kinematically identical to labkit's DH model."""
import numpy as np
import pybullet as p
import pytest

from labkit.robot.jaco import jaco
from labkit.robot import shapes
from labkit.sim import urdf


@pytest.fixture(scope="module")
def robot():
    client = p.connect(p.DIRECT)
    body = p.loadURDF(str(urdf.URDF_PATH), useFixedBase=True, physicsClientId=client)
    links = {p.getJointInfo(body, j, physicsClientId=client)[12].decode(): j
             for j in range(p.getNumJoints(body, physicsClientId=client))}
    yield client, body, links
    p.disconnect(client)


def test_committed_urdf_is_not_stale():
    assert urdf.URDF_PATH.read_text() == urdf.urdf_text(), \
        "assets/jaco URDF is stale: run python -m labkit.sim.urdf"


def test_limits_come_from_the_dh_model(robot):
    client, body, links = robot
    arm = jaco()
    for i in range(6):
        info = p.getJointInfo(body, links[f"jaco_body_{i + 1}"], physicsClientId=client)
        assert info[11] == pytest.approx(arm.qd_max[i])
        if np.isfinite(arm.q_min[i]):
            assert (info[8], info[9]) == pytest.approx((arm.q_min[i], arm.q_max[i]))
        else:
            assert info[2] == p.JOINT_REVOLUTE and info[8] > info[9]  # continuous


def test_frames_and_jacobian_match_labkit_over_random_configurations(robot):
    client, body, links = robot
    arm = jaco()
    arm_joints = [links[f"jaco_body_{i}"] for i in range(1, 7)]
    rng = np.random.default_rng(7)
    worst_frame = worst_jac = 0.0
    for _ in range(100):
        q = rng.uniform(-2 * np.pi, 2 * np.pi, 6)
        for j, qi in zip(arm_joints, q):
            p.resetJointState(body, j, qi, physicsClientId=client)
        frames = arm.frames(q)
        for i in range(1, 7):
            s = p.getLinkState(body, links[f"jaco_link_{i}"], computeForwardKinematics=True,
                               physicsClientId=client)
            R = np.reshape(p.getMatrixFromQuaternion(s[5]), (3, 3))
            worst_frame = max(worst_frame, np.abs(np.array(s[4]) - frames[i][:3, 3]).max(),
                              np.abs(R - frames[i][:3, :3]).max())
        # Jacobian of a point 5 cm along the approach axis of the end effector
        point_local = np.array([0.01, -0.02, 0.05])
        point = frames[6][:3, :3] @ point_local + frames[6][:3, 3]
        lin, ang = p.calculateJacobian(body, links["jaco_link_6"], point_local.tolist(),
                                       list(q) + [0.0] * 3, [0.0] * 9, [0.0] * 9,
                                       physicsClientId=client)
        J = np.vstack([np.array(lin), np.array(ang)])[:, :6]
        worst_jac = max(worst_jac, np.abs(J - arm.jacobian(q, point=point)).max())
    assert worst_frame <= 1e-6 and worst_jac <= 1e-6, (worst_frame, worst_jac)


def test_fingers_open_and_close():
    tip_open = shapes.finger_points(0.0)[2]
    tip_closed = shapes.finger_points(shapes.FINGER_Q_MAX)[2]
    # open: the tip leans outward; closed: it crosses towards (past) the approach axis
    assert tip_open[0] > 0.02 and tip_closed[0] + shapes.FINGER_RADIUS < 0.0
