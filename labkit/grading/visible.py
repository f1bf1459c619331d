"""Visible checks: what a student sees in the notebook while working on an exercise.

The convention is otter-grader's ``grader.check("q1")``: a check reports, never raises,
so Run All reaches the end of a notebook whose exercises are not done yet. A
visible-check cell (metadata ``{"labkit": {"check": "NN-slug"}}``) calls :func:`check`
with the exercise id, its cases and the notebook's namespace::

    from labkit.grading.visible import call, check, raises

    check("04-search", [
        call("shortest_path", "a", graph.get, is_d, expect=(["a", "b", "c", "d"], 3),
             label="shortest_path('a', graph, goal d)", why="the path through b and c, cost 3"),
        raises("solve_qp", *contradictory, error=ValueError, why="two rows no velocity satisfies"),
    ], globals())

Each case calls the student's function by name (or reads a top-level variable with
:func:`value`) and is reported on one line: ``✓`` with what came back, or ``✗`` with
what came back and, in words, what was expected (``why``; the comparers of
:mod:`labkit.grading.checks` describe the student's value, never the expected one).
An exercise whose function still raises ``NotImplementedError`` (or whose answer is
still ``None``) is reported as **not done yet**, in one line, and the notebook goes on
with labkit's reference. A name that is not defined, an error, a hang (each case has a
time limit) are reported on the case's line.

The grader runs each exercise cell alone (:mod:`labkit.grading.grade`), so the check
also looks at the cell that defined the graded names (IPython keeps every cell's
source) and warns when that cell uses a name it does not define itself.
"""
from __future__ import annotations

import signal
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable

from labkit.grading.checks import describe, equal

CASE_SECONDS = 10.0
"""Default time limit of one visible case (s); the grader's limit per exercise is 20 s."""

_MISSING = object()


@dataclass(frozen=True)
class VisibleCase:
    """One visible case: call ``fn(*args, **kwargs)`` (or read ``var``), then judge it."""

    label: str
    fn: str | None = None
    var: str | None = None
    args: tuple = ()
    kwargs: dict = field(default_factory=dict)
    expect: Any = None
    compare: Callable | None = None
    why: str = ""
    error: type | None = None
    seconds: float = CASE_SECONDS
    shown: Callable | None = None

    @property
    def target(self) -> str:
        return self.fn if self.fn is not None else self.var


def _label(fn: str, args, kwargs) -> str:
    parts = [describe(a, 40) for a in args] + [f"{k}={describe(v, 40)}" for k, v in kwargs.items()]
    return f"{fn}({', '.join(parts)})"


def call(fn: str, *args, expect=None, compare: Callable | None = None, why: str = "", label: str | None = None,
         shown: Callable | None = None, seconds: float = CASE_SECONDS, **kwargs) -> VisibleCase:
    """A case that calls the student's function ``fn`` (by name) and compares the result
    with ``expect`` by ``compare(got, expect)`` (default :func:`~labkit.grading.checks.equal`;
    any comparer of :mod:`labkit.grading.checks`, or a function returning ``None`` when
    right and otherwise a message about ``got``). ``why`` says in words what is expected;
    ``label`` is how the call is shown (default: the function and its arguments), ``shown``
    how a result is shown (default: its truncated repr)."""
    return VisibleCase(label or _label(fn, args, kwargs), fn=fn, args=tuple(args), kwargs=kwargs, expect=expect,
                       compare=compare, why=why, seconds=seconds, shown=shown)


def raises(fn: str, *args, error: type = ValueError, why: str = "", label: str | None = None,
           seconds: float = CASE_SECONDS, **kwargs) -> VisibleCase:
    """A case that passes when ``fn(*args, **kwargs)`` raises ``error`` (or a subclass)."""
    return VisibleCase(label or _label(fn, args, kwargs), fn=fn, args=tuple(args), kwargs=kwargs, error=error,
                       why=why or f"a {error.__name__}", seconds=seconds)


def value(var: str, expect=None, compare: Callable | None = None, why: str = "", label: str | None = None) -> VisibleCase:
    """A case that reads the student's top-level variable ``var`` and compares it (as :func:`call`)."""
    return VisibleCase(label or var, var=var, expect=expect, compare=compare, why=why)


def _formula(got):
    """``(Formula, None)`` for a formula answer given as text (or a Formula), else ``(None, message)``."""
    from labkit.errors import LabkitError
    from labkit.ltl import Formula, parse

    if isinstance(got, Formula):
        return got, None
    if not isinstance(got, str):
        return None, f"is {describe(got, 60)}, not a formula string"
    try:
        return parse(got), None
    except LabkitError as exc:
        return None, f"is {got!r}, which does not parse ({str(exc).splitlines()[0]})"


