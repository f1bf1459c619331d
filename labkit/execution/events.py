"""What a person does to the scene while the robot works: a displaced object (§4, reactivity).

The paper's controller reacts to an object moved *within* the geometry it tracks: every
goal is rebuilt from the object positions read at each control step. A
:class:`Displacement` moves one object by (dx, dy) at a given control step, the way a
person nudging it would; ``labkit run --displace OBJECT:DX,DY@STEP`` makes one.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

from labkit.errors import LabkitError, SceneError
from labkit.execution.params import CONTROL_PERIOD

_NUMBER = r"([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)"
_DISPLACE = re.compile(rf"^\s*([A-Za-z_][\w\-]*)\s*:\s*{_NUMBER}\s*,\s*{_NUMBER}\s*@\s*(\d+)\s*$")

#: Largest horizontal shift a displacement may make (m): beyond it the object leaves the table.
MAX_SHIFT = 0.5


@dataclass(frozen=True)
class Displacement:
    """Move ``name`` by (dx, dy) m at control step ``step``."""

    name: str
    dx: float
    dy: float
    step: int

    def to_json(self) -> dict:
        """``object``, ``dx``, ``dy`` (m) and ``step``."""
        return {"object": self.name, "dx": self.dx, "dy": self.dy, "step": self.step}


def parse_displace(text: str, scene) -> Displacement:
    """Parse ``OBJECT:DX,DY@STEP`` (metres, control step index) against ``scene``.

    >>> from labkit.planning import load_scene
    >>> parse_displace("book:0.05,-0.02@300", load_scene())
    Displacement(name='book', dx=0.05, dy=-0.02, step=300)

    Raises
    ------
    LabkitError
        malformed text, or a shift beyond :data:`MAX_SHIFT`; SceneError for an object
        the scene does not have.
    """
    m = _DISPLACE.match(text or "")
    if m is None:
        raise LabkitError(f"--displace {text!r}: expected OBJECT:DX,DY@STEP, e.g. book:0.05,-0.02@300 "
                          f"(DX, DY in metres, STEP a control step, {CONTROL_PERIOD * 1000:g} ms each)")
    name, dx, dy, step = m.groups()
    try:
        scene.object(name)
    except SceneError as exc:
        raise SceneError(f"--displace {text!r}: {exc}") from None
    dx, dy = float(dx), float(dy)
    if max(abs(dx), abs(dy)) > MAX_SHIFT:
        raise LabkitError(f"--displace {text!r}: a shift of more than {MAX_SHIFT:g} m would push {name} "
                          f"off the table")
    return Displacement(name, dx, dy, int(step))
