"""Visible checks (labkit.grading.visible): per case ✓ or ✗ with the call, what came back and
what was expected in words; "not done yet" for an unsolved exercise; never an exception —
and in a real notebook kernel a wrong solution shows ✗ with its reason, and an exercise
cell that leans on another cell is warned about."""
import importlib.util
import json
import sys
import time
from pathlib import Path

import nbformat
import numpy as np
from labkit.book import notebook_client

from labkit.grading.checks import close, unordered
from labkit.grading.release import cell_source, exercise_of, notebook_text, release_notebook
from labkit.grading.visible import call, check, cosafe_formula, on_word, raises, value

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("course_wrong_for_visible", Path(__file__).with_name("wrong.py"))
wrong = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = wrong
_spec.loader.exec_module(wrong)


def report_of(capsys, *args):
    report = check(*args)
    return report, capsys.readouterr().out


def test_a_right_answer_shows_each_call_and_what_came_back(capsys):
    def double(x):
        return 2 * x

    report, out = report_of(capsys, "00-x", [call("double", 2, expect=4), call("double", np.ones(2), expect=np.full(2, 2.0),
                                                                             compare=close(1e-12), label="double(ones)")],
                            {"double": double})
    assert report and report.passed and report.done
    assert out.splitlines()[:3] == ["✓ double(2) → 4", "✓ double(ones) → array of shape (2,): [2. 2.]",
                                    "✓ 00-x: all 2 visible cases pass"]


def test_a_wrong_answer_says_what_came_back_and_in_words_what_was_expected(capsys):
    def sort(xs):
        return list(xs)

    report, out = report_of(capsys, "00-x", [call("sort", [3, 1, 2], expect=[1, 2, 3], why="the items in increasing order"),
                                             call("sort", [1], expect=[1])], {"sort": sort})
    assert not report and report.done
    assert "✗ sort([3, 1, 2]): returned [3, 1, 2] at [0]" not in out  # the comparer's words, not a diff of the answer
    line = out.splitlines()[0]
    assert line.startswith("✗ sort([3, 1, 2]): returned ") and line.endswith("— expected the items in increasing order")
    assert "[1, 2, 3]" not in line  # the expected value itself is never shown
    assert out.splitlines()[-1] == "✗ 00-x: 1 of 2 visible cases pass"


def test_an_unsolved_exercise_is_not_done_yet_in_one_line_and_partly_done_ones_say_which(capsys):
    def todo(*a):
        raise NotImplementedError()

    report, out = report_of(capsys, "00-x", [call("f", 1, expect=1), call("f", 2, expect=2)], {"f": todo})
    assert not report.done and out.splitlines()[0] == (
        "☐ 00-x: not done yet — f raises NotImplementedError; write your code in the exercise cell above")
    report, out = report_of(capsys, "00-x", [value("a", expect=1), value("b", expect=2), call("g", 1, expect=1)],
                            {"a": 1, "b": None, "g": todo})
    assert report.done and not report.passed
    assert out.splitlines()[:3] == ["✓ a", "☐ b is still None: not done yet", "☐ g raises NotImplementedError: not done yet"]


def test_it_never_raises_whatever_the_students_code_does(capsys):
    def boom(x):
        raise KeyError("where")

    def exits(x):
        raise SystemExit(3)

    def hangs(x):
        while True:
            pass

    t0 = time.perf_counter()
    report, out = report_of(capsys, "00-x", [
        call("boom", 1, expect=1), call("exits", 1, expect=1), call("hangs", 1, expect=1, seconds=0.5),
        call("missing", 1, expect=1), call("number", 1, expect=1),
        call("boom", 1, expect=1, compare=lambda got, want: 1 / 0),
    ], {"boom": boom, "exits": exits, "hangs": hangs, "number": 7})
    assert time.perf_counter() - t0 < 5
    lines = out.splitlines()
    assert lines[0] == "✗ boom(1) raised KeyError: 'where'"
    assert lines[1] == "✗ exits(1) raised SystemExit: 3"
    assert lines[2] == "✗ hangs(1): still running after 0.5 s (an endless loop?)"
    assert lines[3] == "✗ missing(1): missing is not defined — run the exercise cell above first"
    assert lines[4] == "✗ number(1): number is a int, not a function"
    _, out = report_of(capsys, "00-x", [call("ok", 1, compare=lambda got, want: 1 / 0)], {"ok": lambda x: x})
    assert "cannot be checked (ZeroDivisionError" in out
    _, out = report_of(capsys, "00-x", [None], {})  # a broken check cell itself
    assert out.startswith("✗ the visible check itself failed:")


