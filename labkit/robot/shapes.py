"""The JACO2 6-DOF body and its KG-3-like hand as primitives: one geometry list for all.

The URDF (:mod:`labkit.sim.urdf`), the clearance monitor (:mod:`labkit.sim.clearance`)
and the controller's goals (:mod:`labkit.execution.goals`) all read the shapes listed
here, so what is drawn, what is simulated and what is kept clear are the same thing.
Link names are the URDF's: ``jaco_link_0..6`` are the DH frames 0..6 of
:meth:`~labkit.robot.dh.SerialArm.frames`, ``jaco_body_i`` the moving body of joint i,
``jaco_finger_k`` the proximal and distal phalanx of finger k (rigidly together: one
joint per finger, as the KG-3's underactuated fingers are driven).

The geometry is ours, sized like the real arm: a cylinder along every DH segment, a
silver ring on every actuator, a hand body and three fingers on DH frame 6 (the end
effector; its z axis is the approach direction).

>>> round(closing_angle(0.5 * 0.06), 3)    # fingertips on the faces of a 6 cm wide object
0.287
>>> closing_angle(0.2)                     # wider than the open hand: the fingers stay open
0.0
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from labkit.robot.jaco import DH_TABLE

#: KG-3 finger facts: bases 0.115 m beyond the physical joint 6 (0.160 m before the end
#: effector), i.e. 0.045 m before DH frame 6; proximal joint range 0-1.51 rad.
FINGER_BASE_Z = -0.045
FINGER_RADIUS = 0.027
#: Finger angles about the approach axis: a thumb opposite two fingers.
FINGER_PHI = (0.0, np.pi - 0.45, np.pi + 0.45)
FINGER_OPEN_TILT = 0.55    # rad, the open finger leans outward from the approach axis
FINGER_BEND = 0.35         # rad, the distal phalanx bends inward relative to the proximal
FINGER_PROXIMAL = 0.044    # m
FINGER_DISTAL = 0.040      # m
FINGER_WIDTH, FINGER_THICK = 0.020, 0.010
FINGER_Q_MAX = 1.51
FINGER_QD_MAX = 1.0        # rad/s

DARK = (0.13, 0.13, 0.15, 1.0)
GREY = (0.25, 0.25, 0.28, 1.0)
SILVER = (0.78, 0.79, 0.82, 1.0)

#: Radii of the cylinder along each DH segment (body 1..6), m.
SEGMENT_RADIUS = (0.042, 0.042, 0.036, 0.034, 0.030, 0.030)


@dataclass(frozen=True)
class Shape:
    """A primitive on a link: ``kind`` 'box' (size = full sizes) or 'cylinder' (radius, length).

    ``pose`` is the 4x4 pose of the shape in its link frame (a cylinder's axis is its z).
    """

    link: str
    kind: str
    size: tuple
    pose: np.ndarray
    rgba: tuple
    collide: bool = True


def _rot_to(z_dir) -> np.ndarray:
    """A rotation whose z axis is the unit vector ``z_dir``."""
    z = np.asarray(z_dir, float) / np.linalg.norm(z_dir)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _pose(R=None, p=(0.0, 0.0, 0.0)) -> np.ndarray:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    T[:3, 3] = p
    return T


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _segment(link, start, end, radius, rgba, collide=True):
    start, end = np.asarray(start, float), np.asarray(end, float)
    length = float(np.linalg.norm(end - start))
    return Shape(link, "cylinder", (radius, length), _pose(_rot_to(end - start), (start + end) / 2),
                 rgba, collide)


def finger_frame(k: int) -> np.ndarray:
    """Pose of finger k's joint frame in DH frame 6: x radial outward, joint axis -y."""
    phi = FINGER_PHI[k]
    return _pose(_rz(phi), (FINGER_RADIUS * np.cos(phi), FINGER_RADIUS * np.sin(phi), FINGER_BASE_Z))


def finger_pose(k: int, q: float) -> np.ndarray:
    """Pose of finger k's link in DH frame 6 at proximal joint angle ``q`` (rad; the joint
    turns about the link's -y axis, so a growing ``q`` closes the finger)."""
    return finger_frame(k) @ _pose(_ry(-q))


def finger_points(q: float) -> np.ndarray:
    """Base, knuckle and tip of a finger at joint angle ``q`` in its joint frame (3, 3)."""
    a1 = FINGER_OPEN_TILT - q
    a2 = a1 - FINGER_BEND
    knuckle = FINGER_PROXIMAL * np.array([np.sin(a1), 0.0, np.cos(a1)])
    tip = knuckle + FINGER_DISTAL * np.array([np.sin(a2), 0.0, np.cos(a2)])
    return np.array([np.zeros(3), knuckle, tip])


def link_shapes() -> list[Shape]:
    """Every visual/collision primitive of the arm and gripper (the single geometry list)."""
    shapes = [
        Shape("jaco_link_0", "cylinder", (0.050, 0.140), _pose(p=(0, 0, 0.070)), GREY),
        Shape("jaco_link_0", "cylinder", (0.056, 0.012), _pose(p=(0, 0, 0.006)), SILVER),
    ]
    for i, row in enumerate(DH_TABLE, start=1):
        body = f"jaco_body_{i}"
        end = np.array([row.a, 0.0, row.d])
        r = SEGMENT_RADIUS[i - 1]
        if i == 1:
            shapes.append(_segment(body, (0, 0, 0.14), end, r, DARK))
        elif i == 6:  # the wrist tube up to the physical joint 6 (0.16 m before the EE)
            shapes.append(_segment(body, (0, 0, 0), (0, 0, row.d + 0.160), r, DARK))
        elif np.linalg.norm(end) > 1e-3 + r / 4:
            shapes.append(_segment(body, (0, 0, 0), end, r, DARK))
        # the actuator ring on the joint axis (a wide, thin silver cylinder)
        z_ring = 0.14 if i == 1 else 0.0
        shapes.append(Shape(body, "cylinder", (r + 0.006, 0.024), _pose(p=(0, 0, z_ring)),
                            SILVER, collide=False))
    # hand (in DH frame 6, z = approach): a ring at joint 6, the hand body, the palm
    shapes += [
        Shape("jaco_link_6", "cylinder", (0.037, 0.020), _pose(p=(0, 0, -0.160)), SILVER, False),
        _segment("jaco_link_6", (0, 0, -0.150), (0, 0, -0.060), 0.040, DARK),
        Shape("jaco_link_6", "cylinder", (0.046, 0.015), _pose(p=(0, 0, -0.0525)), GREY),
    ]
    for k in range(3):
        base, knuckle, tip = finger_points(0.0)
        name = f"jaco_finger_{k + 1}"
        for a, b, L in ((base, knuckle, FINGER_PROXIMAL), (knuckle, tip, FINGER_DISTAL)):
            R = _rot_to(b - a)
            # keep the finger's flat face tangential: its x along the finger-frame y
            R = np.column_stack([np.cross([0.0, 1.0, 0.0], R[:, 2]), [0.0, 1.0, 0.0], R[:, 2]])
            shapes.append(Shape(name, "box", (FINGER_THICK, FINGER_WIDTH, L),
                                _pose(R, (a + b) / 2), DARK))
    return shapes


#: Horizontal radius of the open gripper around the approach axis, fingers included (m).
GRIPPER_RADIUS = FINGER_RADIUS + float(finger_points(0.0)[:, 0].max()) + FINGER_THICK / 2
#: How far the open fingertips reach past the end-effector point along the approach axis (m).
FINGERTIP_DEPTH = float(finger_points(0.0)[2, 2] + FINGER_BASE_Z + FINGER_THICK / 2)
#: How far the open fingers' knuckles are before the end-effector point along the approach
#: axis (m): the open hand is widest from there to the tips, so an object whose top is
#: beyond the knuckles fits between the open fingers.
KNUCKLE_HEIGHT = -float(finger_points(0.0)[1, 2] + FINGER_BASE_Z)


def _open_hand_width() -> float:
    """Widest box side (m) that fits centred between the open fingers at the knuckles."""
    inner = FINGER_RADIUS + float(finger_points(0.0)[1, 0]) - FINGER_THICK / 2  # a knuckle's inner face, off-axis
    half = min(inner * abs(np.cos(phi)) - FINGER_WIDTH / 2 * abs(np.sin(phi)) for phi in FINGER_PHI)
    return 2.0 * half


#: The widest side (m) of a box the open hand fits around, across its closing axis (the
#: thumb opposite the two fingers), with the box centred: a graspable object's narrower
#: side must be narrower than this.
OPEN_HAND_WIDTH = _open_hand_width()


def fingertip_reach(q: float) -> float:
    """Distance (m) from the approach axis to the inner face of a fingertip at joint angle ``q``."""
    return FINGER_RADIUS + float(finger_points(q)[2, 0]) - FINGER_THICK / 2


def closing_angle(half_width: float) -> float:
    """Proximal finger angle (rad) at which the fingertip pads touch a face ``half_width`` off-axis.

    Bisection on :func:`fingertip_reach`, which falls monotonically as the finger closes;
    0 when the face is beyond the open fingertips.
    """
    lo, hi = 0.0, FINGER_Q_MAX
    if fingertip_reach(lo) <= half_width:
        return 0.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if fingertip_reach(mid) > half_width else (lo, mid)
    return 0.5 * (lo + hi)
