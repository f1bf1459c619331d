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

Speed: each pair first gets a lower bound, the distance between the axis-aligned boxes
around its two shapes (exact for the table and the walls). fcl computes the pair only
when that bound is below :data:`CUTOFF` or below the smallest distance seen so far for
the pair's link group or body. So, per step, every value below ``CUTOFF`` is exact
(above it, a lower bound that is itself above ``CUTOFF``), every penetration is exact,
and the run minima per link group and per body (:meth:`ClearanceMonitor.minima`) are
exact: a pair whose bound exceeds the minimum so far cannot lower it.
"""
from __future__ import annotations

from dataclasses import dataclass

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
#: The covering spheres' bounds are computed anew once a shape has moved by this much (m).
REFRESH = 0.02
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


def _transform(T) -> fcl.Transform:
    T = np.asarray(T, dtype=float)
    return fcl.Transform(T[:3, :3], T[:3, 3])


def _shift(T, T0, reach_one) -> np.ndarray:
    """How far (m) any point of each shape moved from poses ``T0`` to ``T`` (k, 4, 4), at most:
    ``|dt| + |dR|_F reach``, ``reach_one`` (k, 2) the farthest point from each shape's origin, and 1."""
    d = (T - T0).reshape(-1, 16)
    d *= d
    return np.einsum("ij,ij->i", np.sqrt(d @ _POSE_R_T), reach_one)


#: Sums a relative pose's squared changes, (R | t) flattened row by row (12,), into those of R and of t (2,).
_ROTATION_TRANSLATION = np.tile([[1.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0]], (3, 1))
#: The same for a whole 4x4 pose flattened (16,): its last row does not change.
_POSE_R_T = np.vstack([_ROTATION_TRANSLATION, np.zeros((4, 2))])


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
        if self.placed[i] != key:
            self.objects[i].setTransform(_transform(T))
            self.placed[i] = key
        return self.objects[i]


