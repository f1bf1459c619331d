"""Reports: student names never collide with a report nor become formulas, nothing
run-dependent is written, and one student's unwritable report loses no other."""
import csv
import os

import pytest

from labkit.grading.grade import CaseResult, ExerciseResult, StudentResult
from labkit.grading.report import csv_cell, csv_text, feedback_markdown, stable_text, student_id, write_all


@pytest.mark.parametrize("name", ["grades.csv", "students", "feedback"])
def test_student_names_are_only_ever_inside_students(tmp_path, name):
    written, failed = write_all(tmp_path, [StudentResult(name), StudentResult("bob")], [])
    assert failed == [] and sorted(os.listdir(tmp_path)) == ["grades.csv", "students"]
    assert (tmp_path / "students" / name / "feedback.md").is_file()
    assert (tmp_path / "students" / "bob" / "results.json").is_file()


def test_one_unwritable_report_loses_no_other(tmp_path):
    (tmp_path / "students").mkdir()
    (tmp_path / "students" / "ann").write_text("in the way")  # a file where ann's folder goes
    written, failed = write_all(tmp_path, [StudentResult("ann"), StudentResult("bob")], [])
    assert len(failed) == 1 and failed[0].startswith("the reports of ann could not be written")
    assert (tmp_path / "students" / "bob" / "feedback.md").is_file() and (tmp_path / "grades.csv").is_file()


def test_cells_a_spreadsheet_would_evaluate_are_neutralised():
    for text in ("=1+1", "+1", "-1", "@SUM(A1)", "\t=1", "\r=1"):
        assert csv_cell(text) == "'" + text
    assert csv_cell("alice") == "alice" and csv_cell("1-2") == "1-2"

    class Suite:
        exercises = ()

    rows = list(csv.reader(csv_text([StudentResult('=HYPERLINK("x","y")')], [Suite()]).splitlines()))
    assert rows[1][0] == '\'=HYPERLINK("x","y")'


def test_feedback_has_no_addresses_nor_sandbox_paths():
    note = "the cell printed <Foo object at 0x7f3a2b1c9d40> and wrote /tmp/labkit-exercise-k2j3h4/home/x.txt"
    ex = ExerciseResult("01-a", "01.ipynb", 1.0, 0.0,
                        (CaseResult("c", False, "returned <object object at 0x55d1c0ffee00>", "at 0xDEADBEEF00"),),
                        note)
    page = feedback_markdown(StudentResult("ann", (ex,)))
    assert "0x7f3a" not in page and "0x55d1" not in page and "0xDEADBEEF00" not in page
    assert "labkit-exercise-" not in page and "<sandbox>" in page and "0x…" in page
    assert stable_text("0xff is fine, as is 0x1234") == "0xff is fine, as is 0x1234"


def test_student_ids_are_printable_text():
    assert student_id(os.fsdecode(b"caf\xc3\xa9")) == "café"
    assert student_id(os.fsdecode(b"bad\xff")) == "bad\\xff"
    assert student_id("two\nlines\ttab") == "two\\nlines\\ttab"
