"""Grade a folder of submissions against the hidden checks.

What the grader executes: for every exercise the hidden checks declare, it finds the
cell of the student's notebook whose metadata says ``{"labkit": {"exercise": id}}``
(or, if the student lost that metadata, the last code cell that defines the graded
names), and runs **only that cell**, alone, in a fresh sandboxed process
(:mod:`labkit.grading.sandbox`); no other cell of the notebook runs. The process then
calls the student's function on the inputs of every hidden case and sends the values
back; the grader compares them, in its own process, with the values labkit's
reference gave (computed once, before any student code runs).

Scores: an exercise's points are shared by its cases in proportion to their weights. An
exercise whose cell imports its labkit reference, or whose code calls it at run time
(a tripwire), scores 0. A missing notebook, a missing cell, an error, a timeout, a
crash or the memory limit cost only the cases they hit.
"""
from __future__ import annotations

import os
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

from labkit.errors import GradingError
from labkit.grading.checks import describe


@dataclass(frozen=True)
class Limits:
    """Per-exercise wall time (s), per-notebook wall time (s), memory (MiB) and the size
    cap (MiB) of any file the student's code writes, stdout and stderr included."""

    exercise_s: float = 20.0
    notebook_s: float = 300.0
    memory_mb: int = 2048
    output_mb: int = 8


@dataclass(frozen=True)
class CaseResult:
    """One hidden case as the student sees it: passed, or why not (``detail``: the
    last lines of an error)."""

    name: str
    passed: bool
    message: str = ""
    detail: str = ""


@dataclass(frozen=True)
class ExerciseResult:
    """The score of one exercise of one student, with its cases and a general note."""

    id: str
    notebook: str
    points: float
    score: float
    cases: tuple = ()
    note: str = ""
    seconds: float = 0.0


@dataclass(frozen=True)
class StudentResult:
    """All exercises of one student, in the order of the hidden checks."""

    student: str
    exercises: tuple = field(default_factory=tuple)

    @property
    def total(self) -> float:
        return round(sum(e.score for e in self.exercises), 4)

    @property
    def max(self) -> float:
        return round(sum(e.points for e in self.exercises), 4)


def default_checks() -> Path:
    """``$LABKIT_CHECKS``, else the ``tests/checks`` folder of the labkit checkout."""
    if os.environ.get("LABKIT_CHECKS"):
        return Path(os.environ["LABKIT_CHECKS"])
    import labkit

    return Path(labkit.__file__).resolve().parents[1] / "tests" / "checks"


def last_lines(text: str, n: int = 6) -> str:
    """The last ``n`` non-empty lines of an error text."""
    return "\n".join([ln for ln in (text or "").splitlines() if ln.strip()][-n:])


def find_notebook(folder: Path, name: str) -> Path | None:
    """The student's copy of notebook ``name``: in the folder, else the shallowest below it."""
    direct = folder / name
    if direct.is_file():
        return direct
    found = sorted((p for p in folder.rglob(name) if p.is_file() and ".ipynb_checkpoints" not in p.parts),
                   key=lambda p: (len(p.parts), str(p)))
    return found[0] if found else None


def _defines(source: str, names) -> bool:
    import ast

    try:
        tree = ast.parse(source)
    except SyntaxError:
        return False
    defined = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            defined.add(node.name)
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            for t in node.targets if isinstance(node, ast.Assign) else [node.target]:
                if isinstance(t, ast.Name):
                    defined.add(t.id)
    return set(names) <= defined


def exercise_cell(nb: dict, exercise_id: str, names) -> tuple[str | None, str]:
    """The source of the student's cell for ``exercise_id`` and a note on how it was found."""
    from labkit.grading.release import cell_source, exercise_of

    code = [c for c in nb["cells"] if c.get("cell_type") == "code"]
    for cell in code:
        meta = exercise_of(cell)
        if meta is not None and meta.get("exercise") == exercise_id:
            return cell_source(cell), ""
    for cell in reversed(code):
        if names and _defines(cell_source(cell), names):
            return cell_source(cell), (f"no cell has the metadata of exercise {exercise_id}; graded the "
                                       f"last cell that defines {', '.join(sorted(names))}")
    return None, f"no cell of exercise {exercise_id} (nor one defining {', '.join(sorted(names))})"


def _zero(prep, message: str) -> ExerciseResult:
    ex = prep.exercise
    return ExerciseResult(ex.id, ex.notebook, ex.points, 0.0,
                          (CaseResult(f"all {len(prep.cases)} cases", False, message),), note=message)


def _compare(compare, got, want):
    try:
        return compare(got, want)
    except Exception as exc:  # a comparer that meets a value it did not expect
        return f"returned {type(got).__name__}, which cannot be compared ({type(exc).__name__}: {exc})"


