"""A plan executed on the simulated JACO, step by step (paper §3.2, §3.3).

Each plan step (:attr:`labkit.planning.Plan.steps`) runs as its phases
(:func:`labkit.execution.motion_phases`): a *reach* phase is the VFI controller of
eq. (2) driving the end effector to the goal of :func:`labkit.execution.reach_goal`,
built from the object positions read from PyBullet at every control step (and rebuilt
as soon as any of them has moved by 0.5 mm, so a moved object is avoided and a displaced
object to be grasped is followed); a *close* or *open* phase moves the fingers. A reach
phase ends when the end effector is inside the region, within ``tol`` of the height and
pointing down; one that does not finish within ``timeout`` seconds fails the step with a
:class:`~labkit.errors.SimulationError` naming where the arm stood.

Integration: every control period (10 ms, Kinova's 100 Hz) the QP's joint velocity is
integrated exactly (``q += q_dot * dt``) and written into PyBullet with
``resetJointState`` (position and velocity), while velocity motors carry the same
``q_dot`` through the physics step so that the held object, welded to the hand by a
fixed constraint, follows. (From GRASP to PLACE, PyBullet ignores contacts between that
object and the robot: the fingers close onto it kinematically.) We reset kinematically
rather than trust motor tracking because the controller is kinematic (the paper's robot
takes velocity commands), the limits are then checked on exactly the commanded signal,
and the run stays bit-for-bit repeatable with the fixed time step.
"""
from __future__ import annotations

import numpy as np
import pybullet as p

from labkit.control import Controller
from labkit.errors import SimulationError
from labkit.execution import CONTROL_PERIOD, Params, motion_phases, reach_goal
from labkit.planning import GRASP, INTER, PLACE
from labkit.robot.jaco import jaco
from labkit.robot.shapes import closing_angle, finger_frame
from labkit.sim.camera import overview_camera, render
from labkit.sim.clearance import GRIPPER_LINKS, ClearanceMonitor
from labkit.sim.record import Execution, Recorder, StepRecord
from labkit.sim.world import TIME_STEP, home_configuration, pose_matrix

#: Object motion (m) below which a goal is not rebuilt.
GOAL_RESOLUTION = 5e-4


