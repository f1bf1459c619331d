"""Grade a folder of submissions against the hidden checks.

What the grader executes: for every exercise the hidden checks declare, it finds the
cell of the student's notebook whose metadata says ``{"labkit": {"exercise": id}}``
(or, if the student lost that metadata, the last code cell that defines the graded
names), and runs **only that cell**, alone, in a fresh sandboxed process
(:mod:`labkit.grading.sandbox`); no other cell of the notebook runs. The process then
calls the student's function on the inputs of every hidden case and sends the values
back; the grader decodes and compares them, in its own process and within a time
budget per case (:mod:`labkit.grading.budget`), with the values labkit's reference gave
(computed once, before any student code runs).

Each student's folder is copied once (regular files only, capped:
:mod:`labkit.grading.submission`); their notebooks are read and checked before any of
their code runs, and every exercise runs in that copy, which it may read but not
change.

Scores: an exercise's points are shared by its cases in proportion to their weights. An
exercise whose cell imports its labkit reference, or whose code calls it at run time
(a tripwire), scores 0. A missing or malformed notebook, a missing cell, an error, a
timeout, a crash, a limit or a malformed message cost only that student the cases they
hit.
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

from labkit.errors import GradingError
from labkit.grading.checks import describe, parse_cell

MAX_CELL_CHARS = 1_000_000


@dataclass(frozen=True)
class Limits:
    """What one submission may use.

    Per exercise: ``exercise_s`` wall time (s); ``memory_mb`` for all its processes
    together (MiB; per process where the grader cannot make cgroups); ``output_mb``,
    the size of any file it writes, stdout and stderr included (MiB); ``processes``,
    how many it may run at once. Per notebook: ``notebook_s`` wall time (s). Per case:
    ``compare_s``, the grader's own time to decode and compare the answer (s). Per
    student: ``folder_mb`` and ``files``, what their folder may hold to be graded.
    """

    exercise_s: float = 20.0
    notebook_s: float = 300.0
    memory_mb: int = 2048
    output_mb: int = 8
    processes: int = 64
    compare_s: float = 10.0
    folder_mb: int = 100
    files: int = 10_000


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
    """All exercises of one student, in the order of the hidden checks (``student``:
    the folder name as printable text, :func:`labkit.grading.report.student_id`)."""

    student: str
    exercises: tuple = field(default_factory=tuple)

    @property
    def total(self) -> float:
        return round(sum(e.score for e in self.exercises), 4)

    @property
    def max(self) -> float:
        return round(sum(e.points for e in self.exercises), 4)


def default_checks() -> Path:
    """The hidden checks: ``$LABKIT_CHECKS``, ``./tests/checks`` or the checkout's
    (:func:`labkit.resources.course_dir`)."""
    from labkit.resources import course_dir

    return course_dir("checks")


def last_lines(text: str, n: int = 6) -> str:
    """The last ``n`` non-empty lines of an error text."""
    return "\n".join([ln for ln in (text or "").splitlines() if ln.strip()][-n:])


def _defines(source: str, names) -> bool:
    from labkit.grading.course import top_level_names

    tree = parse_cell(source)
    return tree is not None and set(names) <= top_level_names(tree)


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


def _verdict(c, want, msg) -> str | None:
    """Decode the student's value and compare it (None: right)."""
    from labkit.grading import wire

    try:
        got = wire.decode(msg["value"])
    except Exception as exc:  # a malformed value from the student's process
        return f"returned a value the grader cannot read ({exc})"
    return _compare_each(c, got, want) if c.each is not None else _compare(c.compare, got, want)


