"""The PyBullet world built from a :class:`~labkit.planning.Scene` (paper §4, Figure 5).

Table, walls, a coloured patch per region of interest, the cuboid objects (dynamic
boxes resting on the table), the JACO of :mod:`labkit.sim.urdf` on its base pose and,
for the picture, a simple seated person. The world runs headless (``p.DIRECT``) with a
fixed time step, so a run is bit-for-bit repeatable.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

from labkit.errors import SimulationError
from labkit.robot.jaco import Q_HOME, jaco
from labkit.robot.shapes import FINGER_Q_MAX
from labkit.sim.urdf import URDF_PATH

#: Physics time step (s); the executor's control period is a whole number of these.
TIME_STEP = 0.01
GRAVITY = -9.81


def _quat_yaw(yaw: float):
    return p.getQuaternionFromEuler((0.0, 0.0, yaw))


def pose_matrix(position, quaternion) -> np.ndarray:
    """4x4 pose from a position and a PyBullet (x, y, z, w) unit quaternion.

    >>> pose_matrix((1.0, 2.0, 3.0), (0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4))).round(6)[:3]
    array([[ 0., -1.,  0.,  1.],
           [ 1.,  0.,  0.,  2.],
           [ 0.,  0.,  1.,  3.]])
    """
    x, y, z, w = quaternion
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w), position[0]],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w), position[1]],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y), position[2]],
        [0.0, 0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class World:
    """Handles of a built world: the PyBullet client, body ids and the robot's joint and link indices."""

    client: int
    scene: object
    robot: int
    arm_joints: tuple
    finger_joints: tuple
    links: dict
    bodies: dict      # object name -> body id
    statics: dict     # "table", wall names -> body id

    # ---------------------------------------------------------------- robot
    def set_arm(self, q, qd=None) -> None:
        """Put the arm at ``q`` (rad) with joint velocity ``qd`` (rad/s), kinematically.

        The velocity motors get ``qd`` too, so a physics step carries the arm (and a
        held object) along at that velocity.
        """
        qd = [0.0] * 6 if qd is None else [float(v) for v in qd]
        p.resetJointStatesMultiDof(self.robot, self.arm_joints, [[float(v)] for v in q],
                                   [[v] for v in qd], physicsClientId=self.client)
        p.setJointMotorControlArray(self.robot, self.arm_joints, p.VELOCITY_CONTROL,
                                    targetVelocities=qd, forces=[500.0] * 6, physicsClientId=self.client)

    def set_fingers(self, angles) -> None:
        """Put the three proximal finger joints at ``angles`` (rad, 0 = open; scalar or 3)."""
        angles = np.clip(np.broadcast_to(np.asarray(angles, float), (3,)), 0.0, FINGER_Q_MAX)
        for j, a in zip(self.finger_joints, angles):
            p.resetJointState(self.robot, j, float(a), physicsClientId=self.client)
        p.setJointMotorControlArray(self.robot, list(self.finger_joints), p.POSITION_CONTROL,
                                    targetPositions=[float(a) for a in angles], forces=[50.0] * 3,
                                    physicsClientId=self.client)

    def link_pose(self, link: str) -> np.ndarray:
        """World pose (4x4) of a URDF link frame (e.g. ``jaco_link_6``, the end effector)."""
        s = p.getLinkState(self.robot, self.links[link], computeForwardKinematics=True,
                           physicsClientId=self.client)
        return pose_matrix(s[4], s[5])

    # ---------------------------------------------------------------- objects
    def object_pose(self, name: str) -> np.ndarray:
        """World pose (4x4) of an object (its box centre)."""
        pos, orn = p.getBasePositionAndOrientation(self.bodies[name], physicsClientId=self.client)
        return pose_matrix(pos, orn)

    def move_object(self, name: str, dx: float, dy: float) -> None:
        """Shift an object horizontally by (dx, dy) m, as a person nudging it would."""
        pos, orn = p.getBasePositionAndOrientation(self.bodies[name], physicsClientId=self.client)
        p.resetBasePositionAndOrientation(self.bodies[name], (pos[0] + dx, pos[1] + dy, pos[2]),
                                          orn, physicsClientId=self.client)

    def step(self) -> None:
        """Advance the physics by one :data:`TIME_STEP`."""
        p.stepSimulation(physicsClientId=self.client)

    def close(self) -> None:
        """Disconnect the PyBullet client."""
        if p.isConnected(self.client):
            p.disconnect(self.client)


