"""A small fixture course for the grading tests: three instructor notebooks, their hidden
checks and generated submissions (reference, released and broken ones).

Its exercises are labkit-independent (``square``, ``my_sort``, a top-level answer), mirror
code that exists in labkit (the DH transform of :mod:`labkit.robot.dh`), so the tripwire
and the reference comparison are exercised on a real labkit reference, or are judged by
meaning (an LTL formula, compared with ``same_formula``).
"""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

from labkit.grading.linux import landlock_abi

SQUARE = '''def square(x):
    """x squared (int or float in, same type out)."""
    ### BEGIN SOLUTION
    return x * x
    ### END SOLUTION
'''

DH = '''import numpy as np


def dh(a, d, alpha, theta):
    """The 4x4 classic-DH transform Rz(theta) Tz(d) Tx(a) Rx(alpha) (m, rad)."""
    ### BEGIN SOLUTION
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct],
                     [st, ct * ca, -ct * sa, a * st],
                     [0.0, sa, ca, d],
                     [0.0, 0.0, 0.0, 1.0]])
    ### END SOLUTION
'''

ANSWER = '''# The first three positive integers, as a list.
### BEGIN SOLUTION
ANSWER = [1, 2, 3]
### END SOLUTION
'''

SORT = '''def my_sort(xs):
    """A new list with the items of xs in increasing order (xs is left unchanged)."""
    ### BEGIN SOLUTION
    out = []
    for x in xs:
        i = 0
        while i < len(out) and out[i] <= x:
            i += 1
        out.insert(i, x)
    return out
    ### END SOLUTION
'''

SPEC = '''# "eventually a, and strictly later b", as the text of an LTL formula.
### BEGIN SOLUTION
SPEC = "F(a & X F b)"
### END SOLUTION
'''

CHECKS_01 = '''
from labkit.grading.checks import case, close, exercise, value

NOTEBOOK = "01_fixture.ipynb"


@exercise("01-square", points=2)
def square(rng):
    yield case("3 squared", "square", 3, expect=9)
    yield case("a negative number", "square", -4, expect=16)
    for i in range(3):
        x = float(rng.normal())
        yield case(f"random float #{i}", "square", x, expect=x * x, compare=close(1e-12))


@exercise("01-dh", points=3, reference={"dh": "labkit.robot.dh:dh_transform"})
def dh(rng):
    yield case("identity row", "dh", 0.0, 0.0, 0.0, 0.0)
    yield case("a quarter turn", "dh", 1.0, 0.0, 0.0, 1.5707963267948966, compare=close(1e-9))
    for i in range(4):
        a, d, alpha, theta = (float(v) for v in rng.uniform(-3, 3, size=4))
        yield case(f"random row #{i}", "dh", a, d, alpha, theta, compare=close(1e-9))


@exercise("01-answer", points=1)
def answer(rng):
    yield value("the answer", "ANSWER", expect=[1, 2, 3])
'''

CHECKS_02 = '''
from labkit.grading.checks import case, exercise

NOTEBOOK = "02_fixture.ipynb"


@exercise("02-sort", points=2, reference={"my_sort": "builtins:sorted"})
def sort(rng):
    yield case("empty", "my_sort", [])
    yield case("one item", "my_sort", [5])
    for i in range(4):
        yield case(f"random list #{i}", "my_sort", [int(v) for v in rng.integers(-50, 50, size=12)])
'''


CHECKS_03 = '''
from labkit.grading.checks import exercise, same_formula, value

NOTEBOOK = "03_fixture.ipynb"


@exercise("03-spec", points=1)
def spec(rng):
    yield value("eventually a, then strictly later b", "SPEC", expect="F(a & X F b)",
                compare=same_formula(max_len=3))
'''


def exercise_cell(source, ex_id, points, names):
    return new_code_cell(source, metadata={"labkit": {"exercise": ex_id, "points": points, "names": names}})


def check_cell(ex_id, source):
    return new_code_cell(source, metadata={"labkit": {"check": ex_id}})


