"""Geometric primitives of the VFI constraints (paper §3.3, Figure 4), in world coordinates.

Sign convention (stated once, used everywhere in :mod:`labkit.control`):

- A :class:`Plane` is ``{x : n . x = offset}`` with a unit normal ``n``; the signed
  distance of a point is ``d(p) = n . p - offset``, positive on the side ``n`` points to.
  That side is the **allowed** side: a keep-out row keeps the robot point where
  ``d >= d_safe``. So a table has its normal up, a wall its normal towards the robot.
- A :class:`Region` (a relaxed task region, an axis-aligned box) exposes its four lateral
  planes with normals pointing **into** the box: keeping the end effector inside the
  region is keeping it on the positive side of all four.
- A :class:`Cylinder` is the paper's semi-infinite cylinder: an axis line and a radius
  (margin included), cut by a plane ``top`` whose normal points away from the object
  (up). The forbidden zone is "within the radius and below ``top``".

Every primitive is a frozen dataclass of float numpy arrays (m); normals and directions
are normalised on construction.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from labkit.errors import ControlError


def _vector(value, name: str, unit: bool = False) -> np.ndarray:
    v = np.asarray(value, dtype=float).reshape(-1)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ControlError(f"{name} must be 3 finite numbers, got {value!r}")
    if unit:
        norm = np.linalg.norm(v)
        if norm < 1e-12:
            raise ControlError(f"{name} must not be the zero vector")
        v = v / norm
    v.setflags(write=False)
    return v


@dataclass(frozen=True, eq=False)
class Point:
    """A static point ``position`` (m)."""

    position: np.ndarray
    name: str = "point"

    def __post_init__(self):
        object.__setattr__(self, "position", _vector(self.position, f"{self.name}: position"))


@dataclass(frozen=True, eq=False)
class Line:
    """A static line through ``point`` along ``direction`` (normalised)."""

    point: np.ndarray
    direction: np.ndarray
    name: str = "line"

    def __post_init__(self):
        object.__setattr__(self, "point", _vector(self.point, f"{self.name}: point"))
        object.__setattr__(self, "direction", _vector(self.direction, f"{self.name}: direction", unit=True))


@dataclass(frozen=True, eq=False)
class Plane:
    """The plane ``n . x = offset`` (unit normal ``n``); ``d(p) = n . p - offset``.

    >>> table = Plane.through([0.0, 0.0, 0.7], [0.0, 0.0, 2.0], name="table")
    >>> table.normal, table.offset, table.distance([0.3, 0.1, 0.75])
    (array([0., 0., 1.]), 0.7, 0.05...)
    """

    normal: np.ndarray
    offset: float
    name: str = "plane"

    def __post_init__(self):
        raw = _vector(self.normal, f"{self.name}: normal")
        norm = np.linalg.norm(raw)
        if norm < 1e-12:
            raise ControlError(f"{self.name}: normal must not be the zero vector")
        object.__setattr__(self, "normal", _vector(raw / norm, f"{self.name}: normal"))
        object.__setattr__(self, "offset", float(self.offset / norm))

    @classmethod
    def through(cls, point, normal, name: str = "plane") -> "Plane":
        """The plane through ``point`` with normal ``normal`` (any length)."""
        n = _vector(normal, f"{name}: normal", unit=True)
        return cls(n, float(n @ _vector(point, f"{name}: point")), name)

    @classmethod
    def horizontal(cls, height: float, name: str = "plane") -> "Plane":
        """The plane ``z = height`` with its normal up."""
        return cls(np.array([0.0, 0.0, 1.0]), float(height), name)

    def distance(self, p) -> float:
        """Signed distance ``n . p - offset`` (m), positive on the allowed side."""
        return float(self.normal @ np.asarray(p, dtype=float) - self.offset)


@dataclass(frozen=True, eq=False)
class Region:
    """An axis-aligned box: ``centre`` and full side lengths ``size`` (m).

    >>> box = Region([0.4, 0.0, 0.75], [0.2, 0.1, 0.05], name="heat")
    >>> [(p.name, p.normal.tolist(), round(p.distance(box.centre), 3)) for p in box.lateral_planes()]
    [('heat+x', [-1.0, 0.0, 0.0], 0.1), ('heat-x', [1.0, 0.0, 0.0], 0.1), ('heat+y', [0.0, -1.0, 0.0], 0.05), ('heat-y', [0.0, 1.0, 0.0], 0.05)]
    """

    centre: np.ndarray
    size: np.ndarray
    name: str = "region"

    def __post_init__(self):
        object.__setattr__(self, "centre", _vector(self.centre, f"{self.name}: centre"))
        size = _vector(self.size, f"{self.name}: size")
        if np.any(size <= 0):
            raise ControlError(f"{self.name}: size must be positive, got {size.tolist()}")
        object.__setattr__(self, "size", size)

    def lateral_planes(self) -> tuple:
        """The four side planes, normals pointing into the box: (+x, -x, +y, -y) faces."""
        half = self.size / 2
        planes = []
        for axis, label in ((0, "x"), (1, "y")):
            for side, sign in (("+", 1.0), ("-", -1.0)):
                n = np.zeros(3)
                n[axis] = -sign  # the +x face has its inward normal along -x
                face = self.centre[axis] + sign * half[axis]
                planes.append(Plane(n, float(n[axis] * face), f"{self.name}{side}{label}"))
        return tuple(planes)

    def height_plane(self, height: float | None = None) -> Plane:
        """The horizontal plane of the task error (§3.3): ``z = height`` (default: centre z)."""
        return Plane.horizontal(self.centre[2] if height is None else height, f"{self.name}:height")

    def contains(self, p, margin: float = 0.0) -> bool:
        """True when ``p`` lies inside the box's lateral faces by at least ``margin`` (m)."""
        return all(plane.distance(p) >= margin for plane in self.lateral_planes())


@dataclass(frozen=True, eq=False)
class Cylinder:
    """A semi-infinite cylinder (Figure 4): ``axis`` line, ``radius`` (m, margin included),
    cut by the plane ``top`` (normal away from the object). Forbidden: within the radius
    *and* below ``top``.

    >>> c = Cylinder.vertical([0.5, 0.2], radius=0.06, top_height=0.85, name="salad")
    >>> c.axis.direction, c.top.offset, c.forbids([0.52, 0.2, 0.8]), c.forbids([0.52, 0.2, 0.9])
    (array([0., 0., 1.]), 0.85, True, False)
    """

    axis: Line
    radius: float
    top: Plane
    name: str = "cylinder"

    def __post_init__(self):
        if not float(self.radius) > 0:
            raise ControlError(f"{self.name}: radius must be positive, got {self.radius!r}")
        object.__setattr__(self, "radius", float(self.radius))

    @classmethod
    def vertical(cls, xy, radius: float, top_height: float, name: str = "cylinder") -> "Cylinder":
        """A vertical cylinder around ``(x, y)`` cut by the horizontal plane ``z = top_height``."""
        x, y = (float(v) for v in xy)
        return cls(Line([x, y, 0.0], [0.0, 0.0, 1.0], f"{name}:axis"), radius,
                   Plane.horizontal(top_height, f"{name}:top"), name)

    def forbids(self, p) -> bool:
        """True when ``p`` is inside the forbidden zone (within the radius and below the top)."""
        p = np.asarray(p, dtype=float)
        r = p - self.axis.point
        radial = r - self.axis.direction * (self.axis.direction @ r)
        return bool(radial @ radial < self.radius**2 and self.top.distance(p) < 0)
