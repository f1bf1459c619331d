"""The course checked as an instructor edits it: ``labkit course check``.

The ``.ipynb`` files in ``notebooks/`` are the course's source, edited in JupyterLab or by
hand and committed as nbformat writes them (one-space indent, sorted keys, no outputs),
so their diffs are line by line. After an edit, one command says whether the course
still holds together (:func:`check_course`):

- every notebook is a valid nbformat-4 notebook, written canonically, with no outputs and
  no execution counts;
- every exercise cell has well-formed metadata ``{"labkit": {"exercise": "NN-slug",
  "points": P, "names": [...]}}`` (``NN`` the notebook's number; each name defined by
  the cell), a solution block, and no exercise id is used twice in the course;
- every exercise cell is self-contained (it uses no name it does not define or import:
  the grader runs it alone), is followed by its visible-check cell ``{"labkit":
  {"check": "NN-slug"}}``, and no later cell but its check uses the student's names;
- every exercise has a heading ``### Exercise NN-slug (P points) — title`` in the markdown
  above its cell, with the points of its metadata, and the notebook says, at or before its
  first exercise, that the grader "runs each exercise cell alone";
- the notebook opens with a markdown cell whose first line is its title ``# NN · Title``;
- it opens and closes as every course notebook does (:func:`shape_problems`): right after
  the title, ``## What you will be able to do`` with 3-5 bullets, an ``**Assumes:**`` and a
  ``**Time:** about N min`` line; after its last code cell, ``## Summary``, ``## What you
  rebuilt from the paper`` (citing the paper by ``§``) and ``## Check your understanding``
  with 3-5 numbered questions, each answer folded in ``<details><summary>Answer</summary>``;
- every visible-check cell calls :func:`labkit.grading.visible.check` with its exercise id
  and never stops the notebook (no ``assert`` or ``raise`` at its top level), and a cell
  that calls ``check("NN-slug", ...)`` carries that check metadata;
- every exercise has hidden checks with the same points, every graded name is in the
  cell's ``names``, and no hidden check is left without its exercise;
- the released notebook (:func:`~labkit.grading.release.release_notebook`) is valid Python.
"""
from __future__ import annotations

import ast
import builtins
import json
import re
from dataclasses import dataclass
from pathlib import Path

from labkit.errors import GradingError
from labkit.grading.markers import has_solution
from labkit.grading.release import cell_source, exercise_of, notebook_text, release_notebook

_ID = re.compile(r"^(\d\d)-[a-z0-9]+(?:-[a-z0-9]+)*$")
_HEADING = re.compile(r"^#{2,4} Exercise (\S+) \((\d+(?:\.\d+)?) points?\) — \S", re.M)
RULE = "runs each exercise cell alone"
"""The words, in the markdown at or before a notebook's first exercise, that say how it is graded."""


@dataclass(frozen=True)
class Problem:
    """One thing wrong with the course: the ``notebook``, the 0-based ``cell`` (or None) and what."""

    notebook: str
    cell: int | None
    message: str

    def __str__(self) -> str:
        return f"{self.notebook}" + (f" cell {self.cell}" if self.cell is not None else "") + f": {self.message}"


def bound_names(tree) -> set:
    """Every name a piece of code binds (assignments, definitions, arguments, imports)."""
    bound = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and isinstance(node.ctx, (ast.Store, ast.Del)):
            bound.add(node.id)
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            bound.add(node.name)
        elif isinstance(node, ast.arg):
            bound.add(node.arg)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            bound |= {(a.asname or a.name).split(".")[0] for a in node.names}
        elif isinstance(node, ast.ExceptHandler) and node.name:
            bound.add(node.name)
    return bound


def top_level_names(tree) -> set:
    """The names a piece of code defines at its top level (functions, classes, assignments)."""
    defined = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            defined.add(node.name)
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            for t in node.targets if isinstance(node, ast.Assign) else [node.target]:
                if isinstance(t, ast.Name):
                    defined.add(t.id)
    return defined


_NAME_ERROR = re.compile(r"NameError: name '([A-Za-z_]\w*)' is not defined")


