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
    ``qd_max`` so the box is never empty.
    """
    q = np.asarray(q, dtype=float)  # finite; the infinite limits of continuous joints give +-inf
    upper = np.minimum(np.maximum(eta * (arm.q_max - q), -arm.qd_max), arm.qd_max)
    lower = np.maximum(np.minimum(eta * (arm.q_min - q), arm.qd_max), -arm.qd_max)
    return lower, upper
