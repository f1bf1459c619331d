"""Exercises of notebooks 01 and 02: each cell runs alone, its visible check passes with the
reference solution and reports a wrong one (without raising)."""
import contextlib
import io
import json
from pathlib import Path

import pytest

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"


def exercises():
    out = []
    for name in ("01_ltl_semantics.ipynb", "02_dfa_construction.ipynb"):
        cells = json.loads((NOTEBOOKS / name).read_text())["cells"]
        for i, cell in enumerate(cells):
            meta = cell.get("metadata", {}).get("labkit", {})
            if "exercise" in meta:
                check = cells[i + 1]
                assert check["metadata"]["labkit"] == {"check": meta["exercise"]}
                out.append(pytest.param("".join(cell["source"]), "".join(check["source"]), meta,
                                        id=meta["exercise"]))
    return out


def run_check(check: str, ns: dict) -> str:
    """What the visible-check cell prints in the namespace ``ns`` (it must not raise)."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(check, "check", "exec"), ns)
    return out.getvalue()


@pytest.mark.parametrize("source, check, meta", exercises())
def test_exercise_cell_is_self_contained_and_checked(source, check, meta):
    assert "### BEGIN SOLUTION" in source and "### END SOLUTION" in source
    assert meta["points"] > 0 and meta["names"]
    ns = {}
    exec(compile(source, meta["exercise"], "exec"), ns)        # alone, in a fresh namespace
    assert all(n in ns for n in meta["names"])
    shown = run_check(check, ns)                              # the reference passes
    assert f"✓ {meta['exercise']}: all " in shown and "✗" not in shown

    wrong = dict(ns)
    for n in meta["names"]:
        wrong[n] = "true" if isinstance(ns[n], str) else (lambda *a, **k: None)
    shown = run_check(check, wrong)                           # a wrong answer: reported, never raised
    assert "✗ " in shown and f"✗ {meta['exercise']}: " in shown
