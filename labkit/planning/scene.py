"""The scene: objects O, locations 𝓛 with their labels Γ, and the workspace (paper §3.1, §4).

A scene file is TOML (read with :mod:`tomllib`), SI units throughout (m, kg, rad)::

    name = "assistive"
    [table]      centre = [x, y, z], size = [sx, sy, sz], rgba = [r, g, b, a]
    [[walls]]    name, centre, size, rgba              (boxes with thickness)
    [robot]      model, base = [x, y, z], yaw, reach, shoulder_height, gripper_opening
    [inter]      position = [x, y, z]                  (where loc_inter is, above the table)
    [person]     position = [x, y, z], yaw             (optional, for the picture)
    [[locations]] name, label, centre = [x, y], size = [sx, sy, sz], rgba
    [[objects]]  name, size = [sx, sy, sz], rgba, mass, at = "<location name>"
    [tasks]      <task name> = "<co-safe LTL formula over obj@label>"

A location's ``centre`` is given on the table top (its z is the table-top height); its
``size`` is the full size of the region box standing on the table (the controller's
keep-in box). Sizes are full edge lengths; :attr:`Location.half_size` is half of it.
The table top is ``table.centre[2] + table.size[2] / 2``.

Loading checks every field and raises :class:`~labkit.errors.SceneError` naming it
(``locations[2].centre``, ``objects.meat.at``, ``tasks.task1``, ...) and the number at
fault in plain units: a malformed file, a missing or mistyped field, an unknown robot
model, duplicate names, two objects in one location, an object in no location, a region
off the table or out of the arm's reach (every corner of its top face within ``reach``
of the shoulder, and its centre reachable with the gripper pointing down at every
working height, :data:`WORK_HEIGHTS`, by the kinematics the controller uses:
:func:`labkit.robot.reach.reach_down`), a region lower than an object, ``inter`` too
low above the table (:data:`INTER_CLEARANCE`) or not reachable with the gripper down,
overlapping regions, an object that does not fit its region, the gripper opening or the
open hand (:data:`~labkit.robot.shapes.OPEN_HAND_WIDTH`), and a task
formula naming an unknown object or label (with the closest known name suggested).

Examples
--------
>>> scene = load_scene()
>>> scene.object_names
('meat', 'salad', 'book', 'pen')
>>> scene.labels
('book', 'cool', 'heat', 'pen', 'pers', 'prep', 'wait')
>>> scene.label_of("pers-2"), scene.initial["book"]
('pers', 'pers-1')
>>> sorted(scene.exclusive_groups()[0])[:2]
['meat@book', 'meat@cool']
"""
from __future__ import annotations

import difflib
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

from labkit.errors import LabkitError, SceneError
from labkit.ltl import check_cosafe, parse
from labkit.resources import scene_file
from labkit.robot.shapes import OPEN_HAND_WIDTH

INTER = "inter"
"""Name of the intermediate location loc_inter (§3.2): the gripper, and what it holds."""

DEFAULT_SCENE = scene_file("assistive")
"""The paper's assistive scene (§4, Figure 5), shipped as package data."""

MODELS = ("j2n6s300",)
"""The robot models labkit has the kinematics of: the Kinova JACO2 6-DOF."""

WORK_HEIGHTS = (0.04, 0.20)
"""Heights above the table top (m) the end effector works at over a region: grasping and
placing (from about 4 cm) and travelling (20 cm); each region's centre must be reachable
with the gripper down at both."""

INTER_CLEARANCE = 0.10
"""How far (m) ``inter`` must be above the top of the tallest object standing on the table:
the hand carries objects there."""


@dataclass(frozen=True)
class Box:
    """An axis-aligned box: ``centre`` (3,), full ``size`` (3,) in m, colour ``rgba``."""

    name: str
    centre: tuple
    size: tuple
    rgba: tuple

    @property
    def half_size(self) -> tuple:
        """Half sizes (m)."""
        return tuple(s / 2 for s in self.size)

    @property
    def top(self) -> float:
        """Height of the top face (m)."""
        return self.centre[2] + self.size[2] / 2


