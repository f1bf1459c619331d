"""Serial arms from a classic Denavit-Hartenberg table: frames and geometric Jacobian.

Classic DH (Craig's "distal" convention as Kinova publishes it): the transform from
frame i-1 to frame i is ``Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``, and joint i turns
about the z axis of frame i-1 with ``theta_i = sign_i * q_i + offset_i``. Frame 0 sits
at ``base`` (a world pose); the end effector is ``frames(q)[-1] @ tool``.

The fast path (:meth:`SerialArm.kinematics`, used by the controller every step): the
constant parts of every DH row (``cos alpha``, ``sin alpha``, ``a``, ``d``) are plain
floats computed once per arm, and the chain of 3x4 poses is multiplied out in scalar
arithmetic, which on 6 joints is about three times faster than numpy's small-matrix
products. :meth:`SerialArm.frames` and :meth:`SerialArm.jacobian` are the readable
reference forms; the tests check that all of them agree.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from math import cos, sin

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

    Examples
    --------
    A two-link planar arm (unit links) stretched along x, then bent by 90 degrees:

    >>> arm = SerialArm("two-link", (DHJoint(1.0, 0.0, 0.0), DHJoint(1.0, 0.0, 0.0)),
    ...                 q_min=-np.ones(2), q_max=np.ones(2), qd_max=np.ones(2))
    >>> arm.ee_pose([0.0, 0.0])[:3, 3].round(6)
    array([2., 0., 0.])
    >>> arm.jacobian([0.0, np.pi / 2])[:2].round(6)
    array([[-1., -1.],
           [ 1.,  0.]])
    """

    name: str
    joints: tuple
    q_min: np.ndarray
    q_max: np.ndarray
    qd_max: np.ndarray
    base: np.ndarray = field(default_factory=lambda: np.eye(4))
    tool: np.ndarray = field(default_factory=lambda: np.eye(4))

    def __post_init__(self):
        n = len(self.joints)
        for name in ("q_min", "q_max", "qd_max"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (n,):
                raise ValueError(f"{self.name}: {name} has shape {value.shape}, expected ({n},)")
            object.__setattr__(self, name, value)
        for name in ("base", "tool"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (4, 4):
                raise ValueError(f"{self.name}: {name} must be a 4x4 pose, got shape {value.shape}")
            object.__setattr__(self, name, value)
        # Constant parts of the DH transforms, computed once (see the module docstring):
        # per joint (cos alpha, sin alpha, a, d, sign, offset) as plain floats.
        rows = tuple(
            (float(np.cos(j.alpha)), float(np.sin(j.alpha)), float(j.a), float(j.d), float(j.sign), float(j.offset))
            for j in self.joints
        )
        object.__setattr__(self, "_rows", rows)
        object.__setattr__(self, "_sign", np.array([j.sign for j in self.joints], dtype=float))
        object.__setattr__(self, "_signs", tuple(float(j.sign) for j in self.joints))
        object.__setattr__(self, "_base12", tuple(self.base[:3].ravel().tolist()))
        object.__setattr__(self, "_tool_p", tuple(self.tool[:3, 3].tolist()))

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joints)

    def _chain(self, q) -> list:
        """Frames 0..n as flat row-major 3x4 tuples ``(R | p)``, in scalar arithmetic.

        Multiplies the running pose by ``Rz(theta) Tz(d) Tx(a) Rx(alpha)`` written out:
        its columns are x = (ct, st, 0), y = (-st ca, ct ca, sa), z = (st sa, -ct sa, ca),
        t = (a ct, a st, d). Plain floats beat numpy on 3x4 matrices by ~3x.
        """
        out = [self._base12]
        r00, r01, r02, p0, r10, r11, r12, p1, r20, r21, r22, p2 = self._base12
        for (ca, sa, a, d, sign, offset), qi in zip(self._rows, q):
            theta = sign * qi + offset
            ct, st = cos(theta), sin(theta)
            y0, y1, z0, z1, t0, t1 = -st * ca, ct * ca, st * sa, -ct * sa, a * ct, a * st
            p0, p1, p2 = (r00 * t0 + r01 * t1 + r02 * d + p0, r10 * t0 + r11 * t1 + r12 * d + p1,
                          r20 * t0 + r21 * t1 + r22 * d + p2)
            r00, r01, r02 = r00 * ct + r01 * st, r00 * y0 + r01 * y1 + r02 * sa, r00 * z0 + r01 * z1 + r02 * ca
            r10, r11, r12 = r10 * ct + r11 * st, r10 * y0 + r11 * y1 + r12 * sa, r10 * z0 + r11 * z1 + r12 * ca
            r20, r21, r22 = r20 * ct + r21 * st, r20 * y0 + r21 * y1 + r22 * sa, r20 * z0 + r21 * z1 + r22 * ca
            out.append((r00, r01, r02, p0, r10, r11, r12, p1, r20, r21, r22, p2))
        return out

    def frames(self, q) -> np.ndarray:
        """World poses of frames 0..n, shape (n+1, 4, 4)."""
        out = np.zeros((self.n + 1, 4, 4))
        out[:, :3, :] = np.array(self._chain(np.asarray(q, dtype=float).tolist())).reshape(-1, 3, 4)
        out[:, 3, 3] = 1.0
        return out

    def ee_pose(self, q, frames=None) -> np.ndarray:
        """World pose of the end effector (4x4); ``frames`` reuses a :meth:`frames` result."""
        frames = self.frames(q) if frames is None else frames
        return frames[-1] @ self.tool

    def jacobian(self, q, point=None, frames=None) -> np.ndarray:
        """Geometric Jacobian (6, n), rows [linear; angular], of a point fixed to the last link.

        ``point`` is a world point (default: the end-effector origin); the linear rows map
        q-dot to that point's velocity in the world frame. ``frames`` reuses a
        :meth:`frames` result of the same ``q``.
        """
        frames = self.frames(q) if frames is None else frames
        if point is None:
            p = frames[-1, :3, :3] @ self.tool[:3, 3] + frames[-1, :3, 3]
        else:
            p = np.asarray(point, dtype=float)
        z = frames[:-1, :3, 2] * self._sign[:, None]
        jac = np.empty((6, self.n))
        jac[:3] = np.cross(z, p - frames[:-1, :3, 3]).T
        jac[3:] = z.T
        return jac

    def kinematics(self, q) -> tuple:
        """The end-effector pose (4x4) and its geometric Jacobian (6, n) in one pass.

        The same numbers as ``ee_pose(q)`` and ``jacobian(q)``; this is the controller's
        fast path (scalar arithmetic, one array built at the end).
        """
        chain = self._chain(np.asarray(q, dtype=float).tolist())
        r00, r01, r02, p0, r10, r11, r12, p1, r20, r21, r22, p2 = chain[-1]
        t0, t1, t2 = self._tool_p
        px, py, pz = (p0 + r00 * t0 + r01 * t1 + r02 * t2, p1 + r10 * t0 + r11 * t1 + r12 * t2,
                      p2 + r20 * t0 + r21 * t1 + r22 * t2)
        columns = []  # column i: [z_i x (p - o_i); z_i] with z_i, o_i the axis and origin of frame i-1
        for frame, sign in zip(chain, self._signs):
            zx, zy, zz = sign * frame[2], sign * frame[6], sign * frame[10]
            rx, ry, rz = px - frame[3], py - frame[7], pz - frame[11]
            columns.append((zy * rz - zz * ry, zz * rx - zx * rz, zx * ry - zy * rx, zx, zy, zz))
        end = np.empty((4, 4))
        end[:3] = np.array(chain[-1]).reshape(3, 4) @ self.tool
        end[3] = (0.0, 0.0, 0.0, 1.0)
        return end, np.array(columns).T.copy()

    def within_limits(self, q, tol: float = 0.0) -> bool:
        """True when every joint of ``q`` lies in ``[q_min - tol, q_max + tol]``."""
        q = np.asarray(q, dtype=float)
        return bool(np.all(q >= self.q_min - tol) and np.all(q <= self.q_max + tol))

    def random_q(self, rng, margin: float = 0.0) -> np.ndarray:
        """A uniform random configuration ``margin`` rad inside the limits (continuous: [-pi, pi])."""
        lo = np.where(np.isfinite(self.q_min), self.q_min + margin, -np.pi)
        hi = np.where(np.isfinite(self.q_max), self.q_max - margin, np.pi)
        return rng.uniform(lo, hi)
