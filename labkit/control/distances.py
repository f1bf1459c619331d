"""Distances between a robot point and a static primitive, and their Jacobians (Marinho 2019).

For a robot point ``p(q)`` with translation Jacobian ``J_t`` (3 x n, ``p_dot = J_t q_dot``):

- plane (unit normal ``n``, offset ``c``): ``d = n . p - c`` (signed, plain distance, m),
  ``J_d = n^T J_t``;
- line (point ``c``, unit direction ``l``): ``D = |r - l l^T r|^2`` with ``r = p - c``
  (squared distance, m^2; its safe value is ``R^2``), ``J_D = 2 (r - l l^T r)^T J_t``;
- point ``c``: ``D = |p - c|^2`` (m^2), ``J_D = 2 (p - c)^T J_t``.

Every function takes plain arrays and also works on stacks: a (k, 3) array of normals,
line points or points gives k distances and a (k, n) Jacobian at once (the controller's
vectorised path uses exactly these functions).
"""
from __future__ import annotations

import numpy as np


def point_plane_distance(p, J_t, normal, offset):
    """Signed distance ``d = n . p - offset`` of point ``p`` to a plane, and ``J_d = n^T J_t``.

    Parameters
    ----------
    p : (3,) robot point (m).  J_t : (3, n) its translation Jacobian.
    normal : (3,) unit normal, or (k, 3) for k planes.  offset : float or (k,) (m).

    Returns
    -------
    d : float or (k,) ;  J_d : (n,) or (k, n)

    >>> d, J = point_plane_distance([0.0, 0.0, 0.8], np.eye(3), [0.0, 0.0, 1.0], 0.7)
    >>> round(float(d), 6), J
    (0.1, array([0., 0., 1.]))
    """
    normal = np.asarray(normal, dtype=float)
    return normal @ np.asarray(p, dtype=float) - offset, normal @ J_t


def point_line_distance(p, J_t, point, direction):
    """Squared distance ``D`` of ``p`` to the line through ``point`` along unit ``direction``.

    Returns ``(D, J_D)`` with ``J_D = 2 (r - l l^T r)^T J_t`` and ``r = p - point``;
    ``point``/``direction`` may be (k, 3) stacks.

    >>> D, J = point_line_distance([0.3, 0.4, 2.0], np.eye(3), [0.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    >>> round(float(D), 6), J
    (0.25, array([0.6, 0.8, 0. ]))
    """
    direction = np.asarray(direction, dtype=float)
    r = np.asarray(p, dtype=float) - np.asarray(point, dtype=float)
    radial = r - direction * (direction * r).sum(axis=-1, keepdims=True)
    return (radial * radial).sum(axis=-1), 2.0 * radial @ J_t


def point_point_distance(p, J_t, point):
    """Squared distance ``D = |p - point|^2`` and ``J_D = 2 (p - point)^T J_t``.

    >>> D, J = point_point_distance([1.0, 2.0, 2.0], np.eye(3), [0.0, 0.0, 0.0])
    >>> float(D), J
    (9.0, array([2., 4., 4.]))
    """
    r = np.asarray(p, dtype=float) - np.asarray(point, dtype=float)
    return (r * r).sum(axis=-1), 2.0 * r @ J_t


def axis_alignment(R, J_w, desired=(0.0, 0.0, -1.0), axis: int = 2):
    """Error ``e = a - a_d`` of a body axis ``a = R[:, axis]`` and its Jacobian ``J_e``.

    ``a_dot = omega x a = -[a]_x J_w q_dot``, so ``J_e = -[a]_x J_w`` (3 x n). With the
    defaults it measures how far the tool z axis is from pointing straight down.

    >>> e, J = axis_alignment(np.eye(3), np.eye(3))
    >>> e, J.round(3)
    (array([0., 0., 2.]), array([[ 0.,  1.,  0.],
           [-1.,  0.,  0.],
           [ 0.,  0.,  0.]]))
    """
    a = np.asarray(R, dtype=float)[:, axis]
    skew = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return a - np.asarray(desired, dtype=float), -skew @ J_w
