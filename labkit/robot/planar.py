"""A planar 3-link arm for the 2-D teaching figures, with the :class:`SerialArm` interface.

The arm moves in the world x-z plane (a vertical plane, so "height" is z as for the
JACO): its DH frame 0 is turned by +90 deg about world x, which makes every joint axis
the world -y axis. At ``q = 0`` the links lie along +x; a positive joint angle lifts
the next link towards +z.

Its links are lines; each carries control points (``arm.points``, see
:class:`~labkit.robot.dh.ControlPoint`) whose spheres cover it: the link is cut into
pieces of at most :data:`SPACING` m, one sphere of the piece's half length per piece
(:func:`~labkit.robot.dh.segment_spheres`), named ``link<i>.<k>``.
"""
from __future__ import annotations

import numpy as np

from math import ceil

from labkit.robot.dh import DHJoint, SerialArm, segment_spheres

#: Link lengths (m) of the default teaching arm.
LENGTHS = (0.5, 0.4, 0.3)

#: Longest piece of a link covered by one control point's sphere (m).
SPACING = 0.1

#: Frame 0 of the arm in the world: DH x-y plane -> world x-z plane.
BASE_XZ = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])


def planar(lengths=LENGTHS, base=None, q_limit: float = np.radians(160.0), qd_max: float = 1.0) -> SerialArm:
    """A planar revolute arm with the given link lengths (m), moving in the world x-z plane.

    ``base`` (4x4) is the pose of its frame 0 (default :data:`BASE_XZ`, at the origin);
    every joint is limited to ``[-q_limit, q_limit]`` rad and ``qd_max`` rad/s. The control
    points cover every link (see the module docstring).

    >>> arm = planar()
    >>> arm.n, arm.ee_pose([0.0, 0.0, 0.0])[:3, 3].round(6)
    (3, array([1.2, 0. , 0. ]))
    >>> len(arm.points), arm.points[0]
    (12, ControlPoint(name='link1.1', link=1, offset=(-0.45, 0.0, 0.0), radius=0.05))
    >>> arm.ee_pose([np.pi / 2, 0.0, 0.0])[:3, 3].round(6)
    array([0. , 0. , 1.2])
    """
    joints = tuple(DHJoint(a=float(length), d=0.0, alpha=0.0) for length in lengths)
    n = len(joints)
    points = tuple(point for i, joint in enumerate(joints, start=1)
                   for point in segment_spheres(joint, i, ceil(joint.a / SPACING - 1e-9), name=f"link{i}."))
    return SerialArm(
        name=f"planar{n}",
        joints=joints,
        q_min=np.full(n, -q_limit),
        q_max=np.full(n, q_limit),
        qd_max=np.full(n, qd_max),
        base=BASE_XZ.copy() if base is None else np.asarray(base, dtype=float),
        points=points,
    )
