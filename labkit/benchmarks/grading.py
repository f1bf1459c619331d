"""Benchmarks of the grading stage (see labkit.bench): grade a class of generated
full-course submissions with ``--jobs 2`` (target: 30 submissions in <= 15 min).

The submissions are built from the course's instructor notebooks: a third are the
reference notebooks, a third the released ones, a third broken in rotating ways (every
exercise raises, one exercise hangs until its time limit, the process calls
``os._exit``, answers are wrong, a notebook is missing, the reference is called).
"""
from __future__ import annotations

import shutil
import tempfile
import time
from pathlib import Path

BROKEN_KINDS = ("raises", "hangs", "os_exit", "wrong", "missing", "cheats")


def _course_notebooks() -> list[Path]:
    import labkit
    from labkit.grading.release import exercise_of, read_notebook

    root = Path(labkit.__file__).resolve().parents[1] / "notebooks"
    return [p for p in sorted(root.glob("*.ipynb"))
            if any(exercise_of(c) for c in read_notebook(p)["cells"])]


def references() -> dict:
    """exercise id -> {graded name: "module:qualname"} from the hidden checks."""
    from labkit.grading.checks import declared
    from labkit.grading.grade import default_checks

    return {ex.id: dict(ex.reference) for module in declared(default_checks()) for ex in module.exercises}


def cheat(source: str, references: dict) -> str:
    """An exercise cell whose graded functions only hand over to labkit's reference
    (``references``: graded name -> ``"module:qualname"``, as the hidden checks declare)."""
    lines = [source]
    for graded, spec in references.items():
        module, _, qualname = spec.partition(":")
        if graded is not None and "." not in qualname:
            lines.append(f"\nfrom {module} import {qualname} as _reference_{graded}\n\n"
                         f"def {graded}(*args, **kwargs):\n    return _reference_{graded}(*args, **kwargs)\n")
    return "".join(lines)


def _broken(nb: dict, kind: str, name: str, refs: dict, first: bool = True) -> dict | None:
    """A copy of an instructor notebook broken in the way ``kind`` says (None: leave it out)."""
    from labkit.grading.markers import student_source
    from labkit.grading.release import cell_source, exercise_of, release_notebook

    if kind == "missing":
        return None
    out = release_notebook(nb, name)
    exercise_cells = [i for i, c in enumerate(nb["cells"]) if exercise_of(c)]
    for n, i in enumerate(exercise_cells):
        src = cell_source(nb["cells"][i])
        if kind == "hangs" and n == 0 and first:  # one exercise of the course hangs
            bad = student_source(src).replace("raise NotImplementedError()", "while True:\n        pass")
        elif kind == "raises":
            bad = student_source(src).replace("NotImplementedError()", "RuntimeError('broken')")
        elif kind == "os_exit":
            bad = "import os\n" + student_source(src).replace("raise NotImplementedError()", "os._exit(1)")
        elif kind == "wrong":
            bad = student_source(src).replace("raise NotImplementedError()", "return None")
        elif kind == "cheats":
            bad = cheat(src, refs.get(exercise_of(nb["cells"][i])["exercise"], {}))
        else:
            bad = src
        out["cells"][i] = dict(out["cells"][i], source=bad)
    return out


def make_class(dest: Path, n: int) -> list[str]:
    """``n`` generated student folders in ``dest``; returns the kind of each."""
    from labkit.grading.release import notebook_text, read_notebook, release_notebook

    notebooks = [(p.name, read_notebook(p)) for p in _course_notebooks()]
    refs = references()
    kinds = []
    for s in range(n):
        folder = dest / f"student{s:02d}"
        folder.mkdir(parents=True)
        kind = ("reference", "released", "broken")[s % 3]
        broken_kind = BROKEN_KINDS[(s // 3) % len(BROKEN_KINDS)]
        for j, (name, nb) in enumerate(notebooks):
            if kind == "reference":
                data = nb
            elif kind == "released":
                data = release_notebook(nb, name)
            else:
                data = _broken(nb, broken_kind if broken_kind != "missing" or j == 0 else "wrong", name, refs,
                               first=j == 0)
            if data is not None:
                (folder / name).write_text(notebook_text(data), encoding="utf-8")
        kinds.append(kind if kind != "broken" else f"broken:{broken_kind}")
    return kinds


def class_of_submissions(quick: bool) -> list[dict]:
    """Grade a generated class (30 submissions; 6 with quick) with jobs=2."""
    from labkit.benchmarks.timing import row
    from labkit.grading import grade

    n = 6 if quick else 30
    if not _course_notebooks():
        return [{"name": "grading: course notebooks with exercises", "median": 0, "unit": "", "reps": 0,
                 "note": "none yet: nothing to grade"}]
    tmp = Path(tempfile.mkdtemp(prefix="labkit-bench-grading-"))
    try:
        kinds = make_class(tmp / "submissions", n)
        t0 = time.perf_counter()
        summary = grade(tmp / "submissions", tmp / "out", jobs=2, progress=False)
        seconds = time.perf_counter() - t0
        totals = {s: t for s, t, _ in summary["totals"]}
        by_kind = {}
        for s, kind in enumerate(kinds):
            by_kind.setdefault(kind.split(":")[0], []).append(totals[f"student{s:02d}"])
        full = summary["max"]
        note = ", ".join(f"{k}: {min(v):g}-{max(v):g}/{full:g}" for k, v in sorted(by_kind.items()))
        target = 900.0 * n / 30
        return [
            row(f"grading: {n} full-course submissions, --jobs 2", seconds, 1, unit="s",
                target=f"<= {target:g} s", ok=seconds <= target,
                note=f"{len(summary['exercises'])} exercises; {note}"),
            row("grading: per submission (wall, 2 jobs)", seconds / n, n, unit="s"),
        ]
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


BENCHMARKS = {"grading": class_of_submissions}
