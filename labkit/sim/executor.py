"""A plan executed on the simulated JACO, step by step (paper §3.2, §3.3).

Each plan step (:attr:`labkit.planning.Plan.steps`) runs as its phases
(:func:`labkit.execution.motion_phases`): a *reach* phase is the VFI controller of
eq. (2) (the JACO's elbow and wrist kept clear too: ``Params.points``) driving the end
effector to the goal of :func:`labkit.execution.reach_goal`,
built from the object poses read from PyBullet at every control step (and rebuilt as
soon as any of them has moved by 0.5 mm, so a moved object is avoided and a displaced
object to be grasped is followed); a *close* or *open* phase moves the fingers.

A reach phase ends when the end effector is inside the region, within ``tol`` of the
height and pointing down (and, grasping, turned to the object: the hand first goes over
the object at the travel height and turns, then descends). It fails the step with a
:class:`~labkit.errors.SimulationError` that says why: at once when the target region
has no free spot (naming the object in the way), after ``stall_time`` without progress
(naming the constraints that hold the hand back), after ``timeout`` at the latest.

Grasping (:mod:`labkit.sim.grip`): each finger closes until it touches the object (by
geometry), and the object is attached to the hand only once PyBullet sees the fingers
touching it: from then on it is part of the hand, massless to PyBullet and put at its
grasp pose in the hand every control step (no friction grasp is simulated, and nothing
sags or slips). Placing: the object is let go at rest, at most ``release_gap`` +
``place_tol`` above the table, with its mass back, and the fingers open.

Integration: every control period (10 ms, Kinova's 100 Hz) the QP's joint velocity is
integrated exactly (``q += q_dot * dt``) and written into PyBullet with
``resetJointState`` (position and velocity), while velocity motors carry the same
``q_dot`` through the physics step. We reset kinematically rather than trust motor
tracking because the controller is kinematic (the paper's robot takes velocity
commands), the limits are then checked on exactly the commanded signal, and the run
stays bit-for-bit repeatable with the fixed time step. Every control step the clearance
monitor (:mod:`labkit.sim.clearance`) measures every robot link against every body.
"""
from __future__ import annotations

from math import asin

import numpy as np
import pybullet as p

from labkit.control import Controller
from labkit.control.controller import yaw_row
from labkit.errors import SimulationError
from labkit.execution import (CONTROL_PERIOD, DisplaceError, Params, RegionBlocked, grip_axis, motion_phases,
                              reach_goal)
from labkit.execution.bodies import static_parts
from labkit.planning import GRASP, INTER, PLACE
from labkit.robot.jaco import jaco
from labkit.robot.shapes import FINGER_Q_MAX
from labkit.sim.camera import closeup_camera, overview_camera, render
from labkit.sim.clearance import ClearanceMonitor
from labkit.sim.grip import FINGERS, contact_angles, finger_contacts, holds
from labkit.sim.record import Execution, Recorder, StepRecord
from labkit.sim.world import TIME_STEP, home_configuration, pose_matrices

