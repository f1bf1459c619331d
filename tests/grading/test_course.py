"""The course's own notebooks against their hidden checks (whatever notebooks exist):
every exercise has checks, reference notebooks score full marks, released ones zero,
and the exercise conventions the grader relies on hold."""
import ast
import builtins
import json
import shutil
from pathlib import Path

import pytest

from labkit.benchmarks.grading import cheat, references
from labkit.grading import checks as checks_api
from labkit.grading import grade, release
from labkit.grading.course import bound_names
from labkit.grading.release import cell_source, exercise_of, release_notebook

pytestmark = pytest.mark.xdist_group("course-class")  # one worker grades the class once

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOKS = ROOT / "notebooks"
CHECKS = ROOT / "tests" / "checks"


def course_exercises() -> dict:
    """notebook name -> {exercise id: metadata} for every notebook with exercise cells."""
    found = {}
    for path in sorted(NOTEBOOKS.glob("*.ipynb")):
        nb = json.loads(path.read_text())
        metas = [exercise_of(c) for c in nb["cells"]]
        exercises = {m["exercise"]: m for m in metas if m}
        if exercises:
            found[path.name] = exercises
    return found


def declared() -> dict:
    """notebook name -> {exercise id: Exercise} of the hidden-check modules (not prepared)."""
    out = {}
    for module in checks_api.declared(CHECKS):
        out.setdefault(module.notebook, {}).update({ex.id: ex for ex in module.exercises})
    return out


def test_every_exercise_of_the_course_has_hidden_checks_and_no_check_is_stale():
    course, checks = course_exercises(), declared()
    for notebook, exercises in course.items():
        have = checks.get(notebook, {})
        missing = sorted(set(exercises) - set(have))
        assert not missing, f"{notebook}: exercises without hidden checks in tests/checks: {missing}"
        for ex_id, meta in exercises.items():
            assert float(meta.get("points", -1)) == have[ex_id].points, \
                f"{notebook} {ex_id}: {meta.get('points')} points in the notebook, {have[ex_id].points} in the checks"
    for notebook, exercises in checks.items():
        stale = sorted(set(exercises) - set(course.get(notebook, {})))
        assert not stale, f"tests/checks declares exercises that {notebook} does not have: {stale}"
    for nc in checks_api.load(CHECKS):  # every graded name is one the cell's metadata lists
        for prep in nc.exercises:
            names = set(course[nc.notebook][prep.exercise.id].get("names", []))
            targets = {c.target for c in prep.cases}
            assert targets <= names, f"{prep.exercise.id}: checks grade {sorted(targets - names)}, not in names"


@pytest.mark.parametrize("notebook", sorted(course_exercises()) or ["(no notebook has exercises yet)"])
def test_exercise_cells_follow_the_conventions(notebook):
    """Self-contained exercise cells; later cells never use the student's names; the
    released notebook is valid Python everywhere and, up to the first exercise, the
    instructor's (which tests/test_notebooks.py runs), so it runs up to there."""
    path = NOTEBOOKS / notebook
    assert path.is_file(), "the course has no notebook with exercise cells yet"
    nb = json.loads(path.read_text())
    problems = []
    for i, cell in enumerate(nb["cells"]):
        meta = exercise_of(cell)
        if cell.get("cell_type") != "code" or meta is None:
            continue
        tree = ast.parse(cell_source(cell))
        free = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Load)}
        free -= bound_names(tree) | set(dir(builtins))
        if free:
            problems.append(f"cell {i} ({meta['exercise']}) uses names it does not define: {sorted(free)}")
        following = nb["cells"][i + 1].get("metadata", {}).get("labkit", {}) if i + 1 < len(nb["cells"]) else {}
        if following.get("check") != meta["exercise"]:
            problems.append(f"cell {i + 1}, right after exercise {meta['exercise']}, is not its visible check "
                            f"(metadata {{\"labkit\": {{\"check\": \"{meta['exercise']}\"}}}})")
        names = set(meta.get("names", []))
        for j in range(i + 1, len(nb["cells"])):
            later = nb["cells"][j]
            if later.get("cell_type") != "code" or "check" in later.get("metadata", {}).get("labkit", {}):
                continue
            t = ast.parse(cell_source(later))
            if exercise_of(later) is None:
                used = {n.id for n in ast.walk(t) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Load)}
                if used & names:
                    problems.append(f"cell {j} uses {sorted(used & names)}, the student's answer to "
                                    f"{meta['exercise']}, without the visible-check metadata "
                                    f"{{\"labkit\": {{\"check\": \"{meta['exercise']}\"}}}} (other later "
                                    f"cells should use labkit's reference)")
            names -= bound_names(t)  # rebound (e.g. imported from labkit) from here on
    released = release_notebook(nb, notebook)
    first = next(i for i, c in enumerate(nb["cells"]) if exercise_of(c))
    assert released["cells"][:first] == nb["cells"][:first], "the release changed cells before the first exercise"
    for i, cell in enumerate(released["cells"]):
        if cell.get("cell_type") == "code":
            try:
                compile(cell_source(cell), f"{notebook} cell {i}", "exec")
            except SyntaxError as exc:
                problems.append(f"released cell {i} is not valid Python: {exc}")
    assert not problems, f"{notebook}: " + "; ".join(problems)