def defined_elsewhere(nb: dict, source: str, error: str) -> str | None:
    """Why an exercise cell failed with a ``NameError`` (in ``error``, the error's text) when
    another cell of the same notebook defines or imports that name: the words for the
    feedback, else None.

    >>> nb = {"cells": [{"cell_type": "code", "source": "def helper(x):\\n    return x"},
    ...                 {"cell_type": "code", "source": "def f(x):\\n    return helper(x)"}]}
    >>> print(defined_elsewhere(nb, nb["cells"][1]["source"], "NameError: name 'helper' is not defined"))
    helper is defined in another cell of the notebook (cell 0: `def helper(x):`), not in this exercise cell; the grader runs each exercise cell alone, so define or import helper inside it
    """
    found = _NAME_ERROR.search(error or "")
    if not found:
        return None
    name = found.group(1)
    for i, cell in enumerate(nb.get("cells", [])):
        text = cell_source(cell)
        if cell.get("cell_type") != "code" or text == source:
            continue
        try:
            tree = ast.parse(text)
        except SyntaxError:
            continue
        imported = {(a.asname or a.name).split(".")[0] for node in tree.body
                    if isinstance(node, (ast.Import, ast.ImportFrom)) for a in node.names}
        if name in top_level_names(tree) | imported:
            first = next((ln.strip() for ln in text.splitlines() if name in ln), text.strip().splitlines()[0])
            return (f"{name} is defined in another cell of the notebook (cell {i}: `{first[:60]}`), not in this "
                    f"exercise cell; the grader runs each exercise cell alone, so define or import {name} inside it")
    return None


def free_names(source: str) -> set:
    """Names a cell reads but neither defines, imports nor gets from Python's builtins."""
    tree = ast.parse(source)
    used = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Load)}
    return used - bound_names(tree) - set(dir(builtins))


def checked_ids(tree) -> list[str]:
    """The exercise ids that a cell's code passes to ``check("NN-slug", ...)``."""
    ids = []
    for node in ast.walk(tree):
        if (isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant)
                and isinstance(node.args[0].value, str)
                and (getattr(node.func, "id", None) == "check" or getattr(node.func, "attr", None) == "check")):
            ids.append(node.args[0].value)
    return ids


def _convention_problems(name: str, cells: list) -> list:
    """Headings, the grading rule and the visible-check cells of one notebook (see the module docstring)."""
    out = []
    first = cell_source(cells[0]).splitlines()[:1] if cells and cells[0].get("cell_type") == "markdown" else []
    if not first or not re.match(rf"^# {re.escape(name[:2])} · \S", first[0]):
        out.append(Problem(name, 0, f"the notebook does not open with its title '# {name[:2]} · Title' "
                                    f"(a markdown cell)"))
    exercises = [(i, exercise_of(c)) for i, c in enumerate(cells) if exercise_of(c)]
    for n, (i, meta) in enumerate(exercises):
        ex_id, points = meta.get("exercise"), meta.get("points")
        above = next((j for j in range(i - 1, -1, -1) if cells[j].get("cell_type") == "markdown"), None)
        found = [p for h, p in _HEADING.findall(cell_source(cells[above]) if above is not None else "") if h == ex_id]
        if not found:
            out.append(Problem(name, i, f"{ex_id}: no heading '### Exercise {ex_id} ({points} points) — title' in "
                                        f"the markdown cell above it"))
        elif isinstance(points, (int, float)) and float(found[0]) != float(points):
            out.append(Problem(name, above, f"{ex_id}: the heading says {found[0]} points, the metadata {points}"))
        if n == 0 and not any(RULE in cell_source(c) for c in cells[:i] if c.get("cell_type") == "markdown"):
            out.append(Problem(name, i, f"{ex_id}, the first exercise: no markdown at or before it says that the "
                                        f"grader {RULE} (imports and helpers inside the cell)"))
    for i, cell in enumerate(cells):
        if cell.get("cell_type") != "code":
            continue
        tag = cell.get("metadata", {}).get("labkit", {}).get("check")
        try:
            tree = ast.parse(cell_source(cell))
        except SyntaxError:
            continue  # reported with the cell's exercise or as a later cell
        ids = checked_ids(tree)
        if tag is not None:
            if tag not in ids:
                out.append(Problem(name, i, f"the visible check of {tag} does not call check({tag!r}, cases, "
                                            f"globals()) of labkit.grading.visible"))
            stops = [node for node in tree.body if isinstance(node, (ast.Assert, ast.Raise))]
            if stops:
                out.append(Problem(name, i, f"the visible check of {tag} can stop the notebook (a top-level "
                                            f"{type(stops[0]).__name__.lower()} at line {stops[0].lineno}): "
                                            f"report through check() instead"))
        for other in sorted(set(ids) - {tag}):
            out.append(Problem(name, i, f"calls check({other!r}) without the metadata "
                                        f'{{"labkit": {{"check": "{other}"}}}}'))
    return out


