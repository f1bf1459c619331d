"""Controller goals from a scene and where its objects are now (paper §3.3, eq. 3-6).

One definition of the constraint set of a motion, used by notebook 06's kinematic loop
and by the simulator alike (the simulator passes the object positions it reads back at
every control step, so a moved object is avoided and a displaced one followed):

- the task error is the signed distance of the end effector to a horizontal plane at the
  goal height (:func:`phase_height`);
- the target location's region box (shrunk by the footprint of a carried object, so the
  object stays inside) gives four lateral keep-in planes; ``inter`` is a small box around
  its point; a grasp's region is a small box around the object to grasp, where it is;
- the table top, the inner face of every wall and the person's front (the reach of its
  upper body towards the table, :func:`labkit.execution.bodies.person_front`) are
  keep-out planes, moved out by the end effector's safe distance (:func:`keep_out_planes`);
- a region holding another object is used as a region: the end effector is sent to the
  largest part of it that object's cylinder leaves free (:func:`free_region`), and a
  region with no free part is refused at once, naming the object in the way
  (:class:`RegionBlocked`);
- a grasp turns the hand about the vertical first, so that the fingers close across the
  object's narrower side (:func:`grip_axis`, the controller's yaw term), and descends
  only once it has turned;
- every object neither held nor being grasped is a vertical semi-infinite cylinder
  (Figure 4): radius = half the diagonal of its footprint plus the gripper's reach (or the
  carried object's) plus ``d_safe``, cut by a plane above its top by the depth the
  fingertips (or the carried object) reach below the end effector, plus ``d_safe``.

Positions are object centres (3,), in m; :func:`arrangement_positions` gives them for an
arrangement of the abstraction (each object resting on the table at its location's
centre), when there is no simulator to read them from.
"""
from __future__ import annotations

import numpy as np

from labkit.control import Cylinder, Goal, Plane, Region
from labkit.errors import SimulationError
from labkit.execution.bodies import PERSON, person_facing, person_front
from labkit.execution.params import Params
from labkit.execution.phases import Phase
from labkit.planning import INTER, Scene
from labkit.robot.shapes import FINGERTIP_DEPTH, GRIPPER_RADIUS, KNUCKLE_HEIGHT

#: Side of the box around ``inter``'s point, and of a grasp's box around the object (m).
INTER_BOX, GRASP_BOX = 0.06, 0.024


def footprint(size) -> float:
    """Half the diagonal of a box's horizontal footprint (m): the radius of a circle around it."""
    return 0.5 * float(np.hypot(size[0], size[1]))


def arrangement_positions(scene: Scene, arrangement=None) -> dict:
    """Object -> centre (3,) when each rests on the table at its location's centre.

    ``arrangement``: object -> location (default ``scene.initial``); objects at ``inter``
    (in the gripper) are left out.
    """
    arrangement = dict(scene.initial if arrangement is None else arrangement)
    top = scene.table.top
    out = {}
    for name, at in arrangement.items():
        if at is None or at == INTER:
            continue
        x, y, _ = scene.location(at).centre
        out[name] = np.array([x, y, top + scene.object(name).size[2] / 2])
    return out


class RegionBlocked(SimulationError):
    """A region has no free spot for what the hand carries: the objects standing in it (``blockers``)."""

    def __init__(self, message: str, blockers=()):
        super().__init__(message)
        self.blockers = tuple(blockers)


def keep_out_planes(scene: Scene, params: Params = Params()) -> tuple:
    """The table top (normal up), each wall's face towards the table centre and the person's
    front (normal the way the person faces), moved out so that the end effector keeps
    ``table_margin`` / ``wall_margin`` / ``person_margin`` (``d_safe`` included)."""
    top = scene.table.top
    planes = [Plane.horizontal(top + params.table_margin - params.d_safe, "table")]
    centre_xy = np.array(scene.table.centre[:2], dtype=float)
    for wall in scene.walls:
        centre, size = np.array(wall.centre, dtype=float), np.array(wall.size, dtype=float)
        axis = int(np.argmin(size[:2]))  # a wall is thin along x or y
        normal = np.zeros(3)
        normal[axis] = np.sign(centre_xy[axis] - centre[axis]) or 1.0
        face = centre + normal * size[axis] / 2
        planes.append(Plane.through(face + normal * (params.wall_margin - params.d_safe), normal, wall.name))
    if scene.person is not None:
        facing = person_facing(scene)
        front = np.asarray(scene.person, float) + facing * person_front(scene)
        planes.append(Plane.through(front + facing * (params.person_margin - params.d_safe), facing, PERSON))
    return tuple(planes)


