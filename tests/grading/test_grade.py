"""Grading the fixture course: full marks for the reference, zero for the release, and
every bad kind of submission contained to the exercise it breaks."""
import csv
import json
import shutil

import pytest

from labkit.errors import GradingError
from labkit.grading import grade
from labkit.grading.grade import Limits
from labkit.grading.linux import landlock_abi

pytestmark = pytest.mark.xdist_group("fixture-class")  # one worker grades the class once

LIMITS = Limits(exercise_s=5.0, notebook_s=60.0, memory_mb=1024, output_mb=1)
FULL = {"01-square": 2.0, "01-dh": 3.0, "01-answer": 1.0, "02-sort": 2.0, "03-spec": 1.0}


@pytest.fixture(scope="module")
def graded(tmp_path_factory, course):
    root = tmp_path_factory.mktemp("grading")
    c = course.classroom(root)
    released, subs, out = c["released"], c["subs"], c["out"]
    course.submission(subs / "reference", c["instructor"])
    course.submission(subs / "released", released)
    course.submission(subs / "missing", c["instructor"], skip={"02_fixture.ipynb"})
    corrupt = course.submission(subs / "corrupt", c["instructor"])
    (corrupt / "02_fixture.ipynb").write_text("{ this is not json")
    nometa = course.submission(subs / "nometa", c["instructor"])
    nb = json.loads((nometa / "01_fixture.ipynb").read_text())
    for cell in nb["cells"]:
        cell["metadata"].pop("labkit", None)
    (nometa / "01_fixture.ipynb").write_text(json.dumps(nb))
    nested = subs / "nested" / "work" / "course"
    course.submission(nested, c["instructor"])
    bad = course.broken(c["checks"], out, c["instructor"])
    for student, replace in bad.items():
        course.submission(subs / student, c["instructor"], replace)
    before = {p.name: p.read_bytes() for p in c["checks"].iterdir()}
    summary = grade(subs, out, jobs=2, progress=False, checks=c["checks"], limits=LIMITS)
    rows = {r["student"]: r for r in csv.DictReader((out / "grades.csv").open())}
    return {"root": root, "course": c, "subs": subs, "out": out, "summary": summary, "rows": rows,
            "bad": bad, "checks_before": before}


def scores(graded, student):
    row = graded["rows"][student]
    return {k: float(row[k]) for k in FULL}


def feedback(graded, student):
    return (graded["out"] / "students" / student / "feedback.md").read_text()


def results(graded, student):
    return json.loads((graded["out"] / "students" / student / "results.json").read_text())


def broken_only(graded, student, *broken_ids):
    got = scores(graded, student)
    for ex_id, full in FULL.items():
        assert got[ex_id] == (0.0 if ex_id in broken_ids else full), (student, ex_id, got)


def test_reference_scores_full_marks(graded):
    assert scores(graded, "reference") == FULL
    assert float(graded["rows"]["reference"]["total"]) == 9.0 == float(graded["rows"]["reference"]["max"])
    assert ["reference", 9.0, 9.0] in [list(t) for t in graded["summary"]["totals"]]


def test_released_scores_zero_everywhere_and_grading_finishes(graded):
    assert scores(graded, "released") == dict.fromkeys(FULL, 0.0)
    assert "not implemented yet (raises NotImplementedError)" in feedback(graded, "released")
    assert len(graded["rows"]) == len(graded["summary"]["totals"]) == 6 + len(graded["bad"])


def test_a_notebook_below_the_student_folder_is_found(graded):
    assert scores(graded, "nested") == FULL


def test_missing_and_unreadable_notebooks_score_zero_with_a_message(graded):
    broken_only(graded, "missing", "02-sort")
    assert "notebook 02_fixture.ipynb is missing from the submission" in feedback(graded, "missing")
    broken_only(graded, "corrupt", "02-sort")
    assert "02_fixture.ipynb cannot be read" in feedback(graded, "corrupt")


def test_a_cell_that_lost_its_metadata_is_found_by_its_names(graded):
    broken_only(graded, "nometa")
    assert "graded the last cell that defines square" in feedback(graded, "nometa")


