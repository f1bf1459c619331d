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

Noticing and replanning (beyond the paper, :mod:`labkit.execution.observe`): every
control step the abstract state is read from the simulator (the location of every
object, ``inter`` for the one in the hand) and compared with what the plan expects; a
difference the plan did not make is an :class:`~labkit.execution.Event`. With an empty
hand the robot stops the current step at once (safe anywhere: it carries nothing);
carrying an object it finishes the step (the hand never lets go mid-air), unless the
step became impossible (its place region taken), when it stops with the object kept.
It then plans again (:func:`labkit.planning.plan_task` with ``start``) from the observed
node and the DFA state of the letters observed so far, and goes on with the new plan; a
task that has become impossible ends the run with the planner's reason.

Integration: every control period (10 ms, Kinova's 100 Hz) the QP's joint velocity is
integrated exactly (``q += q_dot * dt``) and written into PyBullet with
``resetJointState`` (position and velocity), while velocity motors carry the same
``q_dot`` through the physics step. We reset kinematically rather than trust motor
tracking because the controller is kinematic (the paper's robot takes velocity
commands), the limits are then checked on exactly the commanded signal, and the run
stays bit-for-bit repeatable with the fixed time step. PyBullet's arm is put back at the
integrated ``q`` after a step only when something reads it (the carried object, finger
contacts, a frame): the next period's reset starts the physics step from the same state
either way. Every control step the clearance monitor (:mod:`labkit.sim.clearance`)
measures every robot link against every body; it is handed each plan step's control steps
together when the step ends (one vectorised pass instead of one call per step; nothing in
the loop reads them before), the links' poses from the joint angles
(:func:`labkit.sim.urdf.link_poses`, PyBullet's finger angles) in one pass too, and in a
second process while the next step runs (:mod:`labkit.sim.background`; the same numbers).
"""
from __future__ import annotations

from bisect import bisect_right
from dataclasses import replace
from math import asin, inf

import numpy as np
import pybullet as p

from labkit.control import Controller
from labkit.errors import SimulationError
from labkit.execution import (CONTROL_PERIOD, DisplaceError, Params, RegionBlocked, Replan, changes, grip_axis,
                              motion_phases, reach_goal, replan, start_location)
from labkit.execution.bodies import static_parts
from labkit.planning import GRASP, INTER, PLACE
from labkit.robot.jaco import jaco
from labkit.robot.shapes import FINGER_Q_MAX
from labkit.sim.background import Measuring
from labkit.sim.camera import closeup_camera, overview_camera, render
from labkit.sim.clearance import ClearanceMonitor
from labkit.sim.grip import FINGERS, contact_angles, finger_contacts, holds
from labkit.sim.record import Execution, Recorder, StepRecord
from labkit.sim.urdf import link_poses
from labkit.sim.world import TIME_STEP, home_configuration, pose_matrices

#: Object motion (m) below which a goal is not rebuilt.
GOAL_RESOLUTION = 5e-4
#: Metres of progress a radian of the gripper's tilt or yaw counts for (the hand is ~10 cm).
ANGLE_SCALE = 0.1
#: Simulated seconds the frames after a replan carry its banner.
BANNER_SECONDS = 3.0


class Interrupted(Exception):
    """A plan step stopped because an event was noticed (internal: the executor replans)."""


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
    moves : sequence of Move
        put objects into other regions at given control steps (a person changing the task's state).
    replan : bool
        notice events and plan again (the default); ``False`` runs the plan as the paper
        does, once, whatever happens.
    planner : dict, optional
        budgets of every replan (``max_nodes``, ``timeout`` of :func:`~labkit.planning.plan_task`).
    background : bool
        measure clearances in a second process while the run goes on
        (:mod:`labkit.sim.background`; the same numbers), when the machine has two cores.
    """

    def __init__(self, world, params: Params = Params(), q0=None, frame_every: int = 0,
                 frame_size=(320, 240), displace=None, closeups: bool = False, moves=(), replan: bool = True,
                 planner=None, background: bool = True):
        scene = world.scene
        self.world, self.scene, self.params, self.displace = world, scene, params, displace
        self.moves, self.replanning, self.planner = tuple(moves), bool(replan), dict(planner or {})
        self.events, self.pending, self.replans, self.plans = [], [], [], []
        self.arm = jaco(base=scene.robot.pose())
        self.controller = Controller(self.arm, eta=params.eta, lam=params.lam, d_safe=params.d_safe,
                                     backend=params.backend, w_yaw=params.w_yaw,
                                     points=[c for c in self.arm.points if c.name in params.points])
        self.q = np.array(home_configuration(scene) if q0 is None else q0, dtype=float)
        self.held, self.grasp_pose, self.offset = None, None, 0.0  # offset: EE z - held object's bottom z
        self.grip = None          # the object being grasped, carried or placed (grip pairs of the monitor)
        self.moved_by_hand = []   # objects a displacement moved
        self.fingers, self._fingers_set = np.zeros(3), [0.0] * 3
        self._substeps = int(round(CONTROL_PERIOD / TIME_STEP))
        self._body_ids = tuple(world.bodies.values())
        self.k = 0                                                  # control steps so far
        self.frame_every = frame_every
        parts, sizes = static_parts(scene), {o.name: o.size for o in scene.objects}
        self.monitor = ClearanceMonitor(parts, sizes, base=scene.robot.pose())
        self._measures = Measuring(self.monitor, self.arm, parts, sizes, scene.robot.pose(), background)
        self._batch_rows = []  # the first log row of each batch handed over
        self._grasps = []      # the GRASP records whose deepest penetration the log gives at the end
        self._hand_link = world.links["jaco_link_6"]
        self._qd, self._synced = np.zeros(6), True
        camera = overview_camera(scene)
        self.recorder = Recorder(self.monitor.bodies, self.monitor.groups, tuple(world.bodies),
                                 lambda: render(world.client, camera, *frame_size))
        self.closeups = (lambda T_hand, centre: render(world.client, closeup_camera(T_hand, centre), *frame_size)) \
            if closeups else None
        self._goal_key, self._goal = None, None
        self._object_index = {name: i for i, name in enumerate(world.bodies)}
        self._locate = Locator(scene)
        if tuple(world.bodies) != self.monitor.objects:
            raise ValueError("Executor: the world's objects and the monitor's must come in one order")
        self._unmeasured = []   # the monitor's inputs of the control steps not measured yet (_measure)
        self._cells = [((0.0,) * 3, (0.0,) * 3, None)] * len(self._body_ids)  # (lo, hi, location): none yet
        world.set_arm(self.q)
        world.set_fingers(self.fingers)
        self._read_objects()
        self.expected = self.arrangement()   # what the plan implies now (the robot's own changes applied)
        self.trace = [dict(self.expected)]   # the arrangements observed: start, events, step ends
        self.completed = False

    # ------------------------------------------------------------ reading the simulator
    def _read_objects(self) -> None:
        """Object poses from PyBullet: ``self.states`` (k, 7) positions and quaternions (:attr:`poses`
        makes the 4x4 poses from them when asked)."""
        client, get = self.world.client, p.getBasePositionAndOrientation
        flat = []
        for b in self._body_ids:
            position, quaternion = get(b, physicsClientId=client)
            flat += position
            flat += quaternion
        self.states = np.array(flat).reshape(-1, 7)
        self._poses = None

    @property
    def poses(self) -> dict:
        """Object name -> world pose (4x4) read this control step."""
        if self._poses is None:
            self._poses = dict(zip(self.world.bodies, pose_matrices(self.states[:, :3], self.states[:, 3:])))
        return self._poses

    def object_poses(self) -> dict:
        """World pose (4x4) of every object, read from PyBullet."""
        return {name: self.world.object_pose(name) for name in self.world.bodies}

    def arrangement(self) -> dict:
        """Object -> location observed in the simulator (``inter`` when held, None when nowhere),
        from the poses read this control step."""
        found = dict(zip(self.world.bodies, self._located()))
        if self.held is not None:
            found[self.held] = INTER
        return found

    def _located(self) -> list:
        """The location of each object now; searched for again only for an object that has left the
        cell (:meth:`Locator.cell`) it was last found in, where every location stays what it was."""
        cells, stale = self._cells, []
        positions = self.states[:, :3].tolist()
        for i, ((x, y, z), (lo, hi, _)) in enumerate(zip(positions, cells)):
            if not (lo[0] < x < hi[0] and lo[1] < y < hi[1] and lo[2] < z < hi[2]):
                stale.append(i)
        if stale:
            for i, at in zip(stale, self._locate([positions[i] for i in stale])):
                cells[i] = self._locate.cell(positions[i]) + (at,)
        return [at for _, _, at in cells]

    def link_poses(self) -> np.ndarray:
        """World poses (k, 4, 4) of the monitor's links now (:func:`~labkit.sim.urdf.link_poses`)."""
        return link_poses(self.arm, self.q, self.fingers, self.monitor.links)[0]

    def _finger_angles(self) -> list:
        """The proximal finger joints' angles in PyBullet (its position motors track the commanded
        ``fingers`` within a step, and a contact may push them)."""
        world = self.world
        return [s[0] for s in p.getJointStates(world.robot, world.finger_joints, physicsClientId=world.client)]

    def _sync(self) -> None:
        """Put PyBullet's arm at the integrated ``q`` (the physics step left it where its motors
        took it), before anything reads the robot from PyBullet: the carried object's hand
        pose, finger contacts, a frame."""
        if not self._synced:
            self.world.set_arm(self.q, self._qd, motors=False)  # the next period sets the motors again
            self._synced = True

    def _hand_pose(self) -> tuple:
        """The hand's (``jaco_link_6``) world position and quaternion in PyBullet, synced first."""
        self._sync()
        return p.getLinkState(self.world.robot, self._hand_link, physicsClientId=self.world.client)[4:6]

    # ------------------------------------------------------------ one control period
    def tick(self, qd, index: int, support=False) -> None:
        """Integrate ``qd`` for one period, step the physics, measure clearances, log."""
        world, d = self.world, self.displace
        by = []
        if d is not None and self.k == d.step:
            self._displace(d)
            by.append(f"--displace {d.text()}")
        for m in self.moves:
            if m.step == self.k:
                self._move(m)
                by.append(f"--move {m.text()}")
        world.set_arm(self.q, qd)
        self._qd, self._synced = qd, True
        fingers = self.fingers.tolist()
        if fingers != self._fingers_set:
            world.set_fingers(self.fingers)
            self._fingers_set = fingers
        for _ in range(self._substeps):
            world.step()
        self.q = self.q + CONTROL_PERIOD * qd
        self._synced = False
        if self.held is not None:
            self._carry(*self._hand_pose())
        self._read_objects()
        self._notice(by)
        self._unmeasured.append((self.q, self._finger_angles(), self.states, self.held, self.grip,
                                support and self.held is not None))
        self.recorder.add((self.k + 1) * CONTROL_PERIOD, self.q, qd, self.fingers, index, self.states)
        if self.frame_every and self.k % self.frame_every == 0:
            self._frame()
        self.k += 1

    def _frame(self) -> None:
        self._sync()
        self.recorder.frame(self._banner())

    def _measure(self) -> None:
        """Hand the clearance monitor the control steps logged since the last call, all at once
        (:class:`~labkit.sim.background.Measuring`), and log the measures come back so far."""
        if not self._unmeasured:
            return
        q, fingers, states, held, grip, support = zip(*self._unmeasured)
        self._batch_rows.append(self.recorder.n - len(q))
        self._unmeasured = []
        self._measures.submit((np.array(q), np.array(fingers), np.array(states), held, grip, support))
        self._log_measures(self._measures.ready())

    def _log_measures(self, results) -> None:
        for index, (measures, ee) in results:
            self.recorder.measured(self._batch_rows[index], measures, ee)

    def _finish_measures(self) -> tuple:
        """Wait for the last measures, log them and the GRASP steps' deepest penetrations; the run minima."""
        results, minima = self._measures.finish()
        self._log_measures(results)
        for record in self._grasps:   # the deepest any link went into any body, closing and lifting
            record.grasp["max_penetration_m"] = self.recorder.deepest(record.index)
        return minima

    def _banner(self) -> str | None:
        """The caption of a frame within :data:`BANNER_SECONDS` after a replan (the GIF marks each)."""
        if not self.replans or (self.k - self.replans[-1].step) * CONTROL_PERIOD > BANNER_SECONDS:
            return None
        r = self.replans[-1]
        what = f"{r.length} actions" if r.found else "no plan"
        return f"replan {len(self.replans)} at {r.time:.1f} s: {r.events[0].text() if r.events else ''} -> {what}"

    def _notice(self, by) -> None:
        """Compare the abstract state read now with the expected one; log every difference as an
        event (``by``: this step's scripted actions), with the states just before and after it."""
        now = self.arrangement()
        if now == self.expected:
            return
        found = changes(self.expected, now, self.k, (self.k + 1) * CONTROL_PERIOD, by)
        if not found:
            return
        if self.expected != self.trace[-1]:
            self.trace.append(dict(self.expected))
        self.trace.append(now)
        self.expected = dict(now)
        self.events += found
        self.pending += found

    def _displace(self, d) -> None:
        """Apply displacement ``d``, or refuse it (:class:`DisplaceError`) when it is not physical."""
        self._shift(d.name, d.dx, d.dy, f"--displace {d.text()}")

    def _move(self, m) -> None:
        """Apply move ``m`` (the object to its location's centre), or refuse it like a displacement."""
        T = self.poses[m.name]
        x, y = self.scene.location(m.location).centre[:2]
        self._shift(m.name, x - T[0, 3], y - T[1, 3], f"--move {m.text()}")

    def _shift(self, name: str, dx: float, dy: float, what: str) -> None:
        """Move object ``name`` by (dx, dy) on the table, or refuse (:class:`DisplaceError`) when
        it is in the gripper, or would stand off the table or inside another body."""
        if name == self.held:
            raise DisplaceError(f"{what}: refused: {name} is in the gripper at control step {self.k}; "
                                f"pick a step when it stands on the table")
        T = self.poses[name].copy()
        T[:2, 3] += (dx, dy)
        size = np.asarray(self.scene.object(name).size, float)
        corners = np.abs(T[:2, :2]) @ (size[:2] / 2)
        table = self.scene.table
        (tx, ty, _), (hx, hy, _) = table.centre, table.half_size
        x, y = T[0, 3], T[1, 3]
        if x - corners[0] < tx - hx or x + corners[0] > tx + hx or y - corners[1] < ty - hy or y + corners[1] > ty + hy:
            raise DisplaceError(f"{what}: refused: {name} would stand at ({x:.3f}, {y:.3f}) m, off the table "
                                f"(x {tx - hx:.2f} to {tx + hx:.2f} m, y {ty - hy:.2f} to {ty + hy:.2f} m)")
        inside = self.monitor.overlaps(name, T, self.link_poses(), self.poses, ignore=("table",))
        if inside:
            body, depth = inside[0]
            raise DisplaceError(f"{what}: refused at control step {self.k}: {name} would end "
                                f"{depth * 1000:.0f} mm inside {body}")
        self.world.move_object(name, dx, dy)
        self.moved_by_hand.append(name)
        self._read_objects()

    # ------------------------------------------------------------ phases
    def goal(self, phase, step, target, aligned: bool = True):
        """The controller goal of a reach phase, rebuilt only when an object has moved."""
        where = np.rint(self.states[:, :3] / GOAL_RESOLUTION)
        if self.held is not None:
            where[self._object_index[self.held]] = 0.0
        key = (phase, step.ee, self.held, aligned, where.tobytes())
        if key != self._goal_key:
            poses = self.poses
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
        outside = sum(0.0 if v <= 0.0 else v for v in (-1e-4 - c for c in result.region_clearance.tolist()))
        height = max(0.0, abs(result.task_error) - tol)
        tilt = max(0.0, result.down_error - params.angle_tol)
        yaw = 0.0
        if result.yaw_error is not None:
            yaw = max(0.0, abs(asin(max(-1.0, min(1.0, result.yaw_error)))) - params.yaw_tol)
        return outside + height + ANGLE_SCALE * (tilt + yaw), outside, height, tilt, yaw

    def reach(self, phase, step, target, support, where: str) -> None:
        """Drive the end effector to the phase's goal; fail on a blocked region, a stall or the timeout."""
        params = self.params
        aligned = phase.height != "grasp"   # a grasp turns the hand first, at the travel height
        tol = params.place_tol if phase.height == "place" else params.tol
        best, since, last_goal, result = np.inf, 0, None, None
        for _ in range(int(round(params.timeout / CONTROL_PERIOD))):
            if self.pending and self.replanning and self.held is None:
                raise Interrupted   # an empty hand stops anywhere
            try:
                goal = self.goal(phase, step, target, aligned)
            except RegionBlocked as exc:
                if self.pending and self.replanning:
                    raise Interrupted from None   # the region was taken: stop, the object kept in the hand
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
        self._sync()
        contacts = finger_contacts(self.world, target, self.params.grip_tolerance)
        record.grasp = {"object": target, "finger_angles_rad": [round(float(a), 6) for a in self.fingers],
                        "finger_contacts": int(sum(c is not None for c in contacts)),
                        "contact_distances_m": [None if c is None else round(float(c), 6) for c in contacts]}
        if self.closeups is not None:
            image = self.closeups(self.world.link_pose("jaco_link_6"), self.poses[target][:3, 3])
            self.recorder.closeups.append((record.index, target, image))
        if not holds(contacts):
            if self.pending and self.replanning:   # taken away while the fingers closed: open them, replan
                self._move_fingers(np.zeros(3), record.index, support)
                raise Interrupted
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
        self.expected[target] = self.scene.locate(self.poses[target][:3, 3])
        record.place = {"object": target, "release_position_m": [round(float(v), 6) for v in self.poses[target][:3, 3]]}
        self._move_fingers(np.zeros(3), record.index, support)

    def _move_fingers(self, goal, index: int, support) -> None:
        step = self.params.finger_speed * CONTROL_PERIOD
        while np.any(np.abs(self.fingers - goal) > 1e-9):
            self.fingers = self.fingers + np.clip(goal - self.fingers, -step, step)
            self.tick(np.zeros(6), index, support)

    def _attach(self, name: str) -> None:
        """Make ``name`` part of the hand: massless (static to PyBullet) and moved with the hand
        every control step at its pose in the hand now (:meth:`_carry`)."""
        client = self.world.client
        hand = self._hand_pose()
        obj = p.getBasePositionAndOrientation(self.world.bodies[name], physicsClientId=client)
        self.grasp_pose = p.multiplyTransforms(*p.invertTransform(*hand), *obj)  # the object in the hand's frame
        p.changeDynamics(self.world.bodies[name], -1, mass=0.0, physicsClientId=client)
        self.held = name
        self.expected[name] = INTER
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
        try:
            for phase in motion_phases(step.action, step.ee):
                if phase.kind == "reach":
                    self.reach(phase, step, target, support, where)
                elif phase.kind == "close":
                    self.close(record, target, support, where)
                else:
                    self.open(record, target, support)
        except Interrupted:
            if step.action == GRASP and self.held is None:   # stopped before the fingers held it
                self._collide(target, True)
                self.grip = None
            if step.action == PLACE and self.held is None:   # stopped lifting off the placed object
                self._placed(record, target)
            raise
        finally:
            self._measure()
        if step.action == GRASP:
            self._grasps.append(record)
        if step.action == PLACE:
            self._placed(record, target)

    def _placed(self, record, target) -> None:
        """After a PLACE: ``target`` collides with the hand again; where it settled."""
        self._collide(target, True)
        self.grip = None
        settled = self.poses[target][:3, 3]
        released = np.array(record.place["release_position_m"])
        record.place["settled_position_m"] = [round(float(v), 6) for v in settled]
        record.place["settle_error_m"] = float(np.linalg.norm(settled - released))

    def execute(self, plan, on_step=None, raise_on_failure: bool = False) -> Execution:
        """Run every step of ``plan`` after v0; stop at the first failed step.

        After an event (module docstring) the rest of the plan is replaced by a new plan
        from the observed state (:meth:`replan`); the steps are numbered over the whole run.
        ``on_step`` is called with each finished :class:`~labkit.sim.record.StepRecord`
        (a GRASP's ``max_penetration_m`` and the log's clearances are filled in when the run
        ends: the monitor may still be measuring); ``raise_on_failure`` re-raises a failed step's
        :class:`~labkit.errors.SimulationError` instead of returning the log with
        ``error`` set. A refused displacement (:class:`~labkit.execution.DisplaceError`)
        is always raised.
        """
        try:
            return self._execute(plan, on_step, raise_on_failure)
        except BaseException:
            self._measures.close()
            raise

    def _execute(self, plan, on_step, raise_on_failure: bool) -> Execution:
        records, error = [], None
        self.task, self.plans = plan.task, [plan]
        queue = list(plan.steps[1:])
        while queue:
            step = replace(queue.pop(0), index=len(records) + 1)
            record = StepRecord(step.index, step.action, step.ee, step.held, self.k * CONTROL_PERIOD,
                                plan=len(self.plans) - 1)
            records.append(record)
            finished = False
            try:
                self.run_step(step, record)
                record.status, finished = "done", True
            except Interrupted:
                record.status = "interrupted"
            except SimulationError as exc:
                if raise_on_failure:
                    raise
                record.status, error = "failed", str(exc)
            record.duration = self.k * CONTROL_PERIOD - record.start
            record.observed = self.arrangement()
            self.trace.append(dict(record.observed))
            if on_step is not None:
                on_step(record)
            if error:
                break
            if self.pending and self.replanning:
                found = self.replan(start_location(step.action, step.ee, finished, self.held is not None))
                if not found.found:
                    error = (f"replanning at {found.time:.2f} s after {'; '.join(e.text() for e in found.events)}: "
                             f"no plan from the observed state: {found.reason}")
                    break
                queue = list(found.plan.steps[1:])
        self.completed = error is None
        if self.frame_every:  # the final state closes the film
            self._frame()
        return self.recorder.execution(records, error, self._finish_measures())

    def replan(self, ee: str) -> Replan:
        """Plan again from the observed state, the end effector at ``ee``
        (:func:`labkit.execution.replan`: the observed node, the DFA state of the word observed so far)."""
        events, self.pending = tuple(self.pending), []
        record = replan(self.scene, self.task, self.trace, self.held, ee, step=self.k, time=self.k * CONTROL_PERIOD,
                        events=events, **self.planner)
        self.replans.append(record)
        if record.found:
            self.plans.append(record.plan)
        return record


def execute(world, plan, params: Params = Params(), q0=None, frame_every: int = 0, frame_size=(320, 240),
            displace=None, on_step=None, raise_on_failure: bool = False, closeups: bool = False, moves=(),
            replan: bool = True, background: bool = True) -> Execution:
    """Run ``plan`` in ``world`` with a fresh :class:`Executor`; its log (see :meth:`Executor.execute`)."""
    executor = Executor(world, params, q0, frame_every, frame_size, displace, closeups, moves, replan,
                        background=background)
    return executor.execute(plan, on_step, raise_on_failure)


class Locator:
    """:meth:`Scene.locate <labkit.planning.Scene.locate>` of k positions at once: the first
    location whose region box holds each position (from 1 cm below the table top to the box's
    top), or None.

    >>> from labkit.planning import load_scene
    >>> scene = load_scene()
    >>> Locator(scene)([scene.location("heat").centre, (0.0, 0.0, 2.0)])
    ['heat', None]
    """

    def __init__(self, scene):
        boxes = [loc.box() for loc in scene.locations]
        inf = (np.inf,) * 3   # a last box that holds everything: no location
        self._lo = np.array([(lo[0], lo[1], lo[2] - 0.01) for lo, _ in boxes] + [tuple(-v for v in inf)])
        self._hi = np.array([hi for _, hi in boxes] + [inf])
        self._names = [loc.name for loc in scene.locations] + [None]
        self._faces = [sorted(set(self._lo[:-1, a].tolist() + self._hi[:-1, a].tolist())) for a in range(3)]

    def __call__(self, positions) -> list:
        P = np.asarray(positions, dtype=float)[:, None, :]
        first = ((P >= self._lo) & (P <= self._hi)).all(axis=2).argmax(axis=1)
        names = self._names
        return [names[i] for i in first.tolist()]

    def cell(self, position) -> tuple:
        """``(lo, hi)``: the open box around ``position`` between the nearest region box faces on each
        axis, in which every point is in the same region boxes as ``position`` (so has its location);
        empty (lo = hi) when ``position`` is on a face."""
        lo, hi = [], []
        for v, faces in zip(position, self._faces):
            i = bisect_right(faces, v)
            below = faces[i - 1] if i else -inf
            above = faces[i] if i < len(faces) else inf
            lo.append(v if below == v else below)
            hi.append(v if below == v else above)
        return tuple(lo), tuple(hi)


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
