"""Noticing and replanning: the abstract state observed against the plan's (beyond the paper).

The paper plans once, on a static graph (§3.2). A person who takes the salad back from
the table changes what the plan assumed; the controller's reactivity (every goal rebuilt
from the object positions) cannot help there. This module is what the robot needs, in
plain Python, to notice such a change and plan again from where it is:

- :func:`changes` compares the *abstract* state read from the simulator (which location
  holds each object, ``inter`` for the one in the hand, ``None`` for one in no region)
  with what the plan expects at this control step; every difference the plan did not
  cause is an :class:`Event`.
- :func:`observed_word` turns the arrangements the run has gone through into letters
  Π(L(v)), and :func:`dfa_state` reads them with the task's DFA: the state a replan starts
  from. A co-safe task's accepting states are absorbing, so a task once satisfied stays
  satisfied — the state is kept, never reset to z0.
- :func:`replan_start` is the planner's view of the observed state: the abstraction node
  (action, end-effector location, held object, arrangement) and the scene over the
  objects that stand in a region (an object in none cannot be grasped by any plan, and
  every proposition about it is false while it stays there).
- :func:`replan` plans again from there (:func:`labkit.planning.plan_task` with
  ``start``); its :class:`Replan` records when, why, from which node and DFA state, how
  long the new plan is and how long it took.

>>> from labkit.planning import load_scene, task_of
>>> scene = load_scene()
>>> task = task_of(scene, "task1")
>>> served = {"meat": "heat", "salad": "pers-2", "book": "pers-1", "pen": "pen"}
>>> taken_back = {**served, "salad": "wait"}
>>> [e.text() for e in changes(served, taken_back, step=1200, time=12.0)]
['salad moved from pers-2 to wait']
>>> start = dict(scene.initial)
>>> dfa_state(task, observed_word(task, scene, [start, served, taken_back]))   # meat@heat & salad@pers was seen
(1, 1)
"""
from __future__ import annotations

import time as clock
from dataclasses import dataclass
from types import MappingProxyType

from labkit.errors import LabkitError
from labkit.planning import GRASP, HOLD, INTER, MOVE, PLACE, Node, letter_function, plan_task


@dataclass(frozen=True)
class Event:
    """A change of the abstract state that the plan did not make: ``object`` went from
    ``source`` to ``target`` (locations; ``inter``: in the hand; ``None``: in no region),
    noticed at control step ``step`` (``time`` s, its end); ``by`` names the scripted
    action that made it (``"--move salad:wait@1500"``), if any."""

    step: int
    time: float
    object: str
    source: str | None
    target: str | None
    by: str | None = None

    def text(self) -> str:
        """``"salad moved from pers-2 to wait"``."""
        where = (lambda loc: "no region" if loc is None else loc)  # noqa: E731
        return f"{self.object} moved from {where(self.source)} to {where(self.target)}"

    def to_json(self) -> dict:
        """``step``, ``time``, ``object``, ``from``, ``to``, ``by``."""
        return {"step": self.step, "time": round(self.time, 4), "object": self.object, "from": self.source,
                "to": self.target, "by": self.by}


def changes(expected: dict, observed: dict, step: int, time: float, by=None) -> list:
    """The :class:`Event` of every object whose observed location differs from the expected one.

    ``expected`` is what the plan implies now (the last observed state with the robot's own
    grasps and placements applied), ``observed`` what the simulator shows; ``by`` the
    scripted actions of this control step (text), if any.
    """
    cause = "; ".join(by) if by else None
    return [Event(step, time, name, expected.get(name), where, cause)
            for name, where in observed.items() if expected.get(name) != where]


def observed_word(task, scene, arrangements) -> tuple:
    """The letters Π(L(·)) over ``task``'s propositions of the observed ``arrangements``
    (object → location dicts, in the order the run went through them)."""
    objects = scene.object_names
    letter = letter_function(task.aps, objects, scene.label_map)
    return tuple(letter(tuple(a.get(o) for o in objects)) for a in arrangements)


def dfa_state(task, word) -> tuple:
    """``(before, after)``: the DFA state before the last letter of ``word`` is read, and
    after it (z0 and δ(z0, σ) for a one-letter word). A replan starts from ``before`` at the
    node whose letter is that last one (:func:`labkit.planning.plan_task`'s ``start``).

    Raises
    ------
    LabkitError
        an empty word (a run always has its start's letter).
    """
    if not word:
        raise LabkitError("an observed word has at least the start's letter")
    run = task.dfa.run(word)
    return run[-2], run[-1]


