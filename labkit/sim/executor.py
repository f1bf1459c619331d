"""Execution of a task plan on the simulated JACO (paper §3.2 and §3.3).

The plan is a path ``v_0 v_1 ... v_m`` of abstraction nodes ``v = (action, ee, held,
arrangement)``. Step k executes node ``v_k``: its action takes the end effector from
``v_{k-1}.ee`` to ``v_k.ee``. As in the paper, HOLD and MOVE are done by the VFI
controller of eq. (2), GRASP and PLACE by closing and opening the gripper. The
abstraction says nothing about heights, so each step is a short list of *phases*
(:func:`motion_phases`), each a controller goal or a gripper action:

======  ===========================================================================
MOVE    to a location: go above it at the travel height; to ``inter``: go to its point
HOLD    the same, carrying the object
GRASP   descend over the object (tracking its current position), close the fingers,
        attach the object to the hand with a fixed constraint, lift to travel height
PLACE   descend until the object is just above the table, detach it, open the
        fingers, retreat to travel height
======  ===========================================================================

A controller goal is the paper's: the task error x~ is the signed distance of the end
effector to a horizontal plane at the goal height (§3.3), the goal region's four lateral
planes are keep-in VFIs, the table and the walls are keep-out planes, and every
non-manipulated object gets a semi-infinite cylinder cut by a plane above its top
(eq. 4-6). The object poses are read from the simulator at every control step and the
goal is rebuilt as soon as any of them has moved (by 0.5 mm), so an object moved during
execution is avoided, and a displaced object to be grasped is followed. A goal is
reached when the end effector is inside the region, within ``tol`` of the height,
pointing down; a phase that does not finish within ``timeout`` seconds raises
:class:`~labkit.errors.SimulationError`.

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

from dataclasses import dataclass, field

import numpy as np
import pybullet as p

from labkit.errors import SimulationError
from labkit.planning import INTER
from labkit.robot.jaco import jaco
from labkit.sim import urdf
from labkit.sim.clearance import GRIPPER_LINKS, ClearanceMonitor
from labkit.sim.world import TIME_STEP, base_pose, pose_matrix

CONTROL_PERIOD = 0.01
"""Controller period (s): Kinova's velocity interface runs at 100 Hz."""


class PlanStepError(SimulationError, ValueError):
    """A plan step no phase list exists for (an unknown action, GRASP or PLACE at ``inter``)."""


@dataclass(frozen=True)
class Params:
    """Execution parameters (SI units).

    ``eta``/``lam``: gain and damping of eq. (2); ``d_safe``: VFI margin (m);
    ``travel``: end-effector height above the table for travel (m); ``tol``: height
    tolerance of a goal (m); ``timeout``: longest phase (s); ``release_gap``: height of
    the object's bottom above the table when it is released (m); ``wall_margin``: the
    end effector's safe distance to a wall (m); ``table_margin``: its safe height above
    the table (the open fingertips reach 0.032 m past it).
    """

    eta: float = 2.0
    lam: float = 0.005
    d_safe: float = 0.01
    travel: float = 0.20
    tol: float = 0.004
    angle_tol: float = 0.03
    timeout: float = 25.0
    release_gap: float = 0.003
    wall_margin: float = 0.09
    table_margin: float = 0.036
    finger_speed: float = 1.0


@dataclass(frozen=True)
class Phase:
    """One part of a plan step: ``kind`` "reach" (a controller goal at ``height``:
    "travel", "inter", "grasp" or "place"), "close" or "open" (the gripper)."""

    kind: str
    height: str | None = None

    def describe(self, ee: str) -> str:
        """A short name, e.g. ``"reach travel height over heat"``."""
        if self.kind != "reach":
            return f"{self.kind} the fingers at {ee}"
        return "reach inter" if self.height == "inter" else f"reach {self.height} height over {ee}"


def motion_phases(action: str, ee: str) -> tuple:
    """The phases that execute an abstraction node ``(action, ee, ...)`` (module docstring).

    >>> [(ph.kind, ph.height) for ph in motion_phases("GRASP", "prep")]
    [('reach', 'grasp'), ('close', None), ('reach', 'travel')]
    >>> motion_phases("MOVE", "inter")
    (Phase(kind='reach', height='inter'),)
    """
    if action in ("MOVE", "HOLD"):
        return (Phase("reach", "inter" if ee == INTER else "travel"),)
    if action not in ("GRASP", "PLACE"):
        raise PlanStepError(f"unknown action {action!r}; expected GRASP, PLACE, HOLD or MOVE")
    if ee == INTER:
        raise PlanStepError(f"{action} at {INTER}: objects are grasped and placed only at locations")
    if action == "GRASP":
        return (Phase("reach", "grasp"), Phase("close"), Phase("reach", "travel"))
    return (Phase("reach", "place"), Phase("open"), Phase("reach", "travel"))


