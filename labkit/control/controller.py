"""The VFI-constrained kinematic controller of eq. (2) with the constraint set of §3.3.

Build a :class:`Goal` from plain primitives, make a :class:`Controller` once, then call
``controller.step(q, goal)`` every control period and integrate ``result.qdot``::

    from labkit.control import Controller, Cylinder, Goal, Plane, Region
    goal = Goal(
        region=Region(centre=[0.45, -0.2, 0.80], extents=[0.20, 0.15, 0.10], name="heat"),
        height=0.80,                                   # target EE height (world z, m)
        keep_out=(Plane.horizontal(0.72, "table"),     # normals point to the allowed side
                  Plane.through([0.0, -0.6, 0.0], [0.0, 1.0, 0.0], "wall")),
        cylinders=(Cylinder.vertical([0.3, 0.1], radius=0.07, top_height=0.86, name="salad"),),
    )
    controller = Controller(jaco(base=...), eta=2.0, lam=0.01, d_safe=0.02)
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
- joint velocity limits and joint position dampers (rate ``eta_joint``) as bounds.

**Departure from the paper (pick-and-place needs it):** with ``point_down=True`` the
cost also holds ``w_down |J_e q_dot + eta e|^2``, where ``e = a - (0, 0, -1)`` is the
error of the tool z axis ``a`` from pointing straight down and ``J_e = -[a]_x J_w``.
The paper's task only fixes the height; a gripper that reaches the height tilted or
sideways cannot close around an object standing on the table, nor set one down upright.
The yaw about the vertical stays free. Turn it off for the planar arm.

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
from dataclasses import dataclass
from math import acos

import numpy as np

from labkit.control.distances import axis_alignment, point_line_distance, point_plane_distance
from labkit.control.geometry import Cylinder, Plane, Region
from labkit.control.qp import BACKENDS, QP, make_backend
from labkit.control.vfi import cylinder_stack, joint_box, keep_out, plane_stack, semi_cylinder_rows
from labkit.errors import ControlError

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

    def row_names(self) -> tuple:
        """Names of the VFI rows in order: region faces, keep-out planes, cylinder sides, tops."""
        return (tuple(p.name for p in self.region.lateral_planes()) + tuple(p.name for p in self.keep_out)
                + tuple(f"{c.name}:side" for c in self.cylinders) + tuple(f"{c.name}:top" for c in self.cylinders))


@dataclass(frozen=True, eq=False)
class StepResult:
    """One control step's command and everything worth logging.

    ``qdot`` (n,) rad/s, zeros on a safe stop; ``status`` one of
    :data:`STATUSES`; ``detail`` the solver's own words; ``task_error`` x_tilde (m);
    ``down_error`` angle of the tool z axis from straight down (rad); ``position`` of the
    end effector (m). Per VFI row (names in ``names``): ``clearance`` (m: ``d - d_safe``
    for planes, ``sqrt(D) - R`` for cylinder sides, ``d_top`` for tops; negative means the
    row's safe value is not met), ``on`` (False for a switched-off cylinder row),
    ``residual = w - W qdot`` (>= 0 when the row holds) and ``active`` (on and tight to
    1e-6). ``qp`` is the step's eq. (2) problem (after a ``"relaxed"`` command its region
    rows show negative residuals); ``seconds`` the solvers' wall time.
    """

    qdot: np.ndarray
    status: str
    detail: str
    task_error: float
    down_error: float
    position: np.ndarray
    names: tuple
    clearance: np.ndarray
    on: np.ndarray
    residual: np.ndarray
    active: np.ndarray
    qp: QP
    seconds: float

    @property
    def ok(self) -> bool:
        """True when the command is a motion (``"optimal"`` or ``"relaxed"``), False on a safe stop."""
        return self.status in ("optimal", "relaxed")


@dataclass(frozen=True, eq=False)
class _GoalArrays:
    """A goal's primitives stacked into arrays once, for the vectorised row assembly.

    ``normals``/``offsets`` hold every plane: the 4 region faces, the keep-out planes,
    then the cylinders' cutting planes; the first ``n_planes`` give eq. (3) rows.
    """

    normals: np.ndarray
    offsets: np.ndarray
    n_planes: int
    floors: np.ndarray      # lower bound on w of the eq. (3) rows: -max_approach for faces
    points: np.ndarray      # cylinder axes (c, 3)
    directions: np.ndarray  # (c, 3)
    R2: np.ndarray          # squared radii (c,)
    R: np.ndarray           # radii (c,)
    planes_on: np.ndarray   # (n_planes,) True: plane rows are never switched off
    names: tuple

    @classmethod
    def of(cls, goal: Goal, max_approach: float) -> "_GoalArrays":
        planes = goal.region.lateral_planes() + goal.keep_out
        normals, offsets = plane_stack(planes + tuple(c.top for c in goal.cylinders))
        floors = np.concatenate([np.full(4, -max_approach), np.full(len(goal.keep_out), -np.inf)])
        points, directions, R2, _, _ = cylinder_stack(goal.cylinders)
        return cls(normals, offsets, len(planes), floors, points, directions, R2, np.sqrt(R2),
                   np.ones(len(planes), dtype=bool), goal.row_names())


class Controller:
    """Eq. (2) for one arm with one backend; call :meth:`step` every control period.

    Parameters
    ----------
    arm : SerialArm — its ``tool`` frame is the controlled point (origin) and gripper (z axis).
    eta : float — VFI and task gain (1/s).  lam : float — damping lambda.
    d_safe : float — safe distance to every plane (m).
    backend : "osqp" (fast, default) or "cvxpy" (the teaching form).
    point_down : bool — add the gripper-down term (see the module docstring); ``w_down`` its weight.
    eta_joint : float — gain of the joint dampers (default ``eta``).
    max_approach : float — largest approach speed a violated region row demands (m/s).
    w_limit, limit_band, k_limit : float — joint-limit repulsion (see the module docstring):
        weight (default 10, 0 turns it off), band width (rad, default 0.35) and gain (1/s, default 1).
    w_yaw : float — weight of the yaw term of goals with a ``grip_axis`` (module docstring).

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
    """

    def __init__(self, arm, eta: float = 2.0, lam: float = 0.01, d_safe: float = 0.02, *,
                 backend: str = "osqp", point_down: bool = True, w_down: float = 1.0,
                 eta_joint: float | None = None, max_approach: float = 0.15,
                 w_limit: float = 10.0, limit_band: float = 0.35, k_limit: float = 1.0, w_yaw: float = 1.0):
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
        self._band_lo = arm.q_min[self._limited] + self.limit_band  # the bands' inner edges
        self._band_hi = arm.q_max[self._limited] - self.limit_band
        if backend not in BACKENDS:
            raise ControlError(f"unknown QP backend {backend!r}; choose one of {', '.join(BACKENDS)}")
        self._solvers = {}
        self._goal, self._arrays = None, None

    # ------------------------------------------------------------------ assembly
    def _arrays_of(self, goal: Goal) -> _GoalArrays:
        if goal is not self._goal:
            if not isinstance(goal, Goal):
                raise ControlError(f"step() needs a Goal, got {type(goal).__name__}")
            half = goal.region.extents[:2] / 2
            if np.any(half <= self.d_safe):
                raise ControlError(f"region {goal.region.name!r} is too small for d_safe={self.d_safe} m: "
                                   f"half extents {half.tolist()} must exceed it")
            self._goal, self._arrays = goal, _GoalArrays.of(goal, self.max_approach)
        return self._arrays

    def assemble(self, q, goal: Goal, kinematics=None):
        """The QP of one step and its log data, from ``arm.kinematics(q)`` (or a given one).

        Returns ``(qp, info)`` with ``info = (task_error, down_error, position, clearance, on)``.
        """
        q = np.asarray(q, dtype=float)
        if q.shape != (self.arm.n,) or not np.isfinite(q).all():
            raise ControlError(f"q must be {self.arm.n} finite joint angles, got {q!r}")
        arrays = self._arrays_of(goal)
        pose, jac = self.arm.kinematics(q) if kinematics is None else kinematics
        p, J_t, eta, n_planes = pose[:3, 3], jac[:3], self.eta, arrays.n_planes
        # Every plane at once: region faces, keep-out planes, cylinder tops.
        d, J_d = point_plane_distance(p, J_t, arrays.normals, arrays.offsets)
        # Eq. (3): region faces (demand capped at max_approach) and keep-out planes.
        W, w = keep_out(d[:n_planes], J_d[:n_planes], self.d_safe, eta)
        np.maximum(w, arrays.floors, out=w)
        clearance, on = d - self.d_safe, arrays.planes_on
        if len(arrays.R):  # eq. (4)-(6)
            d_top = d[n_planes:]
            D, J_D = point_line_distance(p, J_t, arrays.points, arrays.directions)
            W_cyl, w_cyl = semi_cylinder_rows(D, J_D, arrays.R2, d_top, J_d[n_planes:], eta)
            W, w = np.concatenate((W, W_cyl)), np.concatenate((w, w_cyl))
            clearance = np.concatenate((clearance[:n_planes], np.sqrt(D) - arrays.R, d_top))
            on = np.concatenate((on, d_top < 0.0, D < arrays.R2))
        # Task (eq. 2, §3.3): x_tilde = z_ee - height, J its row; then the gripper-down term.
        x_tilde = p[2] - goal.height
        e_down, J_down = axis_alignment(pose[:3, :3], jac[3:])
        rows = 4 if self.point_down else 1
        joints = self._limited
        A, b = np.zeros((rows + len(joints), self.arm.n)), np.empty(rows + len(joints))
        A[0], b[0] = J_t[2], eta * x_tilde
        if self.point_down:
            s = self._sqrt_w_down
            A[1:4], b[1:4] = s * J_down, (s * eta) * e_down
        if len(joints):  # joint-limit repulsion (module docstring); zero rows outside the bands
            qj = q[joints]
            b[rows:] = 0.0
            if (qj < self._band_lo).any() or (qj > self._band_hi).any():
                band = self.limit_band
                lo = np.maximum(0.0, (self._band_lo - qj) / band)  # depth s_i into the band, in [0, 1]
                hi = np.maximum(0.0, (qj - self._band_hi) / band)
                s = self._sqrt_w_limit * (lo + hi)
                A[rows + np.arange(len(joints)), joints] = s
                b[rows:] = -s * (self.k_limit * band) * (lo - hi)
        if goal.grip_axis is not None:  # the yaw term (module docstring), one more cost row
            row, value, _ = yaw_row(pose, jac, goal.grip_axis, self._sqrt_w_yaw, eta)
            A, b = np.vstack([A, row]), np.append(b, value)
        lower, upper = joint_box(self.arm, q, self.eta_joint)
        down = acos(min(1.0, max(-1.0, -float(pose[2, 2]))))
        return QP(A, b, self.lam, W, w, lower, upper), (float(x_tilde), down, p.copy(), clearance, on)

    # ------------------------------------------------------------------ solve
    def solve(self, qp: QP):
        """Solve ``qp`` on this controller's backend (one compiled solver per problem shape)."""
        shape = (qp.A.shape[1], qp.A.shape[0], qp.W.shape[0])
        solver = self._solvers.get(shape)
        if solver is None:
            solver = self._solvers[shape] = make_backend(self.backend, *shape)
        return solver.solve(qp)

    def step(self, q, goal: Goal) -> StepResult:
        """One control step: kinematics, rows, QP; a safe stop on infeasible or failed solves.

        If eq. (2) is infeasible (or so nearly infeasible that the solver fails), the same
        QP is solved with the four region rows made soft (:meth:`QP.soften`, penalty
        :data:`RHO_SOFT`): the least-violating approach to the region that keeps every
        keep-out, cylinder and joint row. Status ``"relaxed"``, a normal command; the
        region rows' ``residual`` is then negative by the relaxation. If even that is
        infeasible: ``q_dot = 0`` with ``"infeasible-safe-stop"`` (or ``"solver-failed"``).
        """
        qp, (x_tilde, down, p, clearance, on) = self.assemble(q, goal)
        sol, status, seconds = self.solve(qp), "optimal", 0.0
        if sol.status != "optimal":
            seconds += sol.seconds
            sol = self.solve(qp.soften(4, RHO_SOFT))  # the region rows come first
            status = "relaxed"
        if sol.status == "optimal":
            qdot = sol.x[: self.arm.n]
        else:
            qdot = np.zeros(self.arm.n)
            status = "infeasible-safe-stop" if sol.status == "infeasible" else "solver-failed"
        seconds += sol.seconds
        residual = qp.w - qp.W @ qdot
        return StepResult(qdot, status, sol.detail, x_tilde, down, p, self._arrays.names, clearance, on,
                          residual, on & (residual <= 1e-6), qp, seconds)


def yaw_row(pose, jac, grip_axis, weight: float = 1.0, eta: float = 1.0) -> tuple:
    """The yaw term's cost row ``(weight J_y, weight eta e_y)`` and the error ``e_y`` (module
    docstring): ``e_y`` is the sine of the angle about the vertical between the tool's x
    axis and ``grip_axis`` (either sign of it); ``jac`` the geometric Jacobian (6, n).

    >>> J = np.zeros((6, 1)); J[5, 0] = 1.0          # one joint turning about the vertical
    >>> row, value, e = yaw_row(np.eye(4), J, [1.0, 1.0, 0.0])
    >>> round(e, 6), row.round(6).tolist()          # 45 deg off; turning +z reduces the error
    (-0.707107, [0.707107])
    """
    u = np.asarray(grip_axis, dtype=float)
    v = np.array([-u[1], u[0], 0.0]) / np.hypot(u[0], u[1])  # z_w x u
    x = np.asarray(pose, dtype=float)[:3, 0]
    e = float(x @ v)
    return weight * (np.cross(x, v) @ jac[3:]), weight * eta * e, e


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
    out["names"], out["dt"], out["wall"] = goal.row_names(), dt, time.perf_counter() - t0
    return out
