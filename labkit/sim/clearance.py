"""The clearance monitor: every robot link against every body, every control step (python-fcl).

The robot side is every collision shape of :func:`labkit.robot.shapes.link_shapes`, in
the link groups of :data:`LINK_GROUPS`, and the object in the gripper (group
:data:`HELD`). The bodies are the fixed parts of
:func:`labkit.execution.bodies.static_parts` (table, walls, the person and its chair)
and every object. Distances are signed (negative: penetration depth), in metres.

Left out: the base against the table it stands on, and the held object against the
table while a GRASP or PLACE sets it down there (``support``). *Grip pairs* -- the hand
and the fingers against the object being grasped, carried or placed (``grip``) -- are
measured, but count only as contact and penetration, not as clearance: touching that
object is the point of the step, going into it is not.

Speed: the monitor measures many control steps at once (:meth:`ClearanceMonitor.measure_steps`;
the executor hands it each plan step's poses when the step ends). Every pair first gets a
lower bound: from the spheres covering its two shapes (:func:`covering_spheres`) at the
last step where they were computed (anew after every :data:`REFRESH` of motion), less how
far the shapes have moved since (exact for the base against the fixed bodies: they never
move). fcl computes a pair at a step only when that bound is below :data:`CUTOFF` or below
the smallest distance seen so far for the pair's link group or body; a pair's last exact
distance, less how far the pair has moved relative to each other since, is a bound too.
So, per step, every value below ``CUTOFF`` is exact (above it, a lower bound that is
itself above ``CUTOFF``), every penetration is exact, and the run minima per link group
and per body (:meth:`ClearanceMonitor.minima`) are exact: a pair whose bound exceeds the
minimum so far cannot lower it.
"""
from __future__ import annotations

from dataclasses import dataclass
from math import sqrt

import fcl
import numpy as np

from labkit.robot.shapes import link_shapes

#: The robot's links in groups, from the base to the fingertips (URDF link names).
LINK_GROUPS = (
    ("base", ("jaco_link_0",)),
    ("shoulder", ("jaco_body_1",)),
    ("upper_arm", ("jaco_body_2",)),
    ("forearm", ("jaco_body_3", "jaco_body_4")),
    ("wrist", ("jaco_body_5", "jaco_body_6")),
    ("hand", ("jaco_link_6",)),
    ("fingers", ("jaco_finger_1", "jaco_finger_2", "jaco_finger_3")),
)
#: The group of the object in the gripper.
HELD = "held_object"
#: The groups whose contact with the grasped object is a grip, not a collision.
GRIP_GROUPS = ("hand", "fingers")
#: The link the robot stands on the table with.
BASE_LINK = "jaco_link_0"
#: Distances below this (m) are computed exactly at every step.
CUTOFF = 0.05
#: The covering spheres' bounds are computed anew once a shape has moved along a path this long (m).
REFRESH = 0.01
#: A pair's last exact distance is reused while its relative pose moves by less than this
#: (m, and rad in each rotation entry): resting objects jitter by ~1 um a step in PyBullet.
REUSE = 1e-5


def fcl_geometry(kind: str, size) -> fcl.CollisionGeometry:
    """An fcl box (full sizes), cylinder (radius, length; axis z) or sphere (radius)."""
    if kind == "box":
        return fcl.Box(*map(float, size))
    if kind == "cylinder":
        return fcl.Cylinder(float(size[0]), float(size[1]))
    if kind == "sphere":
        return fcl.Sphere(float(size[0]))
    raise ValueError(f"unknown shape kind {kind!r}")


_REQUEST = fcl.DistanceRequest(enable_signed_distance=True)


def fcl_quaternion(R) -> np.ndarray:
    """The unit quaternion of a rotation matrix in fcl's order (w, x, y, z; PyBullet's is x, y, z, w),
    by Shepperd's method: from its largest component.

    >>> fcl_quaternion([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]).round(6).tolist()
    [0.707107, 0.0, 0.0, 0.707107]
    """
    (a, b, c), (d, e, f), (g, h, i) = np.asarray(R, dtype=float).tolist()
    if a + e + i > 0.0:
        s = 2.0 * sqrt(1.0 + a + e + i)
        q = (s / 4, (h - f) / s, (c - g) / s, (d - b) / s)
    elif a > e and a > i:
        s = 2.0 * sqrt(1.0 + a - e - i)
        q = ((h - f) / s, s / 4, (b + d) / s, (c + g) / s)
    elif e > i:
        s = 2.0 * sqrt(1.0 + e - a - i)
        q = ((c - g) / s, (b + d) / s, s / 4, (f + h) / s)
    else:
        s = 2.0 * sqrt(1.0 + i - a - e)
        q = ((d - b) / s, (c + g) / s, (f + h) / s, s / 4)
    return np.array(q)