def _compare_each(c, got, want):
    """The verdict of an ``each`` case: every input's result must be right."""
    if not isinstance(got, list) or len(got) != len(want):
        return "the results did not come back as one per input"
    wrong = [(k, v) for k, (g, w) in enumerate(zip(got, want)) if (v := _compare(c.compare, g, w))]
    if not wrong:
        return None
    k, verdict = wrong[0]
    return f"wrong for {len(wrong)} of {len(want)} inputs; for {describe(c.each[k])}: {verdict}"


def _case_result(c, want, msg, run) -> CaseResult:
    """The verdict on one case from the message its call sent back (None: no message)."""
    from labkit.grading import wire

    if msg is not None and msg.get("reference"):
        names = ", ".join(s.replace(":", ".") for s in msg["reference"])
        return CaseResult(c.name, False, f"calls labkit's reference {names}")
    if run.get("cell") is False:
        return CaseResult(c.name, False, "the exercise cell raised an error", last_lines(run.get("cell_error")))
    if msg is None:
        return CaseResult(c.name, False, run.get("fate") or "no result came back", last_lines(run.get("stderr"), 4))
    if not msg.get("ok"):
        tail, mro = last_lines(str(msg.get("error", ""))), msg.get("mro") or []
        if mro[:1] == ["NotImplementedError"]:
            return CaseResult(c.name, False, "not implemented yet (raises NotImplementedError)")
        if c.raises is not None:
            return CaseResult(c.name, True) if c.raises in mro else \
                CaseResult(c.name, False, f"raised {mro[0] if mro else 'an error'}, expected a {c.raises}", tail)
        on = "" if msg.get("index") is None or c.each is None else f" on input {describe(c.each[msg['index']])}"
        return CaseResult(c.name, False, f"raised an error{on}", tail)
    if c.raises is not None:
        return CaseResult(c.name, False, f"returned a value, expected a {c.raises} to be raised")
    try:
        got = wire.decode(msg.get("value"))
    except Exception as exc:  # a malformed value from the student's process
        return CaseResult(c.name, False, f"returned a value the grader cannot read ({exc})")
    verdict = _compare_each(c, got, want) if c.each is not None else _compare(c.compare, got, want)
    return CaseResult(c.name, verdict is None, verdict or "")


def _condensed(results: list) -> list:
    """Feedback without repetition: one line if every case failed alike, and an error
    text quoted only the first time it appears."""
    if len(results) > 1 and len({(r.passed, r.message, r.detail) for r in results}) == 1 and not results[0].passed:
        return [CaseResult(f"all {len(results)} cases", False, results[0].message, results[0].detail)]
    out, seen = [], set()
    for r in results:
        out.append(CaseResult(r.name, False, r.message + " (the same as above)") if r.detail and r.detail in seen
                   else r)
        seen.add(r.detail)
    return out


def judge(prep, run: dict, scanned=()) -> ExerciseResult:
    """Score one exercise from what its sandbox sent back (see the module docstring)."""
    ex = prep.exercise
    used = set(scanned) | set(run.get("cell_reference") or [])
    results = []
    for i, (c, want) in enumerate(zip(prep.cases, prep.expected)):
        msg = run["cases"][i] if i < len(run["cases"]) else None
        used |= set((msg or {}).get("reference") or [])
        results.append(_case_result(c, want, msg, run))
    weights = sum(c.weight for c in prep.cases)
    score = ex.points * sum(c.weight for c, r in zip(prep.cases, results) if r.passed) / weights
    note = ""
    if used:
        names = ", ".join(s.replace(":", ".") for s in sorted(used))
        note = (f"uses labkit's reference implementation of this exercise ({names}); "
                f"a solution that calls the reference earns no points")
        score = 0.0
    elif run.get("cell") is False:
        note = "the exercise cell raised an error"
    elif run.get("fate") and not run.get("done"):
        note = run["fate"]
    return ExerciseResult(ex.id, ex.notebook, ex.points, round(score, 4), tuple(_condensed(results)), note,
                          run.get("seconds", 0.0))


