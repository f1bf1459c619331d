"""``labkit course check``: the course as committed holds together, and each kind of
editing mistake an instructor can make is reported with its notebook and cell."""
import json
import shutil
from pathlib import Path

import pytest

from labkit.cli import main
from labkit.grading.course import check_course
from labkit.grading.release import exercise_of, notebook_text

ROOT = Path(__file__).resolve().parents[2]


def test_the_committed_course_has_no_problem():
    assert [str(p) for p in check_course(ROOT / "notebooks", ROOT / "tests" / "checks")] == []


@pytest.fixture
def course(tmp_path):
    shutil.copytree(ROOT / "notebooks", tmp_path / "notebooks")
    shutil.copytree(ROOT / "tests" / "checks", tmp_path / "checks")
    return tmp_path


def edit(course, name, change):
    path = course / "notebooks" / name
    nb = json.loads(path.read_text())
    change(nb)
    path.write_text(notebook_text(nb))


def first_exercise(nb):
    return next(i for i, c in enumerate(nb["cells"]) if exercise_of(c))


def problems(course):
    return [str(p) for p in check_course(course / "notebooks", course / "checks")]


def test_an_exercise_that_leans_on_another_cell_is_reported(course):
    def change(nb):
        i = first_exercise(nb)
        nb["cells"][i]["source"] = "".join(nb["cells"][i]["source"]) + "\n_ = helper_from_elsewhere(1)\n"
    edit(course, "03_abstraction.ipynb", change)
    found = problems(course)
    assert len(found) == 1 and "uses names it does not define: ['helper_from_elsewhere']" in found[0]
    assert found[0].startswith("03_abstraction.ipynb cell ")


def test_metadata_mistakes_are_reported(course):
    def change(nb):
        i = first_exercise(nb)
        nb["cells"][i]["metadata"]["labkit"]["points"] = 7            # the checks say otherwise
        nb["cells"][i + 1]["metadata"] = {}                             # the visible check lost its tag
    edit(course, "05_vfi_geometry.ipynb", change)
    found = " | ".join(problems(course))
    assert "7 points in the notebook" in found and "is not its visible check" in found


def test_a_duplicate_id_a_bad_id_and_a_stale_check_are_reported(course):
    def change(nb):
        ids = [i for i, c in enumerate(nb["cells"]) if exercise_of(c)]
        first = nb["cells"][ids[0]]["metadata"]["labkit"]["exercise"]
        nb["cells"][ids[1]]["metadata"]["labkit"]["exercise"] = first
    edit(course, "02_dfa_construction.ipynb", change)
    edit(course, "06_constrained_controller.ipynb",
         lambda nb: nb["cells"][first_exercise(nb)]["metadata"]["labkit"].update(exercise="6-QP"))
    found = " | ".join(problems(course))
    assert "exercise 02-progression again" in found
    assert "exercise id '6-QP' is not '06-slug'" in found
    assert "hidden checks for 06-assemble, which no cell declares" in found   # its cell lost its id


def test_outputs_and_hand_formatting_are_reported(course):
    path = course / "notebooks" / "01_ltl_semantics.ipynb"
    nb = json.loads(path.read_text())
    code = next(c for c in nb["cells"] if c["cell_type"] == "code")
    code["outputs"] = [{"output_type": "stream", "name": "stdout", "text": ["hello\n"]}]
    code["execution_count"] = 3
    path.write_text(json.dumps(nb, indent=2))
    found = " | ".join(problems(course))
    assert "has outputs or an execution count" in found and "not written canonically" in found


def test_the_command_exits_1_and_prints_each_problem(course, capsys):
    edit(course, "07_pick_and_place.ipynb", lambda nb: nb["cells"][first_exercise(nb) + 1].update(metadata={}))
    assert main(["course", "check", "--notebooks", str(course / "notebooks"), "--checks", str(course / "checks")]) == 1
    out = capsys.readouterr()
    check_cell = first_exercise(json.loads((course / "notebooks" / "07_pick_and_place.ipynb").read_text())) + 1
    assert f"07_pick_and_place.ipynb cell {check_cell}: the cell right after exercise 07-phases" in out.out
    assert "2 problem(s)" in out.err  # the untagged check cell also reads the student's answer
    assert main(["course", "check", "--notebooks", str(course / "nowhere")]) == 2
    assert "notebooks folder" in capsys.readouterr().err
