"""Serial arms from a classic Denavit-Hartenberg table: frames and geometric Jacobian.

Classic DH (Craig's "distal" convention as Kinova publishes it): the transform from
frame i-1 to frame i is ``Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``, and joint i turns
about the z axis of frame i-1 with ``theta_i = sign_i * q_i + offset_i``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class DHJoint:
    """One row of a classic DH table; ``theta = sign * q + offset`` (m, rad)."""

    a: float
    d: float
    alpha: float
    offset: float = 0.0
    sign: float = 1.0


def dh_transform(a: float, d: float, alpha: float, theta: float) -> np.ndarray:
    """The 4x4 transform ``Rz(theta) Tz(d) Tx(a) Rx(alpha)`` of one DH row.

    >>> dh_transform(1.0, 0.0, 0.0, np.pi / 2).round(6)[:3, 3]
    array([0., 1., 0.])
    """
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


@dataclass(frozen=True, eq=False)
class SerialArm:
    """A revolute serial arm: DH rows, base pose, tool transform and joint limits.

    ``q_min``/``q_max`` are position limits in rad (``-inf``/``inf`` for continuous
    joints); ``qd_max`` are velocity limits in rad/s. ``frames(q)`` returns the world
    poses of frames 0..n; the end effector is ``frames(q)[-1] @ tool``.
    """

    name: str
    joints: tuple
    q_min: np.ndarray
    q_max: np.ndarray
    qd_max: np.ndarray
    base: np.ndarray = field(default_factory=lambda: np.eye(4))
    tool: np.ndarray = field(default_factory=lambda: np.eye(4))

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joints)

    def frames(self, q) -> np.ndarray:
        """World poses of frames 0..n, shape (n+1, 4, 4)."""
        q = np.asarray(q, dtype=float)
        out = np.empty((self.n + 1, 4, 4))
        out[0] = self.base
        for i, j in enumerate(self.joints):
            out[i + 1] = out[i] @ dh_transform(j.a, j.d, j.alpha, j.sign * q[i] + j.offset)
        return out

    def ee_pose(self, q) -> np.ndarray:
        """World pose of the end effector (4x4)."""
        return self.frames(q)[-1] @ self.tool

    def jacobian(self, q, point=None) -> np.ndarray:
        """Geometric Jacobian (6, n), rows [linear; angular], of a point fixed to the last link.

        ``point`` is a world point (default: the end-effector origin); the linear rows map
        q-dot to that point's velocity in the world frame.
        """
        frames = self.frames(q)
        p = (frames[-1] @ self.tool)[:3, 3] if point is None else np.asarray(point, dtype=float)
        jac = np.empty((6, self.n))
        for i, j in enumerate(self.joints):
            z, o = frames[i][:3, 2] * j.sign, frames[i][:3, 3]
            jac[:3, i] = np.cross(z, p - o)
            jac[3:, i] = z
        return jac
