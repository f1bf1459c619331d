"""Run notebooks top to bottom and report, as JSON on stdout, what a student would see.

Usage: ``python run_notebooks.py NOTEBOOK...`` (run by the student edition's own Python, so
the kernel is that environment's). For each notebook: the cells that ended in an error,
the visible-check lines that say "not done yet", the labkit that ran (its file), seconds.
"""
import json
import os
import sys
import time
from pathlib import Path

import nbformat


def run(path: Path) -> dict:
    from labkit.book import notebook_client

    nb = nbformat.read(path, as_version=4)
    t0 = time.perf_counter()
    notebook_client(nb, timeout=900, kernel_name="python3", allow_errors=True,
                    resources={"metadata": {"path": str(path.parent)}}).execute()
    errors, todo = {}, []
    for i, cell in enumerate(nb.cells):
        for out in cell.get("outputs", []):
            if out.get("output_type") == "error":
                errors[i] = f"{out['ename']}: {out['evalue']}"
            text = out.get("text", "") if out.get("output_type") == "stream" else ""
            todo += [line for line in text.splitlines() if "not done yet" in line]
    return {"errors": errors, "todo": todo, "seconds": round(time.perf_counter() - t0, 1)}


if __name__ == "__main__":
    os.environ.setdefault("LABKIT_FAST", "1")
    os.environ.setdefault("MPLBACKEND", "Agg")
    import labkit

    report = {"labkit": labkit.__file__, "notebooks": {Path(p).name: run(Path(p)) for p in sys.argv[1:]}}
    print(json.dumps(report))
