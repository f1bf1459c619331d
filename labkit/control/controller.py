"""The VFI-constrained kinematic controller of eq. (2) with the constraint set of §3.3.

Build a :class:`Goal` from plain primitives, make a :class:`Controller` once, then call
``controller.step(q, goal)`` every control period and integrate ``result.qdot``::

    from labkit.control import Controller, Cylinder, Goal, Plane, Region
    goal = Goal(
        region=Region(centre=[0.45, -0.2, 0.80], size=[0.20, 0.15, 0.10], name="heat"),
        height=0.80,                                   # target EE height (world z, m)
        keep_out=(Plane.horizontal(0.72, "table"),     # normals point to the allowed side
                  Plane.through([0.0, -0.6, 0.0], [0.0, 1.0, 0.0], "wall")),
        cylinders=(Cylinder.vertical([0.3, 0.1], radius=0.07, top_height=0.86, name="salad"),),
    )
    arm = jaco(base=...)
    controller = Controller(arm, eta=2.0, lam=0.01, d_safe=0.02, points=arm.points)  # links kept clear too
    result = controller.step(q, goal)                  # StepResult
    q = q + dt * result.qdot

What one step solves (eq. 2): ``min |J q_dot + eta x_tilde|^2 + lam |q_dot|^2`` (plus the
two cost terms below) s.t.

- the task error ``x_tilde = z_ee - height``, the signed distance of the end effector to
  the horizontal plane of the target region (§3.3), with ``J`` its Jacobian row;
- the region's four lateral planes as keep-in rows (eq. 3, d_safe inside each face; a
  violated row demands at most ``max_approach`` m/s, see :func:`~labkit.control.vfi.region_rows`);
- every keep-out plane (walls, table) as eq. (3) with ``d_safe``;
- every cylinder as eq. (4)-(6) (radius and top height already include their margins);
- joint velocity limits and joint position dampers (rate ``eta_joint``) as bounds;
- with ``points`` (control points on the links, e.g. ``arm.points``: the JACO's elbow,
  wrist and hand, :data:`labkit.robot.jaco.CONTROL_POINTS`), the same keep-out planes and
  cylinders for the sphere of radius r around each point: eq. (3) with ``d_safe + r``,
  eq. (4)-(6) with radius ``R + r`` cut ``r`` above the top, each point with its own
  translation Jacobian. The paper constrains the end effector only; this keeps every
  link clear. Their rows follow the end effector's, named ``point:plane``,
  ``point:cylinder:side`` and ``point:cylinder:top`` (``elbow:table``,
  ``wrist:salad:side``); the region rows bind the end effector alone.

All rows (and the task terms) come from one vectorised pass over every point and every
primitive (:class:`~labkit.control.vfi.RowPass`), the points' Jacobians from one product
(:class:`~labkit.robot.dh.PointKinematics`); the QP goes to ``backend`` (default DAQP, a
dense active-set solver; :mod:`labkit.control.qp` says why).

**Departure from the paper (pick-and-place needs it):** with ``point_down=True`` the
cost also holds ``w_down |J_e q_dot + eta e|^2``, where ``e = a - (0, 0, -1)`` is the
error of the tool z axis ``a`` from pointing straight down and ``J_e = -[a]_x J_w``.
The paper's task only fixes the height; a gripper that reaches the height tilted or
sideways cannot close around an object standing on the table, nor set one down upright.
The yaw about the vertical stays free, unless the goal asks to grasp (the next term). Turn it off
for the planar arm.

**Departure from the paper (a grasp across the narrow side):** a goal with a
``grip_axis`` ``u`` (a horizontal unit vector) adds ``w_yaw |J_y q_dot + eta e_y|^2`` to
the cost, with ``e_y = x . (z_w x u)`` the sine of the hand's yaw error -- ``x`` the
tool's x axis, along which the three fingers close (the thumb opposite the other two),
``z_w`` the world's vertical -- and ``J_y = (x x (z_w x u))^T J_w`` its Jacobian
(``x_dot = w x x``). It turns the hand about the vertical until its fingers close along
``u`` (either sign), so that they close across the object's narrower side; like the
gripper-down term it is a cost, not a constraint. Goals without ``grip_axis`` leave the
yaw free, as in the paper.

**Departure from the paper (a local controller near its joint limits):** the cost also
holds a joint-limit repulsion ``w_limit s_i^2 (q_dot_i - k_limit band s_i sign_i)^2`` for
every joint with finite limits, where ``s_i = max(0, 1 - dist_i / band)`` is how deep
joint ``i`` is in the band of width ``limit_band`` before its nearer limit and
``sign_i`` points away from it: inside the band the joint is asked to move back to the
band's edge at gain ``k_limit``; outside every band the term is exactly zero, so
eq. (2) is unchanged there. The paper's dampers only stop a joint *at* its limit: near
the robot's base (the pen and book regions) the JACO folded its elbow (J3) into the
19 deg limit and stalled there, feasible but short of the height (a local minimum).
Defaults ``w_limit = 10``, ``limit_band = 0.35`` rad (20 deg), ``k_limit = 1`` 1/s;
``w_limit = 0`` turns it off.

**Failures:** ``result.qdot`` is never NaN and never stale. If the QP is infeasible (or
the solver stalls), the controller solves the *least-violating* QP in the region rows
only -- they are the rows the robot is expected to violate, since it starts outside
the target region -- keeping every other row hard; the command is then marked
``"relaxed"`` (a normal motion, see :meth:`Controller.step`). If that is infeasible too
(the keep-out, cylinder and joint rows contradict each other), the controller returns
the safe stop ``q_dot = 0``: it keeps every keep-out row whose distance is still at or
above its safe value, every damper and every velocity limit; status
``"infeasible-safe-stop"``. If the solver fails (or returns rows violated by more than
:data:`~labkit.control.qp.FEASIBILITY_TOL`), ``q_dot = 0`` with ``"solver-failed"``.

The controlled point is the origin of ``arm.tool`` (the end effector), the gripper axis
its z axis. Reuse one :class:`Goal` object while the geometry does not change: its
primitives are stacked into arrays once per goal object.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import cached_property
from math import acos, isfinite

import numpy as np

from labkit.control.geometry import Cylinder, Plane, Region
from labkit.control.qp import BACKENDS, QP, make_backend
from labkit.control.vfi import JointBox, RowPass
from labkit.errors import ControlError
from labkit.robot.dh import PointKinematics, check_points

STATUSES = ("optimal", "relaxed", "infeasible-safe-stop", "solver-failed")

#: Penalty on the squared slacks of the region rows in the least-violating QP (see Controller.step).
RHO_SOFT = 1e3


@dataclass(frozen=True, eq=False)
class Goal:
    """What one motion (MOVE or HOLD, §3.2) aims at, in world coordinates (m).

    ``region`` is the target box (its lateral planes become keep-in rows); ``height`` the
    target end-effector height (default: the region's centre z); ``keep_out`` the planes
    the end effector must stay on the positive side of; ``cylinders`` one semi-infinite
    cylinder per non-manipulated object; ``grip_axis`` the horizontal direction the
    fingers must close along (the yaw term of the module docstring; ``None``: yaw free).
    """

    region: Region
    height: float | None = None
    keep_out: tuple = ()
    cylinders: tuple = ()
    grip_axis: np.ndarray | None = None

    def __post_init__(self):
        if not isinstance(self.region, Region):
            raise ControlError(f"Goal.region must be a Region, got {type(self.region).__name__}")
        object.__setattr__(self, "height", float(self.region.centre[2] if self.height is None else self.height))
        object.__setattr__(self, "keep_out", tuple(self.keep_out))
        object.__setattr__(self, "cylinders", tuple(self.cylinders))
        for plane in self.keep_out:
            if not isinstance(plane, Plane):
                raise ControlError(f"Goal.keep_out holds a {type(plane).__name__}, expected Plane")
        for cyl in self.cylinders:
            if not isinstance(cyl, Cylinder):
                raise ControlError(f"Goal.cylinders holds a {type(cyl).__name__}, expected Cylinder")
        if self.grip_axis is not None:  # the yaw term (module docstring): a horizontal unit vector
            u = np.asarray(self.grip_axis, dtype=float).reshape(-1)
            if u.shape != (3,) or not np.isfinite(u).all() or np.hypot(u[0], u[1]) < 1e-9:
                raise ControlError(f"Goal.grip_axis must be 3 finite numbers with a horizontal part, got {self.grip_axis!r}")
            u = np.array([u[0], u[1], 0.0]) / np.hypot(u[0], u[1])
            u.setflags(write=False)
            object.__setattr__(self, "grip_axis", u)

    def row_names(self, points=()) -> tuple:
        """Names of the VFI rows in order: region faces, keep-out planes, cylinder sides, tops;
        then for each control point (by name) its keep-out planes, sides and tops, named
        ``point:plane``, ``point:cylinder:side``, ``point:cylinder:top`` (e.g. ``elbow:table``)."""
        own = (tuple(p.name for p in self.keep_out) + tuple(f"{c.name}:side" for c in self.cylinders)
               + tuple(f"{c.name}:top" for c in self.cylinders))
        names = tuple(p.name for p in self.region.lateral_planes()) + own
        for point in points:
            names += tuple(f"{getattr(point, 'name', point)}:{name}" for name in own)
        return names


@dataclass(eq=False)
class StepResult:
    """One control step's command and everything worth logging (not frozen, as :class:`QP`:
    one is built every control step, and a frozen one costs 1.2 us more to build).

    ``qdot`` (n,) rad/s, zeros on a safe stop; ``status`` one of
    :data:`STATUSES`; ``detail`` the solver's own words; ``task_error`` x_tilde (m);
    ``down_error`` angle of the tool z axis from straight down (rad); ``position`` of the
    end effector (m). Per VFI row (names in ``names``): ``clearance`` (m: ``d - d_safe``
    for planes, ``sqrt(D) - R`` for cylinder sides, ``d_top`` for tops, each less a control
    point's radius; negative means the row's safe value is not met), ``on`` (False for a
    switched-off cylinder row), ``residual = w - W qdot`` (>= 0 when the row holds) and
    ``active`` (on and tight to 1e-6), these three computed when first read. ``qp`` is the
    step's eq. (2) problem (after a ``"relaxed"`` command its region rows show negative
    residuals); ``seconds`` the solvers' wall time; ``yaw_error`` the sine ``e_y`` of the
    hand's yaw error of a goal with a ``grip_axis`` (module docstring; None without one).
    """

    qdot: np.ndarray
    status: str
    detail: str
    task_error: float
    down_error: float
    position: np.ndarray
    names: tuple
    on: np.ndarray
    qp: QP
    seconds: float
    gaps: tuple = field(default=(), repr=False)  # (RowPass, gap): what `clearance` is computed from
    yaw_error: float | None = None

    @cached_property
    def clearance(self) -> np.ndarray:
        """Per VFI row: ``d - d_safe`` for planes, ``sqrt(D) - R`` for sides, ``d_top`` for tops (m)."""
        rows, gap = self.gaps
        return rows.clearance(gap)

    @property
    def region_clearance(self) -> np.ndarray:
        """``clearance[:4]`` (the four region faces, m), computed alone: what a loop reads every step."""
        rows, gap = self.gaps
        return rows.face_clearance(gap)

    @cached_property
    def residual(self) -> np.ndarray:
        """``w - W qdot`` per VFI row (>= 0 when the row holds)."""
        return self.qp.w - self.qp.W @ self.qdot

    @cached_property
    def active(self) -> np.ndarray:
        """Rows that are on and tight to 1e-6."""
        return self.on & (self.residual <= 1e-6)

    @property
    def ok(self) -> bool:
        """True when the command is a motion (``"optimal"`` or ``"relaxed"``), False on a safe stop."""
        return self.status in ("optimal", "relaxed")


class Controller:
    """Eq. (2) for one arm with one backend; call :meth:`step` every control period.

    Parameters
    ----------
    arm : SerialArm — its ``tool`` frame is the controlled point (origin) and gripper (z axis).
    eta : float — VFI and task gain (1/s).  lam : float — damping lambda.
    d_safe : float — safe distance to every plane (m).
    backend : "daqp" (dense active set, the fast default), "osqp" (the previous loop solver) or
        "cvxpy" (the teaching form); all three give the same answers and the same failures.
    point_down : bool — add the gripper-down term (see the module docstring); ``w_down`` its weight.
    eta_joint : float — gain of the joint dampers (default ``eta``).
    max_approach : float — largest approach speed a violated region row demands (m/s).
    w_limit, limit_band, k_limit : float — joint-limit repulsion (see the module docstring):
        weight (default 10, 0 turns it off), band width (rad, default 0.35) and gain (1/s, default 1).
    w_yaw : float — weight of the yaw term of goals with a ``grip_axis`` (module docstring).
    points : sequence of :class:`~labkit.robot.dh.ControlPoint` — points on the links kept clear
        as well (module docstring); default none, the paper's end effector only; ``arm.points``
        is the arm's documented set.

    Examples
    --------
    >>> from labkit.robot import jaco
    >>> from labkit.robot.jaco import Q_HOME
    >>> goal = Goal(Region([0.3, -0.3, 0.3], [0.2, 0.2, 0.2], name="box"), height=0.3,
    ...             keep_out=(Plane.horizontal(0.0, "table"),))
    >>> result = Controller(jaco()).step(Q_HOME, goal)
    >>> result.status, result.qdot.shape, result.names
    ('optimal', (6,), ('box+x', 'box-x', 'box+y', 'box-y', 'table'))
    >>> bool(np.all(result.residual >= -1e-9)), round(result.task_error, 3)
    (True, 0.211)
    >>> arm = jaco()
    >>> result = Controller(arm, points=arm.points).step(Q_HOME, goal)
    >>> result.names[4:], result.clearance[4:].round(3)
    (('table', 'elbow:table', 'wrist:table', 'hand:table'), array([0.491, 0.611, 0.458, 0.421]))
    """

    def __init__(self, arm, eta: float = 2.0, lam: float = 0.01, d_safe: float = 0.02, *,
                 backend: str = "daqp", point_down: bool = True, w_down: float = 1.0,
                 eta_joint: float | None = None, max_approach: float = 0.15,
                 w_limit: float = 10.0, limit_band: float = 0.35, k_limit: float = 1.0, points=(),
                 w_yaw: float = 1.0):
        if not (eta > 0 and lam >= 0 and d_safe >= 0 and max_approach > 0 and w_down >= 0
                and w_limit >= 0 and limit_band > 0 and k_limit >= 0):
            raise ControlError(f"need eta > 0, lam >= 0, d_safe >= 0, max_approach > 0, w_down >= 0, "
                               f"w_limit >= 0, limit_band > 0, k_limit >= 0; got eta={eta}, lam={lam}, "
                               f"d_safe={d_safe}, max_approach={max_approach}, w_down={w_down}, "
                               f"w_limit={w_limit}, limit_band={limit_band}, k_limit={k_limit}")
        self.arm, self.eta, self.lam, self.d_safe = arm, float(eta), float(lam), float(d_safe)
        self.backend, self.point_down, self.w_down = backend, bool(point_down), float(w_down)
        self._sqrt_w_down = float(np.sqrt(self.w_down))
        self._sqrt_w_yaw = float(np.sqrt(max(float(w_yaw), 0.0)))
        self.eta_joint = self.eta if eta_joint is None else float(eta_joint)
        self.max_approach = float(max_approach)
        self.w_limit, self.limit_band, self.k_limit = float(w_limit), float(limit_band), float(k_limit)
        limited = np.isfinite(arm.q_min) & np.isfinite(arm.q_max)
        self._limited = np.flatnonzero(limited) if self.w_limit > 0 else np.zeros(0, dtype=int)
        self._sqrt_w_limit = float(np.sqrt(self.w_limit))
        self._limit0 = 1 + 3 * self.point_down  # the first joint-limit row of A (after the task and down rows)
        self._band_lo = arm.q_min[self._limited] + self.limit_band  # the bands' inner edges
        self._band_hi = arm.q_max[self._limited] - self.limit_band
        self._bands = tuple(zip(range(len(self._limited)), self._limited.tolist(), self._band_lo.tolist(),
                                self._band_hi.tolist()))  # (row, joint, lower band edge, upper band edge)
        if backend not in BACKENDS:
            raise ControlError(f"unknown QP backend {backend!r}; choose one of {', '.join(BACKENDS)}")
        self.points = tuple(points)
        check_points(self.points, arm.n, "Controller(points=...)")
        self._q_shape = (arm.n,)
        self._kin = PointKinematics(arm, self.points)
        self._box = JointBox(arm, self.eta_joint)
        self._solvers = {}
        self._goal, self._rows, self._names = None, None, ()

    # ------------------------------------------------------------------ assembly
    def _rows_of(self, goal: Goal) -> RowPass:
        if goal is not self._goal:
            if not isinstance(goal, Goal):
                raise ControlError(f"step() needs a Goal, got {type(goal).__name__}")
            half = goal.region.size[:2] / 2
            if np.any(half <= self.d_safe):
                raise ControlError(f"region {goal.region.name!r} is too small for d_safe={self.d_safe} m: "
                                   f"half sizes {half.tolist()} must exceed it")
            # The cost rows of eq. (2) (module docstring), as extra rows of the same pass: the
            # task x_tilde = z_ee - height; the gripper-down term on the tool axis (stacked last),
            # e = a - (0, 0, -1) with J_e = J_a = -[a]_x J_w; zero rows for the joint-limit
            # repulsion, filled in by assemble() inside the bands.
            eta, axis, s = self.eta, len(self.points) + 1, self._sqrt_w_down
            extra = [(0, np.array([0.0, 0.0, 1.0]), goal.height, eta)]
            if self.point_down:
                extra += [(axis, s * e, -s * e[2], eta) for e in np.eye(3)]
            extra += [(0, np.zeros(3), 0.0, 0.0)] * len(self._limited)
            # the yaw term of a grip axis: one more zero row, filled in by assemble() (stacked last)
            self._yaw_v = None if goal.grip_axis is None else _yaw_direction(goal.grip_axis)
            extra += [(0, np.zeros(3), 0.0, 0.0)] * (goal.grip_axis is not None)
            self._rows = RowPass(goal.region, goal.keep_out, goal.cylinders, [c.radius for c in self.points],
                                 self.d_safe, eta, self.max_approach, extra)
            self._goal, self._names = goal, goal.row_names(self.points)
            self._solver = self._backend_for(self.arm.n, len(extra), self._rows.n_rows)
        return self._rows

    def row_names(self, goal: Goal) -> tuple:
        """The names of this controller's VFI rows for ``goal`` (:meth:`Goal.row_names` with its points)."""
        return goal.row_names(self.points)

    def kinematics(self, q) -> tuple:
        """The end effector, the control points and the tool axis at ``q``, stacked
        (:meth:`~labkit.robot.dh.PointKinematics.stacked`)."""
        return self._kin.stacked(q)

    def assemble(self, q, goal: Goal, kinematics=None):
        """The QP of one step and its log data, from :meth:`kinematics` ``(q)`` (or a given one).

        Returns ``(qp, info)`` with ``info = (task_error, down_error, position, clearance, on)``.
        """
        qp, x_tilde, down, position, gap, on, _ = self._assemble(q, goal, kinematics)
        return qp, (x_tilde, down, position, self._rows.clearance(gap), on)

    def _assemble(self, q, goal: Goal, kinematics=None):
        q = np.asarray(q, dtype=float)
        ql = q.tolist()
        if q.shape != self._q_shape or not isfinite(sum(ql)):
            raise ControlError(f"q must be {self.arm.n} finite joint angles, got {q!r}")
        rows = self._rows if goal is self._goal else self._rows_of(goal)
        Ph, J = self._kin.stacked(ql) if kinematics is None else kinematics
        # eq. (3)-(6) for the end effector and every control point, and the cost rows
        W, w, A, b, gap, on = rows(Ph, J)
        for i, j, lo_edge, hi_edge in self._bands:
            if ql[j] < lo_edge or ql[j] > hi_edge:
                self._limit_row(i, j, ql[j], lo_edge, hi_edge, A, b)
        yaw_error = None
        if goal.grip_axis is not None:  # the yaw term (module docstring): the last cost row
            A[-1], b[-1], yaw_error = _yaw_row(*self._kin.x_axis(ql), self._yaw_v, self._sqrt_w_yaw, self.eta)
        lower, upper = self._box(ql)
        position = Ph[0, :3].copy()
        x_tilde, down = position.item(2) - goal.height, acos(min(1.0, max(-1.0, -Ph.item(-2))))
        return QP(A, b, self.lam, W, w, lower, upper), x_tilde, down, position, gap, on, yaw_error

    def _limit_row(self, i, j, x, lo_edge, hi_edge, A, b) -> None:
        """Fill row i of the joint-limit repulsion (the last rows of ``A``, ``b``; module docstring) for
        joint j at ``x``, inside a band: depth s_i into the band before the lower or upper limit."""
        band = self.limit_band
        lo, hi = max((lo_edge - x) / band, 0.0), max((x - hi_edge) / band, 0.0)
        s, row = self._sqrt_w_limit * (lo + hi), self._limit0 + i
        A[row, j], b[row] = s, -s * self.k_limit * band * (lo - hi)

    # ------------------------------------------------------------------ solve
    def solve(self, qp: QP):
        """Solve ``qp`` on this controller's backend (one compiled solver per problem shape)."""
        return self._backend_for(qp.A.shape[1], qp.A.shape[0], qp.W.shape[0]).solve(qp)

    def _backend_for(self, n: int, k: int, m: int):
        solver = self._solvers.get((n, k, m))
        if solver is None:
            solver = self._solvers[n, k, m] = make_backend(self.backend, n, k, m)
        return solver

    def step(self, q, goal: Goal) -> StepResult:
        """One control step: kinematics, rows, QP; a safe stop on infeasible or failed solves.

        If eq. (2) is infeasible (or so nearly infeasible that the solver fails), the same
        QP is solved with the four region rows made soft (:meth:`QP.soften`, penalty
        :data:`RHO_SOFT`): the least-violating approach to the region that keeps every
        keep-out, cylinder and joint row. Status ``"relaxed"``, a normal command; the
        region rows' ``residual`` is then negative by the relaxation. If even that is
        infeasible: ``q_dot = 0`` with ``"infeasible-safe-stop"`` (or ``"solver-failed"``).
        """
        qp, x_tilde, down, p, gap, on, yaw_error = self._assemble(q, goal)
        sol, status, seconds = self._solver.solve(qp), "optimal", 0.0
        if sol.status != "optimal":
            seconds += sol.seconds
            sol = self.solve(qp.soften(4, RHO_SOFT))  # the region rows come first
            status = "relaxed"
        if sol.status == "optimal":
            qdot = sol.x if status == "optimal" else sol.x[: self.arm.n]
        else:
            qdot = np.zeros(self.arm.n)
            status = "infeasible-safe-stop" if sol.status == "infeasible" else "solver-failed"
        seconds += sol.seconds
        return StepResult(qdot, status, sol.detail, x_tilde, down, p, self._names, on, qp, seconds, (self._rows, gap),
                          yaw_error)


