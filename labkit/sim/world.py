"""The PyBullet world built from a :class:`~labkit.planning.Scene` (paper §4, Figure 5).

Table, walls and the seated person (the parts of :func:`labkit.execution.bodies.static_parts`,
fixed bodies with collision shapes), a coloured patch per region of interest, the cuboid
objects (dynamic boxes resting on the table) and the JACO of :mod:`labkit.sim.urdf` on
its base pose. The world runs headless (``p.DIRECT``) with a
fixed time step, so a run is bit-for-bit repeatable.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pybullet as p

from labkit.errors import SimulationError
from labkit.execution.bodies import PERSON, static_parts
from labkit.robot.jaco import jaco
from labkit.robot.reach import REACHED, reach_down
from labkit.robot.shapes import FINGER_Q_MAX
from labkit.sim.urdf import URDF_PATH

#: Physics time step (s); the executor's control period is a whole number of these.
TIME_STEP = 0.01
GRAVITY = -9.81
_ARM_FORCES = (500.0,) * 6  # N m: the velocity motors carry the arm at the commanded q_dot through a step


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


def _rotation_coefficients() -> tuple:
    """``(C, c)``, C (16, 16) and c (16,), with ``T.ravel() = outer(q, q).ravel() @ C + c`` the pose
    of a unit quaternion q at the origin: ``R = I + ...`` (quadratic in q), the last row (0, 0, 0, 1)."""
    C = np.zeros((16, 16))
    x, y, z, w = range(4)
    terms = {0: [(-2, y, y), (-2, z, z)], 1: [(2, x, y), (-2, z, w)], 2: [(2, x, z), (2, y, w)],
             4: [(2, x, y), (2, z, w)], 5: [(-2, x, x), (-2, z, z)], 6: [(2, y, z), (-2, x, w)],
             8: [(2, x, z), (-2, y, w)], 9: [(2, y, z), (2, x, w)], 10: [(-2, x, x), (-2, y, y)]}
    for entry, products in terms.items():
        for c, i, j in products:
            C[4 * i + j, entry] += c
    return C, np.eye(4).ravel()


_QUAT_TO_T, _UNIT_T = _rotation_coefficients()


def pose_matrices(positions, quaternions) -> np.ndarray:
    """:func:`pose_matrix` of k positions (k, 3) and quaternions (k, 4) at once: (k, 4, 4).

    >>> q = (0.0, 0.0, np.sin(np.pi / 8), np.cos(np.pi / 8))
    >>> bool(np.allclose(pose_matrices([(1.0, 2.0, 3.0)] * 2, [q] * 2), pose_matrix((1.0, 2.0, 3.0), q)))
    True
    """
    t, q = np.asarray(positions, float).reshape(-1, 3), np.asarray(quaternions, float).reshape(-1, 4)
    T = (np.matmul(q[:, :, None], q[:, None, :]).reshape(-1, 16) @ _QUAT_TO_T + _UNIT_T).reshape(-1, 4, 4)
    T[:, :3, 3] = t
    return T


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
    person: tuple = ()  # body ids of the person's parts
    extras: dict = field(default_factory=dict, compare=False, repr=False)  # e.g. the camera's layers

    # ---------------------------------------------------------------- robot
    def set_arm(self, q, qd=None, motors: bool = True) -> None:
        """Put the arm at ``q`` (rad) with joint velocity ``qd`` (rad/s), kinematically.

        With ``motors``, the velocity motors get ``qd`` too, so that a physics step carries
        the arm along at that velocity.
        """
        q = np.asarray(q, dtype=float).ravel().tolist()
        qd = [0.0] * len(q) if qd is None else np.asarray(qd, dtype=float).ravel().tolist()
        p.resetJointStatesMultiDof(self.robot, self.arm_joints, [[v] for v in q], [[v] for v in qd],
                                   physicsClientId=self.client)
        if motors:
            p.setJointMotorControlArray(self.robot, self.arm_joints, p.VELOCITY_CONTROL, targetVelocities=qd,
                                        forces=_ARM_FORCES, physicsClientId=self.client)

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
        """Disconnect the PyBullet client (and what was made for it, e.g. the camera's layers)."""
        for extra in self.extras.values():
            extra.close()
        self.extras.clear()
        if OPEN.get(self.client) is self:
            del OPEN[self.client]
        if p.isConnected(self.client):
            p.disconnect(self.client)


#: The worlds built and not closed yet, by PyBullet client (the layered renderer of
#: :func:`labkit.sim.camera.render` looks them up).
OPEN = {}


def _box(client, centre, size, rgba, mass=0.0, collide=True, yaw=0.0):
    half = [s / 2 for s in size]
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=client)
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client) if collide else -1
    return p.createMultiBody(mass, col, vis, centre, _quat_yaw(yaw), physicsClientId=client)


