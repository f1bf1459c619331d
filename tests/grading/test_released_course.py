"""The released course runs: every student notebook, executed top to bottom with its
exercises unsolved, fails only in the visible checks of those exercises — the cells
before them run, and every later stage uses labkit's reference, never the student's
answer (issue: "an unsolved exercise does not break the rest")."""
import os
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

from labkit.grading import release

NOTEBOOKS = sorted((Path(__file__).resolve().parents[2] / "notebooks").glob("*.ipynb"))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_released_notebook_fails_only_in_visible_checks(path, tmp_path):
    os.environ["LABKIT_FAST"] = "1"
    os.environ["MPLBACKEND"] = "Agg"
    released = release(path, tmp_path)[0]
    nb = nbformat.read(released, as_version=4)
    NotebookClient(nb, timeout=600, kernel_name="python3", allow_errors=True,
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    failed = {i: next(o["ename"] for o in c.outputs if o.get("output_type") == "error")
              for i, c in enumerate(nb.cells)
              if c.cell_type == "code" and any(o.get("output_type") == "error" for o in c.outputs)}
    checks = {i for i, c in enumerate(nb.cells) if "check" in c.metadata.get("labkit", {})}
    broken = {i: e for i, e in failed.items() if i not in checks}
    assert not broken, f"{path.name}: cells that fail without a solution and are no visible check: {broken}"
    ran = [c for c in nb.cells if c.cell_type == "code" and c.get("execution_count") is not None]
    assert len(ran) == sum(c.cell_type == "code" for c in nb.cells), "every cell ran"
