"""The hidden-check API: what ``tests/checks/*.py`` declare and how the grader reads it.

A check module covers one notebook. It sets ``NOTEBOOK = "01_ltl_semantics.ipynb"`` and
defines one :func:`exercise` per exercise cell of that notebook: a generator of
:class:`Case` objects (the paper's examples, edge cases, randomised inputs drawn from
the ``rng`` it is given, seeded from the exercise id so every run sends the same cases).

Each case names the student's function (or top-level variable) and its arguments. The
grader computes the expected value **in its own process** with labkit's reference
(``reference=`` maps each graded name to ``"module:qualname"``) or takes the case's
``expect=``; the sandbox only ever receives the arguments. The grader then compares
what the student's function returned with ``compare(got, expected)``, a function that
returns ``None`` when they agree and otherwise a message that describes ``got``
without revealing ``expected``.

Example check module (``tests/checks/nb05_vfi_geometry.py`` has the real one)::

    import numpy as np
    from labkit.grading.checks import case, close, exercise

    NOTEBOOK = "05_vfi_geometry.ipynb"

    @exercise("05-plane-distance", points=2,
              reference={"plane_distance_jacobian": "labkit.control.distances:point_plane_distance"})
    def plane(rng):
        yield case("a point on the table plane", "plane_distance_jacobian",
                   [0.3, -0.2, 0.75], np.eye(3), [0.0, 0.0, 1.0], 0.75, compare=close(1e-9))
        for i in range(5):
            n = rng.normal(size=3)
            yield case(f"random #{i}", "plane_distance_jacobian", rng.normal(size=3),
                       rng.normal(size=(3, 6)), n / np.linalg.norm(n), float(rng.normal()),
                       compare=close(1e-9))

Besides :func:`case` there are :func:`each` (one case over many inputs, e.g. every node
of a small graph), :func:`raises` (the call must raise) and :func:`value` (a top-level
variable). An exercise that takes a callable gets a :class:`labkit.grading.wire.Table`.
When labkit's reference has another signature than the exercise, compute ``expect=``
with it in the check module. A comparer may also receive, as ``expected``, whatever the
check needs (e.g. the problem data of a QP, to judge feasibility and optimality).

The references named in ``reference=`` (and ``forbid=``) are replaced by tripwires in
the sandbox while the student's cell and calls run, and the cell's source is scanned
for imports of them: a graded function that merely calls labkit's reference earns no
points for its exercise.
"""
from __future__ import annotations

import ast
import dataclasses
import hashlib
import importlib
import importlib.util
import math
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from labkit.errors import GradingError

REFERENCE = type("Reference", (), {"__repr__": lambda self: "REFERENCE"})()
"""``expect=REFERENCE`` (the default): the expected value is the reference's return value."""


# --------------------------------------------------------------------------- comparing
def describe(value, limit: int = 120) -> str:
    """A short text for a value in feedback: type and a truncated repr."""
    try:
        import numpy as np

        if isinstance(value, np.ndarray):
            text = np.array2string(value, precision=4, threshold=12, max_line_width=limit)
            return f"array of shape {value.shape}: {text}"[:limit]
    except ImportError:  # pragma: no cover - numpy is a dependency
        pass
    text = _repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _repr(value, depth: int = 0) -> str:
    """``repr`` with sets in sorted order, so that feedback does not depend on hashing."""
    if depth > 20:
        return "..."
    d = depth + 1
    if isinstance(value, (set, frozenset)):
        inner = ", ".join(sorted(_repr(v, d) for v in value))
        if isinstance(value, frozenset):
            return f"frozenset({{{inner}}})" if value else "frozenset()"
        return f"{{{inner}}}" if value else "set()"
    if isinstance(value, list):
        return "[" + ", ".join(_repr(v, d) for v in value) + "]"
    if isinstance(value, tuple) and type(value) is tuple:
        return "(" + ", ".join(_repr(v, d) for v in value) + ("," if len(value) == 1 else "") + ")"
    if isinstance(value, dict) and type(value) is dict:
        return "{" + ", ".join(f"{_repr(k, d)}: {_repr(v, d)}" for k, v in value.items()) + "}"
    return repr(value)


