"""The Gradescope autograder bundle: ``labkit gradescope --out autograder.zip``.

Gradescope builds an image from the bundle once — it unpacks the zip into
``/autograder/source`` and runs ``setup.sh`` there as root — and then, for every
submission, runs ``run_autograder`` with the student's files in ``/autograder/submission/``;
the score must be written to ``/autograder/results/results.json`` (``score``, ``tests`` with
``name``, ``score``, ``max_score``, ``output``).

:func:`bundle` writes a zip holding labkit (the package, its data, ``pyproject.toml``,
``environment.txt``, a short ``README.md``), the hidden checks (``checks/``) and the two
scripts at its root:

- ``setup.sh``: Python 3.11 (from the image's apt if it lacks one) and a virtual
  environment ``source/.venv`` with the pins of ``environment.txt`` (labkit from the bundle);
- ``run_autograder``: ``python -m labkit.grading.gradescope``, i.e. :func:`run` — the
  submission graded as one student with the same hidden checks and the same sandbox as
  ``labkit grade``, its ``results.json`` written where Gradescope reads it.

Two environment variables let the same script run outside Gradescope (the tests do):
``AUTOGRADER_ROOT`` (default ``/autograder``) and ``LABKIT_PYTHON`` (default the bundle's
venv). The zip is deterministic: the same labkit and checks give the same bytes.
"""
from __future__ import annotations

import json
import os
import shutil
import stat
import sys
import tempfile
import zipfile
from pathlib import Path

from labkit.errors import GradingError, LabkitError

SETUP = """#!/usr/bin/env bash
# Gradescope runs this once, as root, in /autograder/source, when it builds the autograder image:
# Python 3.11 and a virtual environment with the exact pins of environment.txt (labkit from here).
set -euo pipefail
cd "$(dirname "$0")"
if ! command -v python3.11 >/dev/null 2>&1; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3.11 python3.11-venv >/dev/null
fi
python3.11 -m venv .venv
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet -r environment.txt
.venv/bin/python -c "import labkit, labkit.sim; print('labkit', labkit.__version__, 'installed')"
"""

RUN = """#!/usr/bin/env bash
# Gradescope runs this for every submission: the student's files are in $ROOT/submission/,
# the score goes to $ROOT/results/results.json. Graded with the hidden checks of checks/.
set -euo pipefail
ROOT="${AUTOGRADER_ROOT:-/autograder}"
PYTHON="${LABKIT_PYTHON:-$ROOT/source/.venv/bin/python}"
cd "$ROOT/source"
export PYTHONPATH="$ROOT/source" LABKIT_CHECKS="$ROOT/source/checks"
exec "$PYTHON" -m labkit.grading.gradescope --root "$ROOT"
"""

README = """# labkit's Gradescope autograder

Written by `labkit gradescope`; upload the zip as the assignment's autograder. Gradescope
runs `setup.sh` once when it builds the image, then `run_autograder` for each submission.
`checks/` holds the hidden checks (one module per notebook), `labkit/` and `assets/` the
package that grades with them in its sandbox, `environment.txt` the exact pins.
"""

_EPOCH = (2020, 1, 1, 0, 0, 0)  # every zip entry's timestamp: the bundle does not depend on when it is built


def _files(root: Path, below: str):
    """``(path, name in the zip)`` of the regular files below ``root``, sorted; caches left out."""
    for path in sorted(root.rglob("*")):
        rel = path.relative_to(root)
        if path.is_file() and not path.is_symlink() and "__pycache__" not in rel.parts \
                and not any(p.endswith(".egg-info") for p in rel.parts):
            yield path, f"{below}/{rel.as_posix()}" if below else rel.as_posix()