def _box(client, centre, size, rgba, mass=0.0, collide=True, yaw=0.0):
    half = [s / 2 for s in size]
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=client)
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client) if collide else -1
    return p.createMultiBody(mass, col, vis, centre, _quat_yaw(yaw), physicsClientId=client)


def _person(client, position, yaw):
    """A seated person and a chair, visual only: boxes, a cylinder and a sphere."""
    R = np.array([[np.cos(yaw), -np.sin(yaw), 0.0], [np.sin(yaw), np.cos(yaw), 0.0], [0, 0, 1]])
    seat = np.asarray(position, float)

    def at(local):  # local x = the direction the person faces
        return (seat + R @ np.asarray(local, float)).tolist()

    wood, cloth, skin, jeans = (0.45, 0.3, 0.18, 1), (0.25, 0.45, 0.7, 1), (0.93, 0.76, 0.62, 1), (0.2, 0.25, 0.4, 1)
    parts = [
        (p.GEOM_BOX, dict(halfExtents=[0.22, 0.22, 0.02]), (0, 0, -0.02), wood),      # seat
        (p.GEOM_BOX, dict(halfExtents=[0.02, 0.22, 0.25]), (-0.22, 0, 0.25), wood),   # chair back
        (p.GEOM_BOX, dict(halfExtents=[0.02, 0.02, 0.22]), (0.19, 0.19, -0.25), wood),
        (p.GEOM_BOX, dict(halfExtents=[0.02, 0.02, 0.22]), (0.19, -0.19, -0.25), wood),
        (p.GEOM_BOX, dict(halfExtents=[0.02, 0.02, 0.22]), (-0.19, 0.19, -0.25), wood),
        (p.GEOM_BOX, dict(halfExtents=[0.02, 0.02, 0.22]), (-0.19, -0.19, -0.25), wood),
        (p.GEOM_BOX, dict(halfExtents=[0.11, 0.17, 0.27]), (-0.08, 0, 0.29), cloth),   # torso
        (p.GEOM_SPHERE, dict(radius=0.10), (-0.06, 0, 0.68), skin),                   # head
        (p.GEOM_BOX, dict(halfExtents=[0.22, 0.075, 0.065]), (0.12, 0.09, 0.07), jeans),   # thighs
        (p.GEOM_BOX, dict(halfExtents=[0.22, 0.075, 0.065]), (0.12, -0.09, 0.07), jeans),
        (p.GEOM_BOX, dict(halfExtents=[0.06, 0.06, 0.22]), (0.32, 0.09, -0.2), jeans),     # shins
        (p.GEOM_BOX, dict(halfExtents=[0.06, 0.06, 0.22]), (0.32, -0.09, -0.2), jeans),
        (p.GEOM_BOX, dict(halfExtents=[0.18, 0.045, 0.045]), (0.1, 0.22, 0.3), cloth),     # arms
        (p.GEOM_BOX, dict(halfExtents=[0.18, 0.045, 0.045]), (0.1, -0.22, 0.3), cloth),
    ]
    for kind, kw, local, rgba in parts:
        vis = p.createVisualShape(kind, rgbaColor=rgba, physicsClientId=client, **kw)
        p.createMultiBody(0.0, -1, vis, at(local), _quat_yaw(yaw), physicsClientId=client)