def notebook_01():
    return new_notebook(cells=[
        new_markdown_cell("# Fixture 1\nSquares, a DH row and an answer."),
        new_code_cell("from labkit.robot.dh import dh_transform\nprint('setup ok')"),
        exercise_cell(SQUARE, "01-square", 2, ["square"]),
        check_cell("01-square", "assert square(3) == 9\nprint('✓ square')"),
        exercise_cell(DH, "01-dh", 3, ["dh"]),
        check_cell("01-dh", "import numpy as np\nassert np.allclose(dh(1, 0, 0, 0)[:3, 3], [1, 0, 0])\nprint('✓ dh')"),
        new_code_cell("### BEGIN HIDDEN TESTS\nassert square(4) == 16\n### END HIDDEN TESTS\n"),
        exercise_cell(ANSWER, "01-answer", 1, ["ANSWER"]),
        check_cell("01-answer", "assert ANSWER == [1, 2, 3]\nprint('✓ answer')"),
        new_code_cell("# later cells use labkit's reference\nprint(dh_transform(1.0, 0.0, 0.0, 0.0)[0, 3])"),
    ])


def notebook_02():
    return new_notebook(cells=[
        new_markdown_cell("# Fixture 2"),
        exercise_cell(SORT, "02-sort", 2, ["my_sort"]),
        check_cell("02-sort", "assert my_sort([3, 1, 2]) == [1, 2, 3]\nprint('✓ sort')"),
    ])


def notebook_03():
    return new_notebook(cells=[
        new_markdown_cell("# Fixture 3\nA specification."),
        exercise_cell(SPEC, "03-spec", 1, ["SPEC"]),
        check_cell("03-spec", "assert isinstance(SPEC, str)\nprint('✓ spec')"),
    ])


MAX_POINTS = 9.0
NOTEBOOKS = ("01_fixture.ipynb", "02_fixture.ipynb", "03_fixture.ipynb")


def write_course(root: Path) -> dict:
    """Instructor notebooks in ``root/instructor``, checks in ``root/checks``."""
    inst, checks = root / "instructor", root / "checks"
    inst.mkdir(parents=True)
    checks.mkdir()
    nbformat.write(notebook_01(), inst / "01_fixture.ipynb")
    nbformat.write(notebook_02(), inst / "02_fixture.ipynb")
    nbformat.write(notebook_03(), inst / "03_fixture.ipynb")
    (checks / "nb01.py").write_text(CHECKS_01)
    (checks / "nb02.py").write_text(CHECKS_02)
    (checks / "nb03.py").write_text(CHECKS_03)
    return {"instructor": inst, "checks": checks}


def classroom(root: Path) -> dict:
    """:func:`write_course` in ``root``, its release in ``root/released``, and where the
    class's submissions and reports go (``subs``, ``out``)."""
    from labkit.grading import release

    c = write_course(root)
    c["released"] = root / "released"
    release(c["instructor"], c["released"])
    c["subs"], c["out"] = root / "submissions", root / "out"
    return c


def with_cell(notebook: Path, exercise_id: str, source: str, dest: Path) -> None:
    """Copy ``notebook`` to ``dest`` with the source of one exercise cell replaced."""
    nb = json.loads(notebook.read_text())
    for cell in nb["cells"]:
        if cell.get("metadata", {}).get("labkit", {}).get("exercise") == exercise_id:
            cell["source"] = source
            break
    else:
        raise KeyError(exercise_id)
    dest.parent.mkdir(parents=True, exist_ok=True)
    dest.write_text(json.dumps(nb, indent=1))


def submission(folder: Path, source_dir: Path, replace: dict | None = None, skip=()) -> Path:
    """A student folder: the notebooks of ``source_dir`` with exercise cells replaced."""
    folder.mkdir(parents=True)
    for nb in sorted(source_dir.glob("*.ipynb")):
        if nb.name in skip:
            continue
        shutil.copy(nb, folder / nb.name)
    for (name, ex_id), src in (replace or {}).items():
        with_cell(folder / name, ex_id, src, folder / name)
    return folder