@dataclass
class StepRecord:
    """What happened in one plan step: timing, status, the letter observed at its end."""

    index: int
    action: str
    ee: str
    held: str | None
    start: float
    duration: float = 0.0
    status: str = "pending"
    observed: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        """Plain data for run.json."""
        return {"index": self.index, "action": self.action, "ee": self.ee, "held": self.held,
                "start": round(self.start, 4), "duration": round(self.duration, 4),
                "status": self.status, "observed_arrangement": dict(self.observed)}


@dataclass
class Execution:
    """The log of a run, per control step: ``t`` (s, the end of the step), ``q`` at that
    time, ``qd`` (the joint velocity commanded during the step), ``ee`` (EE position, m), ``step_of`` (plan step index),
    ``clearance`` (steps, obstacles; +inf where an obstacle was being manipulated),
    ``objects`` (steps, objects, 3: positions read from PyBullet), ``fingers`` (steps, 3:
    proximal finger angles, rad); the
    :class:`StepRecord` of each plan step; rendered ``frames`` and the wall time spent
    rendering them (``render_seconds``); ``error`` if a step failed."""

    steps: list
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    ee: np.ndarray
    step_of: np.ndarray
    clearance: np.ndarray
    clearance_names: tuple
    objects: np.ndarray
    object_names: tuple
    fingers: np.ndarray
    frames: list
    render_seconds: float = 0.0
    error: str | None = None

    @property
    def sim_seconds(self) -> float:
        """Simulated time (s)."""
        return float(self.t[-1]) if len(self.t) else 0.0

    @property
    def min_clearance(self) -> float:
        """Smallest clearance of the whole run (m); +inf if nothing was measured."""
        finite = self.clearance[np.isfinite(self.clearance)]
        return float(finite.min()) if finite.size else float("inf")


# --------------------------------------------------------------------------- geometry
def _box_pose(centre, R=None) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = centre
    if R is not None:
        T[:3, :3] = R
    return T


def locate(scene, position, margin: float = 0.0) -> str | None:
    """The location whose region box holds ``position`` (its lateral faces and height), or None."""
    x, y, z = position
    for loc in scene.locations:
        lo, hi = loc.box()
        if lo[0] + margin <= x <= hi[0] - margin and lo[1] + margin <= y <= hi[1] - margin \
                and lo[2] - 0.01 <= z <= hi[2]:
            return loc.name
    return None


def _footprint(size) -> float:
    """Half diagonal of a box's horizontal footprint (m)."""
    return 0.5 * float(np.hypot(size[0], size[1]))


#: Horizontal radius of the open gripper around the approach axis (fingers included).
GRIPPER_RADIUS = urdf.FINGER_RADIUS + float(urdf.finger_points(0.0)[:, 0].max()) + urdf.FINGER_THICK / 2
#: How far the open fingertips reach past the end-effector point (m).
FINGERTIP_DEPTH = float(urdf.finger_points(0.0)[2, 2] + urdf.FINGER_BASE_Z + urdf.FINGER_THICK / 2)


def closing_angle(half_width: float) -> float:
    """Proximal finger angle (rad) at which the fingertip pads touch a face ``half_width`` off-axis."""
    lo, hi = 0.0, urdf.FINGER_Q_MAX
    reach = lambda q: urdf.FINGER_RADIUS + urdf.finger_points(q)[2, 0] - urdf.FINGER_THICK / 2  # noqa: E731
    if reach(lo) <= half_width:
        return 0.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if reach(mid) > half_width else (lo, mid)
    return 0.5 * (lo + hi)


# --------------------------------------------------------------------------- the run
@dataclass(frozen=True)
class Displacement:
    """Move ``name`` by (dx, dy) m at control step ``step`` (the reactivity demo)."""

    name: str
    dx: float
    dy: float
    step: int