def build_world(scene, arrangement: dict | None = None, q=None, person: bool = True) -> World:
    """Build the scene in a fresh headless PyBullet client.

    Parameters
    ----------
    scene : Scene
        from :func:`labkit.planning.load_scene`.
    arrangement : dict, optional
        object -> location name (default: the scene's initial arrangement); each object
        rests on the table at its location's centre.
    q : array (6,), optional
        initial arm configuration (default: the arm's home pose).

    Returns
    -------
    World
    """
    client = p.connect(p.DIRECT)
    p.resetSimulation(physicsClientId=client)
    p.setGravity(0, 0, GRAVITY, physicsClientId=client)
    p.setTimeStep(TIME_STEP, physicsClientId=client)
    # 10 solver iterations (default 50) hold resting boxes and the grasp constraint (the
    # tests check the carried object keeps its offset in the hand to 1 mm), ~30% faster
    p.setPhysicsEngineParameter(deterministicOverlappingPairs=1, numSolverIterations=10, physicsClientId=client)
    table = scene.table
    statics = {"table": _box(client, table.centre, table.size, table.rgba)}
    for wall in scene.walls:
        statics[wall.name] = _box(client, wall.centre, wall.size, wall.rgba)
    top = table.top
    for loc in scene.locations:  # the coloured patches of Figure 5 (visual only)
        rgba = list(loc.rgba[:3]) + [1.0]
        _box(client, (loc.centre[0], loc.centre[1], top + 0.001), (loc.size[0], loc.size[1], 0.002),
             rgba, collide=False)
    arrangement = dict(scene.initial if arrangement is None else arrangement)
    bodies = {}
    for obj in scene.objects:
        loc = scene.location(arrangement[obj.name])
        centre = (loc.centre[0], loc.centre[1], top + obj.size[2] / 2)
        body = _box(client, centre, obj.size, obj.rgba, mass=obj.mass)
        p.changeDynamics(body, -1, lateralFriction=0.9, spinningFriction=0.001, physicsClientId=client)
        bodies[obj.name] = body
    if person and scene.person is not None:
        _person(client, scene.person, scene.person_yaw)
    T = scene.robot.pose()
    quat = p.getQuaternionFromEuler((0.0, 0.0, scene.robot.yaw))
    if not URDF_PATH.exists():
        raise SimulationError(f"robot asset {URDF_PATH} is missing: run python -m labkit.sim.urdf")
    robot = p.loadURDF(str(URDF_PATH), T[:3, 3].tolist(), quat, useFixedBase=True,
                       physicsClientId=client)
    links = {p.getJointInfo(robot, j, physicsClientId=client)[12].decode(): j
             for j in range(p.getNumJoints(robot, physicsClientId=client))}
    arm_joints = tuple(links[f"jaco_body_{i}"] for i in range(1, 7))
    finger_joints = tuple(links[f"jaco_finger_{k}"] for k in range(1, 4))
    for j in range(p.getNumJoints(robot, physicsClientId=client)):  # no motor fights the resets
        p.changeDynamics(robot, j, linearDamping=0.0, angularDamping=0.0, physicsClientId=client)
    world = World(client, scene, robot, arm_joints, finger_joints, links, bodies, statics)
    world.set_arm(home_configuration(scene) if q is None else q)
    world.set_fingers(0.0)
    return world


def home_configuration(scene) -> np.ndarray:
    """A start configuration: the end effector at the scene's ``inter`` point, pointing down.

    Found by damped least squares on [position; approach axis] from Kinova's home pose
    (steps clipped to 0.2 rad),
    so it is the same every run.
    """
    arm = jaco(base=scene.robot.pose())
    target = np.asarray(scene.inter, float)
    q = Q_HOME.copy()
    for _ in range(200):
        T = arm.ee_pose(q)
        z = T[:3, 2]
        err = np.r_[T[:3, 3] - target, z - (0.0, 0.0, -1.0)]
        if np.linalg.norm(err) < 1e-12:
            break
        J = arm.jacobian(q)
        Jz = np.array([np.cross(J[3:, i], z) for i in range(6)]).T  # d z / dq_i = w_i x z
        A = np.vstack([J[:3], Jz])
        dq = A.T @ np.linalg.solve(A @ A.T + 1e-4 * np.eye(6), err)
        q = q - dq * min(1.0, 0.2 / max(np.linalg.norm(dq), 1e-300))  # at most 0.2 rad a step
    if np.linalg.norm(err) > 1e-6 or np.any(q < arm.q_min) or np.any(q > arm.q_max):
        raise SimulationError(f"scene {scene.name!r}: no start configuration with the gripper "
                              f"down at inter {tuple(target)} (residual {np.linalg.norm(err):.3g})")
    return q
