"""The student edition: a folder an instructor hands out as it is (zip it, or push it as a
repository of its own).

:func:`student_edition` writes into one folder

- ``notebooks/``: the released notebooks (:func:`labkit.grading.release.release`);
- ``labkit/`` and ``assets/``: the package and its data, ``pyproject.toml``;
- ``environment.txt``: the pinned install, ending with ``-e .`` (labkit from the folder);
- ``README.md``: for students — the two commands (set up; open the course), the course
  map, how the exercises and their checks work;

and nothing else: not the instructor notebooks, not the hidden checks (``tests/checks``),
not the tests. Before it returns, every file outside labkit's own source (``labkit/``) is
scanned for the answers of the course (:func:`answers`, :func:`leaks`): the code lines of
every solution block and every answer string; a hit stops the build with the file and
line. labkit's source is openly the reference the later notebooks run on, so it is not
scanned: the grader's tripwires and import scan, not secrecy, keep it out of the answers.
"""
from __future__ import annotations

import ast
import shutil
from pathlib import Path

from labkit.errors import GradingError

#: The shortest solution line (characters, stripped) that counts as answer text; shorter
#: lines (``return out``, ``else:``) are common code, not an answer.
MIN_LINE = 16

#: What a student edition holds besides the notebooks, relative to the labkit checkout.
CHECKOUT_FILES = ("pyproject.toml", "environment.txt")
SKIP = ("__pycache__", "*.pyc", "*.egg-info", ".ipynb_checkpoints")


def answers(notebooks) -> list[tuple[str, str]]:
    """``(exercise id, text)`` of every answer in the instructor notebooks of ``notebooks``:
    each code line of a solution block (stripped, at least :data:`MIN_LINE` characters,
    comments left out) and each string a top-level solution block assigns (a formula
    answer such as ``"F cup@tray"``)."""
    from labkit.grading.markers import blocks
    from labkit.grading.release import cell_source, exercise_of, read_notebook

    found = []
    for path in sorted(Path(notebooks).glob("*.ipynb")):
        for i, cell in enumerate(read_notebook(path)["cells"]):
            meta, source = exercise_of(cell), cell_source(cell)
            lines = source.splitlines()
            for b in blocks(source, f"{path.name} cell {i}"):
                if b.kind != "solution":
                    continue
                owner = meta["exercise"] if meta else f"{path.name} cell {i}"
                body = lines[b.begin + 1:b.end]
                for line in body:
                    text = line.strip()
                    if len(text) >= MIN_LINE and not text.startswith("#"):
                        found.append((owner, text))
                try:
                    tree = ast.parse("\n".join(line[len(b.indent):] for line in body))
                except SyntaxError:
                    continue
                found += [(owner, node.value.value) for node in tree.body
                          if isinstance(node, ast.Assign) and isinstance(node.value, ast.Constant)
                          and isinstance(node.value.value, str) and len(node.value.value.strip()) >= 3]
    return list(dict.fromkeys(found))


def scanned(folder: Path) -> list[Path]:
    """The files of a student edition that must hold no answer: all but labkit's source."""
    folder = Path(folder)
    return sorted(p for p in folder.rglob("*") if p.is_file() and ".venv" not in p.relative_to(folder).parts
                  and p.relative_to(folder).parts[0] != "labkit")


def leaks(folder: Path, notebooks) -> list[str]:
    """Where an answer of the instructor ``notebooks`` appears in the student edition
    ``folder`` (outside labkit's source): ``"file:line: exercise: text"``, one per hit."""
    texts = answers(notebooks)
    out = []
    for path in scanned(folder):
        try:
            content = path.read_text(encoding="utf-8")
        except (UnicodeDecodeError, OSError):
            content = path.read_bytes().decode("latin-1")
        for owner, text in texts:
            # a notebook stores its source JSON-escaped: look for both spellings
            for needle in dict.fromkeys((text, text.replace("\\", "\\\\").replace('"', '\\"'))):
                k = content.find(needle)
                if k >= 0:
                    line = content.count("\n", 0, k) + 1
                    out.append(f"{path.relative_to(folder)}:{line}: {owner}: {text}")
                    break
    return out


def _copy(src: Path, dst: Path) -> None:
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns(*SKIP))