def _is_seq(x) -> bool:
    return isinstance(x, (list, tuple))


def _diff(got, expected, close_to, path: str = "") -> str | None:
    """Where ``got`` differs from ``expected`` (None if nowhere); never shows ``expected``."""
    import numpy as np

    at = f" at {path}" if path else ""
    if isinstance(expected, bool) or isinstance(expected, np.bool_):
        if not isinstance(got, (bool, np.bool_)):
            return f"returned {describe(got)}{at}, which is not a bool"
        return None if bool(got) == bool(expected) else f"returned {got!r}{at}, which is wrong"
    if isinstance(expected, np.ndarray) or (close_to and isinstance(expected, (int, float)) and not isinstance(expected, bool)):
        try:
            g = np.asarray(got, dtype=float)
            e = np.asarray(expected, dtype=float)
        except (TypeError, ValueError):
            return f"returned {describe(got)}{at}, which is not numeric"
        if g.shape != e.shape:
            return f"returned shape {g.shape}{at}, expected shape {e.shape}"
        ok = np.allclose(g, e, rtol=close_to[1], atol=close_to[0], equal_nan=True) if close_to \
            else np.array_equal(g, e, equal_nan=True)
        if ok:
            return None
        if g.ndim == 0:
            return f"returned {describe(got)}{at}, which is wrong"
        bad = int(np.sum(~np.isclose(g, e, rtol=close_to[1], atol=close_to[0], equal_nan=True))) \
            if close_to else int(np.sum(g != e))
        return f"returned {describe(got)}{at}: {bad} of {e.size} entries are wrong"
    if isinstance(expected, (set, frozenset)):
        if not isinstance(got, (set, frozenset)):
            return f"returned a {type(got).__name__}{at}, expected a set"
        return None if set(got) == set(expected) else f"returned {describe(got)}{at}, which is not the right set"
    if isinstance(expected, dict):
        if not isinstance(got, dict):
            return f"returned a {type(got).__name__}{at}, expected a dict"
        if set(got) != set(expected):
            missing, extra = len(set(expected) - set(got)), sorted(map(_repr, set(got) - set(expected)))[:3]
            return (f"returned a dict{at} with wrong keys ({missing} missing"
                    + (f"; unexpected {', '.join(extra)}" if extra else "") + ")")
        for k in expected:
            msg = _diff(got[k], expected[k], close_to, f"{path}[{k!r}]")
            if msg:
                return msg
        return None
    if _is_seq(expected):
        if not _is_seq(got) and not isinstance(got, np.ndarray):
            return f"returned a {type(got).__name__}{at}, expected a {type(expected).__name__}"
        if len(got) != len(expected):
            return f"returned {len(got)} items{at}, expected {len(expected)}"
        for i, (g, e) in enumerate(zip(got, expected)):
            msg = _diff(g, e, close_to, f"{path}[{i}]")
            if msg:
                return msg
        return None
    if isinstance(expected, float) and isinstance(got, (int, float)) and not isinstance(got, bool):
        return None if (got == expected or (math.isnan(got) and math.isnan(expected))) \
            else f"returned {got!r}{at}, which is wrong"
    try:
        same = bool(got == expected) and type(got) is type(expected) or (
            isinstance(got, (int, float)) and isinstance(expected, (int, float)) and got == expected)
    except Exception:  # a comparison that raises (e.g. an array against a scalar)
        same = False
    return None if same else f"returned {describe(got)}{at}, which is wrong"


def equal(got, expected) -> str | None:
    """Exact equality, element by element: lists and tuples alike, sets as sets, dict
    keys exactly, arrays entry by entry, a bool only by a bool.

    >>> equal([1, (2, 3)], [1, [2, 3]]) is None
    True
    >>> equal(1, True)
    'returned 1, which is not a bool'
    """
    return _diff(got, expected, None)