def _shift(T, T0, reach, weight=None) -> np.ndarray:
    """How far (m) any point of each shape moved from poses ``T0`` to ``T`` (..., k, 4, 4; or 3, 4), at most:
    ``|dt| + |dR|_F reach`` (``reach`` (k,) the farthest point from each shape's origin; ``weight``
    (k, 3) the rotation's columns that count: a cylinder turned about its own axis has not moved)."""
    d = T[..., :3, :] - T0[..., :3, :]
    d *= d
    dR = d[..., :3].sum(axis=-2) if weight is None else d[..., :3].sum(axis=-2) * weight
    return np.sqrt(dR.sum(axis=-1)) * reach + np.sqrt(d[..., 3].sum(axis=-1))


def covering_spheres(kind: str, size) -> tuple:
    """Spheres that together contain a shape, for lower bounds: centres (k, 3) in the shape's
    frame and radii (k,). A box (or a cylinder, in its bounding box when it is flat) is cut
    along its longest axis into pieces no longer than its width, each inside one
    sphere; a sphere is itself.

    >>> centres, radii = covering_spheres("cylinder", (0.04, 0.16))
    >>> len(radii), round(float(radii[0]), 4)
    (4, 0.0447)
    """
    if kind == "sphere":
        return np.zeros((1, 3)), np.array([float(size[0])])
    if kind == "box":
        half = np.asarray(size, float) / 2
    else:
        r, length = float(size[0]), float(size[1])
        half = np.array([r, r, length / 2])
    axis = int(np.argmax(half))
    width = np.delete(half, axis)
    n = max(1, int(np.ceil(half[axis] / max(width.max() / 2, 1e-9) - 1e-9)))
    piece = half[axis] / n
    centres = np.zeros((n, 3))
    centres[:, axis] = -half[axis] + piece * (2 * np.arange(n) + 1)
    round_section = kind == "cylinder" and axis == 2  # cut along its axis: a disc of radius r
    corner = width[0] ** 2 if round_section else width @ width
    return centres, np.full(n, float(np.sqrt(piece ** 2 + corner)))


class _Shapes:
    """k shapes as fcl objects, placed on demand."""

    def __init__(self, kinds, sizes):
        self.objects = [fcl.CollisionObject(fcl_geometry(k, s)) for k, s in zip(kinds, sizes)]
        self.placed = [None] * len(self.objects)

    def place(self, i: int, T) -> fcl.CollisionObject:
        """Shape ``i`` moved to pose ``T`` (skipped when it is already there)."""
        key = T.tobytes()
        if self.placed[i] != key:   # (fcl sets a quaternion twice as fast as a matrix)
            self.objects[i].setQuatRotation(fcl_quaternion(T[:3, :3]))
            self.objects[i].setTranslation(T[:3, 3])
            self.placed[i] = key
        return self.objects[i]


class _Cover:
    """The covering spheres of k shapes (:func:`covering_spheres`), for lower bounds."""

    def __init__(self, kinds, sizes):
        covers = [covering_spheres(k, s) for k, s in zip(kinds, sizes)]
        self.owner = np.concatenate([np.full(len(r), i) for i, (_, r) in enumerate(covers)])
        self.starts = np.flatnonzero(np.r_[True, np.diff(self.owner) != 0])
        self.centres = np.vstack([c for c, _ in covers])
        self.radii = np.concatenate([r for _, r in covers])

    def bounds(self, T, parts_T, half, round_) -> np.ndarray:
        """Lower bounds (steps, k, parts) on the distance of the k shapes at poses ``T`` (steps, k, 4, 4)
        to boxes of half sizes ``half`` (parts, 3) grown by ``round_`` (parts,) at ``parts_T`` (steps,
        parts, 4, 4): from each covering sphere's centre to each box, less the sphere's radius, the
        smallest over a shape's spheres."""
        T = T[:, self.owner]
        c = np.einsum("asij,sj->asi", T[..., :3, :3], self.centres) + T[..., :3, 3]       # (steps, spheres, 3)
        local = np.matmul(c[:, None] - parts_T[:, :, None, :3, 3], parts_T[:, :, :3, :3])  # (steps, parts, spheres, 3)
        out = np.maximum(np.abs(local) - half[None, :, None], 0.0)
        d = np.sqrt(np.einsum("apsi,apsi->aps", out, out)) - round_[None, :, None] - self.radii
        return np.minimum.reduceat(d, self.starts, axis=2).transpose(0, 2, 1)