class _Run:
    """The mutable state of one execution: the arm, the gripper, the log."""

    def __init__(self, world, params: Params, controller, frame_every, frame_size, displace):
        from labkit.control import Plane
        from labkit.control.scene import keep_out_planes

        self.world, self.scene, self.params = world, world.scene, params
        self.controller, self.arm, self.q = controller, controller.arm, None
        self.frame_every, self.frame_size, self.displace = frame_every, frame_size, displace
        scene = self.scene
        top = scene.table.top
        self.top = top
        # keep-out planes: the table top and the walls' inner faces (labkit.control.scene),
        # moved out so that the EE keeps table_margin / wall_margin (d_safe included)
        self.keep_out = tuple(
            Plane(plane.normal, plane.offset - params.d_safe
                  + (params.table_margin if plane.name == "table" else params.wall_margin), plane.name)
            for plane in keep_out_planes(scene))
        self.substeps = int(round(CONTROL_PERIOD / TIME_STEP))
        self.held, self.constraint, self.offset = None, None, None  # offset: EE z - object bottom z
        self.fingers = np.zeros(3)
        self._fingers_set = np.zeros(3)
        self.k = 0
        self.names = tuple(o.name for o in scene.objects) + tuple(w.name for w in scene.walls) + ("table",)
        self.monitor = ClearanceMonitor({**{o.name: o.size for o in scene.objects},
                                         **{w.name: w.size for w in scene.walls}, "table": scene.table.size})
        self.static_poses = {w.name: _box_pose(w.centre) for w in scene.walls}
        self.static_poses["table"] = _box_pose(scene.table.centre)
        self.gripper_links = [world.links[name] for name in GRIPPER_LINKS]
        self.log = {key: [] for key in ("t", "q", "qd", "ee", "fingers", "step", "clearance", "objects")}
        self.frames, self.render_seconds = [], 0.0
        self._goal_key, self._goal = None, None
        self.poses = self.object_poses()

    # ------------------------------------------------------------ reading the simulator
    def object_poses(self) -> dict:
        return {name: self.world.object_pose(name) for name in self.world.bodies}

    def gripper_poses(self) -> dict:
        states = p.getLinkStates(self.world.robot, self.gripper_links, computeForwardKinematics=True,
                                 physicsClientId=self.world.client)
        return {name: pose_matrix(s[4], s[5]) for name, s in zip(GRIPPER_LINKS, states)}

    def arrangement(self, poses=None) -> dict:
        """Object -> location observed in the simulator (``inter`` when held, None when nowhere)."""
        poses = self.object_poses() if poses is None else poses
        return {name: INTER if name == self.held else locate(self.scene, T[:3, 3])
                for name, T in poses.items()}

    # ------------------------------------------------------------ one control period
    def tick(self, qd, index: int, manipulated, support=False) -> None:
        """Integrate ``qd`` for one period, step the physics, log, maybe render."""
        world = self.world
        if self.displace is not None and self.k == self.displace.step:
            if self.displace.name == self.held:
                raise SimulationError(f"--displace {self.displace.name}: it is in the gripper at control "
                                      f"step {self.k}; pick a step when it stands on the table")
            world.move_object(self.displace.name, self.displace.dx, self.displace.dy)
        world.set_arm(self.q, qd)
        if np.any(self.fingers != self._fingers_set):
            world.set_fingers(self.fingers)
            self._fingers_set = self.fingers.copy()
        for _ in range(self.substeps):
            world.step()
        self.q = self.q + CONTROL_PERIOD * qd
        world.set_arm(self.q, qd)
        self.poses = self.object_poses()
        poses = {**self.poses, **self.static_poses}
        links = self.gripper_poses()
        obstacles = [n for n in self.names if n not in manipulated]
        dist = self.monitor.distances(links, poses, obstacles, held=self.held)
        if support and self.held is not None:  # the held box rests on the table: not a contact
            dist["table"] = self.monitor.distances(links, poses, ["table"])["table"]
        row = np.array([dist.get(n, np.inf) for n in self.names])
        self.log["t"].append((self.k + 1) * CONTROL_PERIOD)  # the time the logged state holds
        self.log["q"].append(self.q.copy())
        self.log["qd"].append(np.asarray(qd, float).copy())
        self.log["ee"].append(links["jaco_link_6"][:3, 3])
        self.log["fingers"].append(self.fingers.copy())
        self.log["step"].append(index)
        self.log["clearance"].append(row)
        self.log["objects"].append([T[:3, 3] for T in self.poses.values()])
        if self.frame_every and self.k % self.frame_every == 0:
            self.frame()
        self.k += 1

    def frame(self) -> None:
        """Render one overview frame (its time is kept apart in ``render_seconds``)."""
        import time

        from labkit.sim.camera import overview_camera, render

        t0 = time.perf_counter()
        self.frames.append(render(self.world.client, overview_camera(self.scene), *self.frame_size))
        self.render_seconds += time.perf_counter() - t0

    # ------------------------------------------------------------ goals
    def goal(self, phase: Phase, ee: str, poses: dict, target: str | None, manipulated):
        """The controller goal of a reach phase, rebuilt when the scene's geometry moved."""
        from labkit.control import Cylinder, Goal, Region

        scene, params = self.scene, self.params
        held_size = scene.object(self.held).size if self.held else None
        # the geometry that shapes the goal: every object not in the gripper (to 0.5 mm)
        key_xy = tuple(round(poses[n][i, 3] / 5e-4) for n in self.world.bodies if n != self.held
                       for i in range(3))
        key = (phase, ee, self.held, key_xy)
        if key == self._goal_key:
            return self._goal
        top = self.top
        if phase.height == "inter":
            region = Region(scene.inter, (0.06, 0.06, 0.06), "inter")
            height = scene.inter[2]
        else:
            loc = scene.location(ee)
            if phase.height == "grasp":  # centred on the object, where it is now
                centre = poses[target][:3, 3]
                region = Region((centre[0], centre[1], top), (0.024, 0.024, 0.05), f"{target}@{ee}")
                obj = scene.object(target)
                height = max(top + obj.size[2] / 2, top + obj.size[2] - 0.025, top + params.table_margin + 0.004)
                height = max(height, top + FINGERTIP_DEPTH + 0.006)
            else:
                room = np.array(loc.extents[:2]) - (_footprint(held_size) if held_size else 0.0)
                room = np.maximum(room, params.d_safe + 0.01)
                region = Region(loc.centre, (2 * room[0], 2 * room[1], loc.size[2]), loc.name)
                if phase.height == "place":
                    height = top + params.release_gap + self.offset
                else:
                    height = top + params.travel
        # a semi-infinite cylinder around every non-manipulated object (eq. 4-6)
        reach_out = max(GRIPPER_RADIUS, _footprint(held_size) if held_size else 0.0)
        below = max(FINGERTIP_DEPTH, self.offset if self.held else 0.0)
        cylinders = []
        for obj in scene.objects:
            if obj.name in manipulated:
                continue
            c = poses[obj.name][:3, 3]
            cylinders.append(Cylinder.vertical(c[:2], _footprint(obj.size) + reach_out + params.d_safe,
                                               c[2] + obj.size[2] / 2 + below + params.d_safe, obj.name))
        self._goal_key = key
        self._goal = Goal(region, height, self.keep_out, tuple(cylinders))
        return self._goal

    def reach(self, phase: Phase, ee: str, index: int, target, manipulated, support, where: str):
        params = self.params
        limit = int(round(params.timeout / CONTROL_PERIOD))
        for _ in range(limit):
            poses = self.poses
            goal = self.goal(phase, ee, poses, target, manipulated)
            result = self.controller.step(self.q, goal)
            if result.status == "solver-failed":
                raise SimulationError(f"{where}: the QP solver failed ({result.detail})")
            inside = bool(np.all(result.clearance[:4] >= -1e-4))
            if inside and abs(result.task_error) <= params.tol and result.down_error <= params.angle_tol:
                return
            self.tick(result.qdot, index, manipulated, support)
        p_ee = self.arm.ee_pose(self.q)[:3, 3]
        raise SimulationError(
            f"{where}: {phase.describe(ee)} not reached within {params.timeout:g} s "
            f"(end effector at {np.round(p_ee, 3).tolist()}, height error {result.task_error:+.3f} m, "
            f"region faces {np.round(result.clearance[:4], 3).tolist()} m, last QP status {result.status})")

    def gripper(self, close: bool, index: int, target: str, manipulated, support):
        """Close the fingers on ``target`` (then weld it to the hand) or release and open."""
        world, scene = self.world, self.scene
        if close:
            T_hand = self.arm.ee_pose(self.q)
            T_obj = self.object_poses()[target]
            goal_angles = _closing_angles(T_hand, T_obj, scene.object(target).size)
        else:
            p.removeConstraint(self.constraint, physicsClientId=world.client)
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
        quat = _quaternion(rel[:3, :3])
        self.constraint = p.createConstraint(
            world.robot, world.links["jaco_link_6"], world.bodies[name], -1, p.JOINT_FIXED, (0, 0, 0),
            rel[:3, 3].tolist(), (0, 0, 0), quat, (0, 0, 0, 1), physicsClientId=world.client)
        p.changeConstraint(self.constraint, maxForce=500.0, physicsClientId=world.client)
        self.held = name
        self.offset = float(T_hand[2, 3] - (T_obj[2, 3] - self.scene.object(name).size[2] / 2))

    def set_collisions(self, name: str, enable: bool) -> None:
        world = self.world
        for link in range(-1, p.getNumJoints(world.robot, physicsClientId=world.client)):
            p.setCollisionFilterPair(world.robot, world.bodies[name], link, -1, int(enable),
                                     physicsClientId=world.client)