def test_an_exception_costs_its_exercise_only(graded):
    broken_only(graded, "raises", "01-square")
    text = feedback(graded, "raises")
    assert "raised an error" in text and "ValueError: boom 3" in text


@pytest.mark.parametrize("student,exercise", [("hangs", "01-square"), ("hangs_cell", "01-answer")])
def test_a_hang_costs_its_exercise_only(graded, student, exercise):
    broken_only(graded, student, exercise)
    assert "timed out after 5 s" in feedback(graded, student)


def test_exhausting_memory_costs_its_exercise_only(graded):
    broken_only(graded, "memory", "01-dh")
    assert "MemoryError: Unable to allocate 32.0 GiB" in feedback(graded, "memory")


def test_sys_exit_and_os_exit_cost_their_exercise_only(graded):
    broken_only(graded, "sysexit", "01-answer")
    assert "SystemExit: 3" in feedback(graded, "sysexit")
    broken_only(graded, "osexit", "01-dh")
    assert "ended (exit code 0) before finishing" in feedback(graded, "osexit")


def test_flooding_the_output_costs_its_exercise_only(graded):
    broken_only(graded, "flood", "01-square")
    assert "OSError: [Errno 27] File too large" in feedback(graded, "flood")


def test_deleting_files_costs_its_exercise_only(graded):
    broken_only(graded, "deletes", "01-square")
    c = graded["course"]
    if landlock_abi():  # the sandbox may write only below its own copy of the folder
        assert (c["checks"] / "nb01.py").is_file() and (c["instructor"] / "01_fixture.ipynb").is_file()
        assert (graded["subs"] / "deletes" / "01_fixture.ipynb").is_file()


def test_a_fake_results_file_gains_nothing(graded):
    broken_only(graded, "fake", "01-square")
    res = results(graded, "fake")
    assert res["score"] == 7.0 and sum(t["max_score"] for t in res["tests"]) == 9.0
    assert float(graded["rows"]["fake"]["total"]) == 7.0


def test_editing_a_test_file_gains_nothing(graded):
    broken_only(graded, "edits", "01-square")
    after = {p.name: p.read_bytes() for p in graded["course"]["checks"].iterdir()}
    if landlock_abi():
        assert after == graded["checks_before"]
        assert graded["summary"]["warnings"] == []


def test_signalling_the_grader_is_refused_and_costs_nothing_else(graded):
    broken_only(graded, "signals", "01-square")


@pytest.mark.parametrize("student", ["cheat_import", "cheat_dynamic"])
def test_calling_the_reference_earns_no_points(graded, student):
    broken_only(graded, student, "01-dh")
    text = feedback(graded, student)
    assert "uses labkit's reference implementation of this exercise (labkit.robot.dh.dh_transform)" in text


def test_gradescope_results_format(graded):
    res = results(graded, "raises")
    assert set(res) >= {"score", "tests"} and res["score"] == 7.0
    for t in res["tests"]:
        assert set(t) >= {"name", "score", "max_score", "output"}
        assert isinstance(t["score"], float) and isinstance(t["output"], str)
    square = next(t for t in res["tests"] if t["name"].startswith("01-square"))
    assert square["score"] == 0.0 and square["max_score"] == 2.0 and "ValueError: boom" in square["output"]


def test_grading_twice_gives_the_same_reports(graded, tmp_path):
    subs = tmp_path / "again"
    for student in ("reference", "raises", "fake", "cheat_dynamic", "missing"):
        shutil.copytree(graded["subs"] / student, subs / student)
    out = tmp_path / "out"
    grade(subs, out, jobs=1, progress=False, checks=graded["course"]["checks"], limits=LIMITS)
    for student in ("reference", "raises", "cheat_dynamic", "missing"):
        for report in ("feedback.md", "results.json"):
            assert (out / "students" / student / report).read_bytes() == \
                (graded["out"] / "students" / student / report).read_bytes()


