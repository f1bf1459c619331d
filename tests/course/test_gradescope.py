"""``labkit gradescope --out autograder.zip``: the bundle Gradescope expects, tested the way
Gradescope uses it — unpacked into ``<root>/source``, ``setup.sh`` run there (a fresh venv
with the pinned environment), then ``run_autograder`` for a reference, a released and a
broken submission in ``<root>/submission``, each writing ``<root>/results/results.json``."""
import json
import os
import shutil
import stat
import subprocess
import zipfile
from pathlib import Path

import pytest

from labkit.cli import main
from labkit.grading.checks import load
from labkit.grading.release import release

ROOT = Path(__file__).resolve().parents[2]
CHECKS = ROOT / "tests" / "checks"


def course_points() -> dict:
    """exercise id -> points, from the hidden checks."""
    return {p.exercise.id: p.exercise.points for nc in load(CHECKS) for p in nc.exercises}


@pytest.fixture(scope="module")
def autograder(tmp_path_factory):
    """A Gradescope-like root: the bundle unpacked in ``source/`` and its ``setup.sh`` run."""
    base = tmp_path_factory.mktemp("gradescope")
    assert main(["gradescope", "--out", str(base / "autograder.zip")]) == 0
    root = base / "autograder"
    with zipfile.ZipFile(base / "autograder.zip") as z:
        z.extractall(root / "source")
        modes = {i.filename: i.external_attr >> 16 for i in z.infolist()}
    for name in ("setup.sh", "run_autograder"):  # zipfile does not restore modes; Gradescope does
        assert modes[name] & stat.S_IXUSR, f"{name} is not executable in the zip"
        (root / "source" / name).chmod(0o755)
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTEST", "VIRTUAL_ENV", "PYTHONPATH"))}
    setup = subprocess.run(["bash", str(root / "source" / "setup.sh")], cwd=root / "source", env=env,
                           capture_output=True, text=True, timeout=1800)
    assert setup.returncode == 0, setup.stderr[-3000:]
    assert "installed" in setup.stdout
    return root, env, base / "autograder.zip"


def grade_submission(autograder, files: dict) -> tuple[dict, str]:
    """Lay out ``submission/`` with ``files`` (name -> notebook path or text), run
    ``run_autograder`` as Gradescope does, return results.json and the script's stdout."""
    root, env, _ = autograder
    for folder in ("submission", "results"):
        shutil.rmtree(root / folder, ignore_errors=True)
    (root / "submission").mkdir()
    for name, content in files.items():
        target = root / "submission" / name
        target.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, Path):
            shutil.copy(content, target)
        else:
            target.write_text(content)
    done = subprocess.run([str(root / "source" / "run_autograder")], env={**env, "AUTOGRADER_ROOT": str(root)},
                          capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads((root / "results" / "results.json").read_text()), done.stdout


def by_id(results: dict) -> dict:
    return {t["name"].split(" ")[0]: t for t in results["tests"]}


def test_the_bundle_holds_the_two_scripts_labkit_and_the_hidden_checks(autograder, tmp_path):
    _, _, path = autograder
    names = zipfile.ZipFile(path).namelist()
    assert {"setup.sh", "run_autograder", "environment.txt", "pyproject.toml", "README.md"} <= set(names)
    assert sorted(n for n in names if n.startswith("checks/")) == sorted(f"checks/{p.name}" for p in CHECKS.glob("*.py"))
    assert "labkit/grading/sandbox.py" in names and "assets/scenes/assistive.toml" in names
    assert not [n for n in names if n.startswith(("notebooks/", "tests/")) or "__pycache__" in n]
    assert main(["gradescope", "--out", str(tmp_path / "again.zip")]) == 0  # deterministic
    assert (tmp_path / "again.zip").read_bytes() == path.read_bytes()


def test_a_reference_submission_scores_full_marks_with_the_bundles_own_labkit(autograder):
    results, stdout = grade_submission(autograder, {p.name: p for p in (ROOT / "notebooks").glob("*.ipynb")})
    points = course_points()
    assert results["score"] == sum(points.values())
    assert {k: t["score"] for k, t in by_id(results).items()} == points
    assert all(t["max_score"] == points[k] for k, t in by_id(results).items())
    root = autograder[0]
    assert f"graded with labkit from {(root / 'source' / 'labkit').resolve()}" in stdout


def test_a_released_submission_scores_zero_and_says_not_implemented(autograder, tmp_path):
    released = release(ROOT / "notebooks", tmp_path / "released")
    results, _ = grade_submission(autograder, {p.name: p for p in released})
    assert results["score"] == 0
    tests = by_id(results)
    assert set(tests) == set(course_points())
    assert "not implemented yet" in tests["04-search"]["output"]
    assert "not implemented yet" not in tests["01-specs"]["output"]  # a None answer is judged as a value


def test_a_broken_submission_loses_only_what_is_broken(autograder, tmp_path):
    notebooks = {p.name: p for p in (ROOT / "notebooks").glob("*.ipynb")}
    nb = json.loads(notebooks["04_product_and_search.ipynb"].read_text())
    for cell in nb["cells"]:
        if cell.get("metadata", {}).get("labkit", {}).get("exercise") == "04-search":
            cell["source"] = "def shortest_path(start, successors, is_goal):\n    raise RuntimeError('boom')\n"
    files = {name: path for name, path in notebooks.items() if not name.startswith(("04", "06"))}
    files["04_product_and_search.ipynb"] = json.dumps(nb)
    files["upload/nested/06_constrained_controller.ipynb"] = notebooks["06_constrained_controller.ipynb"]
    files["01_ltl_semantics.ipynb"] = "{ this is not a notebook"
    results, _ = grade_submission(autograder, files)
    tests, points = by_id(results), course_points()
    assert tests["04-search"]["score"] == 0 and "raised an error" in tests["04-search"]["output"]
    assert "RuntimeError: boom" in tests["04-search"]["output"]
    assert tests["01-semantics"]["score"] == tests["01-specs"]["score"] == 0
    assert "cannot be read" in tests["01-semantics"]["output"]
    assert tests["06-qp"]["score"] == points["06-qp"]  # found below the submission's own folders
    kept = sum(v for k, v in points.items() if k not in ("04-search", "01-semantics", "01-specs"))
    assert results["score"] == pytest.approx(kept)
