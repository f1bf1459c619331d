"""Vector-field-inequality rows ``W q_dot <= w`` (paper eq. 3-6; Marinho et al. 2019).

Every builder returns a ``(W, w)`` block: ``W`` is (rows, n), ``w`` is (rows,), and the
constraint is ``W @ q_dot <= w`` (rad/s in, the distance's unit per second out).

Conventions (with the plane signs of :mod:`labkit.control.geometry`):

- **keep-out** (forbidden zone) of a distance ``D`` with safe value ``D_safe``:
  ``-J_D q_dot <= eta (D - D_safe)``. While ``D >= D_safe`` the distance may shrink no
  faster than exponentially at rate ``eta``; if it is already smaller, the row pushes it
  back at least that fast.
- **keep-in** (safe zone): ``J_D q_dot <= eta (D_safe - D)``.
- Planes use the plain signed distance and ``d_safe`` (m); lines and points use squared
  distances with safe value ``R^2`` (m^2).
- A region's four lateral planes have inward normals, so staying in the region (the
  paper's "relaxed task region") is the keep-out row of each of them (eq. 3).
"""
from __future__ import annotations

import numpy as np

from labkit.control.distances import point_line_distance, point_plane_distance
from labkit.errors import ControlError


def keep_out(D, J_D, D_safe, eta):
    """Forbidden-zone rows ``-J_D q_dot <= eta (D - D_safe)`` for k distances.

    >>> W, w = keep_out(0.3, np.array([0.0, 1.0]), 0.1, eta=2.0)
    >>> W, w.round(6)
    (array([[-0., -1.]]), array([0.4]))
    """
    J_D = np.asarray(J_D, dtype=float)
    return -(J_D[None] if J_D.ndim == 1 else J_D), eta * (np.asarray(D, dtype=float).reshape(-1) - D_safe)


def keep_in(D, J_D, D_safe, eta):
    """Safe-zone rows ``J_D q_dot <= eta (D_safe - D)`` for k distances.

    >>> W, w = keep_in(0.04, np.array([1.0, 0.0]), 0.09, eta=1.0)
    >>> W, w.round(6)
    (array([[1., 0.]]), array([0.05]))
    """
    J_D = np.asarray(J_D, dtype=float)
    return (J_D[None] if J_D.ndim == 1 else J_D), eta * (D_safe - np.asarray(D, dtype=float).reshape(-1))


def plane_stack(planes):
    """Normals (k, 3) and offsets (k,) of a sequence of :class:`Plane`."""
    planes = tuple(planes)
    return (np.array([p.normal for p in planes], dtype=float).reshape(-1, 3),
            np.array([p.offset for p in planes], dtype=float))


def plane_rows(p, J_t, planes, d_safe, eta, max_approach=np.inf):
    """Eq. (3) for each plane: ``-J_d q_dot <= eta (d - d_safe)``, d the signed distance.

    ``max_approach`` (m/s) caps the speed a *violated* row may demand
    (``w >= -max_approach``); the regions' rows use it (see :func:`region_rows`).

    >>> from labkit.control.geometry import Plane
    >>> W, w = plane_rows([0.0, 0.0, 0.8], np.eye(3), [Plane.horizontal(0.7)], 0.02, eta=1.0)
    >>> W, w.round(6)
    (array([[-0., -0., -1.]]), array([0.08]))
    """
    normals, offsets = plane_stack(planes)
    d, J_d = point_plane_distance(p, J_t, normals, offsets)
    W, w = keep_out(d, J_d, d_safe, eta)
    return W, np.maximum(w, -max_approach)


def region_rows(p, J_t, region, d_safe, eta, max_approach=np.inf):
    """Keep the point inside ``region``: eq. (3) on its four inward lateral planes.

    The end effector usually starts *outside* the target region, so these rows are
    violated and pull it in at least exponentially. ``max_approach`` (m/s) caps that
    demanded speed so that the QP stays feasible under the joint velocity limits far from
    the region (a departure from eq. 3, which assumes the robot starts in the safe set).
    """
    return plane_rows(p, J_t, region.lateral_planes(), d_safe, eta, max_approach)