OPENING = "## What you will be able to do"
CLOSING = ("## Summary", "## What you rebuilt from the paper", "## Check your understanding")
"""The headings a notebook opens with (right after its title) and closes with, in order."""


_BULLET = re.compile(r"^- \S")
_TIME = re.compile(r"^\*\*Time:\*\* about \d+ min\b")
_QUESTION = re.compile(r"^(\d+)\. \S", re.M)
_ANSWER = re.compile(r"<details>\s*<summary>Answer</summary>(.*?)</details>", re.S)


def _opening_problems(cell: dict) -> list[str]:
    """What the cell right after the title lacks of the opening (see :func:`shape_problems`)."""
    lines = [ln.rstrip() for ln in cell_source(cell).splitlines()] if cell.get("cell_type") == "markdown" else []
    text = [ln for ln in lines if ln.strip()]
    if not text or text[0] != OPENING:
        return [f"no markdown cell right after the title opening with '{OPENING}'"]
    out = []
    bullets = 0
    for ln in text[1:]:
        if ln.startswith("**"):
            break
        bullets += bool(_BULLET.match(ln))
    if not 3 <= bullets <= 5:
        out.append(f"'{OPENING}' has {bullets} objectives ('- ' bullets right below it), not 3 to 5")
    if not any(ln.startswith("**Assumes:** ") and ln[13:].strip() for ln in text):
        out.append("the opening has no '**Assumes:** …' line (which notebooks, what knowledge)")
    if not any(_TIME.match(ln) for ln in text):
        out.append("the opening has no '**Time:** about N min' line")
    return out


def _sections(text: str) -> list[tuple[str, str]]:
    """The ``## `` sections of markdown text: (heading line, body), in order."""
    out = []
    for ln in text.splitlines():
        if ln.startswith("## "):
            out.append([ln.rstrip(), []])
        elif out:
            out[-1][1].append(ln)
    return [(h, "\n".join(body)) for h, body in out]


def _questions_problems(body: str) -> list[str]:
    """What the body of ``## Check your understanding`` lacks: 3-5 questions numbered 1, 2, …
    (outside the answers, which may hold lists of their own), each followed by its folded answer."""
    answers = [(m.start(), m.end(), m.group(1)) for m in _ANSWER.finditer(body)]
    starts = [(m.start(), int(m.group(1))) for m in _QUESTION.finditer(body)
              if not any(a <= m.start() < b for a, b, _ in answers)]
    if not 3 <= len(starts) <= 5:
        return [f"'{CLOSING[2]}' has {len(starts)} numbered questions ('1. …'), not 3 to 5"]
    out = []
    if [n for _, n in starts] != list(range(1, len(starts) + 1)):
        out.append(f"'{CLOSING[2]}' numbers its questions {[n for _, n in starts]}, not 1, 2, …")
    for (at, n), (end, _) in zip(starts, starts[1:] + [(len(body), None)]):
        if not any(at < a and b <= end and text.strip() for a, b, text in answers):
            out.append(f"question {n} of '{CLOSING[2]}' has no folded answer "
                       f"(<details><summary>Answer</summary>…</details> before the next question)")
    return out