MUTANT = """


def _labkit_mutant(r):
    # a wrong answer of the same kind: every hidden comparison of values must notice it
    import numpy as _np
    if isinstance(r, bool):
        return not r
    if isinstance(r, (int, float)):
        return r + 1
    if isinstance(r, _np.ndarray):
        return r + 1.0 if r.size else _np.ones(1)
    if isinstance(r, str):
        return r + " & false"
    if isinstance(r, (set, frozenset)):
        return type(r)(set(r) | {("mutant", 1)})
    if isinstance(r, dict) and "accepting" in r:
        return {**r, "accepting": [s for s in range(r["states"]) if s not in r["accepting"]]}
    if isinstance(r, list):
        return r[:-1] if r else [None]
    if isinstance(r, tuple):
        return tuple(_labkit_mutant(x) for x in r)
    if r is None:
        return 0
    from labkit.ltl import Formula, Not
    return Not(r) if isinstance(r, Formula) else r


for _name in NAMES_PLACEHOLDER:
    _orig = globals()[_name]
    globals()[_name] = ((lambda f: lambda *a, **k: _labkit_mutant(f(*a, **k)))(_orig)
                        if callable(_orig) else _labkit_mutant(_orig))
"""


def mutant_notebook(nb: dict) -> dict:
    """The notebook with every exercise's answers replaced by wrong ones of the same kind."""
    out = json.loads(json.dumps(nb))
    for cell in out["cells"]:
        meta = exercise_of(cell)
        if meta is not None:
            cell["source"] = cell_source(cell) + MUTANT.replace("NAMES_PLACEHOLDER", repr(list(meta.get("names", []))))
    return out


@pytest.fixture(scope="module")
def course_graded(tmp_path_factory):
    course = course_exercises()
    root = tmp_path_factory.mktemp("course")
    subs, out = root / "submissions", root / "out"
    (subs / "reference").mkdir(parents=True)
    (subs / "mutant").mkdir(parents=True)
    (subs / "cheat").mkdir(parents=True)
    refs = references()
    for name in course:
        shutil.copy(NOTEBOOKS / name, subs / "reference" / name)
        nb = json.loads((NOTEBOOKS / name).read_text())
        (subs / "mutant" / name).write_text(json.dumps(mutant_notebook(nb)))
        for cell in nb["cells"]:
            if exercise_of(cell):
                cell["source"] = cheat(cell_source(cell), refs.get(exercise_of(cell)["exercise"], {}))
        (subs / "cheat" / name).write_text(json.dumps(nb))
    release(subs / "reference", subs / "released") if course else (subs / "released").mkdir()
    summary = grade(subs, out, jobs=2, progress=False, checks=CHECKS) if course else None
    return course, out, summary


def test_reference_notebooks_score_full_marks_and_released_ones_zero(course_graded):
    course, out, summary = course_graded
    assert course, "the course has no notebook with exercise cells yet"
    import csv

    rows = {r["student"]: r for r in csv.DictReader((out / "grades.csv").open())}
    ids = [ex_id for exercises in course.values() for ex_id in exercises]
    feedback = (out / "students" / "reference" / "feedback.md").read_text()
    for ex_id in ids:
        meta = next(ex for exercises in course.values() for k, ex in exercises.items() if k == ex_id)
        assert float(rows["reference"][ex_id]) == float(meta["points"]), f"{ex_id}:\n{feedback}"
        assert float(rows["released"][ex_id]) == 0.0, ex_id


def test_every_exercise_loses_points_for_wrong_answers(course_graded):
    """The hidden checks can fail: answers of the right kind but wrong value lose points."""
    course, out, summary = course_graded
    assert course, "the course has no notebook with exercises yet"
    import csv

    rows = {r["student"]: r for r in csv.DictReader((out / "grades.csv").open())}
    feedback = (out / "students" / "mutant" / "feedback.md").read_text()
    for exercises in course.values():
        for ex_id, meta in exercises.items():
            assert float(rows["mutant"][ex_id]) < float(meta["points"]), f"{ex_id} is blind to wrong answers"
    assert "uses labkit's reference" not in feedback and "raised an error" not in feedback


def test_solutions_that_call_labkits_reference_earn_nothing(course_graded):
    course, out, summary = course_graded
    assert course, "the course has no notebook with exercises yet"
    import csv

    rows = {r["student"]: r for r in csv.DictReader((out / "grades.csv").open())}
    feedback = (out / "students" / "cheat" / "feedback.md").read_text()
    cheated = [ex_id for ex_id, refs in references().items()
               if any(g is not None and "." not in spec.partition(":")[2] for g, spec in refs.items())]
    assert cheated
    for ex_id in cheated:
        assert float(rows["cheat"][ex_id]) == 0.0, ex_id
        assert f"### {ex_id}: 0 /" in feedback
    assert feedback.count("a solution that calls the reference earns no points") == len(cheated)
