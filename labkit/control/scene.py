"""The paper's constraint set (§3.3) from a scene: keep-out planes, regions, object cylinders.

These functions read a :class:`labkit.planning.Scene` by its attributes only (``table``,
``walls``, ``robot``, ``location(name)``, ``object(name)``, ``initial``); this module
does not import the planning layer, so ``labkit.control`` stays below it.

- the table top and the inner face of every wall are keep-out planes (normals towards
  the workspace);
- a location's region box is the target region (its lateral faces: keep-in rows);
- every object that is neither held nor at the target location is a vertical
  semi-infinite cylinder (Figure 4): radius = half the diagonal of its footprint plus
  ``margin``, cut at its top plus ``margin``.
"""
from __future__ import annotations

import numpy as np

from labkit.control.controller import Goal
from labkit.control.geometry import Cylinder, Plane, Region


def base_pose(scene) -> np.ndarray:
    """World pose (4x4) of the robot base: ``scene.robot.base`` turned by ``yaw`` about +z."""
    c, s = np.cos(scene.robot.yaw), np.sin(scene.robot.yaw)
    pose = np.eye(4)
    pose[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    pose[:3, 3] = scene.robot.base
    return pose


def keep_out_planes(scene) -> tuple:
    """The table top (normal up) and each wall's face towards the table centre."""
    top = scene.table.top
    planes = [Plane.horizontal(top, "table")]
    centre_xy = np.array(scene.table.centre[:2], dtype=float)
    for wall in scene.walls:
        centre, size = np.array(wall.centre, dtype=float), np.array(wall.size, dtype=float)
        axis = int(np.argmin(size[:2]))  # a wall is thin along x or y
        normal = np.zeros(3)
        normal[axis] = np.sign(centre_xy[axis] - centre[axis]) or 1.0
        planes.append(Plane.through(centre + normal * size[axis] / 2, normal, wall.name))
    return tuple(planes)


def region_of(scene, location: str) -> Region:
    """The region box of ``location`` (standing on the table top)."""
    loc = scene.location(location)
    x, y, z = loc.centre
    return Region([x, y, z + loc.size[2] / 2], loc.size, name=loc.name)


def object_cylinders(scene, arrangement=None, skip=(), margin: float = 0.03) -> tuple:
    """One cylinder per object not in ``skip``, at its location in ``arrangement``.

    ``arrangement`` maps object -> location name (default: ``scene.initial``); objects at
    ``"inter"`` (in the gripper) get none.
    """
    arrangement = dict(scene.initial if arrangement is None else arrangement)
    top = scene.table.top
    out = []
    for name, at in arrangement.items():
        if name in skip or at == "inter":
            continue
        obj, loc = scene.object(name), scene.location(at)
        out.append(Cylinder.vertical(loc.centre[:2], float(np.hypot(*obj.size[:2])) / 2 + margin,
                                     top + obj.size[2] + margin, name))
    return tuple(out)


def scene_goal(scene, location: str, height: float | None = None, arrangement=None, held=None,
               margin: float = 0.03) -> Goal:
    """The goal of moving the end effector to ``location`` at ``height`` (default 0.15 m above the table).

    Cylinders: every object of ``arrangement`` except ``held`` and the one at ``location``
    (the object about to be grasped, or none when placing).
    """
    arrangement = dict(scene.initial if arrangement is None else arrangement)
    skip = {held} | {o for o, at in arrangement.items() if at == location}
    height = scene.table.top + 0.15 if height is None else height
    return Goal(region_of(scene, location), height, keep_out_planes(scene),
                object_cylinders(scene, arrangement, skip, margin))
