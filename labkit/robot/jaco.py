"""The Kinova JACO2 6-DOF (j2n6s300) from Kinova's published classic DH table.

Lengths (m): D1 = 0.2755, D2 = 0.4100, D3 = 0.2073, D4 = D5 = 0.0741, D6 = 0.1600,
e2 = 0.0098; wrist angle 60 deg (aa = 30 deg) gives the effective offsets d4b, d5b, d6b.
Limits: J2 in [47, 313] deg, J3 in [19, 341] deg, the others continuous; velocity
36 deg/s (J1-J3) and 48 deg/s (J4-J6).

:data:`CONTROL_POINTS` are the points on the links that the controller keeps clear
besides the end effector (``Controller(arm, points=arm.points)``), each the centre of a
sphere that holds the link geometry around it (the shapes of ``labkit.robot.shapes``: a
cylinder along each DH segment, radii 0.042 / 0.034 / 0.030 m, the hand body r 0.040 m
over z6 in [-0.15, -0.06] m and the palm r 0.046 m over [-0.06, -0.045] m):

- ``elbow``: the origin of frame 2 (joint 3); holds the end of the upper arm and the
  start of the forearm (farthest point 0.044 m);
- ``wrist``: half way from frame 4's origin to frame 5's (joints 5 and 6); holds the end
  of the forearm, the wrist segment and the start of the hand tube (0.074 m);
- ``hand``: 0.10 m behind the end effector on the approach axis; holds the end of the
  hand tube, the hand body and the palm (0.072 m).

Every segment of the arm thus has both ends inside a sphere, so a keep-out plane that
all the spheres clear is cleared by the whole arm (a segment is the convex hull of its
two end discs); against a cylinder the spheres guard the joints, the wrist and the
hand. The shoulder (frame 1) does not move. The fingers stay the end effector's: they
reach 0.03 m past it and 0.06 m off its axis, so callers give the end effector's
primitives that margin (the simulator does).
"""
from __future__ import annotations

import numpy as np

from labkit.robot.dh import ControlPoint, DHJoint, SerialArm, segment_point

D1, D2, D3, D4, D5, D6, E2 = 0.2755, 0.4100, 0.2073, 0.0741, 0.0741, 0.1600, 0.0098
AA = np.radians(30.0)
D4B = D3 + np.sin(AA) / np.sin(2 * AA) * D4
D5B = np.sin(AA) / np.sin(2 * AA) * (D4 + D5)
D6B = np.sin(AA) / np.sin(2 * AA) * D5 + D6

DH_TABLE = (
    DHJoint(a=0.0, d=D1, alpha=np.pi / 2, offset=0.0, sign=-1.0),
    DHJoint(a=D2, d=0.0, alpha=np.pi, offset=-np.pi / 2),
    DHJoint(a=0.0, d=-E2, alpha=np.pi / 2, offset=np.pi / 2),
    DHJoint(a=0.0, d=-D4B, alpha=2 * AA, offset=0.0),
    DHJoint(a=0.0, d=-D5B, alpha=2 * AA, offset=-np.pi),
    DHJoint(a=0.0, d=-D6B, alpha=np.pi, offset=np.pi / 2),
)

Q_MIN = np.radians([-np.inf, 47.0, 19.0, -np.inf, -np.inf, -np.inf])
Q_MAX = np.radians([np.inf, 313.0, 341.0, np.inf, np.inf, np.inf])
QD_MAX = np.radians([36.0, 36.0, 36.0, 48.0, 48.0, 48.0])

#: The JACO's control points (see the module docstring): name, link, offset in the link's DH frame, radius.
CONTROL_POINTS = (
    ControlPoint("elbow", 2, (0.0, 0.0, 0.0), 0.045),
    ControlPoint("wrist", 5, tuple(segment_point(DH_TABLE[4], 0.5)), 0.075),
    ControlPoint("hand", 6, (0.0, 0.0, -0.10), 0.072),
)

#: Kinova's "home" configuration of the j2n6s300 (rad). With the base at the origin the
#: hand (frame 6) is at (0.2142, -0.2576, 0.5109) m; Kinova publishes about (0.21, -0.26, 0.51).
Q_HOME = np.radians([275.0, 167.5, 57.5, 240.0, 82.5, 75.0])


def jaco(base=None, tool=None) -> SerialArm:
    """The JACO2 6-DOF as a :class:`SerialArm`, optionally placed at ``base`` (4x4), with
    its :data:`CONTROL_POINTS`.

    >>> arm = jaco()
    >>> arm.n, round(float(np.degrees(arm.qd_max[0])), 1), [c.name for c in arm.points]
    (6, 36.0, ['elbow', 'wrist', 'hand'])
    >>> arm.ee_pose(Q_HOME)[:3, 3].round(4)
    array([ 0.2142, -0.2576,  0.5109])
    """
    return SerialArm(
        name="jaco2_j2n6s300",
        joints=DH_TABLE,
        q_min=Q_MIN.copy(),
        q_max=Q_MAX.copy(),
        qd_max=QD_MAX.copy(),
        base=np.eye(4) if base is None else np.asarray(base, dtype=float),
        tool=np.eye(4) if tool is None else np.asarray(tool, dtype=float),
        points=CONTROL_POINTS,
    )
