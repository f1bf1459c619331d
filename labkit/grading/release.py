"""Student release: the instructor notebooks with solutions and hidden tests taken out.

For every cell: solution blocks become stubs and hidden-test blocks disappear (see
:mod:`labkit.grading.markers`); a cell left empty by hidden tests is dropped; outputs
and execution counts are cleared. Everything else (other cells, metadata, the exercise
metadata the grader reads, notebook metadata) is kept as it was, and the file is written
the way nbformat writes it, so releasing a released notebook gives the same bytes.
"""
from __future__ import annotations

import json
from pathlib import Path

from labkit.errors import GradingError
from labkit.grading.markers import YOUR_CODE, blocks, student_source


MAX_DEPTH = 64
CELL_TYPES = ("code", "markdown", "raw")


def read_notebook(path: Path) -> dict:
    """The JSON of a notebook file, checked with :func:`check_notebook`; a GradingError
    if it is not a notebook."""
    try:
        nb = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise GradingError(f"{path}: not a readable notebook ({exc})") from None
    except RecursionError:
        raise GradingError(f"{path}: not a readable notebook (its JSON is nested too deeply)") from None
    check_notebook(nb, str(path))
    return nb


def _depth(value) -> int:
    deepest, stack = 0, [(value, 1)]
    while stack:
        v, d = stack.pop()
        deepest = max(deepest, d)
        if d > MAX_DEPTH:
            break
        if isinstance(v, dict):
            stack.extend((x, d + 1) for x in v.values())
        elif isinstance(v, list):
            stack.extend((x, d + 1) for x in v)
    return deepest


def _a(x) -> str:
    name = type(x).__name__
    return ("an " if name[0] in "aeiou" else "a ") + name


def _is_text(x) -> bool:
    return isinstance(x, str) or (isinstance(x, list) and all(isinstance(s, str) for s in x))


def check_notebook(nb, where: str = "notebook") -> None:
    """Check the structure release and grading read (nbformat 4's for those fields):
    a ``cells`` list of objects with a known ``cell_type``, ``source`` text or a list
    of lines, ``metadata`` an object, ``labkit`` metadata of the right types; JSON
    nested at most ``MAX_DEPTH`` levels.

    Raises
    ------
    GradingError
        Naming the notebook, the cell and the field.

    >>> check_notebook({"cells": [{"cell_type": "code", "source": 5, "metadata": {}}]}, "nb")
    Traceback (most recent call last):
    ...
    labkit.errors.GradingError: nb: cell 0: its source is an int, not text
    """
    if not isinstance(nb, dict) or not isinstance(nb.get("cells"), list):
        raise GradingError(f"{where}: not a notebook (no 'cells' list)")
    if _depth(nb) > MAX_DEPTH:
        raise GradingError(f"{where}: not a notebook (its JSON is nested deeper than {MAX_DEPTH} levels)")
    if not isinstance(nb.get("metadata", {}), dict):
        raise GradingError(f"{where}: its metadata is {_a(nb['metadata'])}, not an object")
    for i, cell in enumerate(nb["cells"]):
        here = f"{where}: cell {i}"
        if not isinstance(cell, dict):
            raise GradingError(f"{here} is {_a(cell)}, not an object")
        if cell.get("cell_type") not in CELL_TYPES:
            raise GradingError(f"{here}: its cell_type is not one of {', '.join(CELL_TYPES)}")
        if not _is_text(cell.get("source", "")):
            raise GradingError(f"{here}: its source is {_a(cell['source'])}, not text")
        meta = cell.get("metadata", {})
        if not isinstance(meta, dict):
            raise GradingError(f"{here}: its metadata is {_a(meta)}, not an object")
        if not isinstance(cell.get("outputs", []), list):
            raise GradingError(f"{here}: its outputs are not a list")
        labkit = meta.get("labkit", {})
        if not isinstance(labkit, dict):
            raise GradingError(f"{here}: its labkit metadata is {_a(labkit)}, not an object")
        for key, ok in (("exercise", lambda x: isinstance(x, str)), ("check", lambda x: isinstance(x, str)),
                        ("points", lambda x: isinstance(x, (int, float)) and not isinstance(x, bool)),
                        ("names", lambda x: isinstance(x, list) and all(isinstance(n, str) for n in x))):
            if key in labkit and not ok(labkit[key]):
                raise GradingError(f"{here}: its labkit metadata {key!r} has the wrong type")


