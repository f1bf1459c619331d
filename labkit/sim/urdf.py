"""The JACO2 6-DOF URDF, generated from :data:`labkit.robot.jaco.DH_TABLE` (one source of truth).

Each classic-DH row ``Rz(theta) Tz(d) Tx(a) Rx(alpha)`` with ``theta = sign*q + offset``
becomes two URDF joints: a revolute joint about ``sign*z`` whose origin carries the
offset, ``Rz(offset)``, and a fixed joint ``Tz(d) Tx(a) Rx(alpha)``. So the URDF links
``jaco_link_0..6`` are exactly the DH frames 0..6 of :meth:`SerialArm.frames`, and the
URDF joint positions are labkit's ``q``. The moving body of joint i is ``jaco_body_i``.

The geometry is ours, built from primitives sized like the real arm: a cylinder along
every DH segment (dark grey), a silver ring on every actuator, a hand body and a
three-finger KG-3-like gripper on DH frame 6 (the end effector; its z axis is the
approach direction). Every shape is listed once in :func:`link_shapes`, which both the
URDF and the clearance monitor (:mod:`labkit.sim.clearance`) read.

Run ``python -m labkit.sim.urdf`` to rewrite ``assets/jaco/jaco2_j2n6s300.urdf``.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from labkit.robot.jaco import DH_TABLE, Q_MAX, Q_MIN, QD_MAX

URDF_PATH = Path(__file__).resolve().parents[2] / "assets" / "jaco" / "jaco2_j2n6s300.urdf"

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
    """A primitive on a link: ``kind`` 'box' (size = full extents) or 'cylinder' (radius, length).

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


# ----------------------------------------------------------------------------- URDF text
def _fmt(x) -> str:
    return " ".join(f"{v:.12g}" if abs(v) > 1e-12 else "0" for v in np.atleast_1d(x))


def _rpy(R) -> np.ndarray:
    """URDF roll-pitch-yaw (fixed-axis XYZ) of a rotation matrix."""
    pitch = np.arcsin(-np.clip(R[2, 0], -1.0, 1.0))
    if abs(np.cos(pitch)) > 1e-9:
        roll, yaw = np.arctan2(R[2, 1], R[2, 2]), np.arctan2(R[1, 0], R[0, 0])
    else:  # gimbal lock: put everything in yaw
        roll, yaw = 0.0, np.arctan2(-R[0, 1], R[1, 1])
    return np.array([roll, pitch, yaw])


def _origin(T) -> str:
    return f'<origin xyz="{_fmt(T[:3, 3])}" rpy="{_fmt(_rpy(T[:3, :3]))}"/>'


def _geometry(s: Shape) -> str:
    if s.kind == "box":
        return f'<box size="{_fmt(s.size)}"/>'
    return f'<cylinder radius="{s.size[0]:.12g}" length="{s.size[1]:.12g}"/>'


def _link(name: str, shapes, mass: float) -> str:
    lines = [f'  <link name="{name}">',
             f'    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="{mass:g}"/>'
             f'<inertia ixx="{mass * 1e-3:g}" ixy="0" ixz="0" iyy="{mass * 1e-3:g}" iyz="0" '
             f'izz="{mass * 1e-3:g}"/></inertial>']
    for s in shapes:
        lines.append(f'    <visual>{_origin(s.pose)}<geometry>{_geometry(s)}</geometry>'
                     f'<material name="c{_fmt(s.rgba).replace(" ", "_")}"><color rgba="{_fmt(s.rgba)}"/>'
                     f'</material></visual>')
        if s.collide:
            lines.append(f'    <collision>{_origin(s.pose)}<geometry>{_geometry(s)}</geometry></collision>')
    lines.append("  </link>")
    return "\n".join(lines)


def _joint(name, kind, parent, child, T, axis=None, limit=None) -> str:
    text = f'  <joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>{_origin(T)}'
    if axis is not None:
        text += f'<axis xyz="{_fmt(axis)}"/>'
    if limit is not None:
        lo, hi, vel = limit
        bounds = "" if not np.isfinite(lo) else f' lower="{lo:.9g}" upper="{hi:.9g}"'
        text += f'<limit{bounds} effort="30" velocity="{vel:.9g}"/>'
    return text + "</joint>"


def urdf_text() -> str:
    """The URDF of the JACO2 6-DOF with its KG-3-like gripper, as a string (deterministic)."""
    shapes = link_shapes()
    on = lambda link: [s for s in shapes if s.link == link]  # noqa: E731
    parts = ['<?xml version="1.0"?>',
             "<!-- Generated by labkit.sim.urdf from labkit.robot.jaco.DH_TABLE; do not edit. -->",
             '<robot name="jaco2_j2n6s300">',
             _link("jaco_link_0", on("jaco_link_0"), 4.0)]
    masses = (1.0, 1.0, 0.8, 0.6, 0.5, 0.5)
    for i, row in enumerate(DH_TABLE, start=1):
        finite = np.isfinite(Q_MIN[i - 1])
        parts.append(_link(f"jaco_body_{i}", on(f"jaco_body_{i}"), masses[i - 1]))
        parts.append(_joint(f"jaco_joint_{i}", "revolute" if finite else "continuous",
                            f"jaco_link_{i - 1}", f"jaco_body_{i}", _pose(_rz(row.offset)),
                            axis=(0.0, 0.0, row.sign), limit=(Q_MIN[i - 1], Q_MAX[i - 1], QD_MAX[i - 1])))
        parts.append(_link(f"jaco_link_{i}", on(f"jaco_link_{i}"), 0.3 if i == 6 else 0.01))
        parts.append(_joint(f"jaco_dh_{i}", "fixed", f"jaco_body_{i}", f"jaco_link_{i}",
                            _pose(_rx(row.alpha), (row.a, 0.0, row.d))))
    for k in range(3):
        name = f"jaco_finger_{k + 1}"
        parts.append(_link(name, on(name), 0.02))
        parts.append(_joint(f"jaco_finger_joint_{k + 1}", "revolute", "jaco_link_6", name,
                            finger_frame(k), axis=(0.0, -1.0, 0.0), limit=(0.0, FINGER_Q_MAX, FINGER_QD_MAX)))
    parts.append("</robot>")
    return "\n".join(parts) + "\n"


def write_urdf(path=URDF_PATH) -> Path:
    """Write :func:`urdf_text` to ``path`` (default: the committed asset); return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(urdf_text())
    return path


if __name__ == "__main__":
    print(f"wrote {write_urdf()}")