def obstacle_cylinders(scene: Scene, positions: dict, skip=(), held: str | None = None, offset: float = 0.0,
                       params: Params = Params()) -> tuple:
    """One cylinder (eq. 4-6) per object of ``positions`` not in ``skip`` and not ``held``.

    ``offset`` is the height of the end effector above the carried object's bottom: what
    reaches lowest below the end effector, the fingertips or the carried object, sets the
    cutting plane; the wider of the open gripper and the carried object sets the reach.
    """
    held_size = scene.object(held).size if held else None
    reach_out = max(GRIPPER_RADIUS, footprint(held_size) if held_size else 0.0)
    below = max(FINGERTIP_DEPTH, offset if held else 0.0)
    out = []
    for name, c in positions.items():
        if name in skip or name == held:
            continue
        size = scene.object(name).size
        out.append(Cylinder.vertical(c[:2], footprint(size) + reach_out + params.d_safe,
                                     c[2] + size[2] / 2 + below + params.d_safe, name))
    return tuple(out)


def free_region(scene: Scene, location: str, positions: dict, *, held: str | None = None, offset: float = 0.0,
                skip=(), params: Params = Params()) -> Region:
    """The part of ``location``'s region box where the end effector may set ``held`` down.

    The box, each half side shrunk by the carried object's footprint (so that the object
    stays inside; never below ``d_safe`` + 1 cm), minus the cylinder (Figure 4) of every
    other object of ``positions`` that reaches into it: such a cylinder cuts the box along
    x or along y, whichever cut keeps the larger box (the end effector then enters the
    region where it is free, instead of hovering over the cylinder's top). Objects in
    ``skip`` and ``held`` cut nothing.

    Raises
    ------
    RegionBlocked
        what is left is too narrow for the end effector (half side at most ``d_safe`` +
        5 mm): the message names the objects in the way.
    """
    loc = scene.location(location)
    x, y, z = loc.centre
    room = np.array(loc.half_size[:2]) - (footprint(scene.object(held).size) if held else 0.0)
    room = np.maximum(room, params.d_safe + 0.01)
    lo, hi = np.array([x, y]) - room, np.array([x, y]) + room
    narrowest, d = params.d_safe + 0.005, params.d_safe
    cylinders = obstacle_cylinders(scene, positions, skip, held, offset, params)
    centre = np.array([x, y])
    blockers = []
    for cyl in sorted(cylinders, key=lambda c: float(np.linalg.norm(c.axis.point[:2] - centre))):
        c, R = cyl.axis.point[:2], cyl.radius
        nearest = np.clip(c, lo + d, hi - d)  # the end effector stays d_safe inside the faces
        if np.linalg.norm(nearest - c) >= R:
            continue
        blockers.append(cyl.name)
        best = None
        for axis in (0, 1):
            for keep_below in (True, False):
                a, b = lo.copy(), hi.copy()
                if keep_below:
                    b[axis] = min(b[axis], c[axis] - R + d)
                else:
                    a[axis] = max(a[axis], c[axis] + R - d)
                if np.all((b - a) / 2 > narrowest) and (best is None or np.prod(b - a) > np.prod(best[1] - best[0])):
                    best = (a, b)
        if best is None:
            what = f" for {held}" if held else ""
            raise RegionBlocked(f"region {location!r} has no free spot{what}: "
                                f"{' and '.join(blockers)} {'is' if len(blockers) == 1 else 'are'} in the way",
                                blockers)
        lo, hi = best
    return Region(((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, z + loc.size[2] / 2),
                  (hi[0] - lo[0], hi[1] - lo[1], loc.size[2]), loc.name)


def location_goal(scene: Scene, location: str, height: float, positions: dict, *, held: str | None = None,
                  offset: float = 0.0, skip=(), params: Params = Params()) -> Goal:
    """The goal of taking the end effector (and ``held``) to ``location`` at ``height`` (m).

    The region is the location's :func:`free_region` when the hand carries an object,
    the location's box when it is empty, or a small box around ``inter``'s point.
    Cylinders: every object of ``positions`` except ``held`` and ``skip``.

    >>> from labkit.planning import load_scene
    >>> scene = load_scene()
    >>> goal = location_goal(scene, "heat", scene.table.top + 0.2, arrangement_positions(scene))
    >>> goal.region.name, [c.name for c in goal.cylinders], [p.name for p in goal.keep_out]
    ('heat', ['meat', 'salad', 'book', 'pen'], ['table', 'back', 'left', 'person'])
    """
    if location == INTER:
        region = Region(scene.inter, (INTER_BOX,) * 3, INTER)
    elif held:
        region = free_region(scene, location, positions, held=held, offset=offset, skip=skip, params=params)
    else:
        loc = scene.location(location)
        x, y, z = loc.centre
        region = Region((x, y, z + loc.size[2] / 2), loc.size, loc.name)
    return Goal(region, height, keep_out_planes(scene, params),
                obstacle_cylinders(scene, positions, skip, held, offset, params))


def grasp_height(scene: Scene, target: str, params: Params = Params()) -> float:
    """End-effector height (m) to close the fingers on ``target``: its top 3 mm below the
    open fingers' knuckles (:data:`~labkit.robot.shapes.KNUCKLE_HEIGHT`), so that the open
    hand, widest from the knuckles to the tips, fits around it; never so low that the open
    fingertips or the hand come near the table."""
    top, h = scene.table.top, scene.object(target).size[2]
    return max(top + h - KNUCKLE_HEIGHT + 0.003, top + params.table_margin + 0.004, top + FINGERTIP_DEPTH + 0.006)


def grip_axis(pose, size, hand_axis=None) -> np.ndarray:
    """The horizontal direction (3,) the fingers close along to grasp a box across its narrower side.

    ``pose`` is the object's world pose (4x4), ``size`` its full sizes. The fingers of
    the hand close along its x axis (the thumb opposite the other two), so the controller's
    yaw term turns that axis parallel to this direction (either sign). For a square
    footprint (sides within 1 mm) either side will do: the one nearer ``hand_axis`` (the
    hand's x axis now) is returned, so the hand turns least.

    >>> T = np.eye(4)
    >>> grip_axis(T, (0.06, 0.12, 0.04)).tolist()          # the book: across its 6 cm side
    [1.0, 0.0, 0.0]
    >>> grip_axis(T, (0.07, 0.07, 0.06), hand_axis=[0.1, 0.9, 0.0]).tolist()
    [0.0, 1.0, 0.0]
    """
    R = np.asarray(pose, float)[:3, :3]
    axes = [R[:, i] * (1.0, 1.0, 0.0) for i in (0, 1)]
    axes = [a / max(np.linalg.norm(a), 1e-12) for a in axes]
    sides = float(size[0]), float(size[1])
    if abs(sides[0] - sides[1]) > 1e-3 or hand_axis is None:
        return axes[int(np.argmin(sides))]
    h = np.asarray(hand_axis, float)
    return max(axes, key=lambda a: abs(float(a @ h)))


def phase_height(scene: Scene, phase: Phase, target: str | None = None, offset: float = 0.0,
                 params: Params = Params()) -> float:
    """The goal height (m) of a reach phase: ``inter``'s point, the travel height, the grasp
    height of ``target``, or the place height (the carried object's bottom ``release_gap``
    above the table, with the end effector ``offset`` above that bottom)."""
    top = scene.table.top
    if phase.height == "inter":
        return float(scene.inter[2])
    if phase.height == "travel":
        return top + params.travel
    if phase.height == "grasp":
        return grasp_height(scene, target, params)
    if phase.height == "place":
        return top + params.release_gap + offset
    raise ValueError(f"not a reach phase: {phase}")


def reach_goal(scene: Scene, phase: Phase, ee: str, positions: dict, *, target: str | None = None,
               held: str | None = None, offset: float = 0.0, axis=None, aligned: bool = True,
               params: Params = Params()) -> Goal:
    """The controller goal of a reach phase of a step at location ``ee``.

    ``target`` is the object the step acts on (grasped, carried or placed: no cylinder),
    ``held`` the object in the gripper now, ``offset`` the end effector's height above the
    held object's bottom; ``positions`` may hold ``held`` (it is no obstacle). A grasp's
    region is a small box around ``target`` where it is; ``axis`` is the direction the
    fingers must close along (:func:`grip_axis`, the controller's yaw term); until the
    hand is over the object and turned to it (``aligned`` False) the grasp stays at the
    travel height. The lift that ends a GRASP or a PLACE goes straight up, in the same
    small box around ``target``: the fingers slide along the object's sides.
    """
    skip = {target} if target else set()
    keep_out = keep_out_planes(scene, params)
    cylinders = obstacle_cylinders(scene, positions, skip, held, offset, params)
    over_target = phase.height == "grasp" or (phase.height == "travel" and target is not None and ee != INTER)
    if not over_target:
        height = phase_height(scene, phase, target, offset, params)
        return location_goal(scene, ee, height, positions, held=held, offset=offset, skip=skip, params=params)
    if phase.height == "grasp":
        height = grasp_height(scene, target, params) if aligned else scene.table.top + params.travel
    else:
        height, axis = scene.table.top + params.travel, None
    x, y, _ = positions[target]
    region = Region((x, y, scene.table.top), (GRASP_BOX, GRASP_BOX, 0.05), f"{target}@{ee}")
    return Goal(region, height, keep_out, cylinders, grip_axis=axis)