def close(atol: float = 1e-9, rtol: float = 1e-7) -> Callable:
    """A comparer like :func:`equal` whose numbers (and arrays) need only be close.

    >>> close(1e-6)([0.1 + 0.2, 1.0], [0.3, 1.0]) is None
    True
    """
    def compare(got, expected):
        return _diff(got, expected, (atol, rtol))
    compare.__name__ = f"close(atol={atol:g}, rtol={rtol:g})"
    return compare


def unordered(got, expected) -> str | None:
    """Equal as multisets: a list in any order (items compared with :func:`equal`).

    >>> unordered([3, 1, 2], (1, 2, 3)) is None
    True
    """
    if not _is_seq(got):
        return f"returned a {type(got).__name__}, expected a list"
    if len(got) != len(expected):
        return f"returned {len(got)} items, expected {len(expected)}"
    left = list(expected)
    for g in got:
        for i, e in enumerate(left):
            if equal(g, e) is None:
                del left[i]
                break
        else:
            return f"returned {describe(g)} among its items, which is wrong"
    return None


def _rows(got, n: int):
    """``got = (W, w)`` as float arrays (k, n) and (k,), or a message saying what it is instead."""
    import numpy as np

    try:
        W, w = np.asarray(got[0], dtype=float), np.asarray(got[1], dtype=float).reshape(-1)
        W = W.reshape(len(w), -1) if W.size else W.reshape(0, n)
    except (TypeError, ValueError, IndexError):
        return f"returned {describe(got)}, not a pair (W, w) of a (k, n) array and a (k,) array"
    if W.shape != (len(w), n) or not (np.isfinite(W).all() and np.isfinite(w).all()):
        return f"returned W of shape {W.shape} and w of shape {w.shape}, expected finite (k, {n}) and (k,)"
    return W, w


def _exceeds(rows, values, A, b, bounds, tol: float) -> bool:
    """Does some x with ``A x <= b`` within ``bounds`` give ``row x > value`` for one of ``rows``? (one LP each)"""
    import numpy as np
    from scipy.optimize import linprog

    for row, value in zip(rows, values):
        r = linprog(-np.asarray(row), A_ub=A if len(b) else None, b_ub=b if len(b) else None, bounds=bounds)
        if r.status == 0 and -r.fun > value + tol * (1.0 + np.abs(row).sum() + abs(value)):
            return True
    return False


def same_motions(got, expected, tol: float = 1e-7) -> str | None:
    """A comparer for designed constraint rows: ``got = (W, w)`` must allow, within the
    bounds, exactly the velocities that ``expected = (W_ref, w_ref, lower, upper)`` allows
    (``W x <= w``): no velocity the reference forbids, none it allows forbidden. Any
    equivalent rows pass (scaled, reordered, redundant). Each inclusion is one linear
    program per row (eq. 3 rows are half-spaces, their sets polytopes).

    >>> ref = ([[1.0, 0.0]], [0.5], [-1.0, -1.0], [1.0, 1.0])
    >>> same_motions(([[2.0, 0.0], [1.0, 0.0]], [1.0, 0.6]), ref) is None
    True
    >>> same_motions(([[1.0, 0.0]], [0.7]), ref)
    'allows a velocity that the constraint forbids'
    """
    import numpy as np

    W_ref, w_ref, lower, upper = (np.asarray(v, dtype=float) for v in expected)
    W_ref = W_ref.reshape(len(w_ref), -1)
    rows = _rows(got, W_ref.shape[1])
    if isinstance(rows, str):
        return rows
    W, w = rows
    bounds = list(zip(lower, upper))
    if _exceeds(W_ref, w_ref, W, w, bounds, tol):
        return "allows a velocity that the constraint forbids"
    if _exceeds(W, w, W_ref, w_ref, bounds, tol):
        return "forbids a velocity that the constraint allows"
    return None