def grade_notebook(folder: Path, checks, limits: Limits, landlock: bool = True) -> list[ExerciseResult]:
    """Grade the exercises of one notebook of one student's folder."""
    from labkit.grading.checks import reference_uses
    from labkit.grading.release import read_notebook
    from labkit.grading.sandbox import run_exercise

    path = find_notebook(folder, checks.notebook)
    if path is None:
        return [_zero(p, f"notebook {checks.notebook} is missing from the submission")
                for p in checks.exercises]
    try:
        nb = read_notebook(path)
    except GradingError as exc:
        return [_zero(p, f"{checks.notebook} cannot be read: {str(exc).split(': ', 1)[-1]}")
                for p in checks.exercises]
    out, budget = [], limits.notebook_s
    for prep in checks.exercises:
        ex = prep.exercise
        names = sorted({c.target for c in prep.cases})
        source, note = exercise_cell(nb, ex.id, names)
        if source is None:
            out.append(_zero(prep, note))
            continue
        timeout = min(ex.timeout or limits.exercise_s, budget)
        if timeout < 1.0:
            out.append(_zero(prep, f"the notebook's time limit ({limits.notebook_s:g} s) was used up "
                                   f"by earlier exercises"))
            continue
        run = run_exercise(source, prep.calls, exercise=ex.id, tripwires=ex.tripwires,
                           folder=folder, timeout=timeout, memory_mb=limits.memory_mb,
                           output_mb=limits.output_mb, landlock=landlock)
        budget -= run["seconds"]
        result = judge(prep, run, reference_uses(source, ex.tripwires))
        if note:
            from dataclasses import replace

            result = replace(result, note=f"{note}. {result.note}".strip(". ") if result.note else note)
        out.append(result)
    return out


def grade_student(folder: Path, suite, limits: Limits = Limits(), landlock: bool = True) -> StudentResult:
    """Grade one student's folder against every notebook of the suite."""
    exercises = []
    for checks in suite:
        exercises.extend(grade_notebook(folder, checks, limits, landlock))
    return StudentResult(folder.name, tuple(exercises))


def students(submissions: Path) -> list[Path]:
    """The student folders of ``submissions`` (hidden folders skipped), sorted by name."""
    submissions = Path(submissions)
    if not submissions.is_dir():
        raise GradingError(f"{submissions}: not a folder of submissions")
    return sorted((p for p in submissions.iterdir() if p.is_dir() and not p.name.startswith((".", "_"))),
                  key=lambda p: p.name)


def grade(submissions: Path, out: Path, jobs: int = 1, progress=None, checks: Path | None = None,
          limits: Limits = Limits(), landlock: bool = True) -> dict:
    """Grade every student folder of ``submissions``; write the reports into ``out``.

    Parameters
    ----------
    submissions : a folder with one folder per student holding their notebooks.
    out : where ``grades.csv``, ``feedback/<student>.md`` and ``<student>/results.json`` go.
    jobs : students graded in parallel.
    progress : show a progress bar over students (default: on a terminal).
    checks : the hidden-check modules (default :func:`default_checks`).

    Returns
    -------
    dict
        ``totals`` (list of ``(student, total, max)``), ``exercises``, ``max``,
        ``seconds`` (wall time), ``per_student_s``, ``landlock`` (ABI used, 0 if none),
        ``warnings``.

    Raises
    ------
    GradingError
        No such folder, no student folder in it, or broken hidden checks.
    """
    from labkit.grading import checks as checks_api
    from labkit.grading import report
    from labkit.grading.sandbox import landlock_abi
    from labkit.progress import bar

    t0 = time.monotonic()
    checks = Path(checks) if checks is not None else default_checks()
    if not checks.is_dir():
        raise GradingError(f"{checks}: no hidden checks there (set LABKIT_CHECKS to their folder)")
    if Path(out).resolve() == Path(submissions).resolve():
        raise GradingError(f"{out}: the reports would be written among the submissions")
    folders = [f for f in students(submissions) if f.resolve() != Path(out).resolve()]
    if not folders:
        raise GradingError(f"{submissions}: no student folders in it")
    before = checks_api.digest(checks)
    suite = checks_api.load(checks)
    results = {}
    with ThreadPoolExecutor(max_workers=max(1, int(jobs))) as pool:
        futures = {pool.submit(grade_student, f, suite, limits, landlock): f.name for f in folders}
        for fut in bar(as_completed(futures), total=len(futures), desc="grading", enabled=progress):
            results[futures[fut]] = fut.result()
    ordered = [results[f.name] for f in folders]
    report.write_all(Path(out), ordered, suite)
    warnings = []
    if checks_api.digest(checks) != before:
        warnings.append(f"the hidden checks in {checks} changed during grading; this run used the "
                        f"versions loaded before any submission ran — inspect them before the next run")
    seconds = time.monotonic() - t0
    return {
        "totals": [(r.student, r.total, r.max) for r in ordered],
        "exercises": [p.exercise.id for nc in suite for p in nc.exercises],
        "max": ordered[0].max,
        "seconds": round(seconds, 3),
        "per_student_s": round(seconds / len(ordered), 3),
        "landlock": landlock_abi() if landlock else 0,
        "warnings": warnings,
    }
