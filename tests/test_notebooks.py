"""Every course notebook is committed without outputs, runs top to bottom headless, and in
its instructor version passes every one of its visible checks.

The run is the one ``labkit book`` makes of the instructor course (tests/test_book.py
builds it once per test run and fails on any error cell); here its pages are read for
the visible checks. The released notebooks run in the student edition's own environment
(tests/course/test_student_edition.py).
"""
import html
import importlib.util
import json
import re
import sys
from pathlib import Path

import pytest

from labkit.grading.release import exercise_of

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))

_spec = importlib.util.spec_from_file_location("labkit_test_book_fixture", Path(__file__).with_name("test_book.py"))
_book = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = _book
_spec.loader.exec_module(_book)
book = _book.book  # the executed instructor course, shared with tests/test_book.py


def test_there_are_notebooks():
    assert NOTEBOOKS, "notebooks/ holds no .ipynb"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_committed_without_outputs(path):
    nb = json.loads(path.read_text())
    dirty = [i for i, c in enumerate(nb["cells"]) if c["cell_type"] == "code"
             and (c.get("outputs") or c.get("execution_count") is not None)]
    assert not dirty, f"{path.name}: cells {dirty} have outputs or execution counts"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_runs_top_to_bottom_and_passes_every_visible_check(path, book):
    page = html.unescape(re.sub(r"<[^>]+>", "", (book / f"{path.stem}.html").read_text(encoding="utf-8")))
    ids = [exercise_of(c)["exercise"] for c in json.loads(path.read_text())["cells"] if exercise_of(c)]
    for ex_id in ids:
        assert re.search(rf"✓ {re.escape(ex_id)}: (all \d+ visible cases pass|the visible case passes)", page), \
            f"{path.name}: the visible check of {ex_id} does not pass on the reference solution"
    assert "✗" not in page and "not done yet" not in page and "⚠" not in page