class Executor:
    """One run of plans in a built world: the arm, the gripper, the clearance monitor, the log.

    Parameters
    ----------
    world : World
        from :func:`labkit.sim.world.build_world`, objects in the plan's initial arrangement.
    params : Params
    q0 : array (6,), optional
        start configuration (default: :func:`~labkit.sim.world.home_configuration`).
    frame_every : int
        render an overview frame every this many control steps (0: none).
    frame_size : (int, int)
        frame width and height (pixels).
    displace : Displacement, optional
        move an object by (dx, dy) at a control step (the reactivity demo).
    """

    def __init__(self, world, params: Params = Params(), q0=None, frame_every: int = 0,
                 frame_size=(320, 240), displace=None):
        scene = world.scene
        self.world, self.scene, self.params, self.displace = world, scene, params, displace
        self.arm = jaco(base=scene.robot.pose())
        self.controller = Controller(self.arm, eta=params.eta, lam=params.lam, d_safe=params.d_safe,
                                     backend=params.backend)
        self.q = np.array(home_configuration(scene) if q0 is None else q0, dtype=float)
        self.held, self.constraint, self.offset = None, None, 0.0  # offset: EE z - held object's bottom z
        self.fingers, self._fingers_set = np.zeros(3), np.zeros(3)
        self.k = 0                                                  # control steps so far
        self.frame_every = frame_every
        self.obstacles = scene.object_names + tuple(w.name for w in scene.walls) + ("table",)
        self.monitor = ClearanceMonitor({**{o.name: o.size for o in scene.objects},
                                         **{w.name: w.size for w in scene.walls}, "table": scene.table.size})
        self.static_poses = {w.name: _box_pose(w.centre) for w in scene.walls}
        self.static_poses["table"] = _box_pose(scene.table.centre)
        self.gripper_links = [world.links[name] for name in GRIPPER_LINKS]
        camera = overview_camera(scene)
        self.recorder = Recorder(self.obstacles, tuple(world.bodies),
                                 lambda: render(world.client, camera, *frame_size))
        self._goal_key, self._goal = None, None
        world.set_arm(self.q)
        world.set_fingers(self.fingers)
        self.poses = self.object_poses()

    # ------------------------------------------------------------ reading the simulator
    def object_poses(self) -> dict:
        """World pose (4x4) of every object, read from PyBullet."""
        return {name: self.world.object_pose(name) for name in self.world.bodies}

    def arrangement(self) -> dict:
        """Object -> location observed in the simulator (``inter`` when held, None when nowhere)."""
        return {name: INTER if name == self.held else self.scene.locate(T[:3, 3])
                for name, T in self.object_poses().items()}

    def _gripper_poses(self) -> dict:
        states = p.getLinkStates(self.world.robot, self.gripper_links, computeForwardKinematics=True,
                                 physicsClientId=self.world.client)
        return {name: pose_matrix(s[4], s[5]) for name, s in zip(GRIPPER_LINKS, states)}

    # ------------------------------------------------------------ one control period
    def tick(self, qd, index: int, manipulated, support=False) -> None:
        """Integrate ``qd`` for one period, step the physics, measure clearances, log."""
        world, d = self.world, self.displace
        if d is not None and self.k == d.step:
            if d.name == self.held:
                raise SimulationError(f"--displace {d.name}: it is in the gripper at control step {self.k}; "
                                      f"pick a step when it stands on the table")
            world.move_object(d.name, d.dx, d.dy)
        world.set_arm(self.q, qd)
        if np.any(self.fingers != self._fingers_set):
            world.set_fingers(self.fingers)
            self._fingers_set = self.fingers.copy()
        for _ in range(int(round(CONTROL_PERIOD / TIME_STEP))):
            world.step()
        self.q = self.q + CONTROL_PERIOD * qd
        world.set_arm(self.q, qd)
        self.poses = self.object_poses()
        poses = {**self.poses, **self.static_poses}
        links = self._gripper_poses()
        dist = self.monitor.distances(links, poses, [n for n in self.obstacles if n not in manipulated],
                                      held=self.held)
        if support and self.held is not None:  # the held box rests on the table: not a contact
            dist["table"] = self.monitor.distances(links, poses, ["table"])["table"]
        self.recorder.add((self.k + 1) * CONTROL_PERIOD, self.q, qd, links["jaco_link_6"][:3, 3], self.fingers,
                          index, [dist.get(n, np.inf) for n in self.obstacles],
                          [T[:3, 3] for T in self.poses.values()])
        if self.frame_every and self.k % self.frame_every == 0:
            self.recorder.frame()
        self.k += 1

    # ------------------------------------------------------------ phases
    def goal(self, phase, step, target):
        """The controller goal of a reach phase, rebuilt only when an object has moved."""
        poses = self.poses
        key = (phase, step.ee, self.held, tuple(round(poses[n][i, 3] / GOAL_RESOLUTION)
                                                for n in self.world.bodies if n != self.held for i in range(3)))
        if key != self._goal_key:
            positions = {n: T[:3, 3] for n, T in poses.items() if n != self.held}
            self._goal = reach_goal(self.scene, phase, step.ee, positions, target=target, held=self.held,
                                    offset=self.offset, params=self.params)
            self._goal_key = key
        return self._goal

    def reach(self, phase, step, target, manipulated, support, where: str) -> None:
        """Drive the end effector to the phase's goal, or fail after ``params.timeout``."""
        params = self.params
        for _ in range(int(round(params.timeout / CONTROL_PERIOD))):
            result = self.controller.step(self.q, self.goal(phase, step, target))
            if result.status == "solver-failed":
                raise SimulationError(f"{where}: the QP solver failed ({result.detail})")
            inside = bool(np.all(result.clearance[:4] >= -1e-4))
            if inside and abs(result.task_error) <= params.tol and result.down_error <= params.angle_tol:
                return
            self.tick(result.qdot, step.index, manipulated, support)
        p_ee = self.arm.ee_pose(self.q)[:3, 3]
        raise SimulationError(
            f"{where}: {phase.describe(step.ee)} not reached within {params.timeout:g} s "
            f"(end effector at {np.round(p_ee, 3).tolist()}, height error {result.task_error:+.3f} m, "
            f"region faces {np.round(result.clearance[:4], 3).tolist()} m, last QP status {result.status})")

    def grip(self, close: bool, index: int, target: str, manipulated, support) -> None:
        """Close the fingers on ``target`` (then weld it to the hand), or release it and open."""
        if close:
            goal_angles = _closing_angles(self.arm.ee_pose(self.q), self.object_poses()[target],
                                          self.scene.object(target).size)
        else:
            p.removeConstraint(self.constraint, physicsClientId=self.world.client)
            self.constraint, self.held = None, None
            goal_angles = np.zeros(3)
        step = self.params.finger_speed * CONTROL_PERIOD
        while np.any(np.abs(self.fingers - goal_angles) > 1e-9):
            self.fingers = self.fingers + np.clip(goal_angles - self.fingers, -step, step)
            self.tick(np.zeros(6), index, manipulated, support)
        if close:
            self._attach(target)

    def _attach(self, name: str) -> None:
        world = self.world
        T_hand = world.link_pose("jaco_link_6")
        T_obj = self.object_poses()[name]
        rel = np.linalg.solve(T_hand, T_obj)
        self.constraint = p.createConstraint(
            world.robot, world.links["jaco_link_6"], world.bodies[name], -1, p.JOINT_FIXED, (0, 0, 0),
            rel[:3, 3].tolist(), (0, 0, 0), _quaternion(rel[:3, :3]), (0, 0, 0, 1), physicsClientId=world.client)
        p.changeConstraint(self.constraint, maxForce=500.0, physicsClientId=world.client)
        self.held = name
        self.offset = float(T_hand[2, 3] - (T_obj[2, 3] - self.scene.object(name).size[2] / 2))

    def _collide(self, name: str, enable: bool) -> None:
        """Let (or stop) the robot's links collide with object ``name`` in PyBullet."""
        world = self.world
        for link in range(-1, p.getNumJoints(world.robot, physicsClientId=world.client)):
            p.setCollisionFilterPair(world.robot, world.bodies[name], link, -1, int(enable),
                                     physicsClientId=world.client)

    # ------------------------------------------------------------ a plan
    def run_step(self, step) -> None:
        """Execute one plan step (a :class:`labkit.planning.Step` after v0)."""
        target = step.target if step.action in (GRASP, PLACE) else None
        manipulated = {n for n in (target, self.held) if n}
        support = step.action in (GRASP, PLACE)
        where = f"step {step.index} ({step.action}{' ' + target if target else ''} {step.source} -> {step.ee})"
        if step.action == GRASP:
            self._collide(target, False)
        for phase in motion_phases(step.action, step.ee):
            if phase.kind == "reach":
                self.reach(phase, step, target, manipulated, support, where)
            else:
                self.grip(phase.kind == "close", step.index, target, manipulated, support)
        if step.action == PLACE:
            self._collide(target, True)

    def execute(self, plan, on_step=None, raise_on_failure: bool = False) -> Execution:
        """Run every step of ``plan`` after v0; stop at the first failed step.

        ``on_step`` is called with each finished :class:`~labkit.sim.record.StepRecord`;
        ``raise_on_failure`` re-raises a failed step's
        :class:`~labkit.errors.SimulationError` instead of returning the log with
        ``error`` set.
        """
        records, error = [], None
        for step in plan.steps[1:]:
            record = StepRecord(step.index, step.action, step.ee, step.held, self.k * CONTROL_PERIOD)
            records.append(record)
            try:
                self.run_step(step)
                record.status = "done"
            except SimulationError as exc:
                if raise_on_failure:
                    raise
                record.status, error = "failed", str(exc)
            record.duration = self.k * CONTROL_PERIOD - record.start
            record.observed = self.arrangement()
            if on_step is not None:
                on_step(record)
            if error:
                break
        if self.frame_every:  # the final state closes the film
            self.recorder.frame()
        return self.recorder.execution(records, error)