def notebook_text(nb: dict) -> str:
    """A notebook as nbformat writes it (sorted keys, one-space indent, final newline)."""
    return json.dumps(nb, sort_keys=True, indent=1, ensure_ascii=False) + "\n"


def cell_source(cell: dict) -> str:
    """A cell's source as one string (nbformat stores a string or a list of lines)."""
    src = cell.get("source", "")
    return "".join(src) if isinstance(src, list) else src


def exercise_of(cell: dict):
    """The exercise metadata ``{"exercise", "points", "names"}`` of a cell, or None."""
    meta = cell.get("metadata", {}).get("labkit", {})
    return meta if isinstance(meta, dict) and "exercise" in meta else None


def where(notebook: str, index: int, cell: dict) -> str:
    """How an error names a cell: notebook, 0-based cell index and exercise id."""
    ex = exercise_of(cell)
    return f"{notebook}: cell {index}" + (f" (exercise {ex['exercise']})" if ex else "")


def release_notebook(nb: dict, name: str = "notebook") -> dict:
    """The student version of one notebook's JSON (the input is left unchanged).

    Raises
    ------
    GradingError
        A malformed marker, or an exercise cell with neither a solution block nor a
        ``# YOUR CODE HERE`` stub (its solution would be released); the message names
        the notebook and the cell.
    """
    out = dict(nb)
    cells = []
    for i, cell in enumerate(nb["cells"]):
        here = where(name, i, cell)
        source = cell_source(cell)
        found = blocks(source, here)
        if (exercise_of(cell) is not None and not any(b.kind == "solution" for b in found)
                and YOUR_CODE not in source):  # neither marked nor released already
            raise GradingError(f"{here}: an exercise cell without a '### BEGIN SOLUTION' block "
                               f"(its solution would be released)")
        new = dict(cell)
        if found:
            text = student_source(source, here, markdown=cell.get("cell_type") == "markdown")
            if not text.strip() and all(b.kind == "hidden" for b in found):
                continue  # a hidden-tests cell
            new["source"] = text.splitlines(keepends=True) if isinstance(cell.get("source"), list) else text
        if new.get("cell_type") == "code":
            new["outputs"], new["execution_count"] = [], None
        cells.append(new)
    out["cells"] = cells
    return out


def release(src: Path, dst: Path) -> list[Path]:
    """Write the student version of every notebook of ``src`` (a folder or one .ipynb)
    into the folder ``dst``; returns the written paths, sorted.

    Raises
    ------
    GradingError
        ``src`` holds no notebook, ``dst`` is ``src``'s own folder, or a notebook's
        markers are malformed (nothing is written then).
    """
    src, dst = Path(src), Path(dst)
    if src.is_dir():
        paths = sorted(p for p in src.glob("*.ipynb") if p.is_file())
    elif src.suffix == ".ipynb" and src.is_file():
        paths = [src]
    else:
        raise GradingError(f"{src}: neither a notebook nor a folder")
    if not paths:
        raise GradingError(f"{src}: no .ipynb notebooks to release")
    if dst.exists() and dst.resolve() == paths[0].parent.resolve():
        raise GradingError(f"{dst}: the release would overwrite the instructor notebooks")
    texts = {p.name: notebook_text(release_notebook(read_notebook(p), p.name)) for p in paths}
    dst.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in texts.items():
        (dst / name).write_text(text, encoding="utf-8")
        written.append(dst / name)
    return written
