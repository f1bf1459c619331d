"""Serial arms from a classic Denavit-Hartenberg table: frames and geometric Jacobian.

Classic DH (Craig's "distal" convention as Kinova publishes it): the transform from
frame i-1 to frame i is ``Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``, and joint i turns
about the z axis of frame i-1 with ``theta_i = sign_i * q_i + offset_i``. Frame 0 sits
at ``base`` (a world pose); the end effector is ``frames(q)[-1] @ tool``.

A :class:`ControlPoint` is a point fixed to one link (an elbow, a wrist), the centre of
a sphere that covers the link around it; the controller keeps these spheres clear of
the keep-out planes and cylinders as it does the end effector (§3.3 applied to the
whole arm). An arm carries its documented points in ``SerialArm.points``.

The fast path (:meth:`SerialArm.kinematics` and :class:`PointKinematics`, used by the
controller every step): the constant parts of every DH row (``cos alpha``, ``sin alpha``,
``a``, ``d``) are plain floats computed once per arm, and the chain of 3x4 poses is
multiplied out in scalar arithmetic, which on 6 joints is about three times faster than
numpy's small-matrix products. The chain yields per joint its axis ``z_j`` and
``z_j x o_j``; the translation Jacobians of the end effector and of every control point
then come from one matrix product (:class:`PointKinematics`). :meth:`SerialArm.frames`
and :meth:`SerialArm.jacobian` are the readable reference forms; the tests check that
all of them agree and match finite differences.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from math import cos, sin

import numpy as np

from labkit.errors import ControlError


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


def segment_point(joint: DHJoint, s: float) -> np.ndarray:
    """Offset, in DH frame i, of the point a fraction ``s`` of the way from frame i-1's origin
    to frame i's along the segment of row ``joint`` (``s = 1``: frame i's origin).

    The segment of row i runs along ``(a, 0, d)`` in the moving body of joint i; in frame i
    it is ``(s - 1) (a, d sin alpha, d cos alpha)``.

    >>> segment_point(DHJoint(a=0.4, d=0.0, alpha=np.pi), 0.5).round(6) + 0.0
    array([-0.2,  0. ,  0. ])
    """
    return (float(s) - 1.0) * np.array([joint.a, joint.d * np.sin(joint.alpha), joint.d * np.cos(joint.alpha)]) + 0.0


def segment_spheres(joint: DHJoint, link: int, count: int, link_radius: float = 0.0, name: str = "link") -> tuple:
    """``count`` control points whose spheres cover the segment of DH row ``joint`` (link ``link``).

    The segment (frame ``link - 1``'s origin to frame ``link``'s, see :func:`segment_point`)
    of length L is cut into ``count`` equal pieces; each gets a point at its middle with
    radius ``sqrt(link_radius^2 + (L / (2 count))^2)``, the smallest sphere that holds a
    piece of a cylinder of radius ``link_radius`` around the segment. Names ``name1..``.

    >>> [(c.name, c.link, np.round(c.offset, 6).tolist(), round(c.radius, 3))
    ...  for c in segment_spheres(DHJoint(0.4, 0.0, 0.0), 2, 2)]
    [('link1', 2, [-0.3, 0.0, 0.0], 0.1), ('link2', 2, [-0.1, 0.0, 0.0], 0.1)]
    """
    length = float(np.hypot(joint.a, joint.d))
    radius = float(np.hypot(link_radius, length / (2 * count)))
    return tuple(ControlPoint(f"{name}{k + 1}", link, tuple(segment_point(joint, (k + 0.5) / count)), radius)
                 for k in range(count))


@dataclass(frozen=True)
class ControlPoint:
    """A point fixed to link ``link`` (1..n: it moves with joints 1..link), at ``offset`` (m)
    in DH frame ``link``: the centre of a sphere of ``radius`` (m) that covers the link
    around it. The controller keeps the sphere clear of every keep-out primitive (§3.3).

    >>> ControlPoint("elbow", 2, radius=0.05)
    ControlPoint(name='elbow', link=2, offset=(0.0, 0.0, 0.0), radius=0.05)
    """

    name: str
    link: int
    offset: tuple = (0.0, 0.0, 0.0)
    radius: float = 0.0

    def __post_init__(self):
        offset = tuple(float(v) for v in np.asarray(self.offset, dtype=float).reshape(-1))
        if len(offset) != 3 or not np.isfinite(offset).all():
            raise ControlError(f"control point {self.name!r}: offset must be 3 finite numbers, got {self.offset!r}")
        if not (np.isfinite(self.radius) and self.radius >= 0):
            raise ControlError(f"control point {self.name!r}: radius must be >= 0 m, got {self.radius!r}")
        if not isinstance(self.name, str) or not self.name or ":" in self.name:
            raise ControlError(f"control point name must be a non-empty string without ':', got {self.name!r}")
        object.__setattr__(self, "offset", offset)
        object.__setattr__(self, "radius", float(self.radius))
        object.__setattr__(self, "link", int(self.link))


@dataclass(frozen=True, eq=False)
class SerialArm:
    """A revolute serial arm: DH rows, base pose, tool transform and joint limits.

    ``q_min``/``q_max`` are position limits in rad (``-inf``/``inf`` for continuous
    joints); ``qd_max`` are velocity limits in rad/s. ``frames(q)`` returns the world
    poses of frames 0..n; the end effector is ``frames(q)[-1] @ tool``. ``points`` are
    the arm's documented :class:`ControlPoint` s (default none); ``limits`` is
    ``[q_min; q_max]`` as one (2, n) array.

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
    points: tuple = ()

    def __post_init__(self):
        n = len(self.joints)
        object.__setattr__(self, "points", tuple(self.points))
        check_points(self.points, n, self.name)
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
        limits = np.stack([self.q_min, self.q_max])
        limits.setflags(write=False)
        object.__setattr__(self, "limits", limits)  # (2, n): [q_min; q_max]
        object.__setattr__(self, "_ee_kin", PointKinematics(self, ()))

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

    def frames_many(self, Q) -> np.ndarray:
        """:meth:`frames` of every row of ``Q`` (N, n) at once: (N, n+1, 4, 4), one product per joint.

        >>> arm = SerialArm("two-link", (DHJoint(1.0, 0.0, 0.0), DHJoint(1.0, 0.0, 0.0)),
        ...                 q_min=-np.ones(2), q_max=np.ones(2), qd_max=np.ones(2))
        >>> bool(np.allclose(arm.frames_many([[0.0, 0.5], [0.3, -0.2]])[1], arm.frames([0.3, -0.2])))
        True
        """
        Q = np.asarray(Q, dtype=float).reshape(-1, self.n)
        ca, sa, a, d, sign, offset = np.array(self._rows).T
        theta = Q * sign + offset
        ct, st = np.cos(theta), np.sin(theta)
        A = np.zeros(Q.shape + (4, 4))   # Rz(theta) Tz(d) Tx(a) Rx(alpha), per step and joint
        A[..., 0, 0], A[..., 0, 1], A[..., 0, 2], A[..., 0, 3] = ct, -st * ca, st * sa, a * ct
        A[..., 1, 0], A[..., 1, 1], A[..., 1, 2], A[..., 1, 3] = st, ct * ca, -ct * sa, a * st
        A[..., 2, 1], A[..., 2, 2], A[..., 2, 3], A[..., 3, 3] = sa, ca, d, 1.0
        out = np.empty((len(Q), self.n + 1, 4, 4))
        out[:, 0] = self.base
        for j in range(self.n):
            np.matmul(out[:, j], A[:, j], out=out[:, j + 1])
        return out

    def ee_pose(self, q, frames=None) -> np.ndarray:
        """World pose of the end effector (4x4); ``frames`` reuses a :meth:`frames` result."""
        frames = self.frames(q) if frames is None else frames
        return frames[-1] @ self.tool

    def jacobian(self, q, point=None, frames=None, link=None) -> np.ndarray:
        """Geometric Jacobian (6, n), rows [linear; angular], of a point fixed to link ``link``.

        ``point`` is a world point (default: the end-effector origin); the linear rows map
        q-dot to that point's velocity in the world frame. ``link`` (1..n, default n, the
        last link) is the link the point moves with: joints after it do not move it, so
        their columns are zero. ``frames`` reuses a :meth:`frames` result of the same ``q``.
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
        jac[:, self.n if link is None else int(link):] = 0.0
        return jac

    def point_positions(self, q, points=None) -> np.ndarray:
        """World positions (k, 3) of ``points`` (default: the arm's own), the reference form."""
        frames = self.frames(q)
        points = self.points if points is None else tuple(points)
        return np.array([frames[c.link, :3, :3] @ c.offset + frames[c.link, :3, 3] for c in points]).reshape(-1, 3)

    def kinematics(self, q) -> tuple:
        """The end-effector pose (4x4) and its geometric Jacobian (6, n) in one pass.

        The same numbers as ``ee_pose(q)`` and ``jacobian(q)``; the fast path of
        :class:`PointKinematics` with no control points.
        """
        return self._ee_kin.pose_jacobian(q)

    def within_limits(self, q, tol: float = 0.0) -> bool:
        """True when every joint of ``q`` lies in ``[q_min - tol, q_max + tol]``."""
        q = np.asarray(q, dtype=float)
        return bool(np.all(q >= self.q_min - tol) and np.all(q <= self.q_max + tol))

    def random_q(self, rng, margin: float = 0.0) -> np.ndarray:
        """A uniform random configuration ``margin`` rad inside the limits (continuous: [-pi, pi])."""
        lo = np.where(np.isfinite(self.q_min), self.q_min + margin, -np.pi)
        hi = np.where(np.isfinite(self.q_max), self.q_max - margin, np.pi)
        return rng.uniform(lo, hi)


def check_points(points, n: int, where: str = "arm") -> None:
    """Raise :class:`ControlError` unless ``points`` are :class:`ControlPoint` s on links 1..n with unique names."""
    names = set()
    for c in points:
        if not isinstance(c, ControlPoint):
            raise ControlError(f"{where}: control points must be ControlPoint, got {type(c).__name__}")
        if not 1 <= c.link <= n:
            raise ControlError(f"{where}: control point {c.name!r} is on link {c.link}; links are 1..{n}")
        if c.name in names:
            raise ControlError(f"{where}: two control points are named {c.name!r}")
        names.add(c.name)


class PointKinematics:
    """The end effector and k control points of ``arm`` in one pass, for the control loop.

    ``PointKinematics(arm, points)(q)`` returns ``(P, J_t, a, J_a)``: the positions ``P``
    (1 + k, 3) and translation Jacobians ``J_t`` (1 + k, 3, n) of the end effector (row 0)
    and of each point in order (rows 1..k); the tool's z axis ``a`` (3,) (the gripper's
    approach direction) and its Jacobian ``J_a`` (3, n), ``a_dot = J_a q_dot = -[a]_x J_w
    q_dot``. :meth:`pose_jacobian` gives the end-effector pose and geometric Jacobian
    (what :meth:`SerialArm.kinematics` returns) from the same pass.

    How: the scalar chain yields each joint's axis ``z_j`` and ``z_j x o_j`` (``o_j`` its
    origin) and every point's position; column j of a point's Jacobian is
    ``z_j x (p - o_j) = sum_i p_i (z_j x e_i) - z_j x o_j`` for joints up to its link (zero
    after), so the Jacobians of all points are one product ``[P, 1] @ G`` with ``G``
    (4, 3n) gathered from those numbers. A direction is a point at infinity: the row
    ``[a, 0]`` of the same product is ``z_j x a``, the axis Jacobian.

    >>> from labkit.robot import planar
    >>> P, J, a, J_a = PointKinematics(planar(), [ControlPoint("elbow", 1)])([0.0, 0.0, 0.0])
    >>> P.round(6) + 0.0
    array([[1.2, 0. , 0. ],
           [0.5, 0. , 0. ]])
    >>> J[1].round(6) + 0.0   # the elbow moves with joint 1 only
    array([[0. , 0. , 0. ],
           [0. , 0. , 0. ],
           [0.5, 0. , 0. ]])
    """

    def __init__(self, arm: SerialArm, points=()):
        points = tuple(points)
        n = arm.n
        check_points(points, n, arm.name)
        self.arm, self.points, self.n = arm, points, n
        self._base12, self._tool_p = arm._base12, arm._tool_p
        turns = {(1.0, 0.0): 0, (0.0, 1.0): 1, (-1.0, 0.0): 2, (0.0, -1.0): 3}  # (cos alpha, sin alpha), rounded
        self._steps = tuple((ca, sa, a, d, sign, offset, turns.get((round(ca, 15) + 0.0, round(sa, 15) + 0.0), 4))
                            for ca, sa, a, d, sign, offset in arm._rows)
        tool_R = arm.tool[:3, :3]
        self._tool_R = None if np.array_equal(tool_R, np.eye(3)) else tuple(tool_R.ravel().tolist())
        # The flat list of numbers the chain yields (see _values): per joint j the axis z_j (3),
        # -z_j (3) and -(z_j x o_j) (3); after frame l the points on link l (3 each); then the
        # end-effector rotation (9, row-major) and position (3); then the constants 0.0, 1.0.
        self._after = [[c.offset for c in points if c.link == link] for link in range(n + 1)]
        at, z_at, p_at = 0, [], {}
        for link in range(1, n + 1):
            z_at.append(at)
            at += 9
            for c in points:
                if c.link == link:
                    p_at[c.name] = at
                    at += 3
        ee_R, ee_p, zero, one = at, at + 9, at + 12, at + 13
        # G (4, 3n), column c * n + j: rows i < 3 hold (z_j x e_i)_c, row 3 holds -(z_j x o_j)_c;
        # z x e_x = (0, z_z, -z_y), z x e_y = (-z_z, 0, z_x), z x e_z = (z_y, -z_x, 0).
        pick = (((None, 0), (2, 0), (1, 1)), ((2, 1), (None, 0), (0, 0)), ((1, 0), (0, 1), (None, 0)))
        src = np.zeros((4, 3, n), dtype=np.intp)
        for j in range(n):
            for i in range(3):
                for c, (axis, negated) in enumerate(pick[i]):
                    src[i, c, j] = zero if axis is None else z_at[j] + 3 * negated + axis
            src[3, :, j] = z_at[j] + 6 + np.arange(3)
        self._g_src = src.reshape(4, 3 * n)
        # rows of [P, 1]: the end effector, the points, then the tool z axis as [a, 0]
        starts = [ee_p] + [p_at[c.name] for c in points]
        self._p_src = np.array([[s, s + 1, s + 2, one] for s in starts] + [[ee_R + 2, ee_R + 5, ee_R + 8, zero]],
                               dtype=np.intp)
        links = np.array([n] + [c.link for c in points] + [n])
        mask = np.repeat((np.arange(n)[None, :] < links[:, None])[:, None, :], 3, axis=1)
        self._mask = mask.reshape(-1, 3 * n).astype(float) if (links < n).any() else None
        self._pose_src = np.array([*range(ee_R, ee_R + 3), ee_p, *range(ee_R + 3, ee_R + 6), ee_p + 1,
                                   *range(ee_R + 6, ee_R + 9), ee_p + 2, zero, zero, zero, one], dtype=np.intp)
        self._jw_src = np.array([[z_at[j] + c for j in range(n)] for c in range(3)], dtype=np.intp)
        self._x_src = np.arange(ee_R, ee_R + 9, 3)  # the tool's x axis: column 0 of the rotation
        self._last = (None, None)  # the last q and its numbers

    def _values(self, q) -> np.ndarray:
        """The chain in scalar arithmetic; the numbers laid out in __init__.

        Per joint the running pose's columns x, y, z and origin p become: Rz(theta) turns
        x and y, Tz(d) Tx(a) moves p along z and the new x, Rx(alpha) turns y and z. For
        alpha in {0, pi/2, pi, -pi/2} (most DH tables) that last turn only swaps and negates.
        """
        q = q.tolist() if isinstance(q, np.ndarray) else list(q)
        if q == self._last[0]:  # the controller asks twice at one q (the rows, then the yaw term)
            return self._last[1]
        r00, r01, r02, p0, r10, r11, r12, p1, r20, r21, r22, p2 = self._base12
        vals, after, q_in = [], self._after, q
        for link, ((ca, sa, a, d, sign, offset, turn), qi) in enumerate(zip(self._steps, q), 1):
            zx, zy, zz = sign * r02, sign * r12, sign * r22
            vals += (zx, zy, zz, -zx, -zy, -zz, zz * p1 - zy * p2, zx * p2 - zz * p0, zy * p0 - zx * p1)
            theta = sign * qi + offset
            ct, st = cos(theta), sin(theta)
            r00, r01 = r00 * ct + r01 * st, r01 * ct - r00 * st
            r10, r11 = r10 * ct + r11 * st, r11 * ct - r10 * st
            r20, r21 = r20 * ct + r21 * st, r21 * ct - r20 * st
            if d:
                p0, p1, p2 = p0 + d * r02, p1 + d * r12, p2 + d * r22
            if a:
                p0, p1, p2 = p0 + a * r00, p1 + a * r10, p2 + a * r20
            if turn == 1:    # alpha = pi/2
                r01, r02, r11, r12, r21, r22 = r02, -r01, r12, -r11, r22, -r21
            elif turn == 2:  # alpha = pi
                r01, r02, r11, r12, r21, r22 = -r01, -r02, -r11, -r12, -r21, -r22
            elif turn == 3:  # alpha = -pi/2
                r01, r02, r11, r12, r21, r22 = -r02, r01, -r12, r11, -r22, r21
            elif turn == 4:  # any other alpha (0 leaves y and z as they are)
                r01, r02 = ca * r01 + sa * r02, ca * r02 - sa * r01
                r11, r12 = ca * r11 + sa * r12, ca * r12 - sa * r11
                r21, r22 = ca * r21 + sa * r22, ca * r22 - sa * r21
            for x, y, z in after[link]:
                vals += (r00 * x + r01 * y + r02 * z + p0, r10 * x + r11 * y + r12 * z + p1,
                         r20 * x + r21 * y + r22 * z + p2)
        x, y, z = self._tool_p
        vals += (r00 * x + r01 * y + r02 * z + p0, r10 * x + r11 * y + r12 * z + p1, r20 * x + r21 * y + r22 * z + p2)
        if self._tool_R is not None:
            t = self._tool_R
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = (
                r00 * t[0] + r01 * t[3] + r02 * t[6], r00 * t[1] + r01 * t[4] + r02 * t[7],
                r00 * t[2] + r01 * t[5] + r02 * t[8], r10 * t[0] + r11 * t[3] + r12 * t[6],
                r10 * t[1] + r11 * t[4] + r12 * t[7], r10 * t[2] + r11 * t[5] + r12 * t[8],
                r20 * t[0] + r21 * t[3] + r22 * t[6], r20 * t[1] + r21 * t[4] + r22 * t[7],
                r20 * t[2] + r21 * t[5] + r22 * t[8])
        vals[-3:-3] = (r00, r01, r02, r10, r11, r12, r20, r21, r22)  # the rotation before the position
        vals += (0.0, 1.0)
        out = np.fromiter(vals, float, len(vals))  # a third faster than np.array on a list of floats
        out.setflags(write=False)
        self._last = (q_in, out)
        return out

    def _jacobians(self, v) -> tuple:
        """``[P, 1]`` (2 + k, 4) and the translation Jacobians (2 + k, 3, n), the last row the axis's."""
        Ph = v.take(self._p_src)
        J = Ph @ v.take(self._g_src)
        if self._mask is not None:
            J *= self._mask
        return Ph, J.reshape(-1, 3, self.n)

    def __call__(self, q) -> tuple:
        """``(P, J_t, a, J_a)`` at ``q`` (see the class docstring)."""
        Ph, J = self._jacobians(self._values(q))
        return Ph[:-1, :3], J[:-1], Ph[-1, :3], J[-1]

    def stacked(self, q) -> tuple:
        """The same numbers stacked: ``[P, 1; a, 0]`` (2 + k, 4) and ``[J_t; J_a]`` (2 + k, 3, n)."""
        return self._jacobians(self._values(q))

    def pose_jacobian(self, q) -> tuple:
        """The end-effector pose (4x4) and geometric Jacobian (6, n), rows [linear; angular]."""
        v = self._values(q)
        jac = np.empty((6, self.n))
        jac[:3] = self._jacobians(v)[1][0]
        jac[3:] = v.take(self._jw_src)
        return v.take(self._pose_src).reshape(4, 4), jac

    def x_axis(self, q) -> tuple:
        """The tool's x axis (3,) and the angular rows ``J_w`` (3, n) of :meth:`pose_jacobian`,
        without the pose and the translation rows (the same pass: free after :meth:`stacked` at ``q``)."""
        v = self._values(q)
        return v.take(self._x_src), v.take(self._jw_src)