def cosafe_formula(got, aps=None) -> str | None:
    """A comparer: ``got`` is a formula string that parses, is co-safe and (when ``aps``,
    the expected value, is given) speaks of exactly those propositions.

    >>> cosafe_formula("F a", None), cosafe_formula("G a", None)
    (None, "is 'G a', which is not co-safe (a finite plan cannot satisfy it)")
    """
    from labkit.ltl import is_cosafe

    f, problem = _formula(got)
    if problem:
        return problem
    if not is_cosafe(f):
        return f"is {got!r}, which is not co-safe (a finite plan cannot satisfy it)"
    if aps is not None and set(f.aps) != set(aps):
        return f"is {got!r}, which speaks of {', '.join(sorted(f.aps)) or 'no proposition'}"
    return None


def on_word(word, truth: bool) -> Callable:
    """A comparer for a formula answer: it must hold (``truth=True``) or fail on the finite
    ``word`` (a list of letters, each a set of true propositions). The expected value of
    the case is not used.

    >>> on_word([{"a"}, {"b"}], True)("F(a & X b)", None) is None
    True
    >>> on_word([{"a", "b"}], False)("F(a & F b)", None)
    'is F(a & F b), which holds on the word [{a, b}]'
    """
    def compare(got, _expected=None):
        from labkit.ltl import holds

        f, problem = _formula(got)
        if problem:
            return problem
        if holds(f, [frozenset(a) for a in word]) == truth:
            return None
        shown = "[" + ", ".join("{" + ", ".join(sorted(a)) + "}" for a in word) + "]"
        return f"is {f}, which {'fails' if truth else 'holds'} on the word {shown}"
    return compare


@dataclass(frozen=True)
class Line:
    """The verdict on one case: ``ok``, the text shown, and whether it was not done yet."""

    ok: bool
    text: str
    todo: bool = False


@dataclass(frozen=True)
class Report:
    """What :func:`check` printed: the exercise, one :class:`Line` per case, any warnings.

    True when every case passed. In a notebook it shows nothing more (check printed it).
    """

    exercise: str
    lines: tuple
    warnings: tuple = ()

    @property
    def passed(self) -> bool:
        return bool(self.lines) and all(line.ok for line in self.lines)

    @property
    def done(self) -> bool:
        """False while the exercise is not done yet (every case hit an unsolved stub)."""
        return not (self.lines and all(line.todo for line in self.lines))

    def __bool__(self) -> bool:
        return self.passed

    def text(self) -> str:
        """The report as printed."""
        n, ok = len(self.lines), sum(line.ok for line in self.lines)
        if not self.done:
            head = [f"☐ {self.exercise}: not done yet — {self.lines[0].text}; write your code in the exercise "
                    f"cell above",
                    "  (the rest of the notebook runs on labkit's reference; come back to it)"]
            return "\n".join(head + [f"⚠ {w}" for w in self.warnings])
        out, seen = [], set()
        for line in self.lines:
            if line.todo and line.text in seen:
                continue  # one line per function (or answer) not done yet
            seen.add(line.text)
            out.append(f"☐ {line.text}: not done yet" if line.todo else f"{'✓' if line.ok else '✗'} {line.text}")
        summary = (f"✓ {self.exercise}: the visible case passes" if ok == n == 1 else
                   f"✓ {self.exercise}: all {n} visible cases pass" if ok == n else
                   f"✗ {self.exercise}: {ok} of {n} visible cases pass")
        tail = ["  (the grader runs this exercise cell alone, on more cases, some of them random)"] if ok == n else []
        return "\n".join(out + [summary] + tail + [f"⚠ {w}" for w in self.warnings])

    def __repr__(self) -> str:
        return f"<visible check {self.exercise}: {sum(line.ok for line in self.lines)}/{len(self.lines)} pass>"

    def _ipython_display_(self) -> None:
        """Nothing: :func:`check` has printed the report already."""


class _TimeUp(BaseException):
    """Raised in the student's code when a visible case runs out of time."""


def _timed(fn, seconds: float):
    """``fn()`` under a wall-clock limit (SIGALRM, in the main thread on POSIX; else none)."""
    if seconds <= 0 or not hasattr(signal, "setitimer") or threading.current_thread() is not threading.main_thread():
        return fn()

    def alarm(signum, frame):
        raise _TimeUp()

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        return fn()
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _shown(c: VisibleCase, got) -> str:
    """A returned value as the case shows it."""
    if c.shown is not None:
        try:
            return str(c.shown(got))
        except Exception:  # a value the instructor's function did not expect: fall back
            pass
    import numpy as np

    with np.printoptions(precision=4, suppress=True):
        return _one_line(describe(got, 400), 100)


def _one_line(text: str, limit: int = 160) -> str:
    """``text`` on one line (runs of white space as one space), cut to ``limit`` characters."""
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _error_text(exc: BaseException) -> str:
    return _one_line(f"{type(exc).__name__}: {exc}")