def semi_cylinder_rows(D, J_D, R2, d_top, J_top, eta):
    """Rows of k semi-infinite cylinders (eq. 4-6): first the k side rows, then the k top rows.

    Side row (eq. 4 with the switch of eq. 6): ``-J_D q_dot <= eta (D - R^2)`` while the
    point is below the cutting plane (``d_top < 0``); otherwise ``J_semi = 0`` and the row
    is switched off (``0 <= 0``, so that a point above the object is not held to eq. 4).
    Top row (eq. 5): ``-J_top q_dot <= eta d_top`` while the point is within the radius
    (``D < R^2``), so it cannot descend onto the object; otherwise off. The union of the
    two keeps the point out of "within the radius and below the top".

    Parameters: ``D`` (k,) squared distances to the axes (m^2), ``J_D`` (k, n), ``R2``
    (k,) squared radii, ``d_top`` (k,) signed distances to the cutting planes (m),
    ``J_top`` (k, n), ``eta`` (1/s). Returns ``W`` (2k, n), ``w`` (2k,).

    >>> W, w = semi_cylinder_rows(0.01, np.array([1.0, 0.0]), 0.0036, -0.1, np.array([0.0, 1.0]), 1.0)
    >>> W, w.round(4)  # below the top, outside the radius: side row on, top row off
    (array([[-1.,  0.],
           [ 0.,  0.]]), array([0.0064, 0.    ]))
    """
    W_side, w_side = keep_out(D, J_D, R2, eta)
    W_top, w_top = keep_out(d_top, J_top, 0.0, eta)
    below = np.asarray(d_top, dtype=float).reshape(-1) < 0.0  # eq. (6): side row on
    within = np.asarray(D, dtype=float).reshape(-1) < R2      # top row on
    W = np.concatenate((W_side * below[:, None], W_top * within[:, None]))
    w = np.concatenate((w_side * below, w_top * within))
    return W + 0.0, w + 0.0  # (+ 0.0 turns the -0.0 of switched-off rows into 0.0)


def cylinder_stack(cylinders):
    """Arrays of k cylinders: axis points, directions, R^2, top normals, top offsets."""
    cylinders = tuple(cylinders)
    normals, offsets = plane_stack(c.top for c in cylinders)
    return (np.array([c.axis.point for c in cylinders], dtype=float).reshape(-1, 3),
            np.array([c.axis.direction for c in cylinders], dtype=float).reshape(-1, 3),
            np.array([c.radius**2 for c in cylinders], dtype=float), normals, offsets)


def cylinder_rows(p, J_t, cylinders, eta):
    """The 2k rows of eq. (4)-(6) for k :class:`Cylinder` s (see :func:`semi_cylinder_rows`)."""
    points, directions, R2, normals, offsets = cylinder_stack(cylinders)
    D, J_D = point_line_distance(p, J_t, points, directions)
    d_top, J_top = point_plane_distance(p, J_t, normals, offsets)
    return semi_cylinder_rows(D, J_D, R2, d_top, J_top, eta)


def joint_velocity_rows(arm):
    """``-qd_max <= q_dot <= qd_max`` as rows: ``W = [I; -I]``, ``w = [qd_max; qd_max]``."""
    eye = np.eye(arm.n)
    return np.vstack([eye, -eye]), np.concatenate([arm.qd_max, arm.qd_max])


def joint_limit_rows(arm, q, eta):
    """Position limits as velocity dampers (VFI on the joint distance to each finite limit).

    ``q_dot_i <= eta (q_max_i - q_i)`` and ``-q_dot_i <= eta (q_i - q_min_i)``, i.e. the
    keep-out row of ``D = q_max - q`` (``J_D = -e_i``) and of ``D = q - q_min``
    (``J_D = e_i``) with ``D_safe = 0``. Continuous joints get no rows.
    """
    q = np.asarray(q, dtype=float)
    eye = np.eye(arm.n)
    hi, lo = np.isfinite(arm.q_max), np.isfinite(arm.q_min)
    W_hi, w_hi = keep_out((arm.q_max - q)[hi], -eye[hi], 0.0, eta)
    W_lo, w_lo = keep_out((q - arm.q_min)[lo], eye[lo], 0.0, eta)
    return np.vstack([W_hi, W_lo]), np.concatenate([w_hi, w_lo])


