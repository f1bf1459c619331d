"""The hidden checks tell right from nearly right.

For every exercise, tests/course/wrong.py holds plausible wrong solutions (the reference
cell with one student mistake: BFS for Dijkstra, weak next, Until and Release swapped, a
Jacobian's sign flipped, the cylinder switch's conditions swapped, an off-by-one in plan
extraction, ...) and a trivial answer. They are graded by the real grader, in its sandbox,
against tests/checks. Each wrong solution must lose points where it is wrong and keep at
most a third of the points of what it gets wrong: an exercise's cases are split into
*parts* — each graded name (a function, or one of several answers), and an exercise's
refusals of bad input — and a wrong part earns at most a third of that part's share. Most
exercises have one part; there, a wrong solution earns at most a third of the exercise.
A trivial answer earns nothing.
"""
import importlib.util
import json
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from labkit.grading import checks as checks_api
from labkit.grading.grade import grade_student
from labkit.grading.release import cell_source, exercise_of, notebook_text, read_notebook

ROOT = Path(__file__).resolve().parents[2]
CHECKS = ROOT / "tests" / "checks"
_spec = importlib.util.spec_from_file_location("course_wrong_solutions", Path(__file__).with_name("wrong.py"))
wrong = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = wrong
_spec.loader.exec_module(wrong)


def course() -> dict:
    """notebook name -> its instructor JSON, for every notebook with exercises."""
    out = {}
    for path in sorted((ROOT / "notebooks").glob("*.ipynb")):
        nb = read_notebook(path)
        if any(exercise_of(c) for c in nb["cells"]):
            out[path.name] = nb
    return out


def reference_cells(notebooks) -> dict:
    """exercise id -> the reference source of its cell."""
    return {exercise_of(c)["exercise"]: cell_source(c) for nb in notebooks.values() for c in nb["cells"]
            if exercise_of(c)}


def part(case) -> str:
    """The part of an exercise a case belongs to: its graded name, or "refusals" for a
    case that asks for an error."""
    return "refusals" if case.raises is not None else case.target


def part_scores(result, prep) -> dict:
    """part -> (its share of the exercise's weight, the fraction of it that ``result`` passed)."""
    if len(result.cases) == 1 and result.cases[0].name == f"all {len(prep.cases)} cases" and len(prep.cases) > 1:
        passed = set()  # condensed feedback: every case failed alike
    else:
        passed = {c.name for c in result.cases if c.passed}
    weights, got = {}, {}
    for c in prep.cases:
        weights[part(c)] = weights.get(part(c), 0.0) + c.weight
        got[part(c)] = got.get(part(c), 0.0) + (c.weight if c.name in passed else 0.0)
    total = sum(weights.values())
    return {p: (weights[p] / total, got[p] / weights[p]) for p in weights}


def allowed(scores: dict) -> float:
    """The most a wrong solution may keep, as a fraction of the exercise: every part it gets
    right, and a third of every part it gets wrong."""
    return sum(share * (1.0 if kept == 1.0 else 1 / 3) for share, kept in scores.values())


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    """(exercise, mistake) -> (ExerciseResult, Prepared): one student per k-th mistake of
    every exercise, and one student with every trivial answer, graded by the grader."""
    notebooks, root = course(), tmp_path_factory.mktemp("wrong")
    refs = reference_cells(notebooks)
    suite = checks_api.load(CHECKS)
    preps = {p.exercise.id: p for nc in suite for p in nc.exercises}
    rounds = max(len(m) for m in wrong.WRONG.values())
    students = {}
    for k in range(rounds + 1):
        cells = {}
        for ex, mistakes in wrong.WRONG.items():
            names = list(mistakes)
            if k < rounds and k < len(names):
                cells[ex] = (names[k], wrong.wrong_source(ex, names[k], refs[ex]))
            elif k == rounds:
                cells[ex] = ("trivial", wrong.TRIVIAL[ex])
        folder = root / (f"mistake{k}" if k < rounds else "trivial")
        folder.mkdir()
        for name, nb in notebooks.items():
            nb = json.loads(json.dumps(nb))
            for c in nb["cells"]:
                meta = exercise_of(c)
                if meta and meta["exercise"] in cells:
                    c["source"] = cells[meta["exercise"]][1]
            (folder / name).write_text(notebook_text(nb), encoding="utf-8")
        students[folder] = {ex: m for ex, (m, _) in cells.items()}
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = dict(zip(students, pool.map(lambda f: grade_student(f, suite), students)))
    out = {}
    for folder, mistakes in students.items():
        for ex in results[folder].exercises:
            if ex.id in mistakes:
                out[(ex.id, mistakes[ex.id])] = (ex, preps[ex.id])
    return out