def link_plane_motions(got, problem, samples: int = 41, tol: float = 1e-7) -> str | None:
    """A comparer for designed rows that keep a whole link of the planar arm off a plane
    (eq. 3 for every point of the link): ``problem = (q, link, normal, offset, d_safe, eta)``,
    the link the segment from frame ``link - 1`` to frame ``link`` of ``planar().frames(q)``.
    ``got = (W, w)`` must allow, within the velocity limits, exactly the joint velocities with
    which none of ``samples`` points spread evenly along the link approaches the plane faster
    than eq. (3) permits (:func:`same_motions`).

    At notebook 06's start, link 2 runs from z = 0.47 m to 0.76 m: a row that forbids nothing
    is right for the shelf at z = 0.34 m, and wrong for a plane at z = 0.6 m through the link.

    >>> from labkit.control.viz import PLANAR_Q0
    >>> nothing = ([[0.0, 0.0, 0.0]], [1.0])
    >>> link_plane_motions(nothing, (PLANAR_Q0, 2, (0.0, 0.0, 1.0), 0.34, 0.02, 2.0)) is None
    True
    >>> link_plane_motions(nothing, (PLANAR_Q0, 2, (0.0, 0.0, 1.0), 0.6, 0.02, 2.0))
    'allows a velocity that the constraint forbids'
    """
    import numpy as np

    from labkit.robot import planar

    q, link, normal, offset, d_safe, eta = problem
    arm, n = planar(), np.asarray(normal, dtype=float)
    frames = arm.frames(q)
    a, b = frames[link - 1][:3, 3], frames[link][:3, 3]
    points = a + np.linspace(0.0, 1.0, samples)[:, None] * (b - a)
    W = np.array([-n @ arm.jacobian(q, point=p, link=link)[:3] for p in points])
    return same_motions(got, (W, eta * (points @ n - offset - d_safe), -arm.qd_max, arm.qd_max), tol)


def respects_vfi(got, expected, tol: float = 1e-7) -> str | None:
    """A comparer for designed VFI rows of one distance: ``expected = (J_d, d_tilde, eta,
    lower, upper)``. Safe: every velocity ``got = (W, w)`` allows within the bounds has
    ``J_d x >= -eta d_tilde`` (eq. 3). Not blocking: where ``d_tilde >= 0``, every velocity
    with ``J_d x >= 0`` (not approaching) is allowed. Rows on another, smooth function of
    the distance (its square) pass as long as they are both.

    >>> vfi = ([1.0, 0.0], 0.1, 2.0, [-1.0, -1.0], [1.0, 1.0])   # d_dot = x_1 >= -0.2
    >>> respects_vfi(([[-1.0, 0.0]], [0.1]), vfi) is None            # d_dot >= -0.1: safe, not blocking
    True
    >>> respects_vfi(([[-1.0, 0.0]], [0.3]), vfi)
    'allows a velocity with which the distance shrinks faster than eq. (3) permits'
    """
    import numpy as np

    J_d, d_tilde, eta, lower, upper = expected
    J_d = np.asarray(J_d, dtype=float).reshape(-1)
    rows = _rows(got, len(J_d))
    if isinstance(rows, str):
        return rows
    W, w = rows
    bounds = list(zip(lower, upper))
    if _exceeds([-J_d], [eta * d_tilde], W, w, bounds, tol):
        return "allows a velocity with which the distance shrinks faster than eq. (3) permits"
    if d_tilde >= 0 and _exceeds(W, w, [-J_d], [0.0], bounds, tol):
        return "forbids a velocity that does not approach the obstacle, at a safe point"
    return None