def execute(world, plan, params: Params = Params(), q0=None, frame_every: int = 0, frame_size=(320, 240),
            displace=None, on_step=None, raise_on_failure: bool = False) -> Execution:
    """Run ``plan`` in ``world`` with a fresh :class:`Executor`; its log (see :meth:`Executor.execute`)."""
    executor = Executor(world, params, q0, frame_every, frame_size, displace)
    return executor.execute(plan, on_step, raise_on_failure)


def _box_pose(centre) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = centre
    return T


def _quaternion(R) -> tuple:
    """PyBullet (x, y, z, w) quaternion of a rotation matrix."""
    from scipy.spatial.transform import Rotation

    return tuple(Rotation.from_matrix(R).as_quat())


def _closing_angles(T_hand, T_obj, size) -> np.ndarray:
    """Per finger, the angle at which its pad meets the object's side (box support along the finger)."""
    half = np.asarray(size, float) / 2
    out = np.zeros(3)
    for k in range(3):
        radial = (T_hand @ finger_frame(k))[:3, 0]               # the finger's outward direction
        u = T_obj[:3, :3].T @ radial                              # in the object's frame
        u[2] = 0.0
        u /= max(np.linalg.norm(u), 1e-12)
        reach = min(half[i] / abs(u[i]) for i in range(2) if abs(u[i]) > 1e-9)
        out[k] = closing_angle(reach)
    return out