def table(graded) -> str:
    """The wrong-solution table: exercise, mistake, score / points, and what each part kept."""
    lines = []
    for (ex_id, mistake), (result, prep) in graded.items():
        parts = ", ".join(f"{p} {kept:.0%}" for p, (_, kept) in part_scores(result, prep).items())
        lines.append(f"{ex_id:22} {result.score:6.3g} / {result.points:g}  {mistake}  [{parts}]")
    return "\n".join(lines)


def test_every_exercise_has_plausible_wrong_solutions_and_a_trivial_answer():
    ids = set(reference_cells(course()))
    assert set(wrong.WRONG) == ids and set(wrong.TRIVIAL) == ids
    assert all(len(m) >= 3 for m in wrong.WRONG.values())


def test_a_wrong_solution_keeps_at_most_a_third_of_what_it_gets_wrong(graded):
    too_high, unnoticed = [], []
    for (ex_id, mistake), (result, prep) in graded.items():
        if mistake == "trivial":
            continue
        scores = part_scores(result, prep)
        if all(kept == 1.0 for _, kept in scores.values()):
            unnoticed.append(f"{ex_id}: {mistake}")
        elif result.score > result.points * allowed(scores) + 1e-3:
            too_high.append(f"{ex_id}: {mistake}: {result.score:g} of {result.points:g}")
    assert not unnoticed, f"the hidden checks do not notice: {unnoticed}\n{table(graded)}"
    assert not too_high, f"nearly right scores too much: {too_high}\n{table(graded)}"


def test_a_single_part_exercise_gives_a_wrong_solution_at_most_a_third(graded):
    for (ex_id, mistake), (result, prep) in graded.items():
        if mistake != "trivial" and len(part_scores(result, prep)) == 1:
            assert result.score <= result.points / 3 + 1e-3, f"{ex_id}: {mistake}\n{table(graded)}"


def test_a_trivial_answer_scores_zero(graded):
    high = [f"{ex_id}: {result.score:g}" for (ex_id, m), (result, _) in graded.items()
            if m == "trivial" and result.score > 0]
    assert not high, f"trivial answers that earn points: {high}\n{table(graded)}"


def test_no_many_input_case_can_be_passed_by_a_constant():
    """Every case over many inputs mixes outcomes, so it exercises the function: no single
    answer is right for all of its inputs."""
    same = []
    for nc in checks_api.load(CHECKS):
        for prep in nc.exercises:
            for c, want in zip(prep.cases, prep.expected):
                if c.each is not None and len(c.each) > 1:
                    if len({repr(w) for w in want}) == 1:
                        same.append(f"{prep.exercise.id}: {c.name}")
    assert not same, same


def test_random_search_graphs_have_a_reachable_goal_but_for_the_no_goal_ones():
    prep = next(p for nc in checks_api.load(CHECKS) for p in nc.exercises if p.exercise.id == "04-search")
    case, want = next((c, w) for c, w in zip(prep.cases, prep.expected) if c.name.startswith("30 random"))
    unreachable = [k for k, (cost, *_rest) in enumerate(want) if cost is None]
    assert unreachable == [0, 10, 20]  # every tenth graph is the no-goal case; every other has a path
