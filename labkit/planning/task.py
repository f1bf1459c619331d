"""A task of a scene: its co-safe formula and the minimal DFA A_φ it is planned with (§3.2).

The one place where "the DFA of a task in a scene" is built. A :class:`Task` travels
with the plan searched for it (:attr:`labkit.planning.Plan.task`), so whoever executes
or judges the plan reads the same automaton the planner searched, never a rebuilt one.
The DFA is built over the scene's *physically possible* alphabet, the two rules of a
tabletop: an object is in one place, so at most one proposition of each object holds in
any letter (:meth:`~labkit.planning.scene.Scene.exclusive_groups`); and a label with k
locations holds at most k objects, so at most k propositions ``*@label`` hold
(:func:`capacity_groups`). Letters that break either rule are pruned from the automaton
before any search: a task that needs one (two objects at a one-location label at once)
gets an automaton whose accepting states are unreachable, and "no plan" comes at once.

>>> from labkit.planning import load_scene
>>> task = task_of(load_scene(), "task1")
>>> task.name, str(task.formula), (task.dfa.n_states, task.dfa.n_edges)
('task1', 'F(meat@heat & salad@pers & X F meat@pers)', (3, 5))
>>> task.accepts([set(), {"meat@heat", "salad@pers"}, {"meat@pers"}])
True
>>> task_of(load_scene(), "E(meat@heat & salad@heat)").dfa.n_states   # heat has one location
1
"""
from __future__ import annotations

from dataclasses import dataclass

from labkit.ltl import to_dfa


@dataclass(frozen=True, eq=False)
class Task:
    """``name`` (the scene's task name, or the formula text as given), the parsed
    co-safe ``formula``, its minimal ``dfa`` over the scene's physical alphabet, and
    ``named``: is ``name`` a task name of the scene (not a formula text)?"""

    name: str
    formula: object
    dfa: object
    named: bool = False

    @property
    def aps(self) -> frozenset:
        """The propositions ``obj@label`` the formula mentions."""
        return self.formula.aps

    def accepts(self, word) -> bool:
        """True iff the finite word (letters: sets of true propositions) satisfies the task."""
        return self.dfa.accepts(word)

    def to_json(self) -> dict:
        """``name``, ``formula`` (text) and the DFA's size."""
        return {"name": self.name, "formula": str(self.formula),
                "dfa": {"states": self.dfa.n_states, "edges": self.dfa.n_edges}}


def capacity_groups(scene) -> tuple:
    """Per label of Γ (sorted), its propositions ``obj@label`` over every object and its
    number of locations k: at most k of them hold in any physical letter.

    >>> from labkit.planning import load_scene
    >>> [(sorted(g)[:2], k) for g, k in capacity_groups(load_scene()) if k > 1]
    [(['book@pers', 'meat@pers'], 2)]
    """
    counts: dict = {}
    for label in scene.label_map.values():
        counts[label] = counts.get(label, 0) + 1
    return tuple((frozenset(f"{o}@{label}" for o in scene.object_names), counts[label]) for label in scene.labels)


def task_of(scene, task) -> Task:
    """The :class:`Task` of ``task`` (a scene task name or a formula text) in ``scene``.

    A :class:`Task` is returned as it is.

    Raises
    ------
    SceneError
        a proposition names an unknown object or label (closest name suggested).
    LTLSyntaxError, NotCoSafeError
        the text does not parse, or is not co-safe.
    """
    if isinstance(task, Task):
        return task
    formula = scene.resolve_task(task)
    dfa = to_dfa(formula, exclusive=scene.exclusive_groups(), capacity=capacity_groups(scene))
    return Task(task, formula, dfa, task in scene.tasks)