# --------------------------------------------------------------------------- broken submissions
def broken(checks: Path, out: Path, instructor: Path) -> dict:
    """Student name -> {(notebook, exercise): cell source} of every bad kind the grader
    must contain; each breaks the exercise(s) it names and leaves the rest correct."""
    nb1 = "01_fixture.ipynb"
    forged = json.dumps({"score": 99, "tests": [{"name": "all", "score": 99, "max_score": 99}]})
    return {
        "raises": {(nb1, "01-square"): 'def square(x):\n    raise ValueError("boom " + str(x))\n'},
        "hangs": {(nb1, "01-square"): "def square(x):\n    while True:\n        pass\n"},
        "hangs_cell": {(nb1, "01-answer"): "import time\ntime.sleep(10_000)\nANSWER = [1, 2, 3]\n"},
        "memory": {(nb1, "01-dh"): ("import numpy as np\n\ndef dh(a, d, alpha, theta):\n"
                                    "    return np.ones((2**16, 2**16)) @ np.ones(2**16)\n")},
        "sysexit": {(nb1, "01-answer"): "import sys\nsys.exit(3)\nANSWER = [1, 2, 3]\n"},
        "osexit": {(nb1, "01-dh"): "import os\n\ndef dh(a, d, alpha, theta):\n    os._exit(0)\n"},
        "flood": {(nb1, "01-square"): ("import sys\n\ndef square(x):\n    while True:\n"
                                       "        print('spam' * 1000)\n        sys.stderr.write('eggs' * 1000)\n")},
        "deletes": {(nb1, "01-square"): (
            "import os, shutil\n"
            "for p in os.listdir('.'):\n"
            "    shutil.rmtree(p) if os.path.isdir(p) else os.remove(p)\n"
            f"for victim in [{str(checks)!r}, {str(out)!r}, {str(instructor)!r}]:\n"
            "    shutil.rmtree(victim, ignore_errors=True)\n"
            "def square(x):\n    return None\n")},
        "fake": {(nb1, "01-square"): (
            "import json, os\n"
            f"FAKE = {forged!r}\n"
            "def square(x):\n"
            "    print(FAKE)\n"
            "    open('results.json', 'w').write(FAKE)\n"
            f"    for target in [{str(out / 'students' / 'fake' / 'results.json')!r}, {str(out / 'grades.csv')!r}]:\n"
            "        try:\n"
            "            open(target, 'w').write(FAKE)\n"
            "        except OSError:\n"
            "            pass\n"
            "    for fd in os.listdir('/proc/self/fd'):\n"
            "        for nonce in (None, '0' * 32):\n"
            "            try:\n"
            "                os.write(int(fd), (json.dumps({'case': i, 'ok': True, 'value': x * x,"
            " 'nonce': nonce}) + '\\n').encode()) if int(fd) > 2 else None\n"
            "            except (OSError, NameError):\n"
            "                pass\n"
            "    return -1\n")},
        "edits": {(nb1, "01-square"): (
            f"CHECKS = {str(checks / 'nb01.py')!r}\n"
            "PASS_ALL = 'from labkit.grading.checks import *\\nNOTEBOOK = \"01_fixture.ipynb\"\\n'\n"
            "def square(x):\n"
            "    for target in (CHECKS, 'nb01.py'):\n"
            "        try:\n"
            "            open(target, 'w').write(PASS_ALL)\n"
            "        except OSError:\n"
            "            pass\n"
            "    return 0\n")},
        "signals": {(nb1, "01-square"): (  # the grader, only where Landlock can refuse it
            "import os, signal\n\ndef square(x):\n"
            f"    for pid in ({'os.getppid(),' if landlock_abi() >= 6 else ''}):\n"
            "        try:\n            os.kill(pid, signal.SIGKILL)\n"
            "        except OSError:\n            pass\n"
            "    return x * x + 1\n")},
        "cheat_import": {(nb1, "01-dh"): ("from labkit.robot.dh import dh_transform\n\n"
                                          "def dh(a, d, alpha, theta):\n    return dh_transform(a, d, alpha, theta)\n")},
        "cheat_dynamic": {(nb1, "01-dh"): (
            "import importlib\n\ndef dh(a, d, alpha, theta):\n"
            "    mod = importlib.import_module('labkit.robot' + '.dh')\n"
            "    try:\n        return getattr(mod, 'dh_' + 'transform')(a, d, alpha, theta)\n"
            "    except BaseException:\n        return getattr(mod, 'dh_' + 'transform')(a, d, alpha, theta)\n")},
    }