class _Cover:
    """The covering spheres of k shapes (:func:`covering_spheres`), for lower bounds."""

    def __init__(self, kinds, sizes):
        covers = [covering_spheres(k, s) for k, s in zip(kinds, sizes)]
        self.owner = np.concatenate([np.full(len(r), i) for i, (_, r) in enumerate(covers)])
        self.starts = np.flatnonzero(np.r_[True, np.diff(self.owner) != 0])
        self.centres = np.vstack([c for c, _ in covers])[:, :, None]
        self.radii = np.concatenate([r for _, r in covers])

    def bounds(self, T, parts_T, half, round_) -> np.ndarray:
        """Lower bounds (k, parts) on the distance of the k shapes at poses ``T`` to boxes of
        half sizes ``half`` (parts, 3) grown by ``round_`` (parts,) at ``parts_T``: from each
        covering sphere's centre to each box, less the sphere's radius, the smallest over a
        shape's spheres."""
        T = T[self.owner]
        c = np.matmul(T[:, :3, :3], self.centres)[:, :, 0] + T[:, :3, 3]
        local = np.matmul(c[None, :, :] - parts_T[:, None, :3, 3], parts_T[:, :3, :3])  # (parts, spheres, 3)
        out = np.maximum(np.abs(local) - half[:, None, :], 0.0)
        d = np.sqrt(np.einsum("psi,psi->ps", out, out)) - round_[:, None] - self.radii[None, :]
        return np.minimum.reduceat(d, self.starts, axis=1).T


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

    A pair computed before is computed again only when it may have come below the
    threshold: its last distance, less how far its shapes have moved relative to each
    other since, is also a lower bound (a cylinder turned about its own axis has not
    moved); pairs that moved by less than :data:`REUSE` keep their last distance.
    """

    def __init__(self, parts, objects: dict, base=np.eye(4), exact: bool = False):
        parts = list(parts)
        group_of = {link: g for g, (_, links) in enumerate(LINK_GROUPS) for link in links}
        shapes = sorted((s for s in link_shapes() if s.collide), key=lambda s: group_of[s.link])
        self.groups = tuple(name for name, _ in LINK_GROUPS) + (HELD,)
        self.links = tuple(dict.fromkeys(s.link for s in shapes if s.link != BASE_LINK))
        link_of = np.array([self.links.index(s.link) if s.link != BASE_LINK else -1 for s in shapes])
        self._moving = np.flatnonzero(link_of >= 0)
        self._link_of = link_of[self._moving]
        self._local = np.array([s.pose for s in shapes])[self._moving]
        n = len(shapes)
        self._poses = np.tile(np.eye(4), (n + 1 + len(parts) + len(objects), 1, 1))  # the movers, then the parts
        self._movers = self._poses[:n + 1]  # the robot's shapes, then the held object
        self._movers[:n] = [np.asarray(base, float) @ s.pose for s in shapes]  # the base's stay there
        if np.any(np.diff(self._moving) != 1) or (len(self._moving) and self._moving[-1] != n - 1):
            raise ValueError("ClearanceMonitor: the base link's shapes must come first")
        self._moving_T = self._movers[self._moving[0]:n] if len(self._moving) else self._movers[:0]
        self._robot = _Shapes([s.kind for s in shapes], [s.size for s in shapes])
        self._group = np.array([group_of[s.link] for s in shapes] + [len(LINK_GROUPS)])
        self._group_starts = np.flatnonzero(np.r_[True, np.diff(self._group) != 0])
        parts = list(parts)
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
        self._parts_T = self._poses[n + 1:]
        if parts:
            self._parts_T[:len(parts)] = [part.pose for part in parts]
        for i in range(self._n_static):
            self._parts.place(i, self._parts_T[i])
        self._half = np.array([np.asarray(z, float) / 2 if k == "box" else np.zeros(3) for k, z in zip(kinds, sizes)])
        self._round = np.array([0.0 if k == "box" else float(z[0]) for k, z in zip(kinds, sizes)])
        robot_kinds, robot_sizes = [s.kind for s in shapes], [s.size for s in shapes]
        self._covers = {None: _Cover(robot_kinds, robot_sizes)}
        self._covers.update({o: _Cover(robot_kinds + ["box"], robot_sizes + [tuple(v)]) for o, v in objects.items()})
        self._sizes = {o: np.asarray(v, float) for o, v in objects.items()}
        self._held_shapes = {o: _Shapes(["box"], [tuple(v)]) for o, v in objects.items()}
        self._table = self._body == self.bodies.index("table") if "table" in self.bodies else np.zeros(len(kinds), bool)
        self._modes, self._held = {}, None
        self._rel = np.full((n + 1, len(kinds), 12), np.nan)  # the mover's pose (R | t) in the part's frame, last time
        self._val = np.full((n + 1, len(kinds)), np.nan)       # the pair's distance then
        # a cylinder is the same set turned about its axis: only its axis (R's third column) and centre count
        self._weight = np.ones((n + 1, 12))
        self._weight[[i for i, s in enumerate(shapes) if s.kind == "cylinder"]] = [0, 0, 1, 1] * 3
        reach = [np.linalg.norm(np.asarray(s.size) / 2) if s.kind == "box" else s.size[1] / 2 + s.size[0] for s in shapes]
        part_reach = [float(np.linalg.norm(h)) + r for h, r in zip(self._half, self._round)]
        # the movers' reach (the held object's set when it changes), then the parts', each beside a 1
        self._reach_one = np.column_stack([reach + [0.0] + part_reach, np.ones(len(reach) + 1 + len(part_reach))])
        self._pairs = {}  # the flat indices of a set of candidate pairs -> (ms, js, their weights and reach_one)
        self._n_parts = len(kinds)
        self._run_group = np.full(len(self.groups), np.inf)
        self._run_body = np.full(len(self.bodies), np.inf)
        self._thresholds = {}  # (held, grip, support) -> the threshold of each pair
        self._bounds, self._at = None, None
        self._exact = bool(exact)
        self.max_penetration = 0.0

    def minima(self) -> tuple:
        """``(by_group, by_body)``: the exact smallest clearance of each link group and to each
        body over every :meth:`measure` so far (+inf: never measured)."""
        return self._run_group.copy(), self._run_body.copy()

    def robot_poses(self, link_poses) -> np.ndarray:
        """World poses (shapes, 4, 4) of the robot's collision shapes from the link poses."""
        T = self._movers[:-1].copy()
        T[self._moving] = np.matmul(np.asarray(link_poses, float)[self._link_of], self._local)
        return T

    def _mode(self, held, grip, support) -> tuple:
        """``(skip, grip pairs, measured)`` masks (movers, parts) of a situation, made once."""
        key = (held, grip, support)
        if key not in self._modes:
            n = len(self._movers) - 1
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
        """The clearances of one control step.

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
        n_static, movers, parts_T = self._n_static, self._movers, self._parts_T
        n = len(movers) - 1
        if self.objects:
            parts_T[n_static:] = [object_poses[o] for o in self.objects]
        np.matmul(np.asarray(link_poses, float)[self._link_of], self._local, out=self._moving_T)
        if held != self._held:  # another object in the gripper: its old distances are void
            self._rel[n], self._val[n] = np.nan, np.nan
            self._held = held
            self._reach_one[n, 0] = float(np.linalg.norm(self._sizes[held]) / 2) if held else 0.0
            self._bounds = None
            self._pairs.clear()
        skip, gripping, measured = self._mode(held, grip, support and held is not None)
        if held is not None:
            movers[n] = object_poses[held]
        if self._exact:
            D = self._exact_distances(measured, n)
        else:
            D = self._sphere_bounds(n)
            mode = (held, grip, support and held is not None)
            threshold = self._thresholds.get(mode)
            if threshold is None:  # pairs below it are computed exactly (module docstring); none where skipped
                threshold = np.maximum(np.maximum(self._run_group[self._group][:, None],
                                                  self._run_body[self._body][None]), CUTOFF)
                threshold[gripping] = CUTOFF
                threshold[skip] = -np.inf
                self._thresholds[mode] = threshold
            flat = np.flatnonzero(D < threshold)
            if len(flat):
                self._refine(D, flat, threshold.take(flat), n)
        D[skip] = np.inf
        penetration = max(0.0, -float(D[:n].min()))
        grip_d = float(D[gripping].min()) if grip is not None else np.inf
        if grip is not None:
            D[gripping] = np.inf
        by_group = np.minimum.reduceat(D.min(axis=1), self._group_starts)
        by_body = np.minimum.reduceat(D.min(axis=0), self._body_starts)
        if (by_group < self._run_group).any() or (by_body < self._run_body).any():
            np.minimum(self._run_group, by_group, out=self._run_group)
            np.minimum(self._run_body, by_body, out=self._run_body)
            self._thresholds.clear()
        self.max_penetration = max(self.max_penetration, penetration)
        return Measure(by_body, by_group, penetration, grip_d)

    def _exact_distances(self, measured, n) -> np.ndarray:
        """The reference: fcl's signed distance of every measured pair now (+inf elsewhere)."""
        D = np.full(measured.shape, np.inf)
        movers, parts_T, held_shape = self._movers, self._parts_T, self._held_shapes.get(self._held)
        for m, j in zip(*np.nonzero(measured)):
            a = self._robot.place(m, movers[m]) if m < n else held_shape.place(0, movers[m])
            b = self._parts.place(j, parts_T[j]) if j >= self._n_static else self._parts.objects[j]
            result = fcl.DistanceResult()
            fcl.distance(a, b, _REQUEST, result)
            D[m, j] = result.min_distance
        return D

    def _sphere_bounds(self, n) -> np.ndarray:
        """Lower bounds (movers, parts) from the covering spheres: computed anew when any shape
        has moved by :data:`REFRESH` since the last time, else the last ones less how far
        each mover and each part has moved since (the Hausdorff distance of its shape)."""
        movers, parts_T = self._movers, self._parts_T
        if self._bounds is not None:
            s = _shift(self._poses, self._at, self._reach_one)
            shift = s[:n + 1, None] + s[n + 1:]   # its largest: the largest mover's shift and part's
            if shift.max() <= REFRESH:
                return self._bounds - shift
        if self._held is None:
            bounds = np.empty((n + 1, len(parts_T)))
            bounds[:n] = self._covers[None].bounds(movers[:n], parts_T, self._half, self._round)
            bounds[n] = np.inf
        else:
            bounds = self._covers[self._held].bounds(movers, parts_T, self._half, self._round)
        self._bounds, self._at = bounds, self._poses.copy()
        return bounds.copy()

    def _refine(self, D, flat, threshold, n) -> None:
        """Exact distances where the bounds in ``D`` of the pairs ``flat`` (flat indices into
        ``D``) are below ``threshold``.

        A pair computed before has moved, relative to each other, by at most ``shift`` (the
        Hausdorff distance of the mover's shape between then and now): below :data:`REUSE`
        its last distance is kept; if its last distance less ``shift`` is still at or above
        the threshold, that is the pair's (tighter) bound; otherwise fcl computes it.
        """
        key = flat.tobytes()
        pairs = self._pairs.get(key)
        if pairs is None:
            ms, js = np.divmod(flat, self._n_parts)
            pairs = self._pairs[key] = ms, js, self._weight[ms], self._reach_one[ms]
        ms, js, weight, reach_one = pairs
        movers, parts_T = self._movers, self._parts_T
        A, B = movers[ms, :3], parts_T[js, :3]
        A[:, :, 3] -= B[:, :, 3]
        rel = np.matmul(B[:, :, :3].transpose(0, 2, 1), A).reshape(-1, 12)  # the mover in the part's frame
        rel *= weight
        rels = self._rel.reshape(-1, 12)
        change = rel - rels[flat]
        change *= change
        shift = np.einsum("ij,ij->i", np.sqrt(change @ _ROTATION_TRANSLATION), reach_one)  # |dR|_F reach + |dt|
        last = self._val.take(flat)
        keep = shift < REUSE
        bound = last - shift
        exact = keep | (bound >= threshold)
        need = np.flatnonzero(~exact)  # NaN (never computed) is needed
        if len(need):
            distance, Result, held_shape, n_static = fcl.distance, fcl.DistanceResult, \
                self._held_shapes.get(self._held), self._n_static
            for i, m, j in zip(need.tolist(), ms[need].tolist(), js[need].tolist()):
                a = self._robot.place(m, movers[m]) if m < n else held_shape.place(0, movers[m])
                b = self._parts.place(j, parts_T[j]) if j >= n_static else self._parts.objects[j]
                result = Result()
                distance(a, b, _REQUEST, result)
                last[i] = result.min_distance
            done = flat[need]
            self._val.put(done, last[need])
            rels[done] = rel[need]
            keep[need] = True
        D.put(flat, np.where(keep, last, np.maximum(D.take(flat), bound)))

    def overlaps(self, name: str, T, link_poses, object_poses: dict, ignore=()) -> list:
        """Where object ``name``'s box at pose ``T`` would be inside another body or a robot link:
        ``(what, depth m)`` pairs, deepest first (bodies in ``ignore`` and overlaps under
        0.5 mm left out). ``what`` is a body name or "the robot's <link group>"."""
        box = _Shapes(["box"], [self._sizes[name]])
        a = box.place(0, np.asarray(T, float))
        robot_T = self.robot_poses(link_poses)
        parts_T = self._parts_T.copy()
        if self.objects:
            parts_T[self._n_static:] = [object_poses[o] for o in self.objects]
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