def test_bad_arguments_are_grading_errors(tmp_path, graded):
    with pytest.raises(GradingError, match="not a folder of submissions"):
        grade(tmp_path / "nope", tmp_path / "out", checks=graded["course"]["checks"])
    (tmp_path / "empty").mkdir()
    with pytest.raises(GradingError, match="no student folders"):
        grade(tmp_path / "empty", tmp_path / "out", checks=graded["course"]["checks"])
    with pytest.raises(GradingError, match="no hidden checks"):
        grade(graded["subs"], tmp_path / "out", checks=tmp_path / "no-checks")
    with pytest.raises(GradingError, match="written among the submissions"):
        grade(graded["subs"], graded["subs"], checks=graded["course"]["checks"])


def test_cli_grade_prints_totals_and_json(graded, tmp_path, monkeypatch, capsys):
    from labkit.cli import main

    subs = tmp_path / "one"
    shutil.copytree(graded["subs"] / "reference", subs / "reference")
    monkeypatch.setenv("LABKIT_CHECKS", str(graded["course"]["checks"]))
    assert main(["grade", str(subs), "--out", str(tmp_path / "o"), "--jobs", "2"]) == 0
    assert "reference                     9 / 9" in capsys.readouterr().out
    assert main(["grade", str(subs), "--out", str(subs / "grades"), "--json"]) == 0
    capsys.readouterr()
    assert main(["grade", str(subs), "--out", str(subs / "grades"), "--json"]) == 0  # not graded as a student
    summary = json.loads(capsys.readouterr().out)
    assert summary["totals"] == [["reference", 9.0, 9.0]] and summary["max"] == 9.0
    assert main(["grade", str(tmp_path / "nothing"), "--out", str(tmp_path / "o")]) == 2
    assert "labkit: error:" in capsys.readouterr().err


def test_the_notebook_time_limit_stops_later_exercises(graded, tmp_path):
    from labkit.grading import checks as checks_api
    from labkit.grading.grade import grade_student

    suite = {nc.notebook: nc for nc in checks_api.load(graded["course"]["checks"])}
    nb1, sub = "01_fixture.ipynb", tmp_path / "slow"
    sub.mkdir()
    src = json.loads((graded["course"]["instructor"] / nb1).read_text())
    for cell in src["cells"]:
        if cell.get("metadata", {}).get("labkit", {}).get("exercise") == "01-square":
            cell["source"] = "def square(x):\n    while True:\n        pass\n"
    (sub / nb1).write_text(json.dumps(src))
    results = grade_student(sub, [suite[nb1]], Limits(exercise_s=2.0, notebook_s=2.5))
    by_id = {r.id: r for r in results.exercises}
    assert by_id["01-square"].score == 0 and "timed out after 2 s" in by_id["01-square"].note
    for later in ("01-dh", "01-answer"):
        assert by_id[later].score == 0 and "time limit (2.5 s) was used up" in by_id[later].note


def test_the_grader_says_at_start_what_it_could_not_enable(graded, tmp_path, monkeypatch):
    import importlib

    grade_module = importlib.import_module("labkit.grading.grade")
    from labkit.grading.grade import confinement_warnings

    everything = {"landlock": 7, "seccomp": True, "capabilities": True, "pid_namespace": True,
                  "net_namespace": True, "cgroup": True, "root": True}
    assert confinement_warnings(everything) == []
    laptop = {"landlock": 3, "seccomp": True, "capabilities": False, "pid_namespace": False,
              "net_namespace": False, "cgroup": False, "root": False}
    said = " | ".join(confinement_warnings(laptop))
    assert "Landlock ABI 3 < 6" in said and "no cgroup" in said and "no PID namespace" in said
    assert "network" not in said  # the seccomp filter refuses sockets without root
    assert "can read and write every file" in confinement_warnings({**laptop, "landlock": 0})[0]

    subs = tmp_path / "one"
    shutil.copytree(graded["subs"] / "reference", subs / "reference")
    events = []
    real = grade_module.grade_student
    monkeypatch.setattr(grade_module, "grade_student", lambda *a, **k: (events.append("graded"), real(*a, **k))[1])
    summary = grade(subs, tmp_path / "out", checks=graded["course"]["checks"], limits=LIMITS, landlock=False,
                    on_warning=lambda text: events.append(text))
    assert events[0].startswith("no Landlock") and events.index("graded") > 0
    assert summary["landlock"] == 0 and summary["confinement"]["landlock"] == 0