def free_spot(got, expected, tol: float = 1e-9) -> str | None:
    """A comparer for a place spot in a region with other objects in it (§3.2 PLACE:
    the goal is a region, not a pose): ``expected = (region, footprint, others, margin,
    exists)`` with ``region = (cx, cy, hx, hy)``, ``footprint = (fx, fy)`` and each other
    object ``(x, y, ox, oy)`` (centres and half sizes, m). Where a spot ``exists``, ``got``
    is an ``(x, y)`` at which the footprint lies in the region and at least ``margin`` from
    every other object along x or y; where none exists, ``got`` is None.

    >>> problem = ((0.0, 0.0, 0.1, 0.1), (0.02, 0.02), [(0.0, 0.0, 0.03, 0.03)], 0.01, True)
    >>> free_spot((0.07, 0.0), problem) is None, free_spot((0.0, 0.0), problem)
    (True, '(0.0, 0.0) puts it 0.06 m too close to the object at (0.0, 0.0) (0.01 m apart needed)')
    """
    (cx, cy, hx, hy), (fx, fy), others, margin, exists = expected
    if got is None:
        return "is None, but the region has a free spot" if exists else None
    if not exists:
        return f"is {describe(got, 60)}, but no spot is free: the answer is None"
    try:
        x, y = (float(v) for v in got)
    except (TypeError, ValueError):
        return f"is {describe(got, 60)}, not an (x, y) pair or None"
    if not (abs(x - cx) <= hx - fx + tol and abs(y - cy) <= hy - fy + tol):
        return f"{describe(got, 60)} puts the object partly outside the region"
    for ox, oy, gx, gy in others:
        short = min(fx + gx + margin - abs(x - ox), fy + gy + margin - abs(y - oy))
        if short > tol:
            return (f"{describe(got, 60)} puts it {round(short, 6)} m too close to the object at "
                    f"({ox}, {oy}) ({margin} m apart needed)")
    return None


def _word(word) -> str:
    return "[" + ", ".join("{" + ", ".join(sorted(letter)) + "}" for letter in word) + "]"


def same_formula(aps=None, max_len: int = 4, cosafe: bool = False, nonempty: bool = False,
                 max_words: int = 200_000) -> Callable:
    """A comparer of LTL formulas (a ``Formula`` or its text) by meaning: they must agree
    on every finite word over ``aps`` (default: both formulas' propositions) up to
    ``max_len`` letters (fewer if that would be more than ``max_words`` words, so that a
    formula with many propositions cannot stall the grader); the feedback names the
    first word where they disagree. With ``cosafe=True`` the formula must also be in the
    syntactic co-safe fragment; with ``nonempty=True`` the empty word is not compared
    (e.g. for a progressed formula, whose contract speaks of nonempty words only).

    >>> same_formula()("F(a & F b)", "F(a & X F b)")
    'returned F(a & F b), which disagrees with the specification on the word [{a, b}]'
    >>> same_formula()("!(a | b)", "!a & !b") is None
    True
    """
    def compare(got, expected):
        from labkit.errors import LTLSyntaxError
        from labkit.ltl import Formula, holds, parse
        from labkit.ltl.samples import all_words

        if isinstance(got, str):
            try:
                got = parse(got)
            except LTLSyntaxError as exc:
                return f"returned {got!r}, which does not parse: {exc.reason} at position {exc.pos}"
        if not isinstance(got, Formula):
            return f"returned {describe(got)}, which is not a formula"
        expected = parse(expected) if isinstance(expected, str) else expected
        if cosafe:
            from labkit.ltl import is_cosafe

            if not is_cosafe(got):
                return f"returned {got}, which is not in the co-safe fragment"
        names = sorted(got.aps | expected.aps) if aps is None else sorted(aps)
        length = max_len
        while length > 1 and sum((2 ** len(names)) ** k for k in range(length + 1)) > max_words:
            length -= 1
        for word in all_words(names, length):
            if (word or not nonempty) and holds(got, word) != holds(expected, word):
                return f"returned {got}, which disagrees with the specification on the word {_word(word)}"
        return None
    compare.__name__ = f"same_formula(max_len={max_len})"
    return compare


def same_language(max_len: int = 5, aps=None) -> Callable:
    """A comparer of automata (anything with ``accepts(word)``) by the words they accept:
    every word over ``aps`` (default: the expected automaton's ``ap``) up to ``max_len``
    letters; the feedback names the first word where they disagree."""
    def compare(got, expected):
        from labkit.ltl.samples import all_words

        if not callable(getattr(got, "accepts", None)):
            return f"returned {describe(got)}, which is not an automaton"
        for word in all_words(aps if aps is not None else expected.ap, max_len):
            try:
                ok = bool(got.accepts(word))
            except Exception as exc:
                return f"returned an automaton that fails on the word {_word(word)} ({type(exc).__name__}: {exc})"
            if ok != bool(expected.accepts(word)):
                return (f"returned an automaton that {'accepts' if ok else 'rejects'} the word "
                        f"{_word(word)}, which is wrong")
        return None
    compare.__name__ = f"same_language(max_len={max_len})"
    return compare


