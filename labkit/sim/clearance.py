"""Clearance monitor (python-fcl): signed distances from the gripper to everything it must not touch.

At every control step the executor asks for the minimum distance between the collision
shapes of the gripper (hand and fingers, from :func:`labkit.sim.urdf.link_shapes`) plus
the held object, and each obstacle: every non-manipulated object, the walls and the
table. Distances are signed (negative = penetration depth), in metres.
"""
from __future__ import annotations

import fcl
import numpy as np

from labkit.sim.urdf import link_shapes

#: The links whose shapes make up "the gripper" for the clearance monitor.
GRIPPER_LINKS = ("jaco_link_6", "jaco_finger_1", "jaco_finger_2", "jaco_finger_3")


def fcl_geometry(kind: str, size) -> fcl.CollisionGeometry:
    """An fcl box (full extents) or cylinder (radius, length)."""
    if kind == "box":
        return fcl.Box(*map(float, size))
    if kind == "cylinder":
        return fcl.Cylinder(float(size[0]), float(size[1]))
    raise ValueError(f"unknown shape kind {kind!r}")


def _transform(T) -> fcl.Transform:
    T = np.asarray(T, dtype=float)
    return fcl.Transform(T[:3, :3], T[:3, 3])


class ClearanceMonitor:
    """Signed distances between the gripper (+ held object) and named box obstacles.

    Parameters
    ----------
    boxes : dict
        ``name -> full extents (3,)`` of every box that may be an obstacle or be held
        (objects, walls, table).
    """

    def __init__(self, boxes: dict):
        self._request = fcl.DistanceRequest(enable_signed_distance=True)
        self._gripper = [(s.link, s.pose, fcl.CollisionObject(fcl_geometry(s.kind, s.size)))
                         for s in link_shapes() if s.collide and s.link in GRIPPER_LINKS]
        self._boxes = {name: fcl.CollisionObject(fcl.Box(*map(float, size)))
                       for name, size in boxes.items()}
        self._placed = {}

    def distances(self, link_poses: dict, box_poses: dict, obstacles, held=None) -> dict:
        """Minimum signed distance from the gripper (and ``held``) to each obstacle.

        Parameters
        ----------
        link_poses : dict
            world pose (4x4) of each link in :data:`GRIPPER_LINKS`.
        box_poses : dict
            world pose (4x4) of each box named in ``obstacles`` and of ``held``.
        obstacles : iterable of str
            the boxes to measure against.
        held : str or None
            the box carried by the gripper; it counts as part of the gripper.

        Returns
        -------
        dict
            obstacle name -> distance (m).
        """
        distance, request, Result = fcl.distance, self._request, fcl.DistanceResult
        movers = []
        for link, local, obj in self._gripper:
            obj.setTransform(_transform(link_poses[link] @ local))
            movers.append(obj)
        if held is not None:
            self._place(held, box_poses[held])
            movers.append(self._boxes[held])
        out = {}
        for name in obstacles:
            self._place(name, box_poses[name])
            obj, result = self._boxes[name], Result()
            for m in movers:  # the result keeps the minimum over the calls
                distance(m, obj, request, result)
            out[name] = float(result.min_distance)
        return out

    def _place(self, name: str, T) -> None:
        """Move box ``name`` to pose ``T`` (skipped when it has not moved)."""
        key = np.asarray(T, dtype=float).tobytes()
        if self._placed.get(name) != key:
            self._boxes[name].setTransform(_transform(T))
            self._placed[name] = key
