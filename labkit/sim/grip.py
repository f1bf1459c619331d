"""The grip: fingers that close until they touch, and contacts counted by PyBullet (§3.2 GRASP).

How a grasp closes, by geometry: for each finger, the smallest proximal joint angle at
which its collision shapes (:func:`labkit.robot.shapes.link_shapes`, the same ones the
URDF and the clearance monitor use) touch the object's box, where PyBullet has the box
now, is found with fcl (:func:`contact_angles`: a scan in steps of 0.02 rad, then
bisection to 1e-6 rad); the finger closes at its speed and stops there. The object is
welded to the hand only when PyBullet, independently, sees the thumb and at least one of
the two opposing fingers within ``Params.grip_tolerance`` of it
(:func:`finger_contacts`). From GRASP to PLACE, PyBullet ignores collisions between the
robot and that object (a weld and contacts would fight); the clearance monitor keeps
the pair in view as grip pairs, so a finger going into the object is still measured.
"""
from __future__ import annotations

from functools import lru_cache

import fcl
import numpy as np
import pybullet as p

from labkit.robot.shapes import FINGER_Q_MAX, finger_pose, link_shapes
from labkit.sim.clearance import fcl_geometry

#: The fingers' names (URDF links); finger 1 is the thumb, opposite fingers 2 and 3.
FINGERS = ("jaco_finger_1", "jaco_finger_2", "jaco_finger_3")

_SCAN = 0.02  # rad


@lru_cache(maxsize=3)
def _finger_objects(k: int):
    return [(s.pose, fcl.CollisionObject(fcl_geometry(s.kind, s.size)))
            for s in link_shapes() if s.collide and s.link == FINGERS[k]]


def finger_distance(k: int, q: float, T_hand, box) -> float:
    """Signed distance (m) of finger ``k`` at joint angle ``q`` to the fcl object ``box``;
    ``T_hand`` is the world pose of DH frame 6."""
    request = fcl.DistanceRequest(enable_signed_distance=True)
    T_link = np.asarray(T_hand, float) @ finger_pose(k, q)
    best = np.inf
    for local, obj in _finger_objects(k):
        T = T_link @ local
        obj.setTransform(fcl.Transform(T[:3, :3], T[:3, 3]))
        result = fcl.DistanceResult()
        fcl.distance(obj, box, request, result)
        best = min(best, result.min_distance)
    return float(best)


def contact_angles(T_hand, T_obj, size, start=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Per finger, the joint angle (rad) at which it first touches the box ``size`` at ``T_obj``
    closing from ``start``; NaN for a finger that closes fully without touching it.

    A finger already touching (or in) the box at ``start`` stays there.
    """
    box = fcl.CollisionObject(fcl.Box(*map(float, size)))
    T_obj = np.asarray(T_obj, float)
    box.setTransform(fcl.Transform(T_obj[:3, :3], T_obj[:3, 3]))
    out = np.full(3, np.nan)
    for k in range(3):
        lo = float(start[k])
        if finger_distance(k, lo, T_hand, box) <= 0.0:
            out[k] = lo
            continue
        hi = None
        for q in np.arange(lo + _SCAN, FINGER_Q_MAX + _SCAN, _SCAN):
            q = min(float(q), FINGER_Q_MAX)
            if finger_distance(k, q, T_hand, box) <= 0.0:
                hi = q
                break
            lo = q
        if hi is None:
            continue
        while hi - lo > 1e-6:  # the last angle with clearance, to the micro-radian
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if finger_distance(k, mid, T_hand, box) > 0.0 else (lo, mid)
        out[k] = lo
    return out


def finger_contacts(world, name: str, tolerance: float) -> list:
    """Per finger, PyBullet's smallest distance (m) to object ``name`` if within ``tolerance``, else None."""
    out = []
    for link in FINGERS:
        points = p.getClosestPoints(world.robot, world.bodies[name], tolerance, linkIndexA=world.links[link],
                                    physicsClientId=world.client)
        out.append(min(pt[8] for pt in points) if points else None)
    return out


def holds(contacts) -> bool:
    """True when the thumb and at least one opposing finger touch: a grip that can carry."""
    return contacts[0] is not None and (contacts[1] is not None or contacts[2] is not None)