def _todo(target: str, what: str) -> Line:
    return Line(False, f"{target} {what}", todo=True)


def run_case(c: VisibleCase, namespace: dict) -> Line:
    """Judge one case against the student's names in ``namespace`` (never raises)."""
    target = namespace.get(c.target, _MISSING)
    if target is _MISSING:
        return Line(False, f"{c.label}: {c.target} is not defined — run the exercise cell above first")
    if c.var is not None:
        if target is None:
            return _todo(c.var, "is still None")
        got = target
    else:
        if not callable(target):
            return Line(False, f"{c.label}: {c.fn} is a {type(target).__name__}, not a function")
        t0 = time.perf_counter()
        try:
            got = _timed(lambda: target(*c.args, **c.kwargs), c.seconds)
        except NotImplementedError:
            return _todo(c.fn, "raises NotImplementedError")
        except _TimeUp:
            return Line(False, f"{c.label}: still running after {c.seconds:g} s (an endless loop?)")
        except (Exception, SystemExit) as exc:  # the student's error, reported on its line
            if c.error is not None and isinstance(exc, c.error):
                return Line(True, f"{c.label} raised {type(exc).__name__}, as it should")
            expected = f" — expected {c.why}" if c.why else ""
            return Line(False, f"{c.label} raised {_error_text(exc)}{expected}")
        if c.error is not None:
            return Line(False, f"{c.label} returned {describe(got, 80)} — expected it to raise {c.why}")
        if time.perf_counter() - t0 > c.seconds:  # where no alarm could stop it
            return Line(False, f"{c.label}: took {time.perf_counter() - t0:.0f} s (the limit is {c.seconds:g} s)")
    try:
        verdict = (c.compare or equal)(got, c.expect)
    except Exception as exc:  # a comparer meeting a value it did not expect
        verdict = f"returned {describe(got, 80)}, which cannot be checked ({_error_text(exc)})"
    if verdict is None:
        return Line(True, c.label if c.var is not None else f"{c.label} → {_shown(c, got)}")
    expected = f" — expected {c.why}" if c.why else ""
    return Line(False, f"{c.label}: {_one_line(verdict, 240)}{expected}")


def _cell_source(namespace: dict, names) -> str | None:
    """The source of the latest notebook cell that defines all of ``names`` at its top level
    (from IPython's input history ``In``), or None outside IPython."""
    import ast

    from labkit.grading.course import top_level_names

    history = namespace.get("In")
    if not isinstance(history, list):
        return None
    for source in reversed(history):
        try:
            tree = ast.parse(source)
        except (SyntaxError, ValueError, TypeError):
            continue
        if set(names) <= top_level_names(tree):
            return source
    return None


def alone_warnings(namespace: dict, names) -> list[str]:
    """Warnings about the exercise cell that defines ``names``: the names it uses but
    neither defines nor imports (the grader runs the cell alone, where they are undefined)."""
    from labkit.grading.course import free_names

    source = _cell_source(namespace, names)
    if source is None:
        return []
    try:
        free = sorted(n for n in free_names(source) if n not in ("In", "Out", "get_ipython", "display"))
    except SyntaxError:
        return []
    if not free:
        return []
    listed = ", ".join(free)
    return [f"your exercise cell uses {listed} without defining or importing it there. The grader runs "
            f"the exercise cell alone, where {'these are' if len(free) > 1 else 'it is'} undefined "
            f"(NameError): move {'them' if len(free) > 1 else 'it'} (or the import) into the exercise cell."]


def check(exercise: str, cases, namespace: dict) -> Report:
    """Run the visible ``cases`` of ``exercise`` against the student's names in
    ``namespace`` (pass ``globals()``), print one line per case and a summary, and
    return the :class:`Report`. Never raises.

    >>> def double(x):
    ...     return x + x
    >>> r = check("00-demo", [call("double", 2, expect=4), call("double", 0.5, expect=1.0)], {"double": double})
    ✓ double(2) → 4
    ✓ double(0.5) → 1.0
    ✓ 00-demo: all 2 visible cases pass
      (the grader runs this exercise cell alone, on more cases, some of them random)
    >>> def todo(x):
    ...     raise NotImplementedError()
    >>> r = check("00-demo", [call("todo", 2, expect=4)], {"todo": todo})
    ☐ 00-demo: not done yet — todo raises NotImplementedError; write your code in the exercise cell above
      (the rest of the notebook runs on labkit's reference; come back to it)
    """
    try:
        lines = tuple(run_case(c, namespace) for c in cases)
        names = sorted({c.target for c in cases})
        warnings = tuple(alone_warnings(namespace, names))
        report = Report(exercise, lines, warnings)
    except Exception as exc:  # a broken check cell must not stop the notebook either
        report = Report(exercise, (Line(False, f"the visible check itself failed: {_error_text(exc)}"),))
    print(report.text())
    return report