#: Object motion (m) below which a goal is not rebuilt.
GOAL_RESOLUTION = 5e-4
#: Metres of progress a radian of the gripper's tilt or yaw counts for (the hand is ~10 cm).
ANGLE_SCALE = 0.1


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
    closeups : bool
        at every grasp, once the fingers have closed, render the hand from nearby
        (:func:`~labkit.sim.camera.closeup_camera`, ``frame_size``) into
        :attr:`Execution.closeups <labkit.sim.record.Execution>`.
    """

    def __init__(self, world, params: Params = Params(), q0=None, frame_every: int = 0,
                 frame_size=(320, 240), displace=None, closeups: bool = False):
        scene = world.scene
        self.world, self.scene, self.params, self.displace = world, scene, params, displace
        self.arm = jaco(base=scene.robot.pose())
        self.controller = Controller(self.arm, eta=params.eta, lam=params.lam, d_safe=params.d_safe,
                                     backend=params.backend, w_yaw=params.w_yaw,
                                     points=[c for c in self.arm.points if c.name in params.points])
        self.q = np.array(home_configuration(scene) if q0 is None else q0, dtype=float)
        self.held, self.grasp_pose, self.offset = None, None, 0.0  # offset: EE z - held object's bottom z
        self.grip = None          # the object being grasped, carried or placed (grip pairs of the monitor)
        self.moved_by_hand = []   # objects a displacement moved
        self.fingers, self._fingers_set = np.zeros(3), np.zeros(3)
        self.k = 0                                                  # control steps so far
        self.frame_every = frame_every
        self.monitor = ClearanceMonitor(static_parts(scene), {o.name: o.size for o in scene.objects},
                                        base=scene.robot.pose())
        self._link_ids = [world.links[name] for name in self.monitor.links]
        self._hand = self.monitor.links.index("jaco_link_6")
        camera = overview_camera(scene)
        self.recorder = Recorder(self.monitor.bodies, self.monitor.groups, tuple(world.bodies),
                                 lambda: render(world.client, camera, *frame_size))
        self.closeups = (lambda T_hand, centre: render(world.client, closeup_camera(T_hand, centre), *frame_size)) \
            if closeups else None
        self._goal_key, self._goal = None, None
        self._object_index = {name: i for i, name in enumerate(world.bodies)}
        world.set_arm(self.q)
        world.set_fingers(self.fingers)
        self._read_objects()

    # ------------------------------------------------------------ reading the simulator
    def _read_objects(self) -> None:
        """Object poses from PyBullet: ``self.states`` (k, 7) position + quaternion, ``self.poses`` (4x4)."""
        client = self.world.client
        self.states = np.array([sum(p.getBasePositionAndOrientation(b, physicsClientId=client), ())
                                for b in self.world.bodies.values()], dtype=float)
        self.poses = dict(zip(self.world.bodies, pose_matrices(self.states[:, :3], self.states[:, 3:])))

    def object_poses(self) -> dict:
        """World pose (4x4) of every object, read from PyBullet."""
        return {name: self.world.object_pose(name) for name in self.world.bodies}

    def arrangement(self) -> dict:
        """Object -> location observed in the simulator (``inter`` when held, None when nowhere)."""
        return {name: INTER if name == self.held else self.scene.locate(T[:3, 3])
                for name, T in self.object_poses().items()}

    def link_poses(self) -> np.ndarray:
        """World poses (k, 4, 4) of the monitor's links, read from PyBullet (the hand's position
        and quaternion are kept in ``self._hand_state``)."""
        states = p.getLinkStates(self.world.robot, self._link_ids, computeForwardKinematics=True,
                                 physicsClientId=self.world.client)
        self._hand_state = states[self._hand][4:6]
        return pose_matrices([s[4] for s in states], [s[5] for s in states])

    # ------------------------------------------------------------ one control period
    def tick(self, qd, index: int, support=False) -> None:
        """Integrate ``qd`` for one period, step the physics, measure clearances, log."""
        world, d = self.world, self.displace
        if d is not None and self.k == d.step:
            self._displace(d)
        world.set_arm(self.q, qd)
        if np.any(self.fingers != self._fingers_set):
            world.set_fingers(self.fingers)
            self._fingers_set = self.fingers.copy()
        for _ in range(int(round(CONTROL_PERIOD / TIME_STEP))):
            world.step()
        self.q = self.q + CONTROL_PERIOD * qd
        world.set_arm(self.q, qd, motors=False)  # the next period sets the motors again
        links = self.link_poses()
        if self.held is not None:
            self._carry(*self._hand_state)
        self._read_objects()
        measure = self.monitor.measure(links, self.poses, held=self.held, grip=self.grip,
                                       support=support and self.held is not None)
        self.recorder.add((self.k + 1) * CONTROL_PERIOD, self.q, qd, links[self._hand][:3, 3], self.fingers,
                          index, measure, self.states)
        if self.frame_every and self.k % self.frame_every == 0:
            self.recorder.frame()
        self.k += 1

    def _displace(self, d) -> None:
        """Apply displacement ``d``, or refuse it (:class:`DisplaceError`) when it is not physical."""
        what = f"--displace {d.text()}"
        if d.name == self.held:
            raise DisplaceError(f"{what}: refused: {d.name} is in the gripper at control step {self.k}; "
                                f"pick a step when it stands on the table")
        T = self.poses[d.name].copy()
        T[:2, 3] += (d.dx, d.dy)
        size = np.asarray(self.scene.object(d.name).size, float)
        corners = np.abs(T[:2, :2]) @ (size[:2] / 2)
        table = self.scene.table
        (tx, ty, _), (hx, hy, _) = table.centre, table.half_size
        x, y = T[0, 3], T[1, 3]
        if x - corners[0] < tx - hx or x + corners[0] > tx + hx or y - corners[1] < ty - hy or y + corners[1] > ty + hy:
            raise DisplaceError(f"{what}: refused: {d.name} would stand at ({x:.3f}, {y:.3f}) m, off the table "
                                f"(x {tx - hx:.2f} to {tx + hx:.2f} m, y {ty - hy:.2f} to {ty + hy:.2f} m)")
        inside = self.monitor.overlaps(d.name, T, self.link_poses(), self.poses, ignore=("table",))
        if inside:
            body, depth = inside[0]
            raise DisplaceError(f"{what}: refused at control step {self.k}: {d.name} would end "
                                f"{depth * 1000:.0f} mm inside {body}")
        self.world.move_object(d.name, d.dx, d.dy)
        self.moved_by_hand.append(d.name)
        self._read_objects()

    # ------------------------------------------------------------ phases
    def goal(self, phase, step, target, aligned: bool = True):
        """The controller goal of a reach phase, rebuilt only when an object has moved."""
        poses = self.poses
        where = np.rint(self.states[:, :3] / GOAL_RESOLUTION)
        if self.held is not None:
            where[self._object_index[self.held]] = 0.0
        key = (phase, step.ee, self.held, aligned, where.tobytes())
        if key != self._goal_key:
            positions = {n: T[:3, 3] for n, T in poses.items()}
            axis = None
            if phase.height == "grasp":
                hand_x = self.arm.ee_pose(self.q)[:3, 0]
                axis = grip_axis(poses[target], self.scene.object(target).size, hand_x)
            self._goal = reach_goal(self.scene, phase, step.ee, positions, target=target, held=self.held,
                                    offset=self.offset, axis=axis, aligned=aligned, params=self.params)
            self._goal_key = key
        return self._goal

    def _left(self, result, goal, tol: float) -> tuple:
        """How far the end effector is from done: (total, outside the region, height, tilt, yaw), m and rad."""
        params = self.params
        outside = float(np.maximum(0.0, -1e-4 - result.clearance[:4]).sum())
        height = max(0.0, abs(result.task_error) - tol)
        tilt = max(0.0, result.down_error - params.angle_tol)
        yaw = 0.0
        if goal.grip_axis is not None:
            pose, jac = self.arm.kinematics(self.q)
            yaw = max(0.0, abs(asin(max(-1.0, min(1.0, yaw_row(pose, jac, goal.grip_axis)[2])))) - params.yaw_tol)
        return outside + height + ANGLE_SCALE * (tilt + yaw), outside, height, tilt, yaw

    def reach(self, phase, step, target, support, where: str) -> None:
        """Drive the end effector to the phase's goal; fail on a blocked region, a stall or the timeout."""
        params = self.params
        aligned = phase.height != "grasp"   # a grasp turns the hand first, at the travel height
        tol = params.place_tol if phase.height == "place" else params.tol
        best, since, last_goal, result = np.inf, 0, None, None
        for _ in range(int(round(params.timeout / CONTROL_PERIOD))):
            try:
                goal = self.goal(phase, step, target, aligned)
            except RegionBlocked as exc:
                raise RegionBlocked(f"{where}: {phase.describe(step.ee)} refused at once: {exc}", exc.blockers) from None
            if goal is not last_goal:
                best, since, last_goal = np.inf, self.k, goal
            result = self.controller.step(self.q, goal)
            if result.status == "solver-failed":
                raise SimulationError(f"{where}: the QP solver failed ({result.detail})")
            left = self._left(result, goal, tol)
            if left[0] <= 0.0:  # a grasp: over the object and turned, at the travel height; now descend
                if aligned:
                    return
                aligned = True
                continue
            if left[0] < best - params.stall_progress:
                best, since = left[0], self.k
            elif (self.k - since) * CONTROL_PERIOD >= params.stall_time:
                raise SimulationError(self._stall_message(where, phase, step, result, left))
            self.tick(result.qdot, step.index, support)
        p_ee = self.arm.ee_pose(self.q)[:3, 3]
        raise SimulationError(
            f"{where}: {phase.describe(step.ee)} not reached within {params.timeout:g} s "
            f"(end effector at {np.round(p_ee, 3).tolist()}, height error {result.task_error:+.3f} m, "
            f"region faces {np.round(result.clearance[:4], 3).tolist()} m, last QP status {result.status})")

    def _stall_message(self, where, phase, step, result, left) -> str:
        """Why a reach phase stopped moving: where the hand is, what is left, what holds it back."""
        _, outside, height, tilt, yaw = left
        p_ee = self.arm.ee_pose(self.q)[:3, 3]
        short = []
        if outside > 0:
            short.append(f"{outside:.3f} m outside the region")
        if height > 0:
            short.append(f"height error {result.task_error:+.3f} m")
        if tilt > 0 or yaw > 0:
            short.append(f"tilted {np.degrees(result.down_error):.0f} deg, turned {np.degrees(yaw):.0f} deg too little")
        held_by = list(dict.fromkeys(_constraint(n) for n, a in zip(result.names[4:], result.active[4:]) if a))
        arm = self.arm
        near = [f"joint {i + 1}" for i in range(arm.n) if np.isfinite(arm.q_min[i])
                and min(self.q[i] - arm.q_min[i], arm.q_max[i] - self.q[i]) < 0.02]
        blockers = held_by + [f"{j} at its limit" for j in near]
        why = f"held back by {', '.join(blockers)}" if blockers else "no constraint is active (a local minimum)"
        if result.status != "optimal":
            why += f"; the QP is {result.status} (the region cannot be reached with every other row kept)"
        return (f"{where}: {phase.describe(step.ee)} stalled: no progress for {self.params.stall_time:g} s "
                f"(end effector at {np.round(p_ee, 3).tolist()} m, {', '.join(short) or 'almost there'}); {why}")

    def close(self, record, target, support, where: str) -> None:
        """Close each finger until it touches ``target`` (geometry), check the grip in PyBullet, weld."""
        T_hand = self.arm.ee_pose(self.q)
        angles = contact_angles(T_hand, self.poses[target], self.scene.object(target).size, self.fingers)
        goal = np.where(np.isnan(angles), FINGER_Q_MAX, angles)
        self._move_fingers(goal, record.index, support)
        contacts = finger_contacts(self.world, target, self.params.grip_tolerance)
        record.grasp = {"object": target, "finger_angles_rad": [round(float(a), 6) for a in self.fingers],
                        "finger_contacts": int(sum(c is not None for c in contacts)),
                        "contact_distances_m": [None if c is None else round(float(c), 6) for c in contacts]}
        if self.closeups is not None:
            image = self.closeups(self.world.link_pose("jaco_link_6"), self.poses[target][:3, 3])
            self.recorder.closeups.append((record.index, target, image))
        if not holds(contacts):
            touching = [FINGERS[k] for k, c in enumerate(contacts) if c is not None]
            raise SimulationError(f"{where}: the fingers closed without holding {target} "
                                  f"(touching: {', '.join(touching) or 'none'}); it is not between them")
        self._attach(target)

    def open(self, record, target, support) -> None:
        """Release ``target`` where it is (at rest, ``release_gap`` above the table) and open the fingers."""
        world = self.world
        p.changeDynamics(world.bodies[target], -1, mass=self.scene.object(target).mass, physicsClientId=world.client)
        p.resetBaseVelocity(world.bodies[target], (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), physicsClientId=world.client)
        self.held = None
        record.place = {"object": target, "release_position_m": [round(float(v), 6) for v in self.poses[target][:3, 3]]}
        self._move_fingers(np.zeros(3), record.index, support)

    def _deepest(self, index: int) -> float:
        """The deepest penetration (m) logged during plan step ``index``."""
        rows = self.recorder.rows
        return float(max((pen for pen, k in zip(rows["penetration"], rows["step"]) if k == index), default=0.0))

    def _move_fingers(self, goal, index: int, support) -> None:
        step = self.params.finger_speed * CONTROL_PERIOD
        while np.any(np.abs(self.fingers - goal) > 1e-9):
            self.fingers = self.fingers + np.clip(goal - self.fingers, -step, step)
            self.tick(np.zeros(6), index, support)

    def _attach(self, name: str) -> None:
        """Make ``name`` part of the hand: massless (static to PyBullet) and moved with the hand
        every control step at its pose in the hand now (:meth:`_carry`)."""
        client = self.world.client
        hand = p.getLinkState(self.world.robot, self.world.links["jaco_link_6"], computeForwardKinematics=True,
                              physicsClientId=client)[4:6]
        obj = p.getBasePositionAndOrientation(self.world.bodies[name], physicsClientId=client)
        self.grasp_pose = p.multiplyTransforms(*p.invertTransform(*hand), *obj)  # the object in the hand's frame
        p.changeDynamics(self.world.bodies[name], -1, mass=0.0, physicsClientId=client)
        self.held = name
        self.offset = float(hand[0][2] - (obj[0][2] - self.scene.object(name).size[2] / 2))

    def _carry(self, position, orientation) -> None:
        """Put the held object at its grasp pose in the hand, whose world pose is ``position``, ``orientation``."""
        p.resetBasePositionAndOrientation(self.world.bodies[self.held],
                                          *p.multiplyTransforms(position, orientation, *self.grasp_pose),
                                          physicsClientId=self.world.client)

    def _collide(self, name: str, enable: bool) -> None:
        """Let (or stop) the robot's links collide with object ``name`` in PyBullet."""
        world = self.world
        for link in range(-1, p.getNumJoints(world.robot, physicsClientId=world.client)):
            p.setCollisionFilterPair(world.robot, world.bodies[name], link, -1, int(enable),
                                     physicsClientId=world.client)

    # ------------------------------------------------------------ a plan
    def run_step(self, step, record) -> None:
        """Execute one plan step (a :class:`labkit.planning.Step` after v0), filling ``record``."""
        target = step.target if step.action in (GRASP, PLACE) else None
        support = step.action in (GRASP, PLACE)
        where = f"step {step.index} ({step.action}{' ' + step.target if step.target else ''} {step.source} -> {step.ee})"
        if step.action == GRASP:
            self._collide(target, False)
            self.grip = target
        for phase in motion_phases(step.action, step.ee):
            if phase.kind == "reach":
                self.reach(phase, step, target, support, where)
            elif phase.kind == "close":
                self.close(record, target, support, where)
            else:
                self.open(record, target, support)
        if step.action == GRASP:  # the deepest any link went into any body, closing and lifting
            record.grasp["max_penetration_m"] = self._deepest(step.index)
        if step.action == PLACE:
            self._collide(target, True)
            self.grip = None
            settled = self.poses[target][:3, 3]
            released = np.array(record.place["release_position_m"])
            record.place["settled_position_m"] = [round(float(v), 6) for v in settled]
            record.place["settle_error_m"] = float(np.linalg.norm(settled - released))

    def execute(self, plan, on_step=None, raise_on_failure: bool = False) -> Execution:
        """Run every step of ``plan`` after v0; stop at the first failed step.

        ``on_step`` is called with each finished :class:`~labkit.sim.record.StepRecord`;
        ``raise_on_failure`` re-raises a failed step's
        :class:`~labkit.errors.SimulationError` instead of returning the log with
        ``error`` set. A refused displacement (:class:`~labkit.execution.DisplaceError`)
        is always raised.
        """
        records, error = [], None
        for step in plan.steps[1:]:
            record = StepRecord(step.index, step.action, step.ee, step.held, self.k * CONTROL_PERIOD)
            records.append(record)
            try:
                self.run_step(step, record)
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
        return self.recorder.execution(records, error, self.monitor.minima())


def execute(world, plan, params: Params = Params(), q0=None, frame_every: int = 0, frame_size=(320, 240),
            displace=None, on_step=None, raise_on_failure: bool = False, closeups: bool = False) -> Execution:
    """Run ``plan`` in ``world`` with a fresh :class:`Executor`; its log (see :meth:`Executor.execute`)."""
    executor = Executor(world, params, q0, frame_every, frame_size, displace, closeups)
    return executor.execute(plan, on_step, raise_on_failure)


def _constraint(row: str) -> str:
    """What a VFI row keeps the hand from, in words: ``"salad"`` for ``"salad:side"``, ``"wrist near
    back"`` for a control point's row ``"wrist:back"``.

    >>> _constraint("salad:top"), _constraint("table"), _constraint("wrist:back"), _constraint("elbow:pen:side")
    ('salad', 'table', 'wrist near back', 'elbow near pen')
    """
    parts = row.split(":")
    if parts[-1] in ("side", "top"):
        parts = parts[:-1]
    return " near ".join(parts)
