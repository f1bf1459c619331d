"""The registry of course figures: ``labkit render``, ``labkit book`` and the notebooks use it.

Each stage keeps its figures beside its code, in a module listed in :data:`SOURCES`
that defines ``FIGURES``: a dict from a figure name to a :class:`labkit.registry.Figure`
(its drawing function, the notebook that teaches it, its one-line caption). Long figures
shrink under ``LABKIT_FAST=1`` (see :func:`labkit.fast_mode`).

Files are written with matplotlib's own backends: PNG (raster, ``dpi``), SVG (text kept
as text: ``svg.fonttype = "none"``) and PDF (fonts embedded as TrueType, Type 42). A
PyBullet camera image is written at its native resolution: as itself in PNG, and in SVG
or PDF as one embedded image of exactly its pixels (no resampling), ``dpi`` setting only
its printed size.
"""
from __future__ import annotations

import re
from pathlib import Path

from labkit.errors import LabkitError
from labkit.registry import collect, select

SOURCES = (
    "labkit.ltl.draw",
    "labkit.planning.viz",
    "labkit.control.viz",
    "labkit.sim.viz",
)
FORMATS = ("png", "svg", "pdf")
DPI = 110
#: The dpi range ``labkit render --dpi`` accepts (a 10-inch figure at 600 dpi is 6000 px wide).
DPI_RANGE = (20, 600)
_RC = {"pdf.fonttype": 42, "ps.fonttype": 42, "svg.fonttype": "none", "svg.hashsalt": "labkit"}
_NO_DATE = {"pdf": {"CreationDate": None}, "svg": {"Date": None}, "png": {}}


def registry() -> dict:
    """All registered figures, name -> :class:`~labkit.registry.Figure`, in stage order."""
    return collect(SOURCES, "FIGURES")


def get(name: str):
    """The registered :class:`~labkit.registry.Figure` called ``name``, else a LabkitError."""
    figures = registry()
    return figures[select(figures, [name], "figure")[0]]


def caption(figure) -> str:
    """The one-line caption of a figure, given by name or as a registered entry.

    >>> caption("dfa_phi1")
    "DFA of the paper's phi1 (Task 1): 3 states, 5 edges."
    """
    return get(figure).caption if isinstance(figure, str) else figure.caption


def listing() -> list[tuple[str, str, str]]:
    """``(name, notebook, caption)`` of every registered figure, in stage order."""
    return [(name, fig.notebook, fig.caption) for name, fig in registry().items()]


def shown_by(code: str, figures=None) -> list[str]:
    """The registered figures a cell of code draws, in the order they appear in it.

    A figure counts when the code names it as a string (``FIGURES["dfa_phi1"]()``,
    ``show("dfa_phi1")``) or calls its drawing function by its public name
    (``viz.scene_figure()``).

    >>> shown_by('fig = viz.scene_figure()\\nFIGURES["dfa_fig3"]()')
    ['planning_scene', 'dfa_fig3']
    """
    found = []
    for name, fig in (registry() if figures is None else figures).items():
        patterns = [rf"""["']{re.escape(name)}["']"""]
        fn = getattr(fig.draw, "__name__", "")
        if fn.isidentifier() and not fn.startswith("_") and fn != "make":
            patterns.append(rf"\b{re.escape(fn)}\s*\(")
        hits = [m.start() for p in patterns for m in re.finditer(p, code)]
        if hits:
            found.append((min(hits), name))
    return [name for _, name in sorted(found)]


def check_dpi(dpi) -> int:
    """``dpi`` as an int within :data:`DPI_RANGE`, else a LabkitError."""
    lo, hi = DPI_RANGE
    if isinstance(dpi, bool) or not isinstance(dpi, int) or not lo <= dpi <= hi:
        raise LabkitError(f"--dpi {dpi!r}: expected a whole number of dots per inch from {lo} to {hi}")
    return dpi


def save(image, path, format: str | None = None, dpi: int = DPI) -> Path:
    """Write a matplotlib figure, PIL image or uint8 array to ``path`` (PNG, SVG or PDF).

    ``format`` defaults to the suffix of ``path``. A matplotlib figure is closed after
    it is written.
    """
    import numpy as np
    from PIL import Image

    path = Path(path)
    format = (format or path.suffix.lstrip(".") or "png").lower()
    if format not in FORMATS:
        raise LabkitError(f"unknown figure format {format!r}; use one of {', '.join(FORMATS)}")
    path.parent.mkdir(parents=True, exist_ok=True)
    if not hasattr(image, "savefig"):
        image = image if isinstance(image, Image.Image) else Image.fromarray(np.asarray(image, dtype=np.uint8))
        if format == "png":
            image.save(path, dpi=(dpi, dpi))
            return path
        image = _image_figure(np.asarray(image.convert("RGBA" if "A" in image.getbands() else "RGB")), dpi)
        tight = None
    else:
        tight = "tight"
    import matplotlib.pyplot as plt

    try:
        with plt.rc_context(_RC):
            image.savefig(path, format=format, dpi=dpi, bbox_inches=tight, metadata=_NO_DATE[format])
    finally:
        plt.close(image)
    return path


def _image_figure(pixels, dpi: int):
    """A figure exactly the size of ``pixels`` at ``dpi``, showing them unresampled."""
    from matplotlib.figure import Figure

    h, w = pixels.shape[:2]
    fig = Figure(figsize=(w / dpi, h / dpi), dpi=dpi)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.imshow(pixels, interpolation="none", aspect="auto")
    ax.set_axis_off()
    return fig


def render(out_dir, names=None, format: str = "png", dpi: int = DPI, progress=None) -> list[Path]:
    """Render the named figures (default: all) to ``out_dir/<name>.<format>``; return the paths."""
    from labkit.progress import bar

    if format not in FORMATS:
        raise LabkitError(f"unknown figure format {format!r}; use one of {', '.join(FORMATS)}")
    dpi = check_dpi(dpi)
    figures = registry()
    names = select(figures, names, "figure")
    return [save(figures[name](), Path(out_dir) / f"{name}.{format}", format, dpi)
            for name in bar(names, desc="render", enabled=progress)]


def show(name: str):
    """Draw a registered figure in a notebook with its caption below it (from the registry)."""
    from IPython.display import Markdown, display

    figure = get(name)
    image = figure()
    display(image)
    if hasattr(image, "savefig"):
        import matplotlib.pyplot as plt

        plt.close(image)  # shown once, not again when the cell ends
    display(Markdown(f"*Figure `{name}`: {figure.caption}*"), metadata={"labkit": {"figure": name}})
