"""The phases of a plan step: a controller goal, or a gripper action (§3.2 execution).

Step k executes node ``v_k``: its action takes the end effector from ``v_{k-1}.ee`` to
``v_k.ee``. As in the paper, HOLD and MOVE are done by the VFI controller of eq. (2),
GRASP and PLACE by closing and opening the gripper. The abstraction says nothing about
heights, so each step is a short list of phases:

======  ===========================================================================
MOVE    to a location: go above it at the travel height; to ``inter``: go to its point
HOLD    the same, carrying the object
GRASP   descend over the object (where it is now), close the fingers, lift to travel height
PLACE   descend until the object is just above the table, open the fingers, lift
======  ===========================================================================
"""
from __future__ import annotations

from dataclasses import dataclass

from labkit.errors import LabkitError
from labkit.planning import GRASP, HOLD, INTER, MOVE, PLACE

HEIGHTS = ("travel", "inter", "grasp", "place")
"""The goal heights of a reach phase (:func:`labkit.execution.goals.phase_height`)."""


class PlanStepError(LabkitError, ValueError):
    """A plan step no phase list exists for (an unknown action, GRASP or PLACE at ``inter``)."""


@dataclass(frozen=True)
class Phase:
    """One part of a plan step: ``kind`` "reach" (a controller goal at ``height``, one of
    :data:`HEIGHTS`), "close" or "open" (the gripper)."""

    kind: str
    height: str | None = None

    def describe(self, ee: str) -> str:
        """A short name, e.g. ``"reach travel height over heat"``."""
        if self.kind != "reach":
            return f"{self.kind} the fingers at {ee}"
        return "reach inter" if self.height == "inter" else f"reach {self.height} height over {ee}"


def motion_phases(action: str, ee: str) -> tuple:
    """The phases that execute an abstraction node ``(action, ee, ...)`` (module docstring).

    >>> [(ph.kind, ph.height) for ph in motion_phases("GRASP", "prep")]
    [('reach', 'grasp'), ('close', None), ('reach', 'travel')]
    >>> motion_phases("MOVE", "inter")
    (Phase(kind='reach', height='inter'),)

    Raises
    ------
    PlanStepError
        an unknown action, or GRASP / PLACE at ``inter``.
    """
    if action in (MOVE, HOLD):
        return (Phase("reach", "inter" if ee == INTER else "travel"),)
    if action not in (GRASP, PLACE):
        raise PlanStepError(f"unknown action {action!r}; expected GRASP, PLACE, HOLD or MOVE")
    if ee == INTER:
        raise PlanStepError(f"{action} at {INTER}: objects are grasped and placed only at locations")
    if action == GRASP:
        return (Phase("reach", "grasp"), Phase("close"), Phase("reach", "travel"))
    return (Phase("reach", "place"), Phase("open"), Phase("reach", "travel"))