def yaw_row(pose, jac, grip_axis, weight: float = 1.0, eta: float = 1.0) -> tuple:
    """The yaw term's cost row ``(weight J_y, weight eta e_y)`` and the error ``e_y`` (module
    docstring): ``e_y`` is the sine of the angle about the vertical between the tool's x
    axis and ``grip_axis`` (either sign of it); ``jac`` the geometric Jacobian (6, n).

    >>> J = np.zeros((6, 1)); J[5, 0] = 1.0          # one joint turning about the vertical
    >>> row, value, e = yaw_row(np.eye(4), J, [1.0, 1.0, 0.0])
    >>> round(e, 6), row.round(6).tolist()          # 45 deg off; turning +z reduces the error
    (-0.707107, [0.707107])
    """
    return _yaw_row(np.asarray(pose, dtype=float)[:3, 0], jac[3:], _yaw_direction(grip_axis), weight, eta)


def _yaw_direction(grip_axis) -> np.ndarray:
    """``z_w x u`` of the yaw term, ``u`` the grip axis made horizontal and unit."""
    u = np.asarray(grip_axis, dtype=float)
    return np.array([-u[1], u[0], 0.0]) / np.hypot(u[0], u[1])


def _yaw_row(x, J_w, v, weight: float, eta: float) -> tuple:
    """:func:`yaw_row` from the tool's x axis ``x``, the angular Jacobian ``J_w`` (3, n) and ``v = z_w x u``."""
    e = float(x @ v)
    (x0, x1, x2), (v0, v1, v2) = x.tolist(), v.tolist()
    x_cross_v = np.array([x1 * v2 - x2 * v1, x2 * v0 - x0 * v2, x0 * v1 - x1 * v0])  # np.cross, without its overhead
    return weight * np.dot(x_cross_v, J_w), weight * eta * e, e


