"""Registries that every stage fills: the course figures and the benchmarks.

A stage declares its entries beside its code, as a dict in one of its modules
(``FIGURES`` in a ``viz``/``draw`` module, ``BENCHMARKS`` in ``labkit.benchmarks.*``);
:func:`collect` merges those dicts in stage order and refuses a name declared twice,
and :func:`select` picks entries by name for the command line. A course figure is
declared as a :class:`Figure`: its drawing function, the notebook that teaches it and
its one-line caption. This module is a leaf: every layer may import it.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Callable

from labkit.errors import LabkitError


def collect(sources, attr: str) -> dict:
    """Merge the ``attr`` dicts of the modules ``sources``, in order; a name may occur once.

    >>> collect(["labkit.control.viz"], "FIGURES")["vfi_jacobian_check"].notebook
    '05_vfi_geometry'

    Raises
    ------
    ValueError
        a name declared by two modules (or twice in the merge), naming both.
    """
    merged, where = {}, {}
    for module in sources:
        for name, entry in getattr(importlib.import_module(module), attr).items():
            if name in merged:
                raise ValueError(f"{attr} entry {name!r} is declared by {where[name]} and again by {module}")
            merged[name], where[name] = entry, module
    return merged


def select(entries: dict, names, what: str) -> list:
    """The names asked for (all of ``entries`` when ``names`` is empty), in that order.

    >>> select({"a": 1, "b": 2}, [], "figure"), select({"a": 1, "b": 2}, ["b"], "figure")
    (['a', 'b'], ['b'])

    Raises
    ------
    LabkitError
        for names that ``entries`` does not hold, listing the known ones.
    """
    names = list(names or entries)
    unknown = [n for n in names if n not in entries]
    if unknown:
        raise LabkitError(f"unknown {what}(s) {', '.join(unknown)}; known: {', '.join(entries)}")
    return names


@dataclass(frozen=True)
class Figure:
    """A course figure: ``draw()`` returns a matplotlib Figure, a PIL Image or an (h, w, 3|4)
    uint8 array; ``notebook`` is the stem of the notebook that teaches it (``"02_dfa_construction"``);
    ``caption`` is one line (default: the first line of ``draw``'s docstring).

    Calling a Figure draws it, so ``FIGURES["dfa_phi1"]()`` reads as before.
    """

    draw: Callable = field(repr=False)
    notebook: str
    caption: str = ""

    def __post_init__(self):
        if not self.caption:
            lines = (self.draw.__doc__ or "").strip().splitlines()
            object.__setattr__(self, "caption", lines[0].strip() if lines else "")
        if not self.caption:
            raise ValueError(f"figure function {self.draw.__qualname__} has no caption (no docstring)")
        object.__setattr__(self, "__doc__", self.draw.__doc__ or self.caption)

    def __call__(self):
        return self.draw()