@dataclass(frozen=True)
class Measure:
    """One control step: ``by_body`` (bodies,) the smallest clearance of any robot link (or the
    held object) to each body; ``by_group`` (groups,) the smallest clearance of each link
    group to any body (grip pairs left out, +inf where nothing was measured);
    ``penetration`` (m, >= 0) the deepest any robot link goes into any body, grip pairs
    included; ``grip`` the smallest distance of a grip pair (+inf when nothing is gripped)."""

    by_body: np.ndarray
    by_group: np.ndarray
    penetration: float
    grip: float


@dataclass(frozen=True)
class Measures:
    """:class:`Measure` of N control steps, as arrays: ``by_body`` (N, bodies), ``by_group``
    (N, groups), ``penetration`` (N,), ``grip`` (N,); ``measures[k]`` is step k's."""

    by_body: np.ndarray
    by_group: np.ndarray
    penetration: np.ndarray
    grip: np.ndarray

    def __len__(self) -> int:
        return len(self.penetration)

    def __getitem__(self, k: int) -> Measure:
        return Measure(self.by_body[k], self.by_group[k], float(self.penetration[k]), float(self.grip[k]))


class ClearanceMonitor:
    """Signed distances between the robot's links (+ the held object) and every body.

    Parameters
    ----------
    parts : sequence of :class:`~labkit.execution.bodies.Part`
        the fixed bodies (table, walls, person), each body's parts one after the other.
    objects : dict
        object name -> full sizes (3,) of its box.
    base : array (4, 4)
        world pose of the robot's base link (:data:`BASE_LINK`), which does not move.
    exact : bool
        the reference: fcl computes every measured pair at every step (no bounds, no
        reuse; some 20 times slower). The tests hold the fast path to its figures.

    Attributes
    ----------
    links : tuple of str
        the moving links whose world poses :meth:`measure` takes, in this order.
    groups, bodies : tuple of str
        the names of :attr:`Measure.by_group` and :attr:`Measure.by_body`.

    A pair is computed again only when it may have changed: while the sum of its relative
    pose's changes since its last exact distance (the Hausdorff distance of the mover's
    shape, step to step) stays below :data:`REUSE`, that distance is kept; while that
    distance less the sum stays at or above the pair's threshold, the difference is its bound.
    """

    def __init__(self, parts, objects: dict, base=np.eye(4), exact: bool = False):
        parts = list(parts)
        group_of = {link: g for g, (_, links) in enumerate(LINK_GROUPS) for link in links}
        shapes = sorted((s for s in link_shapes() if s.collide), key=lambda s: group_of[s.link])
        self.groups = tuple(name for name, _ in LINK_GROUPS) + (HELD,)
        self.links = tuple(dict.fromkeys(s.link for s in shapes if s.link != BASE_LINK))
        link_of = np.array([self.links.index(s.link) if s.link != BASE_LINK else -1 for s in shapes])
        n = self._n = len(shapes)
        self._moving = np.flatnonzero(link_of >= 0)
        if np.any(np.diff(self._moving) != 1) or (len(self._moving) and self._moving[-1] != n - 1):
            raise ValueError("ClearanceMonitor: the base link's shapes must come first")
        self._first = int(self._moving[0]) if len(self._moving) else n
        self._link_of = link_of[self._moving]
        self._local = np.array([s.pose for s in shapes])[self._moving]
        self._base_T = np.array([np.asarray(base, float) @ s.pose for s in shapes])[:self._first]
        self._robot = _Shapes([s.kind for s in shapes], [s.size for s in shapes])
        self._group = np.array([group_of[s.link] for s in shapes] + [len(LINK_GROUPS)])
        self._group_starts = np.flatnonzero(np.r_[True, np.diff(self._group) != 0])
        self.objects = tuple(objects)
        self.bodies = tuple(dict.fromkeys(part.body for part in parts)) + self.objects
        self._body = np.array([self.bodies.index(part.body) for part in parts]
                              + [self.bodies.index(o) for o in objects], dtype=int)
        if np.any(np.diff(self._body) < 0):
            raise ValueError("ClearanceMonitor: each body's parts must come one after the other")
        self._body_starts = np.flatnonzero(np.r_[True, np.diff(self._body) != 0])
        kinds = [part.kind for part in parts] + ["box"] * len(objects)
        sizes = [part.size for part in parts] + [tuple(v) for v in objects.values()]
        self._parts = _Shapes(kinds, sizes)
        self._n_static = len(parts)
        self._n_parts = len(kinds)
        self._static_T = np.array([part.pose for part in parts]).reshape(-1, 4, 4)
        for i in range(self._n_static):
            self._parts.place(i, self._static_T[i])
        self._half = np.array([np.asarray(z, float) / 2 if k == "box" else np.zeros(3)
                               for k, z in zip(kinds, sizes)]).reshape(-1, 3)
        self._round = np.array([0.0 if k == "box" else float(z[0]) for k, z in zip(kinds, sizes)])
        self._cover = _Cover([s.kind for s in shapes], [s.size for s in shapes])
        self._object_covers = {o: _Cover(["box"], [tuple(v)]) for o, v in objects.items()}
        self._sizes = {o: np.asarray(v, float) for o, v in objects.items()}
        self._held_shapes = {o: _Shapes(["box"], [tuple(v)]) for o, v in objects.items()}
        self._table = self._body == self.bodies.index("table") if "table" in self.bodies else np.zeros(len(kinds), bool)
        self._modes, self._held = {}, None
        # the movers' reach (the held object's set when it changes) and which rotation columns count
        self._reach = np.array([np.linalg.norm(np.asarray(s.size) / 2) if s.kind == "box" else s.size[1] / 2 + s.size[0]
                                for s in shapes] + [0.0])
        self._weight = np.ones((n + 1, 3))
        self._weight[[i for i, s in enumerate(shapes) if s.kind == "cylinder"]] = (0.0, 0.0, 1.0)
        self._object_reach = np.array([float(np.linalg.norm(h)) for h in self._half[self._n_static:]])
        # each pair's last exact distance, the summed change of its relative pose since, that pose last seen
        pairs = (n + 1) * self._n_parts
        self._last, self._path = np.full(pairs, np.nan), np.full(pairs, np.inf)
        self._rel = np.full((pairs, 3, 4), np.nan)
        self._run_group = np.full(len(self.groups), np.inf)
        self._run_body = np.full(len(self.bodies), np.inf)
        self._exact = bool(exact)
        self.max_penetration = 0.0
        self._fixed = np.array([[self._distance(m, j, self._base_T[m], self._static_T[j]) for j in range(self._n_static)]
                                for m in range(self._first)]).reshape(self._first, self._n_static)

    def minima(self) -> tuple:
        """``(by_group, by_body)``: the exact smallest clearance of each link group and to each
        body over every :meth:`measure` so far (+inf: never measured)."""
        return self._run_group.copy(), self._run_body.copy()

    def robot_poses(self, link_poses) -> np.ndarray:
        """World poses (shapes, 4, 4) of the robot's collision shapes from the link poses."""
        return self._movers(np.asarray(link_poses, float)[None], None)[0, :-1]

    def _movers(self, links, held_T) -> np.ndarray:
        """World poses (steps, shapes + 1, 4, 4) of the robot's shapes and the held object (``held_T``
        (steps, 4, 4), or None: the identity)."""
        T = np.empty((len(links), self._n + 1, 4, 4))
        T[:, :self._first] = self._base_T
        np.matmul(links[:, self._link_of], self._local, out=T[:, self._first:self._n])
        T[:, self._n] = np.eye(4) if held_T is None else held_T
        return T

    def _mode(self, held, grip, support) -> tuple:
        """``(skip, grip pairs, measured)`` masks (movers, parts) of a situation, made once."""
        key = (held, grip, support)
        if key not in self._modes:
            n = self._n
            skip = np.zeros((n + 1, len(self._body)), dtype=bool)
            skip[np.ix_(self._group == 0, self._table)] = True  # the base stands on the table
            if held is None:
                skip[n] = True
            else:
                skip[n, self._body == self.bodies.index(held)] = True
                if support:
                    skip[n, self._table] = True
            gripping = np.zeros_like(skip)
            if grip is not None:
                grippers = np.isin(self._group, [self.groups.index(g) for g in GRIP_GROUPS])
                gripping[np.ix_(grippers, self._body == self.bodies.index(grip))] = True
            self._modes[key] = (skip, gripping, ~skip)
        return self._modes[key]

    def measure(self, link_poses, object_poses: dict, held: str | None = None, grip: str | None = None,
                support: bool = False) -> Measure:
        """The clearances of one control step (:meth:`measure_steps` of one step).

        Parameters
        ----------
        link_poses : array (len(links), 4, 4)
            world poses of :attr:`links`.
        object_poses : dict
            object name -> world pose (4x4) of every object.
        held : str or None
            the object in the gripper (a robot part, group :data:`HELD`).
        grip : str or None
            the object being grasped, carried or placed: its pairs with the hand and the
            fingers are grip pairs.
        support : bool
            the held object is being set on (or lifted off) the table: that pair is left out.
        """
        objects = np.array([object_poses[o] for o in self.objects], dtype=float).reshape(1, -1, 4, 4)
        return self.measure_steps(np.asarray(link_poses, float)[None], objects, [held], [grip], [support])[0]

    def measure_steps(self, link_poses, object_poses, held, grip, support) -> Measures:
        """The clearances of N control steps in order: ``link_poses`` (N, len(links), 4, 4), ``object_poses``
        (N, len(objects), 4, 4) in the order of :attr:`objects`; ``held``, ``grip``, ``support``
        (N each) as in :meth:`measure`, step by step."""
        links, objects = np.asarray(link_poses, float), np.asarray(object_poses, float)
        N = len(links)
        shapes = {"link_poses": (links.shape, (N, len(self.links), 4, 4)),
                  "object_poses": (objects.shape, (N, len(self.objects), 4, 4)),
                  "held": ((len(held),), (N,)), "grip": ((len(grip),), (N,)), "support": ((len(support),), (N,))}
        wrong = [f"{name} {got} (needs {need})" for name, (got, need) in shapes.items() if got != need]
        if wrong:   # numpy would broadcast e.g. one object's pose to every object
            raise ValueError(f"ClearanceMonitor.measure_steps: for {N} steps, wrong shapes: {', '.join(wrong)}")
        unknown = sorted({*held, *grip} - {None, *self.objects})
        if unknown:
            raise ValueError(f"ClearanceMonitor.measure_steps: unknown object {unknown[0]!r} held or gripped; "
                             f"the monitor's objects are {', '.join(self.objects)}")
        by_body, by_group = np.empty((N, len(self.bodies))), np.empty((N, len(self.groups)))
        penetration, grip_d = np.empty(N), np.empty(N)
        modes = [(h, g, bool(s) and h is not None) for h, g, s in zip(held, grip, support)]
        k = 0
        while k < N:
            end = k + 1
            while end < N and modes[end] == modes[k]:
                end += 1
            out = self._segment(links[k:end], objects[k:end], *modes[k])
            by_body[k:end], by_group[k:end], penetration[k:end], grip_d[k:end] = out
            k = end
        return Measures(by_body, by_group, penetration, grip_d)

    def _segment(self, links, objects, held, grip, support) -> tuple:
        """:meth:`measure_steps` of steps in one situation."""
        n, N = self._n, len(links)
        if held != self._held:  # another object in the gripper: its old distances are void
            rows = slice(n * self._n_parts, (n + 1) * self._n_parts)
            self._last[rows], self._path[rows], self._rel[rows] = np.nan, np.inf, np.nan
            self._held = held
            self._reach[n] = float(np.linalg.norm(self._sizes[held]) / 2) if held else 0.0
        movers = self._movers(links, objects[:, self.objects.index(held)] if held is not None else None)
        parts_T = np.empty((N, self._n_parts, 4, 4))
        parts_T[:, :self._n_static] = self._static_T
        parts_T[:, self._n_static:] = objects
        skip, gripping, measured = self._mode(held, grip, support)
        if self._exact:
            D = self._exact_distances(movers, parts_T, measured)
        else:
            D = self._bounds(movers, parts_T, held)
            fixed = (slice(None), slice(0, self._first), slice(0, self._n_static))
            D[fixed] = self._fixed   # the base against the fixed bodies: the same at every step
            measured = measured.copy()
            measured[fixed[1:]] = False
            self._refine(D, measured, gripping, movers, parts_T)
        D[:, skip] = np.inf
        penetration = np.maximum(0.0, -D[:, :n].min(axis=(1, 2)))
        grip_d = D[:, gripping].min(axis=1) if grip is not None else np.full(N, np.inf)
        if grip is not None:
            D[:, gripping] = np.inf
        by_group = np.minimum.reduceat(D.min(axis=2), self._group_starts, axis=1)
        by_body = np.minimum.reduceat(D.min(axis=1), self._body_starts, axis=1)
        np.minimum(self._run_group, by_group.min(axis=0), out=self._run_group)
        np.minimum(self._run_body, by_body.min(axis=0), out=self._run_body)
        self.max_penetration = max(self.max_penetration, float(penetration.max()))
        return by_body, by_group, penetration, grip_d

    def _distance(self, m, j, movers, parts_T) -> float:
        """fcl's signed distance of mover ``m`` at ``movers`` (4, 4) to part ``j`` at ``parts_T`` (4, 4)."""
        a = self._robot.place(m, movers) if m < self._n else self._held_shapes[self._held].place(0, movers)
        b = self._parts.place(j, parts_T) if j >= self._n_static else self._parts.objects[j]
        result = fcl.DistanceResult()
        fcl.distance(a, b, _REQUEST, result)
        return result.min_distance

    def _exact_distances(self, movers, parts_T, measured) -> np.ndarray:
        """The reference: fcl's signed distance of every measured pair at every step (+inf elsewhere)."""
        D = np.full((len(movers),) + measured.shape, np.inf)
        for k in range(len(movers)):
            for m, j in zip(*np.nonzero(measured)):
                D[k, m, j] = self._distance(m, j, movers[k, m], parts_T[k, j])
        return D

    def _bounds(self, movers, parts_T, held) -> np.ndarray:
        """Lower bounds (steps, movers, parts): the covering spheres' at an *anchor* step, first the
        first step and again once a fingertip's or an object's path since the last anchor exceeds
        :data:`REFRESH`; at the steps between, the anchor's less how far each mover and each part
        has moved since."""
        N, n, s0 = len(movers), self._n, self._n_static
        # the path of the last shape (a fingertip, the farthest from the base) and of the objects
        # chooses the anchors; any choice gives lower bounds, this one keeps them within a few cm
        tips = np.concatenate([movers[:, n - 1:, :3, 3], parts_T[:, s0:, :3, 3]], axis=1)
        step = np.zeros(N)
        step[1:] = np.sqrt(np.square(np.diff(tips, axis=0)).sum(axis=2)).max(axis=1)
        anchors, path = [0], 0.0
        for k, moved in enumerate(step.tolist()):
            path += moved
            if path > REFRESH:
                anchors.append(k)
                path = 0.0
        B = np.empty((len(anchors), n + 1, self._n_parts))
        B[:, :n] = self._cover.bounds(movers[anchors, :n], parts_T[anchors], self._half, self._round)
        B[:, n] = np.inf if held is None else \
            self._object_covers[held].bounds(movers[anchors, n:], parts_T[anchors], self._half, self._round)[:, 0]
        if len(anchors) == N:
            return B
        of = np.searchsorted(anchors, np.arange(N), side="right") - 1
        at = np.asarray(anchors)[of]
        D = B[of]
        D -= _shift(movers, movers[at], self._reach, self._weight)[:, :, None]
        D[:, :, s0:] -= _shift(parts_T[:, s0:], parts_T[at, s0:], self._object_reach)[:, None, :]
        return D

    def _refine(self, D, measured, gripping, movers, parts_T) -> None:
        """Exact distances into ``D`` (steps, movers, parts) wherever its bound is below the entry's
        threshold: ``CUTOFF``, and for a pair that is not a grip pair also the smallest distance
        so far of its link group and of its body (the first time, that of the entry with the
        smallest bound). Each pair's entries are taken in time: while its relative pose has
        moved, summed step by step, by less than :data:`REUSE` since its last exact distance,
        that distance is kept; while that distance less the sum is at or above the threshold,
        the difference is its bound; otherwise fcl computes it."""
        group, body, P = self._group, self._body, self._n_parts
        minima = measured & ~gripping
        best_g, best_b = self._run_group, self._run_body
        for owner, best, axis in ((group, best_g, 0), (body, best_b, 1)):
            for c in np.flatnonzero(np.isinf(best)):   # nothing measured yet: the smallest bound's distance
                rows = owner == c
                mask = minima & (rows[:, None] if axis == 0 else rows[None, :])
                if mask.any():
                    k, m, j = np.unravel_index(np.argmin(np.where(mask, D, np.inf)), D.shape)
                    value = D[k, m, j] = self._distance(m, j, movers[k, m], parts_T[k, j])
                    best_g[group[m]], best_b[body[j]] = min(best_g[group[m]], value), min(best_b[body[j]], value)
        threshold = np.maximum(np.maximum(best_g[group][:, None], best_b[body][None, :]), CUTOFF)
        threshold[gripping] = CUTOFF
        ks, ms, js = np.nonzero((D < threshold) & measured)
        if not len(ks):
            return
        pair = ms * P + js
        order = np.lexsort((ks, pair))   # each pair's entries one after the other, in time
        ks, ms, js, pair = ks[order], ms[order], js[order], pair[order]
        rel = self._relative(ks, ms, js, movers, parts_T)
        first, end = np.r_[True, pair[1:] != pair[:-1]], np.r_[pair[1:] != pair[:-1], True]
        prev = np.empty_like(rel)
        prev[1:] = rel[:-1]
        prev[first] = self._rel[pair[first]]
        moved = _shift(rel, prev, self._reach[ms], self._weight[ms])
        moved[np.isnan(moved)] = np.inf   # never seen
        values, last_of, path_of = D[ks, ms, js].tolist(), self._last, self._path
        grips, g_of, b_of = gripping[ms, js].tolist(), group[ms].tolist(), body[js].tolist()
        bg, bb = best_g.tolist(), best_b.tolist()
        for i, (k, m, j, p, step) in enumerate(zip(ks.tolist(), ms.tolist(), js.tolist(), pair.tolist(),
                                                   moved.tolist())):
            g, b = g_of[i], b_of[i]
            limit = CUTOFF if grips[i] else max(CUTOFF, bg[g], bb[b])
            path, last = path_of[p] + step, last_of[p]
            if path < REUSE:
                value = last
            elif last - path >= limit:   # (False for NaN: never computed)
                values[i] = max(values[i], last - path)
                path_of[p] = path
                continue
            else:
                value = last_of[p] = self._distance(m, j, movers[k, m], parts_T[k, j])
                path = 0.0
            path_of[p], values[i] = path, value
            if not grips[i]:
                bg[g], bb[b] = min(bg[g], value), min(bb[b], value)
        self._rel[pair[end]] = rel[end]
        D[ks, ms, js] = values

    def _relative(self, ks, ms, js, movers, parts_T) -> np.ndarray:
        """The poses (entries, 3, 4) of the movers ``ms`` in the frames of the parts ``js`` at steps ``ks``."""
        A, B = movers[ks, ms, :3], parts_T[ks, js, :3]
        A[:, :, 3] -= B[:, :, 3]
        return np.matmul(B[:, :, :3].transpose(0, 2, 1), A)

    def overlaps(self, name: str, T, link_poses, object_poses: dict, ignore=()) -> list:
        """Where object ``name``'s box at pose ``T`` would be inside another body or a robot link:
        ``(what, depth m)`` pairs, deepest first (bodies in ``ignore`` and overlaps under
        0.5 mm left out). ``what`` is a body name or "the robot's <link group>"."""
        box = _Shapes(["box"], [self._sizes[name]])
        a = box.place(0, np.asarray(T, float))
        robot_T = self.robot_poses(link_poses)
        parts_T = np.concatenate([self._static_T, np.array([object_poses[o] for o in self.objects]).reshape(-1, 4, 4)])
        candidates = [(self.bodies[b], self._parts, j, parts_T[j]) for j, b in enumerate(self._body)
                      if self.bodies[b] != name and self.bodies[b] not in ignore]
        candidates += [(f"the robot's {self.groups[g].replace('_', ' ')}", self._robot, m, robot_T[m])
                       for m, g in enumerate(self._group[:-1])]
        found = {}
        for what, shapes, i, pose in candidates:
            result = fcl.DistanceResult()
            fcl.distance(a, shapes.place(i, pose), _REQUEST, result)
            if result.min_distance < -5e-4:
                found[what] = max(found.get(what, 0.0), -float(result.min_distance))
        return sorted(found.items(), key=lambda kv: -kv[1])