def _quaternion(R) -> tuple:
    """PyBullet (x, y, z, w) quaternion of a rotation matrix."""
    from scipy.spatial.transform import Rotation

    return tuple(Rotation.from_matrix(R).as_quat())


def _closing_angles(T_hand, T_obj, size) -> np.ndarray:
    """Per finger, the angle at which its pad meets the object's side (box support along the finger)."""
    half = np.asarray(size, float) / 2
    out = np.zeros(3)
    for k in range(3):
        radial = (T_hand @ urdf.finger_frame(k))[:3, 0]         # the finger's outward direction
        u = T_obj[:3, :3].T @ radial                              # in the object's frame
        u[2] = 0.0
        u /= max(np.linalg.norm(u), 1e-12)
        reach = min(half[i] / abs(u[i]) for i in range(2) if abs(u[i]) > 1e-9)
        out[k] = closing_angle(reach)
    return out


def execute(world, plan, params: Params = Params(), q0=None, frame_every: int = 0,
            frame_size=(320, 240), displace: Displacement | None = None, on_step=None,
            raise_on_failure: bool = False) -> Execution:
    """Run ``plan`` step by step in ``world`` (see the module docstring).

    Parameters
    ----------
    world : World
        from :func:`labkit.sim.world.build_world`, objects in the plan's initial arrangement.
    plan : Plan
        from :func:`labkit.planning.plan_task`; its ``nodes`` are executed from v_1 on.
    params : Params
    q0 : array (6,), optional
        start configuration (default: :func:`~labkit.sim.world.home_configuration`).
    frame_every : int
        render an overview frame every this many control steps (0: none).
    displace : Displacement, optional
        move an object by (dx, dy) at a control step (the reactivity demo).
    on_step : callable, optional
        called with each finished :class:`StepRecord`.
    raise_on_failure : bool
        re-raise a failed step's :class:`~labkit.errors.SimulationError` instead of
        returning the log with ``error`` set.

    Returns
    -------
    Execution
        the log; ``error`` holds the message if a step failed (the run stops there).
    """
    from labkit.control import Controller
    from labkit.sim.world import home_configuration

    scene = world.scene
    arm = jaco(base=base_pose(scene))
    controller = Controller(arm, eta=params.eta, lam=params.lam, d_safe=params.d_safe, backend="osqp")
    run = _Run(world, params, controller, frame_every, frame_size, displace)
    run.q = np.array(home_configuration(scene) if q0 is None else q0, dtype=float)
    world.set_arm(run.q)
    world.set_fingers(run.fingers)
    steps, error = [], None
    for index, (prev, node) in enumerate(zip(plan.nodes, plan.nodes[1:]), start=1):
        target = node.held if node.action == "GRASP" else prev.held if node.action == "PLACE" else None
        record = StepRecord(index, node.action, node.ee, node.held, run.k * CONTROL_PERIOD)
        steps.append(record)
        manipulated = {n for n in (target, run.held) if n}
        support = node.action in ("GRASP", "PLACE")
        where = f"step {index} ({node.action}{' ' + target if target else ''} {prev.ee} -> {node.ee})"
        try:
            if node.action == "GRASP":
                run.set_collisions(target, False)
            for phase in motion_phases(node.action, node.ee):
                if phase.kind == "reach":
                    run.reach(phase, node.ee, index, target, manipulated, support, where)
                else:
                    run.gripper(phase.kind == "close", index, target, manipulated, support)
            if node.action == "PLACE":
                run.set_collisions(target, True)
            record.status = "done"
        except SimulationError as exc:
            if raise_on_failure:
                raise
            record.status, error = "failed", str(exc)
        record.duration = run.k * CONTROL_PERIOD - record.start
        record.observed = run.arrangement()
        if on_step is not None:
            on_step(record)
        if error:
            break
    if frame_every:  # the final state closes the film
        run.frame()
    log = run.log
    n = len(scene.objects) + len(scene.walls) + 1
    return Execution(steps, np.array(log["t"]), np.array(log["q"]).reshape(-1, 6),
                     np.array(log["qd"]).reshape(-1, 6), np.array(log["ee"]).reshape(-1, 3),
                     np.array(log["step"], dtype=int), np.array(log["clearance"]).reshape(-1, n),
                     run.names, np.array(log["objects"]).reshape(-1, len(world.bodies), 3),
                     tuple(world.bodies), np.array(log["fingers"]).reshape(-1, 3), run.frames,
                     run.render_seconds, error)
