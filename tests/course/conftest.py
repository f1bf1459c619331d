"""The student edition installed once per test run: built by ``labkit student-edition`` and
set up in a fresh virtual environment from its own ``environment.txt``, shared by every
worker (a file lock, as tests/test_book.py shares the book). Its released notebooks run
there: 06 and 07 in JupyterLab in a real browser (test_jupyterlab.py), the others
headless (test_student_edition.py)."""
import fcntl
import os
import shutil
import subprocess

import pytest

from labkit.grading.edition import student_edition

#: The released notebooks the browser test runs in JupyterLab; the edition test runs the rest.
BROWSER_NOTEBOOKS = ("06_constrained_controller.ipynb", "07_pick_and_place.ipynb")


def clean_env() -> dict:
    """The environment for the edition's own Python: nothing of this test run's."""
    return {k: v for k, v in os.environ.items() if not k.startswith(("PYTEST", "VIRTUAL_ENV", "PYTHONPATH"))}


@pytest.fixture(scope="session")
def installed_edition(tmp_path_factory):
    """``(folder, python, env)``: the student edition, the Python of its own fresh venv and
    the environment to run it in (nothing of this test run's)."""
    uid = os.environ.get("PYTEST_XDIST_TESTRUNUID")
    base = tmp_path_factory.getbasetemp()
    root = base.parent / f"labkit-edition-{uid}" if uid else base / "labkit-edition"
    course, python = root / "course", root / "course" / ".venv" / "bin" / "python"
    with open(f"{root}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not (root / "installed").exists():
            shutil.rmtree(root, ignore_errors=True)
            student_edition(course)
            subprocess.run(["python3.11", "-m", "venv", str(course / ".venv")], check=True)
            done = subprocess.run([str(python), "-m", "pip", "install", "-q", "-r", "environment.txt"], cwd=course,
                                  env=clean_env(), capture_output=True, text=True)
            if done.returncode != 0:
                pytest.fail(f"the student edition does not install from its environment.txt:\n{done.stderr[-3000:]}")
            (root / "installed").write_text("ok\n")
    return course, python, clean_env()