# --------------------------------------------------------------------------- declaring
@dataclass(frozen=True)
class Case:
    """One hidden case: call ``fn(*args, **kwargs)`` (or read the variable ``var``) in
    the sandbox and compare the result with ``expect`` (default: the reference's)."""

    name: str
    fn: str | None = None
    var: str | None = None
    args: tuple = ()
    kwargs: dict = field(default_factory=dict)
    expect: Any = REFERENCE
    compare: Callable = equal
    weight: float = 1.0
    each: tuple | None = None
    raises: str | None = None

    @property
    def target(self) -> str:
        """The graded name: the function called or the variable read."""
        return self.fn if self.fn is not None else self.var


def case(name: str, fn: str, *args, expect=REFERENCE, compare=None, weight: float = 1.0,
         **kwargs) -> Case:
    """A case that calls the student's function ``fn`` with ``args``/``kwargs``."""
    return Case(name, fn=fn, args=tuple(args), kwargs=kwargs, expect=expect,
                compare=compare or equal, weight=weight)


def each(name: str, fn: str, inputs, expect=REFERENCE, compare=None, weight: float = 1.0) -> Case:
    """A case that calls ``fn(*args)`` for every ``args`` tuple of ``inputs`` (e.g. every
    node of a small graph) and passes if every result is right; ``expect`` (default: the
    reference on each input) is the list of expected results, ``compare`` compares one."""
    inputs = tuple(tuple(a) for a in inputs)
    return Case(name, fn=fn, each=inputs, expect=expect, compare=compare or equal, weight=weight)


def raises(name: str, fn: str, *args, error: type = ValueError, weight: float = 1.0, **kwargs) -> Case:
    """A case that passes if ``fn(*args, **kwargs)`` raises ``error`` (or a subclass)."""
    return Case(name, fn=fn, args=tuple(args), kwargs=kwargs, expect=None, weight=weight,
                raises=error.__name__)


def value(name: str, var: str, expect=REFERENCE, compare=None, weight: float = 1.0) -> Case:
    """A case that reads the student's top-level variable ``var`` (an exercise whose
    answer is a value); ``expect`` defaults to the value the reference names."""
    return Case(name, var=var, expect=expect, compare=compare or equal, weight=weight)


@dataclass(frozen=True)
class Exercise:
    """The hidden checks of one exercise cell (``id`` as in its cell metadata)."""

    id: str
    points: float
    cases: Callable
    reference: tuple = ()
    forbid: tuple = ()
    timeout: float | None = None
    notebook: str = ""
    module: str = ""

    @property
    def tripwires(self) -> tuple:
        """Every labkit ``module:qualname`` the student's code may not call (a reference
        outside labkit, e.g. ``builtins:sorted``, only computes expected values)."""
        specs = [spec for _, spec in self.reference] + list(self.forbid)
        return tuple(dict.fromkeys(s for s in specs if s.split(".")[0].split(":")[0] == "labkit"))


def exercise(id: str, points: float, reference=None, forbid=(), timeout: float | None = None):
    """Decorator: the generator ``fn(rng)`` of an exercise's cases becomes an :class:`Exercise`.

    Parameters
    ----------
    id : the exercise id of the notebook cell, ``"NN-slug"``.
    points : the exercise's points, shared by its cases in proportion to their weights.
    reference : ``{"student_name": "module:qualname"}`` (or one ``"module:qualname"``
        for an exercise with one name): labkit's reference for each graded name.
    forbid : further ``"module:qualname"`` the student's code may not call.
    timeout : seconds for this exercise (cell and every case), default the grader's.
    """
    if isinstance(reference, str):
        reference = {None: reference}
    refs = tuple((reference or {}).items())

    def wrap(fn) -> Exercise:
        return Exercise(id=id, points=float(points), cases=fn, reference=refs,
                        forbid=tuple(forbid), timeout=timeout, module=fn.__module__)
    return wrap