def _patches(client, locations, top: float) -> int | None:
    """The coloured patch of each region of interest (Figure 5) on the table top, visual only: one
    body of one shape per region (a body costs the physics step ~0.5 us even without a collider)."""
    locations = list(locations)
    if not locations:
        return None
    shapes = p.createVisualShapeArray(shapeTypes=[p.GEOM_BOX] * len(locations),
                                      halfExtents=[[loc.size[0] / 2, loc.size[1] / 2, 0.001] for loc in locations],
                                      visualFramePositions=[[loc.centre[0], loc.centre[1], top + 0.001]
                                                            for loc in locations], physicsClientId=client)
    body = p.createMultiBody(0.0, -1, shapes, (0.0, 0.0, 0.0), physicsClientId=client)
    for k, loc in enumerate(locations):
        p.changeVisualShape(body, -1, shapeIndex=k, rgbaColor=list(loc.rgba[:3]) + [1.0], physicsClientId=client)
    return body


def _part(client, part) -> int:
    """A fixed PyBullet body (visual and collision shape) for a :class:`~labkit.execution.bodies.Part`."""
    if part.kind == "box":
        shape = dict(shapeType=p.GEOM_BOX, halfExtents=[s / 2 for s in part.size])
    else:
        shape = dict(shapeType=p.GEOM_SPHERE, radius=part.size[0])
    vis = p.createVisualShape(rgbaColor=part.rgba, physicsClientId=client, **shape)
    col = p.createCollisionShape(physicsClientId=client, **shape)
    quat = quaternion(part.pose[:3, :3])
    return p.createMultiBody(0.0, col, vis, part.pose[:3, 3].tolist(), quat, physicsClientId=client)


def quaternion(R) -> tuple:
    """PyBullet (x, y, z, w) unit quaternion of a rotation matrix (the inverse of :func:`pose_matrix`).

    >>> np.round(quaternion(pose_matrix((0, 0, 0), (0.0, 0.0, 0.6, 0.8))[:3, :3]), 6).tolist()
    [0.0, 0.0, 0.6, 0.8]
    """
    from scipy.spatial.transform import Rotation

    return tuple(float(v) for v in Rotation.from_matrix(np.asarray(R, dtype=float)).as_quat())


def build_world(scene, arrangement: dict | None = None, q=None) -> World:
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
    statics, person_ids = {}, []
    for part in static_parts(scene):
        body = _part(client, part)
        if part.body == PERSON:
            person_ids.append(body)
        else:
            statics[part.body] = body
    top = scene.table.top
    _patches(client, scene.locations, top)
    arrangement = dict(scene.initial if arrangement is None else arrangement)
    bodies = {}
    for obj in scene.objects:
        loc = scene.location(arrangement[obj.name])
        centre = (loc.centre[0], loc.centre[1], top + obj.size[2] / 2)
        body = _box(client, centre, obj.size, obj.rgba, mass=obj.mass)
        p.changeDynamics(body, -1, lateralFriction=0.9, spinningFriction=0.001, physicsClientId=client)
        bodies[obj.name] = body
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
    world = World(client, scene, robot, arm_joints, finger_joints, links, bodies, statics, tuple(person_ids))
    OPEN[client] = world
    world.set_arm(home_configuration(scene) if q is None else q)
    world.set_fingers(0.0)
    return world


def home_configuration(scene) -> np.ndarray:
    """A start configuration: the end effector at the scene's ``inter`` point, pointing down
    (:func:`labkit.robot.reach.reach_down`, from Kinova's home pose first), so it is the
    same every run."""
    arm = jaco(base=scene.robot.pose())
    q, residual = reach_down(arm, scene.inter)
    if residual > REACHED:
        raise SimulationError(f"scene {scene.name!r}: no start configuration with the gripper "
                              f"down at inter {tuple(float(v) for v in scene.inter)} (residual {residual:.3g} m)")
    return q