def bundle(out, checks=None) -> dict:
    """Write the autograder zip ``out`` (see the module docstring).

    Parameters
    ----------
    out : the ``.zip`` file to write.
    checks : the hidden checks (default: ``labkit.resources.course_dir("checks")``).

    Returns
    -------
    dict
        ``out``, ``files`` (entries), ``checks`` (the check modules) and ``bytes``.

    Raises
    ------
    GradingError
        labkit does not run from a checkout, or the checks do not load (the grader would
        fail on every submission).
    """
    import labkit
    from labkit.grading.checks import load
    from labkit.resources import asset, checkout, course_dir

    out, checks = Path(out), course_dir("checks", checks)
    root = checkout()
    if root is None or not (root / "environment.txt").is_file() or not (root / "pyproject.toml").is_file():
        raise GradingError("the Gradescope bundle is built from a labkit checkout (pyproject.toml, "
                           "environment.txt); this labkit is installed without one")
    load(checks)  # refuse a bundle whose checks would not load
    entries = [("setup.sh", SETUP.encode(), True), ("run_autograder", RUN.encode(), True),
               ("README.md", README.encode(), False)]
    for name in ("environment.txt", "pyproject.toml"):
        entries.append((name, (root / name).read_bytes(), False))
    modules = sorted(p for p in Path(checks).glob("*.py"))
    entries += [(f"checks/{p.name}", p.read_bytes(), False) for p in modules]
    for base, below in ((Path(labkit.__file__).resolve().parent, "labkit"), (Path(asset()), "assets")):
        entries += [(name, path.read_bytes(), False) for path, name in _files(base, below)]
    out.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data, executable in entries:
            info = zipfile.ZipInfo(name, date_time=_EPOCH)
            info.external_attr = ((0o755 if executable else 0o644) | stat.S_IFREG) << 16
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, data)
    return {"out": str(out), "files": len(entries), "checks": [p.name for p in modules], "bytes": out.stat().st_size}


def _copy_submission(src: Path, dst: Path) -> None:
    """The submission's regular files (no links, no hidden folders) copied into ``dst``."""
    dst.mkdir(parents=True)
    if not src.is_dir():
        return
    for path in sorted(src.rglob("*")):
        rel = path.relative_to(src)
        if any(part.startswith(".") for part in rel.parts) or path.is_symlink() or not path.is_file():
            continue
        (dst / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(path, dst / rel)


def run(root="/autograder") -> dict:
    """Grade ``root/submission`` as one student with the hidden checks of ``$LABKIT_CHECKS``
    (default ``root/source/checks``) and write ``root/results/results.json``; returns it.

    Whatever the submission holds, a results file is written: a submission the grader
    cannot take (no notebook at all, say) scores 0 with the reason as its output.
    """
    from labkit.grading import grade

    root = Path(root)
    checks = Path(os.environ.get("LABKIT_CHECKS") or root / "source" / "checks")
    (root / "results").mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="labkit-gradescope-") as tmp:
        _copy_submission(root / "submission", Path(tmp) / "class" / "submission")
        try:
            summary = grade(Path(tmp) / "class", Path(tmp) / "out", jobs=1, progress=False, checks=checks)
            found = sorted((Path(tmp) / "out").rglob("results.json"))
            if len(found) != 1:
                raise GradingError(f"the grader wrote {len(found)} results files, not one")
            results = json.loads(found[0].read_text(encoding="utf-8"))
            warnings = list(summary.get("warnings", []))
        except LabkitError as exc:
            results = {"score": 0.0, "output": f"This submission could not be graded: {exc}", "tests": []}
            warnings = []
    (root / "results" / "results.json").write_text(json.dumps(results, indent=2, ensure_ascii=False) + "\n",
                                                  encoding="utf-8")
    import labkit

    print(f"graded with labkit from {Path(labkit.__file__).resolve().parent} and the checks in {checks}: "
          f"{results.get('score', 0):g} points")
    for warning in warnings:
        print(f"warning: {warning}")
    return results


def main(argv=None) -> int:
    """``python -m labkit.grading.gradescope [--root DIR]``: what ``run_autograder`` runs."""
    import argparse

    parser = argparse.ArgumentParser(prog="python -m labkit.grading.gradescope", description=main.__doc__)
    parser.add_argument("--root", default=os.environ.get("AUTOGRADER_ROOT", "/autograder"))
    run(parser.parse_args(argv).root)
    return 0


if __name__ == "__main__":
    sys.exit(main())