def test_refusals_formulas_and_sets(capsys):
    def refuse(x):
        if x < 0:
            raise ValueError("negative")
        return x

    _, out = report_of(capsys, "00-x", [raises("refuse", -1, error=ValueError), raises("refuse", 1, error=ValueError,
                                                                                        why="a ValueError for 1")],
                       {"refuse": refuse})
    assert out.splitlines()[:2] == ["✓ refuse(-1) raised ValueError, as it should",
                                    "✗ refuse(1) returned 1 — expected it to raise a ValueError for 1"]
    _, out = report_of(capsys, "00-x", [value("f", compare=cosafe_formula), value("f", compare=on_word([{"a"}], True)),
                                        value("g", compare=cosafe_formula, why="a co-safe formula")],
                       {"f": "F a", "g": "G a"})
    assert out.splitlines()[:3] == ["✓ f", "✓ f", "✗ g: is 'G a', which is not co-safe (a finite plan cannot satisfy it) "
                                                  "— expected a co-safe formula"]
    _, out = report_of(capsys, "00-x", [call("s", expect=[1, 2], compare=unordered)], {"s": lambda: [2, 1]})
    assert out.startswith("✓ s() → [2, 1]")


def released(name: str) -> dict:
    return release_notebook(json.loads((ROOT / "notebooks" / name).read_text()), name)


def run(nb: dict, tmp_path) -> list:
    path = tmp_path / "nb.ipynb"
    path.write_text(notebook_text(nb))
    ran = nbformat.read(path, as_version=4)
    notebook_client(ran, timeout=300, kernel_name="python3", allow_errors=True,
                    resources={"metadata": {"path": str(ROOT / "notebooks")}}).execute()
    return ran.cells


def test_in_the_notebook_a_wrong_solution_shows_its_reason_and_a_helper_elsewhere_is_warned_about(tmp_path):
    nb, instructor = released("01_ltl_semantics.ipynb"), json.loads((ROOT / "notebooks" / "01_ltl_semantics.ipynb").read_text())
    reference = {exercise_of(c)["exercise"]: cell_source(c) for c in instructor["cells"] if exercise_of(c)}
    cells = nb["cells"]
    semantics = next(i for i, c in enumerate(cells) if (exercise_of(c) or {}).get("exercise") == "01-semantics")
    cells[semantics]["source"] = wrong.wrong_source("01-semantics", "weak next (X true at the last position)",
                                                    reference["01-semantics"])
    specs = next(i for i, c in enumerate(cells) if (exercise_of(c) or {}).get("exercise") == "01-specs")
    cells[specs]["source"] = ('spec_a = EVENTUALLY + "cup@tray"\nspec_b = "F(cup@tray & X F plate@tray)"\n'
                              'spec_c = "book@shelf U cup@tray"\nspec_d = "F(cup@tray & plate@tray)"\n'
                              'spec_e = "F cup@tray & F plate@sink & F book@shelf"\n')
    cells.insert(specs, nbformat.v4.new_code_cell('EVENTUALLY = "F "  # a helper in a cell of its own'))
    ran = run(nb, tmp_path)
    assert not [c for c in ran if any(o.get("output_type") == "error" for o in c.get("outputs", []))]
    shown = {c.metadata["labkit"]["check"]: "".join(o.get("text", "") for o in c.outputs)
             for c in ran if "check" in c.metadata.get("labkit", {})}
    assert ("✗ holds_at(X true, σ, 5): returned True, which is wrong — expected False: X is a strong next: "
            "position 5 is the last, there is no next letter") in shown["01-semantics"]
    assert "✗ 01-semantics: " in shown["01-semantics"]
    assert "✓ 01-specs: all 16 visible cases pass" in shown["01-specs"]  # in the notebook the helper is defined...
    assert ("⚠ your exercise cell uses EVENTUALLY without defining or importing it there. The grader runs the "
            "exercise cell alone") in shown["01-specs"]  # ...but the grader will not have it
