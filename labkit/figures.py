"""The registry of course figures that ``labkit render`` writes.

Each stage keeps its figures beside its code, in a module listed in :data:`SOURCES`
that defines ``FIGURES``: a dict from a figure name to a zero-argument function that
returns a matplotlib ``Figure``, a PIL ``Image`` or an (h, w, 3|4) uint8 array. The
first line of that function's docstring is the figure's caption. Long figures shrink
under ``LABKIT_FAST=1`` (see :func:`labkit.fast_mode`).
"""
from __future__ import annotations

import importlib
from pathlib import Path

SOURCES = (
    "labkit.viz",
    "labkit.ltl.draw",
    "labkit.planning.viz",
    "labkit.control.viz",
    "labkit.sim.viz",
)


def registry() -> dict:
    """All registered figures, name -> function, in stage order."""
    figures = {}
    for module in SOURCES:
        for name, make in importlib.import_module(module).FIGURES.items():
            if name in figures:
                raise ValueError(f"figure {name!r} registered twice (again in {module})")
            figures[name] = make
    return figures


def caption(make) -> str:
    """The first docstring line of a figure function."""
    return (make.__doc__ or "").strip().splitlines()[0] if make.__doc__ else ""


def save(image, path: Path) -> Path:
    """Write a matplotlib figure, PIL image or uint8 array to ``path`` as PNG."""
    import numpy as np
    from PIL import Image

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if hasattr(image, "savefig"):
        import matplotlib.pyplot as plt

        image.savefig(path, dpi=110, bbox_inches="tight")
        plt.close(image)
    elif isinstance(image, Image.Image):
        image.save(path)
    else:
        Image.fromarray(np.asarray(image, dtype=np.uint8)).save(path)
    return path


def render(out_dir, names=None, progress=None) -> list[Path]:
    """Render the named figures (default: all) to ``out_dir/<name>.png``; return the paths."""
    from labkit.errors import LabkitError
    from labkit.progress import bar

    figures = registry()
    names = list(figures) if not names else list(names)
    unknown = [n for n in names if n not in figures]
    if unknown:
        raise LabkitError(f"unknown figure(s) {', '.join(unknown)}; known: {', '.join(figures)}")
    paths = []
    for name in bar(names, desc="render", enabled=progress):
        paths.append(save(figures[name](), Path(out_dir) / f"{name}.png"))
    return paths