def simulate(controller: Controller, q0, goal: Goal, duration: float, dt: float = 0.01, until=None):
    """Integrate ``q <- q + dt * qdot`` (zero-order hold, no simulator) from ``q0``.

    ``until(result) -> bool`` may stop the run early. Returns a dict of arrays over the
    steps: ``t``, ``q``, ``qdot``, ``position``, ``task_error``, ``down_error``,
    ``clearance`` (steps, rows), ``active``, ``on``, ``status`` (list) and ``names``.
    """
    q = np.array(q0, dtype=float)
    log = {key: [] for key in ("t", "q", "qdot", "position", "task_error", "down_error",
                               "clearance", "active", "on", "status")}
    t0 = time.perf_counter()
    for k in range(int(round(duration / dt))):
        r = controller.step(q, goal)
        for key, value in (("t", k * dt), ("q", q.copy()), ("qdot", r.qdot), ("position", r.position),
                           ("task_error", r.task_error), ("down_error", r.down_error),
                           ("clearance", r.clearance), ("active", r.active), ("on", r.on), ("status", r.status)):
            log[key].append(value)
        q = q + dt * r.qdot
        if until is not None and until(r):
            break
    out = {key: (value if key == "status" else np.array(value)) for key, value in log.items()}
    out["names"], out["dt"], out["wall"] = controller.row_names(goal), dt, time.perf_counter() - t0
    return out