def shape_problems(cells: list) -> list[tuple[int | None, str]]:
    """How a notebook's ``cells`` miss the opening and closing every course notebook has:
    ``(cell index or None, what)`` pairs, none when it has them.

    The opening, the markdown cell right after the title cell: :data:`OPENING` first, then
    3-5 objectives as ``- `` bullets, a line ``**Assumes:** …`` and a line ``**Time:** about
    N min``. The closing, in the markdown after the last code cell, its last three ``## ``
    sections in the order of :data:`CLOSING`: a summary (not empty); what the notebook
    rebuilt from the paper, citing it by section (``§3.2``); and 3-5 questions numbered
    ``1.``, ``2.``, …, each followed by its answer folded in
    ``<details><summary>Answer</summary>…</details>``.

    >>> shape_problems([{"cell_type": "markdown", "source": "# 01 · A title"}])[0]
    (1, "no markdown cell right after the title opening with '## What you will be able to do'")
    """
    out = [(1, m) for m in (_opening_problems(cells[1]) if len(cells) > 1 else
                            [f"no markdown cell right after the title opening with '{OPENING}'"])]
    code = [i for i, c in enumerate(cells) if c.get("cell_type") == "code"]
    first = code[-1] + 1 if code else 1
    tail = "\n".join(cell_source(c) for c in cells[first:] if c.get("cell_type") == "markdown")
    found = _sections(tail)[-3:]
    where_ = first if first < len(cells) else None
    if [h for h, _ in found] != list(CLOSING):
        return out + [(where_, f"the markdown after the last code cell does not end with the sections "
                               f"{', '.join(repr(h) for h in CLOSING)} (in this order)")]
    (_, summary), (_, rebuilt), (_, questions) = found
    if not summary.strip():
        out.append((where_, f"'{CLOSING[0]}' is empty"))
    if not re.search(r"§\s?\d", rebuilt):
        out.append((where_, f"'{CLOSING[1]}' cites no section of the paper (§3.2, …)"))
    out += [(where_, m) for m in _questions_problems(questions)]
    return out


def _notebook_problems(path: Path) -> tuple[list, dict]:
    """Problems of one notebook file, and its exercises (id -> (cell index, metadata))."""
    import nbformat

    name, out, exercises = path.name, [], {}
    text = path.read_text(encoding="utf-8")
    try:
        nb = json.loads(text)
        nbformat.validate(nbformat.reads(text, as_version=4))
    except (json.JSONDecodeError, nbformat.ValidationError, nbformat.reader.NotJSONError) as exc:
        return [Problem(name, None, f"not a valid notebook: {str(exc).splitlines()[0]}")], {}
    if notebook_text(nb) != text:
        out.append(Problem(name, None, "not written canonically (save it with nbformat or JupyterLab, "
                                       "one-space indent, sorted keys)"))
    number = name[:2]
    cells = nb["cells"]
    for i, cell in enumerate(cells):
        if cell.get("cell_type") == "code" and (cell.get("outputs") or cell.get("execution_count") is not None):
            out.append(Problem(name, i, "has outputs or an execution count: clear them before committing"))
        meta = exercise_of(cell)
        if meta is None:
            continue
        ex_id, src = meta.get("exercise"), cell_source(cell)
        if not isinstance(ex_id, str) or not _ID.match(ex_id) or ex_id[:2] != number:
            out.append(Problem(name, i, f"exercise id {ex_id!r} is not '{number}-slug'"))
            continue
        if ex_id in exercises:
            out.append(Problem(name, i, f"exercise {ex_id} again (first in cell {exercises[ex_id][0]})"))
        exercises[ex_id] = (i, meta)
        points, names = meta.get("points"), meta.get("names")
        if isinstance(points, bool) or not isinstance(points, (int, float)) or points <= 0:
            out.append(Problem(name, i, f"{ex_id}: points must be a positive number, got {points!r}"))
        if not isinstance(names, list) or not names or not all(isinstance(n, str) and n.isidentifier()
                                                             for n in names):
            out.append(Problem(name, i, f"{ex_id}: names must be a list of the graded Python names, got {names!r}"))
            names = []
        if cell.get("cell_type") != "code":
            out.append(Problem(name, i, f"{ex_id}: an exercise cell must be a code cell"))
            continue
        try:
            tree = ast.parse(src)
        except SyntaxError as exc:
            out.append(Problem(name, i, f"{ex_id}: not valid Python ({exc.msg}, line {exc.lineno})"))
            continue
        if not has_solution(src, f"{name} cell {i}"):
            out.append(Problem(name, i, f"{ex_id}: no ### BEGIN SOLUTION / ### END SOLUTION block"))
        undefined = sorted(set(names) - bound_names(tree))
        if undefined:
            out.append(Problem(name, i, f"{ex_id}: names {undefined} are not defined by the cell"))
        free = sorted(free_names(src))
        if free:
            out.append(Problem(name, i, f"{ex_id}: uses names it does not define: {free} (the grader runs "
                                        f"the cell alone: import or define them inside it)"))
        following = cells[i + 1].get("metadata", {}).get("labkit", {}) if i + 1 < len(cells) else {}
        if following.get("check") != ex_id:
            out.append(Problem(name, i + 1, f"the cell right after exercise {ex_id} is not its visible check "
                                            f'(metadata {{"labkit": {{"check": "{ex_id}"}}}})'))
        students = set(names)
        for j in range(i + 1, len(cells)):
            later = cells[j]
            if later.get("cell_type") != "code" or "check" in later.get("metadata", {}).get("labkit", {}):
                continue
            try:
                t = ast.parse(cell_source(later))
            except SyntaxError as exc:
                out.append(Problem(name, j, f"not valid Python ({exc.msg}, line {exc.lineno})"))
                break
            if exercise_of(later) is None:
                used = {n.id for n in ast.walk(t) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Load)}
                if used & students:
                    out.append(Problem(name, j, f"uses {sorted(used & students)}, the student's answer to {ex_id} "
                                                f"(later cells use labkit's reference)"))
            students -= bound_names(t)  # rebound (e.g. imported from labkit) from here on
    out += _convention_problems(name, cells)
    out += [Problem(name, i, m) for i, m in shape_problems(cells)]
    try:
        released = release_notebook(nb, name)
    except GradingError as exc:
        return out + [Problem(name, None, f"cannot be released: {exc}")], exercises
    for i, cell in enumerate(released["cells"]):
        if cell.get("cell_type") == "code":
            try:
                compile(cell_source(cell), f"{name} cell {i}", "exec")
            except SyntaxError as exc:
                out.append(Problem(name, i, f"the released cell is not valid Python: {exc.msg}"))
    return out, exercises


