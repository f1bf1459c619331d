"""``labkit student-edition``: the folder students get holds the released course and labkit,
installs from its own environment.txt, runs every notebook to the end with every exercise
"not done yet" — and holds no answer anywhere outside labkit's own source."""
import json
import shutil
import subprocess
from pathlib import Path

import pytest

from labkit.cli import main
from labkit.errors import GradingError
from labkit.grading.edition import answers, leaks, scanned, student_edition
from labkit.grading.release import exercise_of, read_notebook, release
from labkit.paper import CITATION

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOKS = ROOT / "notebooks"
OWN_TASK = "E(salad@pers & X E(salad@pers & pen@pers))"  # the 07-own-task answer


@pytest.fixture(scope="module")
def edition(tmp_path_factory):
    out = tmp_path_factory.mktemp("edition") / "course"
    assert main(["student-edition", "--out", str(out)]) == 0
    return out


def test_it_holds_the_released_notebooks_labkit_and_the_two_commands(edition, tmp_path):
    names = sorted(p.name for p in NOTEBOOKS.glob("*.ipynb"))
    assert sorted(p.name for p in (edition / "notebooks").iterdir()) == names
    for path in release(NOTEBOOKS, tmp_path / "released"):
        assert (edition / "notebooks" / path.name).read_bytes() == path.read_bytes()
    top = sorted(p.name for p in edition.iterdir())
    assert top == [".gitignore", "README.md", "assets", "environment.txt", "labkit", "notebooks", "pyproject.toml"]
    assert (edition / "labkit" / "grading" / "visible.py").is_file()
    assert (edition / "assets" / "jaco" / "jaco2_j2n6s300.urdf").is_file()
    assert not list(edition.rglob("checks")) and not list(edition.rglob("test_*.py"))
    assert (edition / "environment.txt").read_text() == (ROOT / "environment.txt").read_text()
    assert (edition / "environment.txt").read_text().split()[-2:] == ["-e", "."]
    readme = (edition / "README.md").read_text()
    assert CITATION in readme
    assert "python3.11 -m venv .venv && .venv/bin/pip install -r environment.txt" in readme
    assert ".venv/bin/jupyter lab notebooks/" in readme and "runs each exercise cell alone" in readme
    for path in (edition / "notebooks").iterdir():  # every exercise a stub, every solution gone
        for cell in read_notebook(path)["cells"]:
            text = "".join(cell["source"])
            assert "BEGIN SOLUTION" not in text and "HIDDEN TESTS" not in text
            if exercise_of(cell):
                assert "# YOUR CODE HERE" in text


def test_no_answer_appears_outside_labkits_own_source(edition):
    texts = [t for _, t in answers(NOTEBOOKS)]
    assert OWN_TASK in texts and 'spec_b = "F(cup@tray & X F plate@tray)"' in texts
    assert "return disj(progress_one(formula.right, letter)," in texts and len(texts) > 150
    files = {p.relative_to(edition).as_posix() for p in scanned(edition)}
    assert "README.md" in files and "notebooks/07_pick_and_place.ipynb" in files and "assets/scenes/assistive.toml" in files
    assert not any(f.startswith("labkit/") for f in files)
    assert leaks(edition, NOTEBOOKS) == []


def test_the_scan_finds_an_answer_wherever_it_is_planted(edition, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(edition, copy)
    with (copy / "README.md").open("a") as f:
        f.write("\nHint: return [(\"reach\", action.lower()), (gripper, None), (\"reach\", \"travel\")]\n")
    nb = json.loads((copy / "notebooks" / "00_tour.ipynb").read_text())
    nb["cells"][0]["source"].append(f"\nTry `{OWN_TASK}`.")
    (copy / "notebooks" / "00_tour.ipynb").write_text(json.dumps(nb, indent=1))
    found = leaks(copy, NOTEBOOKS)
    assert any(f.startswith("README.md:") and "07-phases" in f for f in found)
    assert any(f.startswith("notebooks/00_tour.ipynb:") and "07-own-task" in f for f in found)


def test_an_answer_left_in_a_notebook_stops_the_build_and_nothing_is_written(tmp_path):
    src = tmp_path / "instructor"
    shutil.copytree(NOTEBOOKS, src)
    nb = json.loads((src / "07_pick_and_place.ipynb").read_text())
    nb["cells"][-1]["source"] = list(nb["cells"][-1]["source"]) + [f"\nThe answer: `{OWN_TASK}`."]
    (src / "07_pick_and_place.ipynb").write_text(json.dumps(nb, indent=1, sort_keys=True, ensure_ascii=False) + "\n")
    with pytest.raises(GradingError, match=r"answer\(s\) would be handed out: notebooks/07_pick_and_place.ipynb:\d+: "
                                           r"07-own-task"):
        student_edition(tmp_path / "out", src)
    assert not (tmp_path / "out").exists()
    assert main(["student-edition", "--out", str(tmp_path / "out"), "--notebooks", str(src)]) == 2


def test_a_folder_in_use_is_refused(tmp_path, capsys):
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("mine")
    assert main(["student-edition", "--out", str(tmp_path / "busy")]) == 2
    assert "needs a new or empty folder" in capsys.readouterr().err
    assert (tmp_path / "busy" / "notes.txt").read_text() == "mine"


BROWSER_NOTEBOOKS = ("06_constrained_controller.ipynb", "07_pick_and_place.ipynb")  # as in conftest.py


def test_it_installs_from_its_own_environment_and_every_notebook_runs_to_the_end_unsolved(installed_edition):
    """A fresh virtual environment from the edition's own environment.txt (conftest.py); the
    released notebooks run there (LABKIT_FAST) with no error cell, each exercise "not done
    yet" — these headless, 06 and 07 in JupyterLab (test_jupyterlab.py)."""
    edition, py, env = installed_edition
    runner = Path(__file__).with_name("run_notebooks.py")
    paths = sorted(p for p in (edition / "notebooks").glob("*.ipynb") if p.name not in BROWSER_NOTEBOOKS)
    assert len(paths) + len(BROWSER_NOTEBOOKS) == len(list(NOTEBOOKS.glob("*.ipynb")))
    halves = [paths[i::2] for i in range(2)]  # two kernels at a time
    runs = [subprocess.Popen([str(py), str(runner), *map(str, half)], cwd=edition, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env={**env, "LABKIT_FAST": "1", "MPLBACKEND": "Agg"})
            for half in halves]
    ran = {}
    for run in runs:
        stdout, stderr = run.communicate(timeout=1800)
        assert run.returncode == 0, stderr[-3000:]
        report = json.loads(stdout.splitlines()[-1])
        assert Path(report["labkit"]).resolve().is_relative_to(edition.resolve())  # the edition's labkit, not ours
        ran.update(report["notebooks"])
    for path in paths:
        ran_one = ran[path.name]
        assert ran_one["errors"] == {}, f"{path.name}: {ran_one['errors']}"
        ids = [exercise_of(c)["exercise"] for c in read_notebook(path)["cells"] if exercise_of(c)]
        for ex_id in ids:
            assert any(line.startswith(f"☐ {ex_id}: not done yet") for line in ran_one["todo"]), (path.name, ran_one)