def _case_result(c, want, msg, run, compare_s: float = Limits.compare_s) -> CaseResult:
    """The verdict on one case from the message its call sent back (None: no message)."""
    from labkit.grading import budget

    if msg is not None and msg.get("reference"):
        names = ", ".join(s.replace(":", ".") for s in msg["reference"])
        return CaseResult(c.name, False, f"calls labkit's reference {names}")
    if run.get("cell") is False:
        return CaseResult(c.name, False, "the exercise cell raised an error", last_lines(run.get("cell_error")))
    if msg is None:
        return CaseResult(c.name, False, run.get("fate") or "no result came back", last_lines(run.get("stderr"), 4))
    if not msg["ok"]:
        tail, mro = last_lines(msg["error"]), msg["mro"]
        if mro[:1] == ["NotImplementedError"]:
            return CaseResult(c.name, False, "not implemented yet (raises NotImplementedError)")
        if c.raises is not None:
            return CaseResult(c.name, True) if c.raises in mro else \
                CaseResult(c.name, False, f"raised {mro[0] if mro else 'an error'}, expected a {c.raises}", tail)
        k = msg["index"]
        on = f" on input {describe(c.each[k])}" if c.each is not None and k is not None and k < len(c.each) else ""
        return CaseResult(c.name, False, f"raised an error{on}", tail)
    if c.raises is not None:
        return CaseResult(c.name, False, f"returned a value, expected a {c.raises} to be raised")
    try:
        verdict = budget.within(compare_s, _verdict, c, want, msg)
    except budget.OverBudget:
        verdict = (f"the grader stopped comparing this answer after {compare_s:g} s, its time limit per "
                   f"case (is it much larger than it needs to be?)")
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


def judge(prep, run: dict, scanned=(), compare_s: float = Limits.compare_s) -> ExerciseResult:
    """Score one exercise from what its sandbox sent back (see the module docstring)."""
    ex = prep.exercise
    used = set(scanned) | set(run.get("cell_reference") or [])
    results = []
    for i, (c, want) in enumerate(zip(prep.cases, prep.expected)):
        msg = run["cases"][i] if i < len(run["cases"]) else None
        used |= set((msg or {}).get("reference") or [])
        results.append(_case_result(c, want, msg, run, compare_s))
    weights = sum(c.weight for c in prep.cases)
    score = ex.points * sum(c.weight for c, r in zip(prep.cases, results) if r.passed) / weights
    note = ""
    if used:
        names = ", ".join(s.replace(":", ".") for s in sorted(used))
        note = (f"uses labkit's reference implementation of this exercise ({names}); "
                f"a solution that calls the reference earns no points")
        score = 0.0
    elif run.get("setup"):
        note = f"the grader could not prepare this exercise's sandbox: {last_lines(run['setup'], 1)}"
    elif run.get("cell") is False:
        note = "the exercise cell raised an error"
    elif run.get("fate") and not run.get("done"):
        note = run["fate"]
    elif run.get("rejected"):
        note = f"the grader ignored {run['rejected']} malformed message(s) from the exercise's process"
    return ExerciseResult(ex.id, ex.notebook, ex.points, round(score, 4), tuple(_condensed(results)), note,
                          run.get("seconds", 0.0))


def _notebook(sub, name: str) -> tuple[dict | None, str]:
    """Notebook ``name`` of a submission, checked, with only what grading reads (the
    cells' type, source and metadata), or None and why not."""
    from labkit.grading import submission
    from labkit.grading.release import read_notebook

    path, why = submission.find(sub, name)
    if path is None:
        return None, why
    try:
        nb = read_notebook(path)
    except GradingError as exc:
        return None, f"{name} cannot be read: {str(exc).split(': ', 1)[-1]}"
    cells = [{k: c[k] for k in ("cell_type", "source", "metadata") if k in c} for c in nb["cells"]]
    return {"cells": cells}, ""


def _grade_notebook(sub, loaded, checks, limits: Limits, landlock: bool, forbidden) -> list[ExerciseResult]:
    """Grade the exercises of one notebook (``loaded``: the notebook, or None and why)."""
    from labkit.grading import sandbox
    from labkit.grading.checks import labkit_imports, reference_uses

    nb, why = loaded
    if nb is None:
        return [_zero(p, why) for p in checks.exercises]
    out, budget_s = [], limits.notebook_s
    for prep in checks.exercises:
        ex = prep.exercise
        names = sorted({c.target for c in prep.cases})
        source, note = exercise_cell(nb, ex.id, names)
        if source is None:
            out.append(_zero(prep, note))
            continue
        if len(source) > MAX_CELL_CHARS:
            out.append(_zero(prep, f"the exercise cell is longer than {MAX_CELL_CHARS:,} characters"))
            continue
        timeout = min(ex.timeout or limits.exercise_s, budget_s)
        if timeout < 1.0:
            out.append(_zero(prep, f"the notebook's time limit ({limits.notebook_s:g} s) was used up "
                                   f"by earlier exercises"))
            continue
        run = sandbox.run_exercise(source, prep.calls, exercise=ex.id, tripwires=ex.tripwires, folder=sub.work,
                                   preload=labkit_imports(source), forbidden=forbidden, timeout=timeout,
                                   memory_mb=limits.memory_mb, output_mb=limits.output_mb,
                                   processes=limits.processes, landlock=landlock)
        budget_s -= run["seconds"]
        result = judge(prep, run, reference_uses(source, ex.tripwires), limits.compare_s)
        if note:
            result = replace(result, note=f"{note}. {result.note}".strip(". ") if result.note else note)
        out.append(result)
    return out