def student_edition(out, notebooks=None) -> dict:
    """Write the student edition into the folder ``out`` (see the module docstring).

    Parameters
    ----------
    out : the folder to write; it must not exist or be empty.
    notebooks : the instructor notebooks (default: ``labkit.resources.course_dir("notebooks")``).

    Returns
    -------
    dict
        ``out``, ``notebooks`` (the released files), ``files`` (how many), ``scanned``
        (files scanned for answers) and ``answers`` (answer texts looked for).

    Raises
    ------
    GradingError
        ``out`` is not empty, labkit does not run from a checkout, a notebook's markers
        are malformed, or an answer would be handed out (the file and line named; the
        folder is removed then).
    """
    import labkit
    from labkit.grading.release import release
    from labkit.resources import asset, checkout, course_dir

    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise GradingError(f"{out}: the student edition needs a new or empty folder")
    root = checkout()
    if root is None or not all((root / f).is_file() for f in CHECKOUT_FILES):
        raise GradingError("the student edition is built from a labkit checkout (pyproject.toml, "
                           "environment.txt); this labkit is installed without one")
    notebooks = course_dir("notebooks", notebooks)
    if (root / "environment.txt").read_text(encoding="utf-8").split()[-2:] != ["-e", "."]:
        raise GradingError(f"{root / 'environment.txt'}: does not end with '-e .' (labkit itself)")
    out.mkdir(parents=True, exist_ok=True)
    try:
        released = release(notebooks, out / "notebooks")
        _copy(Path(labkit.__file__).resolve().parent, out / "labkit")
        _copy(Path(asset()), out / "assets")
        for name in CHECKOUT_FILES:
            shutil.copy2(root / name, out / name)
        (out / "README.md").write_text(readme(released), encoding="utf-8")
        (out / ".gitignore").write_text(".venv/\n__pycache__/\n*.egg-info/\n.ipynb_checkpoints/\n",
                                        encoding="utf-8")
        found = leaks(out, notebooks)
        if found:
            raise GradingError(f"{len(found)} answer(s) would be handed out: " + "; ".join(found[:5]))
    except BaseException:
        shutil.rmtree(out, ignore_errors=True)
        raise
    return {"out": str(out), "notebooks": [str(p) for p in released],
            "files": sum(1 for p in out.rglob("*") if p.is_file()), "scanned": len(scanned(out)),
            "answers": len(answers(notebooks))}


def _title(path: Path) -> str:
    """A notebook's first heading, without its ``#`` marks."""
    from labkit.grading.release import cell_source, read_notebook

    for cell in read_notebook(path)["cells"]:
        if cell.get("cell_type") == "markdown":
            for line in cell_source(cell).splitlines():
                if line.startswith("# "):
                    return line[2:].strip()
    return path.stem


def _exercises(path: Path) -> str:
    from labkit.grading.release import exercise_of, read_notebook

    found = [exercise_of(c) for c in read_notebook(path)["cells"] if exercise_of(c)]
    return ", ".join(f"`{m['exercise']}` ({m['points']:g} pt{'' if m['points'] == 1 else 's'})" for m in found) or "—"


def readme(notebooks) -> str:
    """The student edition's README: what it is, set up, open the course, how exercises work."""
    from labkit.paper import CITATION

    rows = "\n".join(f"| [{p.stem}](notebooks/{p.name}) | {_title(p)} | {_exercises(p)} |" for p in notebooks)
    return f"""# labkit — a course on manipulation task planning (student edition)

A staged Jupyter course, with the small Python package `labkit` beside it, that rebuilds the
method of

> {CITATION}.

A task written in co-safe LTL becomes a DFA; the robot's manipulations form an abstraction
graph; their product is searched for a task plan; a VFI-constrained QP controller executes
it on a Kinova JACO simulated in PyBullet.

## Set up (once)

Python 3.11 on Linux x86_64 (PyBullet publishes wheels only there; on Windows use WSL2):

```bash
python3.11 -m venv .venv && .venv/bin/pip install -r environment.txt
```

## Open the course

```bash
.venv/bin/jupyter lab notebooks/
```

Start with `00_tour.ipynb`, then go in order:

| notebook | stage | exercises |
|---|---|---|
{rows}

## How the exercises work

- Every exercise has a heading with its id and points (`### Exercise 04-search (3 points)`),
  one code cell marked `# YOUR CODE HERE`, and a **visible check** right below it.
- The visible check prints one line per case: ✓, or ✗ with what your code was called with,
  what it returned and what was expected. Until you start, it says *not done yet*. It never
  stops the notebook, so Run All always reaches the end, and every later stage runs on
  labkit's own code — being stuck on one exercise never blocks the next.
- The grader **runs each exercise cell alone**, in a fresh Python process: only that cell,
  none of the cells above it, on more cases than the visible check (some random). Put
  everything your answer needs — imports, helper functions — inside the exercise cell. The
  visible check warns you when the cell uses a name it does not define.
- Hand in the `.ipynb` files of `notebooks/` as they are (keep the cells' metadata).
- `labkit/` is the course's reference code, open to read: the later notebooks run on it.
  An exercise answered by calling (or importing) labkit's version of that same function
  earns no points for that exercise; write your own.

Long runs in the notebooks shrink when `LABKIT_FAST=1` is set; the cells themselves never change.
"""