@dataclass(frozen=True)
class Location:
    """A region of interest: ``name``, ``label`` ∈ Γ, ``centre`` (3,) on the table top,
    full ``size`` (3,) of the region box standing on the table, ``rgba``."""

    name: str
    label: str
    centre: tuple
    size: tuple
    rgba: tuple

    @property
    def half_size(self) -> tuple:
        """Half sizes (m) of the region box."""
        return tuple(s / 2 for s in self.size)

    def box(self) -> tuple:
        """``(lo, hi)`` corners (3-tuples, m) of the region box (bottom on the table top)."""
        (x, y, z), (hx, hy, _) = self.centre, self.half_size
        return (x - hx, y - hy, z), (x + hx, y + hy, z + self.size[2])


@dataclass(frozen=True)
class SceneObject:
    """A cuboid object: ``name``, full ``size`` (3,) in m, ``rgba``, ``mass`` in kg."""

    name: str
    size: tuple
    rgba: tuple
    mass: float


@dataclass(frozen=True)
class Robot:
    """The arm's base pose and reach: ``base`` (3,) on the table, ``yaw`` (rad) about +z."""

    model: str
    base: tuple
    yaw: float
    reach: float
    shoulder_height: float
    gripper_opening: float

    @property
    def shoulder(self) -> tuple:
        """Position (3,) of the shoulder (joint 2 axis), ``shoulder_height`` above the base."""
        x, y, z = self.base
        return (x, y, z + self.shoulder_height)

    def pose(self):
        """World pose (4x4 numpy array) of the base: ``base``, turned by ``yaw`` about +z."""
        import numpy as np

        c, s = math.cos(self.yaw), math.sin(self.yaw)
        T = np.eye(4)
        T[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
        T[:3, 3] = self.base
        return T


@dataclass(frozen=True)
class Scene:
    """An immutable scene: workspace geometry, objects, locations, initial arrangement, tasks.

    ``objects`` and ``locations`` keep the file's order (the abstraction's object order);
    ``initial`` maps object → location name; ``tasks`` maps task name → formula text
    (both are read-only views, :class:`types.MappingProxyType`).
    """

    name: str
    table: Box
    walls: tuple
    robot: Robot
    inter: tuple
    objects: tuple
    locations: tuple
    initial: object
    tasks: object
    person: tuple | None = None
    person_yaw: float = 0.0
    path: str | None = None

    # ------------------------------------------------------------------ accessors
    @property
    def object_names(self) -> tuple:
        """Object names, in the file's order."""
        return tuple(o.name for o in self.objects)

    @property
    def location_names(self) -> tuple:
        """Location names, in the file's order (``inter`` excluded)."""
        return tuple(loc.name for loc in self.locations)

    @property
    def labels(self) -> tuple:
        """The label set Γ, sorted."""
        return tuple(sorted({loc.label for loc in self.locations}))

    @property
    def label_map(self) -> dict:
        """Location name → label (the function 𝓛: 𝓛 → Γ of §3.2)."""
        return {loc.name: loc.label for loc in self.locations}

    def label_of(self, location: str) -> str | None:
        """The label of a location; ``None`` for ``inter`` (it has no label)."""
        if location == INTER:
            return None
        return self.location(location).label

    def location(self, name: str) -> Location:
        """The location called ``name`` (raises :class:`SceneError` with a suggestion)."""
        for loc in self.locations:
            if loc.name == name:
                return loc
        raise SceneError(f"unknown location {name!r}{_suggest(name, self.location_names)}")

    def object(self, name: str) -> SceneObject:
        """The object called ``name`` (raises :class:`SceneError` with a suggestion)."""
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise SceneError(f"unknown object {name!r}{_suggest(name, self.object_names)}")

    def position(self, location: str) -> tuple:
        """End-effector reference point (3,) of a location: its centre, or ``inter``'s position."""
        return self.inter if location == INTER else self.location(location).centre

    @property
    def arrangement0(self) -> tuple:
        """Initial arrangement as a tuple of location names in object order (o_𝓛 of v0)."""
        return tuple(self.initial[o] for o in self.object_names)

    def propositions(self) -> tuple:
        """Every proposition ``obj@label`` of the scene (O × Γ), sorted."""
        return tuple(f"{o}@{lab}" for o in sorted(self.object_names) for lab in self.labels)

    def exclusive_groups(self) -> tuple:
        """Per object (file order), the frozenset of its propositions ``obj@label`` over Γ:
        at most one of each group is true in any physical letter (an object is in one place)."""
        return tuple(frozenset(f"{o}@{lab}" for lab in self.labels) for o in self.object_names)

    def check_propositions(self, aps, where: str = "formula") -> None:
        """Raise :class:`SceneError` unless every name in ``aps`` is ``obj@label`` of this scene."""
        for ap in sorted(aps):
            obj, sep, lab = ap.partition("@")
            if not sep:
                tasks = ", ".join(self.tasks) or "none"
                raise SceneError(f"{where}: {ap!r} is neither a task of this scene (tasks: {tasks}) "
                                 f"nor a proposition object@label"
                                 f"{_suggest(ap, tuple(self.tasks) + self.propositions())}")
            if obj not in self.object_names:
                raise SceneError(f"{where}: unknown object {obj!r} in {ap!r}"
                                 f"{_suggest(obj, self.object_names)}")
            if lab not in self.labels:
                raise SceneError(f"{where}: unknown label {lab!r} in {ap!r}"
                                 f"{_suggest(lab, self.labels)}")

    def resolve_task(self, name_or_formula: str):
        """A task name of this scene, or a formula text, as a checked ``labkit.ltl.Formula``.

        Raises
        ------
        SceneError
            a proposition names an unknown object or label (closest name suggested).
        LTLSyntaxError, NotCoSafeError
            the text does not parse.
        """
        text = self.tasks.get(name_or_formula, name_or_formula)
        where = f"tasks.{name_or_formula}" if name_or_formula in self.tasks else "formula"
        formula = parse(text)
        self.check_propositions(formula.aps, where)
        return formula

    def locate(self, position, margin: float = 0.0) -> str | None:
        """The location whose region box holds ``position`` (lateral faces shrunk by ``margin``,
        from 1 cm below the table top to the box's top), or ``None``.

        >>> scene = load_scene()
        >>> scene.locate((*scene.location("heat").centre[:2], scene.table.top + 0.05))
        'heat'
        >>> scene.locate((0.0, 0.0, 2.0)) is None
        True
        """
        x, y, z = position
        for loc in self.locations:
            lo, hi = loc.box()
            if lo[0] + margin <= x <= hi[0] - margin and lo[1] + margin <= y <= hi[1] - margin \
                    and lo[2] - 0.01 <= z <= hi[2]:
                return loc.name
        return None

    def with_arrangement(self, initial: dict) -> "Scene":
        """A copy with another initial arrangement (object → location), checked."""
        _check_arrangement(initial, self.object_names, self.location_names, "initial")
        return Scene(**{**self.__dict__, "initial": MappingProxyType(dict(initial))})


# ---------------------------------------------------------------------- loading
def _suggest(name: str, known) -> str:
    close = difflib.get_close_matches(str(name), [str(k) for k in known], n=1, cutoff=0.5)
    return f" (did you mean {close[0]!r}?)" if close else f"; known: {', '.join(map(str, known))}"


def _get(table: dict, key: str, kind, where: str, default=...):
    if key not in table:
        if default is not ...:
            return default
        raise SceneError(f"{where}.{key}: missing field")
    value = table[key]
    ok = isinstance(value, kind) and not (kind in (int, float, (int, float)) and isinstance(value, bool))
    if not ok:
        raise SceneError(f"{where}.{key}: expected {getattr(kind, '__name__', 'number')}, "
                         f"got {type(value).__name__} {value!r}")
    return value


def _vec(table: dict, key: str, n: int, where: str, positive=False, unit=False, default=...) -> tuple:
    value = _get(table, key, list, where, default)
    if value is None:
        return None
    if len(value) != n or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
        raise SceneError(f"{where}.{key}: expected {n} numbers, got {value!r}")
    vec = tuple(float(v) for v in value)
    if not all(math.isfinite(v) for v in vec):
        raise SceneError(f"{where}.{key}: not finite: {value!r}")
    if positive and min(vec) <= 0:
        raise SceneError(f"{where}.{key}: sizes must be positive, got {value!r}")
    if unit and not all(0.0 <= v <= 1.0 for v in vec):
        raise SceneError(f"{where}.{key}: colour components must lie in [0, 1], got {value!r}")
    return vec


def _num(table: dict, key: str, where: str, positive=False, default=...) -> float:
    value = float(_get(table, key, (int, float), where, default))
    if positive and value <= 0:
        raise SceneError(f"{where}.{key}: must be positive, got {value}")
    return value


def _name(table: dict, where: str, seen: set) -> str:
    name = _get(table, "name", str, where)
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_\-]*", name):
        raise SceneError(f"{where}.name: {name!r} is not a name (letters, digits, _ and -)")
    if name in seen:
        raise SceneError(f"{where}.name: duplicate name {name!r}")
    seen.add(name)
    return name