def grade_student(folder: Path, suite, limits: Limits = Limits(), landlock: bool = True, forbidden=(),
                  student: str | None = None) -> StudentResult:
    """Grade one student's folder against every notebook of the suite: copy it once,
    read its notebooks, then run its exercises one by one in that copy.

    ``forbidden``: folders the exercises must not read even where they could read the
    tree around them (the hidden checks, the submissions, the reports).
    """
    import tempfile  # here, not at the top: every sandbox process imports this package

    from labkit.grading import submission
    from labkit.grading.report import student_id

    folder = Path(folder)
    student = student_id(folder.name) if student is None else student
    with tempfile.TemporaryDirectory(prefix="labkit-grade-") as tmp:
        sub = submission.stage(folder, Path(tmp) / "work", limits.folder_mb * 2**20, limits.files)
        if sub.problem:
            return StudentResult(student, tuple(_zero(p, sub.problem) for nc in suite for p in nc.exercises))
        notebooks = {nc.notebook: _notebook(sub, nc.notebook) for nc in suite}  # before any code runs
        exercises = []
        for nc in suite:
            exercises.extend(_grade_notebook(sub, notebooks[nc.notebook], nc, limits, landlock, forbidden))
    return StudentResult(student, tuple(exercises))


def _grade_safely(folder: Path, student: str, suite, limits: Limits, landlock: bool, forbidden):
    """:func:`grade_student`, and if the grader itself fails on this submission, zeros
    with the error (and a warning) instead of a lost run."""
    try:
        return grade_student(folder, suite, limits, landlock, forbidden, student), None
    except Exception as exc:
        why = f"the grader failed on this submission ({type(exc).__name__}: {exc}); please report it"
        return (StudentResult(student, tuple(_zero(p, why) for nc in suite for p in nc.exercises)),
                f"{student}: {why}")


def students(submissions: Path) -> list[Path]:
    """The student folders of ``submissions``, sorted by name: every folder and every
    symbolic link (graded as one: it scores 0, saying why) whose name does not start
    with ``.`` or ``_``."""
    submissions = Path(submissions)
    if not submissions.is_dir():
        raise GradingError(f"{submissions}: not a folder of submissions")
    return sorted((p for p in submissions.iterdir()
                   if (p.is_symlink() or p.is_dir()) and not p.name.startswith((".", "_"))),
                  key=lambda p: p.name)


def _ids(folders) -> list[str]:
    """Every student's id in the reports, unique even where two folder names print alike."""
    from labkit.grading.report import student_id

    ids, seen = [], set()
    for f in folders:
        base = student = student_id(f.name)
        n = 1
        while student in seen:
            n += 1
            student = f"{base} ({n})"
        seen.add(student)
        ids.append(student)
    return ids


def _instructor_notebooks() -> list[Path]:
    """The instructor's notebooks folder, if there is one where labkit looks for it."""
    from labkit.errors import LabkitError
    from labkit.resources import course_dir

    try:
        return [course_dir("notebooks")]
    except LabkitError:
        return []


def confinement_warnings(found: dict, limits: Limits = Limits()) -> list[str]:
    """What the sandbox could not enable on this machine (``found``: from
    :func:`labkit.grading.sandbox.probe`), and what student code can then do."""
    out = []
    abi = found.get("landlock", 0)
    if not abi:
        out.append("no Landlock on this system (or it was turned off): student code can read and write every "
                   "file your user can (the hidden checks, the instructor's notebooks, labkit's source, other "
                   "submissions, the reports) and signal your processes")
    elif abi < 6:
        out.append(f"Landlock ABI {abi} < 6: student code can signal your other processes (the grader too)")
    if not found.get("seccomp") and not found.get("net_namespace"):
        out.append("no seccomp filter and no network namespace: student code can use the network"
                   + (" (UDP and Unix sockets; Landlock refuses TCP)" if abi >= 4 else ""))
    if not found.get("cgroup"):
        out.append(f"no cgroup (the grader needs to be root or to have a delegated cgroup): memory is capped "
                   f"per process ({limits.memory_mb} MiB each), not for an exercise's processes together, "
                   f"and the number of processes by RLIMIT_NPROC"
                   + (", which does not bind root" if found.get("root") else ""))
    if not found.get("pid_namespace"):
        out.append("no PID namespace (not root): the processes an exercise starts are ended by its keeper, "
                   "which finds them as a child subreaper"
                   + ("" if abi >= 6 else "; without Landlock signal scoping student code can kill the keeper "
                                          "first and leave processes behind"))
    if found.get("root") and not found.get("capabilities"):
        out.append("running as root but the sandbox could not drop its capabilities")
    return out