def replan_start(scene, arrangement: dict, held: str | None, ee: str) -> tuple:
    """``(view, node)``: the scene as the planner sees the observed state, and the start node.

    ``view`` is ``scene`` with the observed ``arrangement`` as its initial one (``inter``
    for the held object, ``None`` for one in no region: no plan can grasp it, and its
    propositions stay false while it stays there); ``node`` is ``(HOLD, ee, held, a)``
    with an object in the hand, else ``(MOVE, ee, None, a)``.

    >>> from labkit.planning import load_scene
    >>> view, v = replan_start(load_scene(), {"meat": "inter", "salad": "wait", "book": None, "pen": "pen"},
    ...                        "meat", "inter")
    >>> v
    Node(action='HOLD', ee='inter', held='meat', arrangement=('inter', 'wait', None, 'pen'))

    Raises
    ------
    LabkitError
        two objects observed in one location (the abstraction holds one per location).
    """
    seen: dict = {}
    for name in scene.object_names:
        where = arrangement.get(name)
        if where not in (INTER, None) and where in seen:
            raise LabkitError(f"{seen[where]} and {name} both stand in {where}: the abstraction holds "
                              f"one object per location")
        seen[where] = name
    initial = {name: arrangement.get(name) for name in scene.object_names}
    view = type(scene)(**{**scene.__dict__, "initial": MappingProxyType(initial)})
    return view, Node(HOLD if held is not None else MOVE, ee, held, view.arrangement0)


def start_location(action: str, ee: str, finished: bool, holding: bool) -> str:
    """Where a replan puts the end effector after a plan step into ``(action, ee)``:
    at ``ee`` when the step finished or when the hand is over ``ee`` (a GRASP stopped
    before the fingers closed, a PLACE after they opened), else ``inter``, the hub every
    location is reached from (the step stopped on its way, Figure 2b).

    >>> start_location("MOVE", "wait", finished=False, holding=False)
    'inter'
    >>> start_location("GRASP", "wait", finished=False, holding=False)
    'wait'
    """
    if finished or (action in (GRASP, PLACE) and not holding):
        return ee
    return INTER


@dataclass(frozen=True)
class Replan:
    """One replanning: at control step ``step`` (``time`` s), prompted by ``events``, from
    abstraction node ``start`` with the DFA in state ``dfa_state`` (after the observed
    word); ``found`` a plan of ``length`` actions (``plan``) in ``seconds`` of search, or
    ``reason`` why none exists."""

    step: int
    time: float
    events: tuple
    dfa_state: int
    start: Node
    found: bool
    length: int | None
    seconds: float
    reason: str = ""
    plan: object = None

    def to_json(self) -> dict:
        """Plain data for run.json (the plan as narrated lines)."""
        return {"step": self.step, "time": round(self.time, 4), "events": [e.text() for e in self.events],
                "dfa_state": self.dfa_state,
                "start": None if self.start is None else {"action": self.start.action, "ee": self.start.ee,
                                                          "held": self.start.held},
                "found": self.found, "plan_length": self.length, "planning_seconds": self.seconds,
                "reason": self.reason or None,
                "plan": self.plan.narration()[1:] if self.plan is not None else []}


def replan(scene, task, trace, held: str | None, ee: str, *, step: int = 0, time: float = 0.0, events=(),
           **budgets) -> Replan:
    """Plan ``task`` again from the last arrangement of ``trace`` (the arrangements observed
    so far, the start's first), the hand holding ``held`` at ``ee``, the DFA in the state the
    observed word leads to; ``step``, ``time`` and ``events`` say when and why (for the
    record); ``budgets`` are :func:`~labkit.planning.plan_task`'s ``max_nodes`` and ``timeout``.

    ``seconds`` in the record is the whole of it: the word read, the start built, the search.

    >>> from labkit.planning import load_scene, task_of
    >>> scene = load_scene()
    >>> served = {"meat": "heat", "salad": "pers-2", "book": "pers-1", "pen": "pen"}
    >>> r = replan(scene, task_of(scene, "task1"), [dict(scene.initial), served, {**served, "salad": "wait"}],
    ...            None, "inter")
    >>> r.found, r.dfa_state, r.plan.narration()[1:3]
    (True, 1, ['MOVE the empty gripper from inter to heat', 'GRASP meat at heat'])
    """
    t0 = clock.perf_counter()
    z_before, z = dfa_state(task, observed_word(task, scene, trace))
    try:
        view, node = replan_start(scene, trace[-1], held, ee)
        result = plan_task(view, task, start=(node, z_before), **budgets)
        found, plan, reason = result.found, result.plan, result.reason
    except LabkitError as exc:
        node, found, plan, reason = None, False, None, str(exc)
    return Replan(step, time, tuple(events), z, node, found, len(plan) if found else None,
                  clock.perf_counter() - t0, "" if found else reason, plan)