def _box(table: dict, where: str) -> Box:
    return Box(table.get("name", where), _vec(table, "centre", 3, where),
               _vec(table, "size", 3, where, positive=True),
               _vec(table, "rgba", 4, where, unit=True, default=[0.7, 0.7, 0.7, 1.0]))


def _list(data: dict, key: str) -> list:
    items = _get(data, key, list, "scene")
    if not items or not all(isinstance(t, dict) for t in items):
        raise SceneError(f"{key}: expected a non-empty array of tables ([[{key}]])")
    return items


def _check_arrangement(initial: dict, objects, locations, where: str) -> None:
    for obj in objects:
        if obj not in initial:
            raise SceneError(f"{where}.{obj}: object {obj!r} is in no location")
    used = {}
    for obj, loc in initial.items():
        if obj not in objects:
            raise SceneError(f"{where}.{obj}: unknown object{_suggest(obj, objects)}")
        if loc not in locations:
            raise SceneError(f"{where}.{obj}: unknown location {loc!r}{_suggest(loc, locations)}")
        if loc in used:
            raise SceneError(f"{where}.{obj}: location {loc!r} already holds {used[loc]!r} "
                             "(one object per location)")
        used[loc] = obj


def parse_scene(text: str, path: str | None = None) -> Scene:
    """A :class:`Scene` from the text of a scene file (see the module docstring)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{path or 'scene'}: malformed TOML: {exc}") from None

    name = _get(data, "name", str, "scene", default="scene")
    table = _box(_get(data, "table", dict, "scene"), "table")
    walls = tuple(_box(w, f"walls[{i}]") for i, w in enumerate(_get(data, "walls", list, "scene", default=[])))
    r = _get(data, "robot", dict, "scene")
    robot = Robot(_get(r, "model", str, "robot", default="j2n6s300"), _vec(r, "base", 3, "robot"),
                  _num(r, "yaw", "robot", default=0.0), _num(r, "reach", "robot", positive=True),
                  _num(r, "shoulder_height", "robot", positive=True),
                  _num(r, "gripper_opening", "robot", positive=True))
    inter = _vec(_get(data, "inter", dict, "scene"), "position", 3, "inter")
    person = data.get("person")
    person_pos = _vec(person, "position", 3, "person") if person is not None else None
    person_yaw = _num(person, "yaw", "person", default=0.0) if person is not None else 0.0

    top = table.top
    seen: set = {INTER}
    locations = []
    for i, t in enumerate(_list(data, "locations")):
        where = f"locations[{i}]"
        if t.get("name") == INTER:
            raise SceneError(f"{where}.name: {INTER!r} is reserved for the intermediate location")
        loc_name = _name(t, where, seen)
        where = f"locations.{loc_name}"
        label = _get(t, "label", str, where)
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", label):
            raise SceneError(f"{where}.label: {label!r} is not an identifier")
        cx, cy = _vec(t, "centre", 2, where)
        locations.append(Location(loc_name, label, (cx, cy, top), _vec(t, "size", 3, where, positive=True),
                                  _vec(t, "rgba", 4, where, unit=True, default=[0.5, 0.5, 0.5, 0.5])))
    seen = set()
    objects, initial = [], {}
    for i, t in enumerate(_list(data, "objects")):
        obj_name = _name(t, f"objects[{i}]", seen)
        where = f"objects.{obj_name}"
        objects.append(SceneObject(obj_name, _vec(t, "size", 3, where, positive=True),
                                   _vec(t, "rgba", 4, where, unit=True, default=[0.8, 0.8, 0.8, 1.0]),
                                   _num(t, "mass", where, positive=True, default=0.1)))
        if "at" not in t:
            raise SceneError(f"{where}.at: missing field (object {obj_name!r} is in no location)")
        initial[obj_name] = _get(t, "at", str, where)
    tasks = _get(data, "tasks", dict, "scene", default={})
    for key, value in tasks.items():
        if not isinstance(value, str):
            raise SceneError(f"tasks.{key}: expected a formula string, got {type(value).__name__}")

    scene = Scene(name, table, walls, robot, inter, tuple(objects), tuple(locations),
                  MappingProxyType(initial), MappingProxyType(dict(tasks)), person_pos, person_yaw,
                  None if path is None else str(path))
    _validate(scene)
    return scene


def _xyz(point) -> str:
    """A point in plain units, e.g. ``(0.000, -0.020, 1.050) m``."""
    return "(" + ", ".join(f"{float(v):.3f}" for v in point) + ") m"


def _validate(scene: Scene) -> None:
    """Geometric and logical checks of a parsed scene (see the module docstring)."""
    from labkit.robot.reach import jaco_reaches_down

    objects, names = scene.object_names, scene.location_names
    _check_arrangement({o: scene.initial[o] for o in objects}, objects, names, "objects")
    if scene.robot.model not in MODELS:
        raise SceneError(f"robot.model: unknown model {scene.robot.model!r}; labkit has the kinematics of "
                         f"{', '.join(MODELS)}")
    (tx, ty, _), (thx, thy, _) = scene.table.centre, scene.table.half_size
    shoulder = scene.robot.shoulder
    reach = scene.robot.reach
    base = scene.robot.pose()
    top = scene.table.top

    def far(point) -> float:
        return math.dist(point, shoulder)

    if far(scene.inter) > reach:
        raise SceneError(f"inter.position: {_xyz(scene.inter)} is {far(scene.inter):.3f} m from the shoulder, "
                         f"beyond the reach {reach:g} m")
    tallest = max(obj.size[2] for obj in scene.objects)
    if scene.inter[2] < top + tallest + INTER_CLEARANCE:
        below = "below" if scene.inter[2] < top else "above"
        raise SceneError(f"inter.position: {_xyz(scene.inter)} is {abs(scene.inter[2] - top):.3f} m {below} the "
                         f"table top at {top:.3f} m; the hand carries objects there, so it must be at least "
                         f"{tallest + INTER_CLEARANCE:.3f} m above it (the tallest object, {tallest:.3f} m, "
                         f"+ {INTER_CLEARANCE:g} m)")
    if not jaco_reaches_down(base, scene.inter):
        raise SceneError(f"inter.position: {_xyz(scene.inter)} is not reachable with the gripper pointing down "
                         f"({far(scene.inter):.3f} m from the shoulder)")
    for loc in scene.locations:
        where = f"locations.{loc.name}"
        (x0, y0, z), (x1, y1, _) = loc.box()
        if x0 < tx - thx or x1 > tx + thx or y0 < ty - thy or y1 > ty + thy:
            raise SceneError(f"{where}.centre: region {loc.name!r} is not on the table")
        corners = [(x, y, z) for x in (x0, x1) for y in (y0, y1)]
        worst = max(far(c) for c in corners)
        if worst > reach:
            raise SceneError(f"{where}.centre: region {loc.name!r} is out of reach ({worst:.3f} m "
                             f"from the shoulder, reach {reach:g} m)")
        for height in WORK_HEIGHTS:
            point = (loc.centre[0], loc.centre[1], top + height)
            if not jaco_reaches_down(base, point):
                raise SceneError(f"{where}.centre: region {loc.name!r} is out of reach with the gripper pointing "
                                 f"down: its centre {height:.2f} m above the table, {_xyz(point)}, is "
                                 f"{far(point):.3f} m from the shoulder")
        low = [obj for obj in scene.objects if obj.size[2] > loc.size[2]]
        if low:
            raise SceneError(f"{where}.size: region {loc.name!r} is {loc.size[2]:.3f} m high, lower than "
                             f"{low[0].name!r} ({low[0].size[2]:.3f} m): an object set down there would not be in it")
    for i, a in enumerate(scene.locations):
        (ax0, ay0, _), (ax1, ay1, _) = a.box()
        for b in scene.locations[i + 1:]:
            (bx0, by0, _), (bx1, by1, _) = b.box()
            if ax0 < bx1 and bx0 < ax1 and ay0 < by1 and by0 < ay1:
                raise SceneError(f"locations.{b.name}.centre: region {b.name!r} overlaps {a.name!r}")
    for obj in scene.objects:
        where = f"objects.{obj.name}.size"
        if min(obj.size[:2]) > scene.robot.gripper_opening:
            raise SceneError(f"{where}: {obj.name!r} is wider than the gripper opening "
                             f"{scene.robot.gripper_opening} m")
        if min(obj.size[:2]) > OPEN_HAND_WIDTH:
            raise SceneError(f"{where}: {obj.name!r} is {min(obj.size[:2]):.3f} m across its narrower side, "
                             f"wider than the open hand fits around ({OPEN_HAND_WIDTH:.3f} m)")
        for loc in scene.locations:  # any object may be placed in any region
            if max(obj.size[:2]) > max(loc.size[:2]) or min(obj.size[:2]) > min(loc.size[:2]):
                raise SceneError(f"{where}: {obj.name!r} does not fit region {loc.name!r}")

    for task, text in scene.tasks.items():
        try:
            formula = check_cosafe(parse(text))
        except SceneError:
            raise
        except LabkitError as exc:
            raise SceneError(f"tasks.{task}: {exc}") from None
        scene.check_propositions(formula.aps, f"tasks.{task}")


def load_scene(path=None) -> Scene:
    """Load and check a scene file; ``None`` → the paper's scene (:data:`DEFAULT_SCENE`).

    Raises
    ------
    SceneError
        the file is missing or malformed, or a field is missing, mistyped or invalid
        (the message names the field).
    """
    if isinstance(path, Scene):
        return path
    path = DEFAULT_SCENE if path is None else Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise SceneError(f"cannot read scene file {str(path)!r}: {exc.strerror}") from None
    return parse_scene(text, str(path))


def make_scene(n_objects: int, n_locations: int, labels=None, tasks=None, initial=None,
               name: str = "synthetic") -> Scene:
    """A synthetic scene for experiments: the paper's table and robot, ``n_locations``
    regions on an arc in front of the robot, ``n_objects`` cubes ``o0, o1, ...``.

    ``labels`` (one per location; default ``l0, l1, ...``, each location its own label),
    ``initial`` (object → location; default ``o_i`` in ``loc{i}``) and ``tasks``
    (name → formula) are optional. The result is checked like a scene file.

    >>> s = make_scene(2, 3, labels=["a", "a", "b"], tasks={"t": "E o0@b"})
    >>> s.location_names, s.labels, s.arrangement0
    (('loc0', 'loc1', 'loc2'), ('a', 'b'), ('loc0', 'loc1'))
    """
    if not 0 < n_objects <= n_locations:
        raise SceneError(f"need 0 < n_objects <= n_locations, got {n_objects} and {n_locations}")
    if not 1 <= n_locations <= 16:
        raise SceneError(f"make_scene places 1 to 16 regions, got {n_locations}")
    labels = list(labels) if labels is not None else [f"l{i}" for i in range(n_locations)]
    if len(labels) != n_locations:
        raise SceneError(f"labels: expected {n_locations} labels, got {len(labels)}")
    initial = dict(initial) if initial is not None else {f"o{i}": f"loc{i}" for i in range(n_objects)}
    radius = 0.56                 # axis-aligned squares on the arc: side <= chord / sqrt(2)
    side = min(0.12, 0.7 * 2 * radius * math.sin(math.pi / (2 * max(n_locations, 2))))
    lines = [f'name = "{name}"', "[table]", "centre = [0.0, 0.0, 0.375]", "size = [1.6, 1.0, 0.75]",
             "[robot]", "base = [0.0, 0.30, 0.75]", f"yaw = {-math.pi / 2}", "reach = 0.91",
             "shoulder_height = 0.2755", "gripper_opening = 0.085", "[inter]",
             "position = [0.0, -0.02, 1.05]"]
    for i in range(n_locations):
        angle = math.pi * (i + 0.5) / n_locations          # a half circle in front (-y)
        x, y = -radius * math.cos(angle), 0.30 - radius * math.sin(angle)
        lines += ["[[locations]]", f'name = "loc{i}"', f'label = "{labels[i]}"',
                  f"centre = [{x:.4f}, {y:.4f}]", f"size = [{side:.4f}, {side:.4f}, 0.25]"]
    for i in range(n_objects):
        lines += ["[[objects]]", f'name = "o{i}"', "size = [0.04, 0.04, 0.04]",
                  f'at = "{initial.get(f"o{i}", "")}"']
    lines.append("[tasks]")
    lines += [f'{key} = "{text}"' for key, text in (tasks or {}).items()]
    return parse_scene("\n".join(lines))