def grade(submissions: Path, out: Path, jobs: int = 1, progress=None, checks: Path | None = None,
          limits: Limits = Limits(), landlock: bool = True, on_warning=None) -> dict:
    """Grade every student folder of ``submissions``; write the reports into ``out``.

    Parameters
    ----------
    submissions : a folder with one folder per student holding their notebooks.
    out : where ``grades.csv`` and ``students/<student>/{feedback.md,results.json}`` go.
    jobs : students graded in parallel.
    progress : show a progress bar over students (default: on a terminal).
    checks : the hidden-check modules (default :func:`default_checks`).
    on_warning : called with each warning as it arises (what the sandbox cannot
        enable here is known before any submission runs).

    Returns
    -------
    dict
        ``totals`` (list of ``(student, total, max)``), ``exercises``, ``max``,
        ``seconds`` (wall time), ``per_student_s``, ``slowest_exercise_s`` (the longest
        sandbox run, limits included), ``landlock`` (ABI used, 0 if none),
        ``confinement`` (what the sandbox enabled), ``warnings``.

    Raises
    ------
    GradingError
        No such folder, no student folder in it, or broken hidden checks.
    """
    from concurrent.futures import ThreadPoolExecutor, as_completed  # (as tempfile above)

    from labkit.grading import checks as checks_api
    from labkit.grading import report
    from labkit.grading.sandbox import probe
    from labkit.progress import bar

    t0 = time.monotonic()
    checks = Path(checks) if checks is not None else default_checks()
    if not checks.is_dir():
        raise GradingError(f"{checks}: no hidden checks there (set LABKIT_CHECKS to their folder)")
    if Path(out).resolve() == Path(submissions).resolve():
        raise GradingError(f"{out}: the reports would be written among the submissions")
    folders = [f for f in students(submissions) if f.is_symlink() or f.resolve() != Path(out).resolve()]
    if not folders:
        raise GradingError(f"{submissions}: no student folders in it")
    before = checks_api.digest(checks)
    suite = checks_api.load(checks)
    warnings = []

    def warn(text: str) -> None:
        warnings.append(text)
        if on_warning is not None:
            on_warning(text)

    confinement = probe(landlock)
    for text in confinement_warnings(confinement, limits):
        warn(text)
    forbidden = [str(Path(p).resolve()) for p in (checks, submissions, out, *_instructor_notebooks())]
    results = {}
    with ThreadPoolExecutor(max_workers=max(1, int(jobs))) as pool:
        futures = {pool.submit(_grade_safely, f, student, suite, limits, landlock, forbidden): student
                   for f, student in zip(folders, _ids(folders))}
        for fut in bar(as_completed(futures), total=len(futures), desc="grading", enabled=progress):
            results[futures[fut]], failure = fut.result()
            if failure:
                warn(failure)
    ordered = [results[s] for s in _ids(folders)]
    _, failed = report.write_all(Path(out), ordered, suite)
    for text in failed:
        warn(text)
    if checks_api.digest(checks) != before:
        warn(f"the hidden checks in {checks} changed during grading; this run used the versions loaded "
             f"before any submission ran — inspect them before the next run")
    seconds = time.monotonic() - t0
    return {
        "totals": [(r.student, r.total, r.max) for r in ordered],
        "exercises": [p.exercise.id for nc in suite for p in nc.exercises],
        "max": ordered[0].max,
        "seconds": round(seconds, 3),
        "per_student_s": round(seconds / len(ordered), 3),
        "slowest_exercise_s": round(max((e.seconds for r in ordered for e in r.exercises), default=0.0), 3),
        "landlock": confinement.get("landlock", 0),
        "confinement": confinement,
        "warnings": warnings,
    }