def joint_box(arm, q, eta):
    """The joint rows as bounds ``lower <= q_dot <= upper``: velocity limits and dampers together.

    Inside the limits this is exactly the intersection of :func:`joint_velocity_rows`
    and :func:`joint_limit_rows`; past a limit the damper's recovery speed is capped at
    ``qd_max`` so the box is never empty. Both bounds are ``eta (limit - q)`` clipped to
    ``[-qd_max, qd_max]`` (continuous joints: infinite limits, so the velocity limits).
    """
    lower, upper = JointBox(arm, eta)(np.asarray(q, dtype=float).tolist())
    return lower.copy(), upper.copy()


class JointBox:
    """:func:`joint_box` of one arm and gain with its constants computed once (the control loop's form).

    Continuous joints keep ``[-qd_max, qd_max]``. A limited joint farther than ``qd_max / eta``
    from both its limits keeps it too (neither damper binds before the velocity limit); the
    others are clipped in scalar arithmetic. When every joint keeps its velocity limits the
    same two read-only arrays are returned, with no copy.
    """

    def __init__(self, arm, eta: float):
        self._eta = float(eta)
        self._lo, self._hi = -arm.qd_max, arm.qd_max.copy()
        self._lo.flags.writeable = self._hi.flags.writeable = False
        finite = np.isfinite(arm.q_min) | np.isfinite(arm.q_max)
        self._limited = [(int(j), float(arm.q_min[j]), float(arm.q_max[j]), float(arm.qd_max[j]),
                          float(arm.q_min[j] + arm.qd_max[j] / eta), float(arm.q_max[j] - arm.qd_max[j] / eta))
                         for j in np.flatnonzero(finite)]

    def __call__(self, q) -> tuple:
        """``(lower, upper)`` at ``q`` (an array or a list)."""
        lower = upper = None
        eta = self._eta
        for j, q_min, q_max, v, free_lo, free_hi in self._limited:
            x = q[j]
            if free_lo <= x <= free_hi:  # both dampers at or beyond +-v: the velocity limit binds
                continue
            if lower is None:
                lower, upper = self._lo.copy(), self._hi.copy()
            lower[j] = min(max(eta * (q_min - x), -v), v)
            upper[j] = min(max(eta * (q_max - x), -v), v)
        return (self._lo, self._hi) if lower is None else (lower, upper)


