"""The scene's fixed bodies as primitives: the table, the walls and the seated person (§4, Figure 5).

One list of parts for everything that needs the geometry: :mod:`labkit.sim.world` builds
them as PyBullet bodies (with collision shapes), :mod:`labkit.sim.clearance` measures
every robot link against them, and :func:`labkit.execution.goals.keep_out_planes` turns
the person into a keep-out plane like a wall. The person is a seated figure on a chair,
facing the table (its local x axis is the direction it faces, ``scene.person_yaw``).

>>> from labkit.planning import load_scene
>>> parts = static_parts(load_scene())
>>> sorted({part.body for part in parts})
['back', 'left', 'person', 'table']
>>> round(person_front(load_scene()), 3)   # the person's forearms end 2 cm short of the table edge
0.28
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: The body name of the seated person and its chair.
PERSON = "person"

WOOD, CLOTH, SKIN, JEANS = (0.45, 0.3, 0.18, 1), (0.25, 0.45, 0.7, 1), (0.93, 0.76, 0.62, 1), (0.2, 0.25, 0.4, 1)

#: The person and the chair in the seat's frame (x: the direction the person faces, z up; m):
#: (kind, size, centre, rgba); boxes by full sizes, the head a sphere by its radius.
PERSON_LAYOUT = (
    ("box", (0.44, 0.44, 0.04), (0.0, 0.0, -0.02), WOOD),         # seat
    ("box", (0.04, 0.44, 0.50), (-0.22, 0.0, 0.25), WOOD),        # chair back
    ("box", (0.04, 0.04, 0.44), (0.19, 0.19, -0.25), WOOD),       # chair legs
    ("box", (0.04, 0.04, 0.44), (0.19, -0.19, -0.25), WOOD),
    ("box", (0.04, 0.04, 0.44), (-0.19, 0.19, -0.25), WOOD),
    ("box", (0.04, 0.04, 0.44), (-0.19, -0.19, -0.25), WOOD),
    ("box", (0.22, 0.34, 0.54), (-0.08, 0.0, 0.29), CLOTH),       # torso
    ("sphere", (0.10,), (-0.06, 0.0, 0.68), SKIN),                # head
    ("box", (0.44, 0.15, 0.13), (0.12, 0.09, 0.07), JEANS),       # thighs
    ("box", (0.44, 0.15, 0.13), (0.12, -0.09, 0.07), JEANS),
    ("box", (0.12, 0.12, 0.44), (0.32, 0.09, -0.2), JEANS),       # shins
    ("box", (0.12, 0.12, 0.44), (0.32, -0.09, -0.2), JEANS),
    ("box", (0.36, 0.09, 0.09), (0.1, 0.22, 0.3), CLOTH),         # arms, resting on the table edge
    ("box", (0.36, 0.09, 0.09), (0.1, -0.22, 0.3), CLOTH),
)


@dataclass(frozen=True, eq=False)
class Part:
    """One primitive of a fixed body: ``kind`` "box" (``size`` = full sizes) or "sphere"
    (``size`` = (radius,)), its world ``pose`` (4x4) and colour ``rgba``."""

    body: str
    kind: str
    size: tuple
    pose: np.ndarray
    rgba: tuple


def _yaw(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _pose(R, p) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def person_parts(scene) -> tuple:
    """The seated person and the chair as :class:`Part` s (none when the scene has no person)."""
    if scene.person is None:
        return ()
    R, seat = _yaw(scene.person_yaw), np.asarray(scene.person, float)
    return tuple(Part(PERSON, kind, tuple(size), _pose(R, seat + R @ np.asarray(centre, float)), rgba)
                 for kind, size, centre, rgba in PERSON_LAYOUT)


def static_parts(scene) -> tuple:
    """The table, every wall and the person, as :class:`Part` s (axis-aligned boxes but the person)."""
    boxes = [scene.table, *scene.walls]
    names = ["table", *(w.name for w in scene.walls)]
    return tuple(Part(name, "box", tuple(b.size), _pose(np.eye(3), b.centre), tuple(b.rgba))
                 for name, b in zip(names, boxes)) + person_parts(scene)


def person_front(scene) -> float | None:
    """How far (m) the person reaches towards the table above its top, from the seat centre
    along the direction the person faces; ``None`` without a person.

    What lies lower (legs, chair legs) is under the table, out of the robot's way.
    """
    if scene.person is None:
        return None
    top, z0 = scene.table.top, float(scene.person[2])
    front = -np.inf
    for kind, size, centre, _ in PERSON_LAYOUT:
        half = np.asarray(size, float) / 2 if kind == "box" else np.full(3, size[0])
        if z0 + centre[2] + half[2] > top:
            front = max(front, centre[0] + half[0])
    return float(front)


def person_facing(scene) -> np.ndarray:
    """Unit vector (3,) of the direction the person faces (towards the table)."""
    return np.array([np.cos(scene.person_yaw), np.sin(scene.person_yaw), 0.0])