# --------------------------------------------------------------------------- loading
def resolve(spec: str):
    """The object named by ``"module:qualname"``."""
    module, _, qualname = spec.partition(":")
    obj = importlib.import_module(module)
    for part in qualname.split("."):
        obj = getattr(obj, part)
    return obj


@dataclass(frozen=True)
class Prepared:
    """An exercise ready to grade: its cases, what the sandbox is sent for each
    (``calls``, wire-encoded) and the expected values, computed once in the grader."""

    exercise: Exercise
    cases: tuple
    calls: tuple
    expected: tuple

    @property
    def max_points(self) -> float:
        return self.exercise.points


@dataclass(frozen=True)
class NotebookChecks:
    """The prepared exercises of one notebook, in declaration order."""

    notebook: str
    exercises: tuple
    path: Path


def seed(exercise_id: str) -> int:
    """The fixed seed of an exercise's random cases."""
    return zlib.crc32(exercise_id.encode())


def prepare(ex: Exercise) -> Prepared:
    """Draw the cases of ``ex`` and compute every expected value with its reference."""
    import numpy as np

    from labkit.grading import wire

    refs = {name: spec for name, spec in ex.reference}
    cases, calls, expected = [], [], []
    for c in ex.cases(np.random.default_rng(seed(ex.id))):
        if not isinstance(c, Case):
            raise GradingError(f"{ex.module}: exercise {ex.id} yielded {c!r}, not a Case")
        where = f"{ex.module}: exercise {ex.id}: case {c.name!r}"
        try:
            args, kwargs = wire.loads(wire.dumps(c.args), True), wire.loads(wire.dumps(c.kwargs), True)
        except (TypeError, ValueError) as exc:
            raise GradingError(f"{where}: arguments cannot be sent to the sandbox ({exc})") from None
        try:
            inputs = None if c.each is None else wire.loads(wire.dumps(c.each), True)
        except (TypeError, ValueError) as exc:
            raise GradingError(f"{where}: inputs cannot be sent to the sandbox ({exc})") from None
        if c.expect is REFERENCE:
            spec = refs.get(c.target, refs.get(None))
            if spec is None:
                raise GradingError(f"{where}: no expect= and no reference for {c.target!r}")
            try:
                ref = resolve(spec)
                if inputs is not None:
                    want = [ref(*a) for a in inputs]
                elif c.fn is not None:
                    want = ref(*args, **kwargs)
                else:
                    want = ref() if callable(ref) else ref
            except Exception as exc:
                raise GradingError(f"{where}: the reference {spec} raised {type(exc).__name__}: {exc}") from exc
        else:
            want = c.expect
        if inputs is not None and (not isinstance(want, (list, tuple)) or len(want) != len(inputs)):
            raise GradingError(f"{where}: expect= needs one expected value per input")
        cases.append(c)
        calls.append({"fn": c.fn, "var": c.var, "args": wire.encode(tuple(c.args)),
                      "kwargs": wire.encode(dict(c.kwargs)),
                      "each": None if c.each is None else wire.encode(c.each)})
        expected.append(want)
    if not cases:
        raise GradingError(f"{ex.module}: exercise {ex.id} has no cases")
    return Prepared(ex, tuple(cases), tuple(calls), tuple(expected))


def digest(directory: Path) -> str:
    """A hash of every check module's bytes (to notice a check edited during grading)."""
    h = hashlib.sha256()
    for path in sorted(Path(directory).glob("*.py")):
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


@dataclass(frozen=True)
class CheckModule:
    """One hidden-check module as declared: its file, the notebook it grades and its
    exercises (not prepared), in declaration order."""

    path: Path
    notebook: str
    exercises: tuple