class RowPass:
    """Eq. (3)-(6) for several robot points against one goal's primitives, in one vectorised pass.

    Point 0 is the end effector (its region faces, keep-out planes and cylinders, safe
    values as in :func:`region_rows`, :func:`plane_rows`, :func:`cylinder_rows`); points
    1..k are spheres of radius ``r_k`` around control points on the links: every keep-out
    plane with safe distance ``d_safe + r_k``, every cylinder with radius ``R + r_k`` cut
    ``r_k`` above its top (the zone the sphere's centre must stay out of). The region
    faces bind the end effector only.

    ``__call__(Ph, J)`` takes the stacked kinematics of
    :meth:`labkit.robot.dh.PointKinematics.stacked`: ``Ph`` (k + 2, 4) the homogeneous
    positions of the end effector and the k points, then the tool axis as ``[a, 0]``; ``J``
    (k + 2, 3, n) their Jacobians. It returns ``(W, w, A, b, gap, on)``: the VFI rows
    ``W q_dot <= w`` in the order end-effector faces (4), keep-out planes, cylinder sides,
    cylinder tops, then per control point its keep-out planes, sides and tops; the
    ``extra`` rows ``A``, ``b`` (below); per VFI row its ``gap``, ``eta`` times the distance
    less its safe value (``eta (D - R^2)`` for sides: the right-hand side before the eq. 6
    switches; :meth:`clearance` turns it into the clearance of
    :class:`~labkit.control.controller.StepResult`) and ``on`` (the eq. 6 switches).

    ``extra`` rows are affine in one stacked row ``s`` (0 the end effector, 1..k the points,
    k + 1 the axis): ``(s, c, offset, gain)`` gives the row ``c^T J_s`` of ``A`` and
    ``gain (c . x_s - offset)`` of ``b``, ``x_s`` the point (or axis) ``Ph_s[:3]`` (the task
    terms of eq. 2).

    How: every row is a linear functional of one stacked row's Jacobian, so all of them are
    one product ``V @ J`` with ``V`` block-sparse (``-n`` for planes, ``-2 radial`` for
    cylinder sides, ``c`` for extra rows). Every plane distance less its safe value, and,
    with ``Q_c = I - l_c l_c^T``, every radial vector ``Q_c (p - c_c)`` of every point to
    every axis (and twice it, negated, for ``V``), is affine in the stacked ``Ph``: all of
    them are one product ``Ph @ B`` (the gaps scaled by ``eta`` in ``B``: the right-hand
    sides). The squared radial vectors summed in threes give D.

    >>> from labkit.control.geometry import Plane, Region
    >>> rows = RowPass(Region([0, 0, 0], [1, 1, 1]), [Plane.horizontal(0.0, "table")], [], [0.05], 0.02, 2.0)
    >>> Ph = np.array([[0.0, 0, 0.3, 1], [0.0, 0, 0.1, 1], [0.0, 0, -1, 0]])
    >>> W, w, A, b, gap, on = rows(Ph, np.array([np.eye(3)] * 3))
    >>> w.round(3)          # faces (4), table for the end effector, table for the sphere (r 0.05)
    array([0.96, 0.96, 0.96, 0.96, 0.56, 0.06])
    >>> rows.clearance(gap).round(3)
    array([0.48, 0.48, 0.48, 0.48, 0.28, 0.03])
    """

    def __init__(self, region, keep_out, cylinders, radii, d_safe: float, eta: float, max_approach: float = np.inf,
                 extra=()):
        if not eta > 0:
            raise ControlError(f"RowPass needs eta > 0, got {eta!r}")
        keep_out, cylinders, extra = tuple(keep_out), tuple(cylinders), tuple(extra)
        r = [0.0] + [float(x) for x in np.asarray(radii, dtype=float).reshape(-1)]  # point 0: the end effector
        K1, nc, eta = len(r), len(cylinders), float(eta)
        S = K1 + 1  # stacked rows: the points, then the axis
        axes, directions, R2, _, _ = cylinder_stack(cylinders)
        R = np.sqrt(R2)
        # The VFI rows in order: (point, kind, primitive)
        rows = [(0, "face", p) for p in region.lateral_planes()]
        for k in range(K1):
            rows += [(k, "plane", p) for p in keep_out] + [(k, "side", c) for c in range(nc)]
            rows += [(k, "top", c) for c in range(nc)]
        m, total = len(rows), len(rows) + len(extra)
        index = {(k, kind, c): i for i, (k, kind, c) in enumerate(rows) if kind in ("side", "top")}
        pairs = [(k, c) for k in range(K1) for c in range(nc)]  # the order of the radial vectors and of D
        X = 3 * len(pairs)
        # B: columns [gap (total) | radial (X) | -2 radial (X)], rows the stacked Ph (S blocks of 4).
        # A gap is eta times the row's value less its safe value: eta (d - safe) for planes and tops,
        # -eta (R + r)^2 for sides (eta D is added per call), (c . x - offset) gain for extra rows.
        B = np.zeros((S, 4, total + 2 * X))
        V = np.zeros((total, S, 3))
        thr, floor, swap = np.full(total, np.inf), np.full(total, -np.inf), np.arange(total)
        for i, (k, kind, prim) in enumerate(rows):
            if kind in ("face", "plane"):
                safe = d_safe + (r[k] if kind == "plane" else 0.0)
                V[i, k], B[k, :, i] = -prim.normal, np.multiply([*prim.normal, -prim.offset - safe], eta)
                if kind == "face":
                    floor[i] = -max_approach
            elif kind == "top":  # eq. (5), on while within the radius: D < (R + r)^2, i.e. the side's gap < 0
                top = cylinders[prim].top
                V[i, k], B[k, :, i] = -top.normal, np.multiply([*top.normal, -top.offset - r[k]], eta)
                thr[i], swap[i] = 0.0, index[(k, "side", prim)]
            else:  # eq. (4), on while below the top: d_top < r, i.e. the top's gap < 0
                B[k, 3, i] = -eta * (R[prim] + r[k]) ** 2
                thr[i], swap[i] = 0.0, index[(k, "top", prim)]
        for j, (s, c, offset, gain) in enumerate(extra):
            V[m + j, s] = c
            B[s, :3, m + j], B[0, 3, m + j] = np.multiply(c, gain), -offset * gain
        Q = np.eye(3)[None] - directions[:, :, None] * directions[:, None, :]  # (nc, 3, 3), symmetric
        for n_pair, (k, c) in enumerate(pairs):
            col = total + 3 * n_pair
            B[k, :3, col:col + 3], B[k, 3, col:col + 3] = Q[c], -Q[c] @ axes[c]
            B[k, :, col + X:col + X + 3] = -2.0 * B[k, :, col:col + 3]
        self._B, self._V = B.reshape(4 * S, -1), V.reshape(total, 3 * S)
        self._thr, self._floor, self._swap, self._eta = thr, floor, swap, eta
        self._m, self._total, self._X = m, total, X
        self.n_rows = m
        self._side_rows = np.array([index[(k, "side", c)] for k, c in pairs], dtype=np.intp)
        self._sum = np.zeros((X, total))  # sums the squared radial vectors in threes, times eta, into the sides
        for n_pair, row in enumerate(self._side_rows):
            self._sum[3 * n_pair:3 * n_pair + 3, row] = eta
        self._J_rows = 3 * S
        self._side_R = np.array([R[c] + r[k] for k, c in pairs])
        self._side_R2 = self._side_R**2
        self._side_V = np.array([index[(k, "side", c)] * 3 * S + 3 * k + e for k, c in pairs for e in range(3)],
                                dtype=np.intp)

    def __call__(self, Ph, J) -> tuple:
        """``(W, w, A, b, gap, on)`` for the stacked kinematics ``Ph``, ``J`` (class docstring)."""
        m, total, X, V = self._m, self._total, self._X, self._V
        big = np.dot(Ph.ravel(), self._B)   # np.dot: the same product as @, a third of a microsecond sooner
        gap = big[:total]
        if X:  # the sides: D = |radial|^2 into their gaps, -2 radial into V
            V.put(self._side_V, big[total + X:])
            radial = big[total:total + X]
            gap += np.dot(radial * radial, self._sum)
        rows = np.dot(V, J.reshape(self._J_rows, -1))
        on = gap.take(self._swap) < self._thr
        rhs = gap * on
        np.maximum(rhs, self._floor, out=rhs)
        rows *= on[:, None]
        return rows[:m], rhs[:m], rows[m:], rhs[m:], gap[:m], on[:m]

    def clearance(self, gap) -> np.ndarray:
        """The clearances (m) of the VFI rows from the ``gap`` that :meth:`__call__` returns: the
        same ``d - safe`` for planes and tops, ``sqrt(D) - R`` for sides (the gap holds ``eta (D - R^2)``)."""
        out = np.true_divide(gap, self._eta)
        if self._X:
            sides = self._side_rows
            out.put(sides, np.sqrt(out.take(sides) + self._side_R2) - self._side_R)
        return out

    def face_clearance(self, gap) -> np.ndarray:
        """The first four entries of :meth:`clearance` (the region faces, planes: ``d - d_safe``), alone."""
        return np.true_divide(gap[:4], self._eta)
