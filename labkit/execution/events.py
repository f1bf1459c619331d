"""What a person does to the scene while the robot works: a displaced or a moved object (§4).

The paper's controller reacts to an object moved *within* the geometry it tracks: every
goal is rebuilt from the object positions read at each control step. A
:class:`Displacement` moves one object by (dx, dy) at a given control step, the way a
person nudging it would; ``labkit run --displace OBJECT:DX,DY@STEP`` makes one. A
:class:`Move` puts an object into another region, the way a person taking the salad back
would (``labkit run --move OBJECT:LOCATION@STEP``): a change of the task's state that the
plan did not make, which the robot notices and replans for (:mod:`labkit.execution.observe`).
"""
from __future__ import annotations

import re
from dataclasses import dataclass

from labkit.errors import LabkitError, SceneError
from labkit.execution.params import CONTROL_PERIOD

_NUMBER = r"([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)"
_DISPLACE = re.compile(rf"^\s*([A-Za-z_][\w\-]*)\s*:\s*{_NUMBER}\s*,\s*{_NUMBER}\s*@\s*(\d+)\s*$")
_MOVE = re.compile(r"^\s*([A-Za-z_][\w\-]*)\s*:\s*([A-Za-z_][\w\-]*)\s*@\s*(\d+)\s*$")

class DisplaceError(LabkitError):
    """A displacement refused when it is due: the object is in the gripper, or would end up
    in another body or off the table."""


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

    def text(self) -> str:
        """The ``OBJECT:DX,DY@STEP`` form."""
        return f"{self.name}:{self.dx:g},{self.dy:g}@{self.step}"


def parse_displace(text: str, scene) -> Displacement:
    """Parse ``OBJECT:DX,DY@STEP`` (metres, control step index) against ``scene``.

    >>> from labkit.planning import load_scene
    >>> parse_displace("book:0.05,-0.02@300", load_scene())
    Displacement(name='book', dx=0.05, dy=-0.02, step=300)

    Whether the object may go there is checked when the step comes (the executor refuses
    a move into another body or off the table with a :class:`DisplaceError`).

    Raises
    ------
    LabkitError
        malformed text; SceneError for an object the scene does not have.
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
    return Displacement(name, float(dx), float(dy), int(step))


@dataclass(frozen=True)
class Move:
    """Put ``name`` at the centre of location ``location`` at control step ``step``."""

    name: str
    location: str
    step: int

    def to_json(self) -> dict:
        """``object``, ``location`` and ``step``."""
        return {"object": self.name, "location": self.location, "step": self.step}

    def text(self) -> str:
        """The ``OBJECT:LOCATION@STEP`` form."""
        return f"{self.name}:{self.location}@{self.step}"


def parse_move(text: str, scene) -> Move:
    """Parse ``OBJECT:LOCATION@STEP`` (a location of ``scene``, a control step index).

    >>> from labkit.planning import load_scene
    >>> parse_move("salad:wait@1500", load_scene())
    Move(name='salad', location='wait', step=1500)

    As for a :class:`Displacement`, the executor refuses the move when its step comes if
    the object is in the gripper or would end inside another body.

    Raises
    ------
    LabkitError
        malformed text; SceneError for an object or a location the scene does not have.
    """
    m = _MOVE.match(text or "")
    if m is None:
        raise LabkitError(f"--move {text!r}: expected OBJECT:LOCATION@STEP, e.g. salad:wait@1500 "
                          f"(LOCATION a location of the scene, STEP a control step, "
                          f"{CONTROL_PERIOD * 1000:g} ms each)")
    name, location, step = m.groups()
    try:
        scene.object(name)
        scene.location(location)
    except SceneError as exc:
        raise SceneError(f"--move {text!r}: {exc}") from None
    return Move(name, location, int(step))