def declared(directory: Path) -> list[CheckModule]:
    """Import every check module of ``directory`` (``*.py`` not starting with ``_``), in
    file-name order: the one loader of hidden checks (:func:`load` prepares them).

    Raises
    ------
    GradingError
        No check module, a module without ``NOTEBOOK``, or an exercise id declared twice.
    """
    directory = Path(directory)
    paths = sorted(p for p in directory.glob("*.py") if not p.name.startswith("_"))
    if not paths:
        raise GradingError(f"{directory}: no hidden-check modules (*.py)")
    tag = hashlib.sha1(str(directory.resolve()).encode()).hexdigest()[:8]
    modules, seen = [], {}
    for path in paths:
        spec = importlib.util.spec_from_file_location(f"labkit_checks_{tag}_{path.stem}", path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        notebook = getattr(module, "NOTEBOOK", None)
        if not isinstance(notebook, str):
            raise GradingError(f"{path}: a check module needs NOTEBOOK = '<file>.ipynb'")
        exercises = []
        for obj in list(vars(module).values()):
            if isinstance(obj, Exercise):
                if obj.id in seen:
                    raise GradingError(f"{path}: exercise {obj.id} already declared in {seen[obj.id]}")
                seen[obj.id] = path.name
                exercises.append(dataclasses.replace(obj, notebook=notebook, module=path.name))
        modules.append(CheckModule(path, notebook, tuple(exercises)))
    return modules


def load(directory: Path) -> list[NotebookChecks]:
    """Import every check module of ``directory`` (:func:`declared`) and prepare its
    exercises, sorted by notebook.

    Raises
    ------
    GradingError
        As :func:`declared`, or an exercise whose cases cannot be prepared.
    """
    suite = [NotebookChecks(m.notebook, tuple(prepare(ex) for ex in m.exercises), m.path)
             for m in declared(directory)]
    return sorted(suite, key=lambda nc: nc.notebook)


# --------------------------------------------------------------------------- scanning
def parse_cell(source: str):
    """The AST of a cell's source, or None if it does not parse (a syntax error, or
    source too deep or too large for the parser)."""
    try:
        return ast.parse(source)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return None


def labkit_imports(source: str) -> list[str]:
    """The labkit modules a cell's imports may name (``import labkit.a.b``; ``from
    labkit.a import b``: ``labkit.a`` and, if ``b`` is a submodule, ``labkit.a.b``).

    >>> labkit_imports("import numpy\\nfrom labkit.ltl import parse\\nimport labkit.robot.dh as d")
    ['labkit.ltl', 'labkit.ltl.parse', 'labkit.robot.dh']
    """
    tree = parse_cell(source)
    found = []
    for node in ast.walk(tree) if tree is not None else ():
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names if a.name.split(".")[0] == "labkit"]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").split(".")[0] == "labkit":
            found += [node.module] + [f"{node.module}.{a.name}" for a in node.names if a.name != "*"]
    return list(dict.fromkeys(found))


def reference_uses(source: str, tripwires) -> list[str]:
    """The tripwired references that a cell's source imports or names through a labkit
    module (``from labkit.x import ref``, ``labkit.x.ref``, ``alias.ref``).

    >>> reference_uses("from labkit.robot.dh import dh_transform as t", ["labkit.robot.dh:dh_transform"])
    ['labkit.robot.dh:dh_transform']
    >>> reference_uses("def dh_transform(a, d, al, th):\\n    return 0", ["labkit.robot.dh:dh_transform"])
    []
    """
    tree = parse_cell(source)
    if tree is None:
        return []
    names = {}
    for spec in tripwires:
        qualname = spec.partition(":")[2]
        if "." not in qualname:
            names.setdefault(qualname, spec)
    aliases, found = set(), []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] == "labkit":
                    aliases.add(a.asname or a.name.split(".")[0])
        elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "labkit":
            for a in node.names:
                if a.name in names:
                    found.append(names[a.name])
                elif a.name != "*":
                    aliases.add(a.asname or a.name)  # maybe a submodule
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and node.attr in names:
            root = node.value
            while isinstance(root, ast.Attribute):
                root = root.value
            if isinstance(root, ast.Name) and root.id in aliases:
                found.append(names[node.attr])
    return list(dict.fromkeys(found))