def check_course(notebooks, checks) -> list[Problem]:
    """Every problem of the course in ``notebooks`` against the hidden checks in ``checks``
    (see the module docstring); an empty list when all holds."""
    from labkit.grading.checks import load

    notebooks, problems, course, seen = Path(notebooks), [], {}, {}
    paths = sorted(notebooks.glob("*.ipynb"))
    if not paths:
        return [Problem(str(notebooks), None, "no notebooks (*.ipynb)")]
    for path in paths:
        found, exercises = _notebook_problems(path)
        problems += found
        for ex_id, (i, meta) in exercises.items():
            if ex_id in seen:
                problems.append(Problem(path.name, i, f"exercise {ex_id} is also in {seen[ex_id]}"))
            seen[ex_id] = path.name
        course[path.name] = exercises
    try:
        suite = load(checks)
    except GradingError as exc:
        return problems + [Problem(str(checks), None, str(exc))]
    for nc in suite:
        exercises = course.get(nc.notebook)
        if exercises is None:
            problems.append(Problem(nc.notebook, None, f"hidden checks {nc.path.name} name a notebook the course "
                                                       f"does not have"))
            continue
        for prep in nc.exercises:
            ex = prep.exercise
            if ex.id not in exercises:
                problems.append(Problem(nc.notebook, None, f"hidden checks for {ex.id}, which no cell declares"))
                continue
            i, meta = exercises[ex.id]
            if meta.get("points") != ex.points:
                problems.append(Problem(nc.notebook, i, f"{ex.id}: {meta.get('points')} points in the notebook, "
                                                        f"{ex.points:g} in the hidden checks"))
            graded = {c.target for c in prep.cases} - set(meta.get("names") or [])
            if graded:
                problems.append(Problem(nc.notebook, i, f"{ex.id}: the hidden checks grade {sorted(graded)}, "
                                                        f"not in the cell's names"))
    checked = {(nc.notebook, p.exercise.id) for nc in suite for p in nc.exercises}
    for notebook, exercises in course.items():
        for ex_id, (i, _) in exercises.items():
            if (notebook, ex_id) not in checked:
                problems.append(Problem(notebook, i, f"{ex_id} has no hidden checks"))
    return problems
