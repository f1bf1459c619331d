"""Where labkit's files are: its package data, and the instructor's course folders.

Package data (the JACO URDF, the scene files) is the package ``labkit.assets`` (the
``assets/`` folder of the checkout, installed inside the wheel), found with
:mod:`importlib.resources`, so a non-editable install works as well as the checkout.

The instructor's notebooks and hidden checks are *not* package data (the student
edition ships the package without them). :func:`course_dir` finds them: an explicit
path first, then an environment variable, then the working tree (``./notebooks``,
``./tests/checks``), then the checkout the package was installed from.

>>> scene_file("assistive").name
'assistive.toml'
>>> sorted(p.stem for p in scene_files())[:1]
['assistive']
"""
from __future__ import annotations

import os
from importlib.resources import files
from pathlib import Path

from labkit.errors import LabkitError

#: Course folders: name -> (environment variable, path inside a working tree / checkout).
COURSE_DIRS = {"notebooks": ("LABKIT_NOTEBOOKS", "notebooks"), "checks": ("LABKIT_CHECKS", "tests/checks")}


def asset(*parts: str) -> Path:
    """A file or folder of the package data, e.g. ``asset("jaco", "jaco2_j2n6s300.urdf")``.

    An editable install made before ``labkit.assets`` existed does not map it; its
    checkout's ``assets/`` folder is then used directly.
    """
    try:
        root = Path(str(files("labkit.assets")))
    except ModuleNotFoundError:
        root = Path(__file__).resolve().parents[1] / "assets"
    return root.joinpath(*parts)


def scene_files() -> list[Path]:
    """Every scene file shipped with labkit (``assets/scenes/*.toml``), sorted by name."""
    return sorted(asset("scenes").glob("*.toml"))


def scene_file(name: str) -> Path:
    """The shipped scene file called ``name`` (without ``.toml``)."""
    path = asset("scenes", f"{name}.toml")
    if not path.is_file():
        known = ", ".join(p.stem for p in scene_files())
        raise LabkitError(f"no scene {name!r} ships with labkit (known: {known})")
    return path


def checkout() -> Path | None:
    """The source checkout labkit runs from (an editable install), or ``None`` for a wheel."""
    root = Path(__file__).resolve().parents[1]
    return root if (root / "pyproject.toml").is_file() and (root / "labkit").is_dir() else None


def course_dir(kind: str, explicit=None) -> Path:
    """The instructor's ``"notebooks"`` or ``"checks"`` folder.

    Looked for in order: ``explicit`` (a command-line option), the environment variable
    (``LABKIT_NOTEBOOKS`` / ``LABKIT_CHECKS``), the working directory (``./notebooks``,
    ``./tests/checks``), the checkout of an editable install.

    Raises
    ------
    LabkitError
        ``explicit`` is not a folder, or none of the places holds one (naming them).
    """
    if kind not in COURSE_DIRS:
        raise LabkitError(f"unknown course folder {kind!r}; known: {', '.join(COURSE_DIRS)}")
    variable, inside = COURSE_DIRS[kind]
    if explicit is not None:
        path = Path(explicit)
        if not path.is_dir():
            raise LabkitError(f"{kind} folder {str(path)!r} does not exist")
        return path
    tried = []
    if os.environ.get(variable):
        path = Path(os.environ[variable])
        if not path.is_dir():
            raise LabkitError(f"{variable}={str(path)!r} is not a folder")
        return path
    for root in (Path.cwd(), checkout()):
        if root is not None:
            tried.append(str(root / inside))
            if (root / inside).is_dir():
                return root / inside
    raise LabkitError(f"no {kind} folder found (looked in {', '.join(tried)}); pass its path, "
                      f"or set {variable}")
