"""Task plans: the accepting path of P read back as robot steps (paper §3.2, §4).

:func:`plan_task` resolves a task (a scene task name or a formula) into a
:class:`~labkit.planning.task.Task` (the formula and its DFA over the scene's physically
possible alphabet), searches the product and returns a :class:`PlanResult`. A found plan
is a :class:`Plan`, an immutable sequence of abstraction nodes with the DFA run beside
it, carrying the task it was searched for; :attr:`Plan.steps` is what an executor
consumes: per node the action, where the end effector comes from and goes to, the
object acted on, the held object (or ``None``), the arrangement (object → location) and
the DFA state.

Executing a plan (§4): step 0 is v0 (the end effector at ``inter``, gripper empty).
For k ≥ 1, MOVE and HOLD steps send the end effector from step k−1's location to step
k's (empty, or carrying ``held``); GRASP closes the gripper on ``held`` at ``ee``;
PLACE opens it, leaving the object at ``ee``.

An unsatisfiable task gives ``found=False`` with the reason (product nodes exhausted,
which DFA states were reachable), never an exception or an endless search.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from types import MappingProxyType

from labkit.errors import LabkitError
from labkit.planning.abstraction import GRASP, HOLD, MOVE, PLACE, Node
from labkit.planning.product import Product, ProductTooLarge, explicit_product, explicit_search
from labkit.planning.scene import load_scene
from labkit.planning.search import best_first
from labkit.planning.task import Task, task_of


@dataclass(frozen=True)
class Step:
    """One plan step, the node v_k reached from v_{k-1}: ``action``, ``source`` (the end
    effector's location before it, ``None`` for v0), ``ee`` (its location after it),
    ``target`` (the object the step grasps, carries or places; ``None`` for MOVE and v0),
    ``held`` (the object in the gripper at v_k), ``arrangement`` (read-only object →
    location at v_k), ``dfa_state`` (after reading this step's letter), ``letter`` (the
    true propositions) and ``text`` (narration)."""

    index: int
    action: str
    source: str | None
    ee: str
    target: str | None
    held: str | None
    arrangement: object
    dfa_state: int
    letter: frozenset
    text: str

    def to_json(self) -> dict:
        """The ``--json`` form: action, ee, held, arrangement, dfa_state (+ index, source,
        target, letter, text)."""
        return {"index": self.index, "action": self.action, "source": self.source, "ee": self.ee,
                "target": self.target, "held": self.held, "arrangement": dict(self.arrangement),
                "dfa_state": self.dfa_state, "letter": sorted(self.letter), "text": self.text}


def narrate(previous: Node | None, node: Node) -> str:
    """One English line for the step into ``node`` (e.g. ``"HOLD salad from wait to inter"``).

    >>> a = ("prep",)
    >>> narrate(Node("MOVE", "inter", None, a), Node("MOVE", "prep", None, a))
    'MOVE the empty gripper from inter to prep'
    >>> narrate(Node("MOVE", "prep", None, a), Node("GRASP", "prep", "meat", ("inter",)))
    'GRASP meat at prep'
    """
    if previous is None:
        return f"START with the gripper empty at {node.ee}"
    if node.action == MOVE:
        return f"MOVE the empty gripper from {previous.ee} to {node.ee}"
    if node.action == HOLD:
        return f"HOLD {node.held} from {previous.ee} to {node.ee}"
    if node.action == GRASP:
        return f"GRASP {node.held} at {node.ee}"
    if node.action == PLACE:
        return f"PLACE {previous.held} at {node.ee}"
    raise LabkitError(f"unknown action {node.action!r}")


def acted_on(previous: Node | None, node: Node) -> str | None:
    """The object the step into ``node`` acts on: grasped, carried (HOLD) or placed.

    >>> a = ("prep",)
    >>> acted_on(Node("HOLD", "heat", "meat", ("inter",)), Node("PLACE", "heat", None, ("heat",)))
    'meat'
    >>> acted_on(Node("MOVE", "inter", None, a), Node("MOVE", "prep", None, a)) is None
    True
    """
    if previous is None or node.action == MOVE:
        return None
    return previous.held if node.action == PLACE else node.held


@dataclass(frozen=True)
class Plan:
    """A task plan: ``nodes`` (v0 … v_F), ``dfa_run`` (z0, then the state after each node's
    letter; one longer than ``nodes``), ``letters`` (Π(L(v)) per node), ``objects``
    (the arrangement order), ``cost``, ``cost_kind`` ("unit" or "metric") and the
    ``task`` (formula and DFA) it was searched for."""

    nodes: tuple
    dfa_run: tuple
    letters: tuple
    objects: tuple
    cost: float
    cost_kind: str
    task: Task

    def __len__(self) -> int:
        """Number of actions (edges), i.e. steps after v0."""
        return len(self.nodes) - 1

    @property
    def actions(self) -> tuple:
        """The action of every step after v0."""
        return tuple(v.action for v in self.nodes[1:])

    @property
    def steps(self) -> tuple:
        """Every node as a :class:`Step`, v0 first."""
        out, prev = [], None
        for k, (v, z, letter) in enumerate(zip(self.nodes, self.dfa_run[1:], self.letters)):
            out.append(Step(k, v.action, None if prev is None else prev.ee, v.ee, acted_on(prev, v), v.held,
                            MappingProxyType(dict(zip(self.objects, v.arrangement))), z, letter,
                            narrate(prev, v)))
            prev = v
        return tuple(out)

    @property
    def initial_arrangement(self) -> dict:
        """Object → location at v0."""
        return dict(zip(self.objects, self.nodes[0].arrangement))

    @property
    def final_arrangement(self) -> dict:
        """Object → location at the plan's last node."""
        return dict(zip(self.objects, self.nodes[-1].arrangement))

    def narration(self) -> list:
        """One English line per step (v0's "START" line first)."""
        return [s.text for s in self.steps]

    def moved(self) -> list:
        """The transfers in order: ``(object, from, to)`` per PLACE."""
        out, source = [], {}
        for prev, v in zip(self.nodes, self.nodes[1:]):
            if v.action == GRASP:
                source[v.held] = v.ee
            elif v.action == PLACE:
                out.append((prev.held, source.pop(prev.held), v.ee))
        return out

    def to_json(self) -> list:
        """The steps as JSON-ready dicts."""
        return [s.to_json() for s in self.steps]


@dataclass(frozen=True)
class PlanResult:
    """The outcome of :func:`plan_task`: ``found``, ``plan`` (or ``None``), ``reason``
    (why no plan), and the search statistics printed by ``labkit plan --json``."""

    found: bool
    plan: Plan | None
    reason: str
    task: Task
    method: str
    cost_kind: str
    heuristic: str
    abstraction_nodes: int
    product_nodes: int
    expanded: int
    seconds: float
    labels: object
    reachable_dfa_states: tuple = ()

    @property
    def formula(self):
        """The task's parsed formula."""
        return self.task.formula

    @property
    def dfa(self):
        """The DFA the product was searched with."""
        return self.task.dfa

    @property
    def cost(self) -> float | None:
        """The plan's cost, ``None`` when no plan was found."""
        return self.plan.cost if self.plan is not None else None

    def to_json(self) -> dict:
        """The ``labkit plan --json`` object (keys listed in the issue, plus context)."""
        return {
            "found": self.found, "task": self.task.name, "formula": str(self.formula),
            "method": self.method, "cost_kind": self.cost_kind, "heuristic": self.heuristic,
            "plan": self.plan.to_json() if self.plan is not None else [],
            "cost": self.cost, "abstraction_nodes": self.abstraction_nodes,
            "product_nodes": self.product_nodes, "expanded": self.expanded,
            "seconds": self.seconds, "labels": dict(self.labels),
            "dfa": {"states": self.dfa.n_states, "edges": self.dfa.n_edges},
            "reason": self.reason, "reachable_dfa_states": list(self.reachable_dfa_states),
        }

    def describe(self) -> str:
        """A human summary: the narrated plan, or the reason there is none."""
        name = f"task {self.task.name}: " if self.task.name.isidentifier() else "task: "
        head = (f"{name}{self.formula}\n"
                f"DFA {self.dfa.n_states} states / {self.dfa.n_edges} edges; {self.method} search "
                f"({self.heuristic if self.method == 'onthefly' else 'networkx Dijkstra'}), "
                f"{self.cost_kind} cost: {self.product_nodes} product nodes, {self.expanded} "
                f"expanded, {self.abstraction_nodes} abstraction nodes, {self.seconds * 1e3:.1f} ms")
        if not self.found:
            return f"{head}\nno plan: {self.reason}"
        lines = [f"{k:3d}. {s.text}  [z={s.dfa_state}]" for k, s in enumerate(self.plan.steps)]
        unit = "actions" if self.cost_kind == "unit" else "m of end-effector travel"
        return f"{head}\nplan: {len(self.plan)} actions, cost {self.plan.cost:.3f} {unit}\n" + "\n".join(lines)


METHODS = ("onthefly", "explicit")
"""Search methods of :func:`plan_task` (the CLI's ``--method`` choices): on the fly, or the
paper's explicit product + networkx Dijkstra."""
HEURISTICS = ("dfa", "distance", "none")
"""A* heuristics of the on-the-fly search (``--heuristic``): relaxed-DFA distance, plain
DFA distance, or none (Dijkstra)."""


def _plan_from(path, product, cost_kind: str, task: Task) -> Plan:
    nodes = tuple(v for v, _ in path)
    letters = tuple(product.letter(v) for v in nodes)
    run = (product.dfa.initial,) + tuple(z for _, z in path)
    cost = sum(product.edge_cost(u, w) for u, w in zip(nodes, nodes[1:]))
    return Plan(nodes, run, letters, product.scene.object_names, cost, cost_kind, task)


def plan_task(scene=None, task: str = "task1", method: str = "onthefly", cost: str = "unit",
              heuristic: str = "dfa", max_nodes: int | None = None) -> PlanResult:
    """Plan ``task`` in ``scene``: the shortest accepting path of P = R × A_φ (§3.2).

    Parameters
    ----------
    scene : Scene, path or None
        ``None`` → the paper's assistive scene.
    task : str or Task
        a task name of the scene (``"task1"``), a co-safe formula over ``obj@label``, or a
        :class:`~labkit.planning.task.Task` of this scene.
    method : {"onthefly", "explicit"}
        search successors as they are generated (stopping at the first accepting node),
        or build the whole product in networkx first and run its Dijkstra (the paper).
    cost : {"unit", "metric"}
        number of actions, or end-effector travel (m).
    heuristic : {"dfa", "distance", "none"}
        on the fly only: A* with the relaxed-DFA distance to acceptance (the default,
        :func:`labkit.planning.product.relaxed_distances`), A* with the plain DFA
        distance ``dfa.distance_to_accepting()``, or Dijkstra.
    max_nodes : int, optional
        product node budget; past it the result is "no plan" saying so.

    Returns
    -------
    PlanResult

    Examples
    --------
    >>> r = plan_task(None, "E meat@heat")
    >>> r.found, len(r.plan), r.plan.narration()[-1]
    (True, 5, 'PLACE meat at heat')
    """
    if method not in METHODS:
        raise LabkitError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if heuristic not in HEURISTICS:
        raise LabkitError(f"heuristic must be one of {', '.join(HEURISTICS)}, got {heuristic!r}")
    scene = load_scene(scene)
    t0 = time.perf_counter()
    task = task_of(scene, task)
    dfa = task.dfa
    product = Product(scene, dfa, cost, prune_sinks=(method == "onthefly"))
    common = dict(task=task, method=method, cost_kind=cost,
                  heuristic=heuristic if method == "onthefly" else "none",
                  labels=MappingProxyType(scene.label_map))
    p0 = product.initial()
    proof = None                      # why on-the-fly search need not start, if it need not

    if method == "explicit":
        try:
            P = explicit_product(product, max_nodes=max_nodes)
        except ProductTooLarge as exc:
            return PlanResult(False, None, str(exc), abstraction_nodes=0, product_nodes=max_nodes or 0,
                              expanded=max_nodes or 0, seconds=time.perf_counter() - t0, **common)
        path, _ = explicit_search(P, product)
        n_abs = len({v for v, _ in P})
        n_prod, expanded = P.number_of_nodes(), P.number_of_nodes()
        reachable = tuple(sorted({z for _, z in P}))
    else:
        h = product.heuristic(heuristic) if heuristic != "none" else None
        if product.is_dead(p0):
            proof = f"the DFA state after v0's letter, {p0[1]}, is a rejecting sink"
        elif h is not None and h(p0) == float("inf"):
            proof = f"the {heuristic} heuristic is infinite at p0 (no accepting state lies beyond it)"
        if proof:
            path, n_abs, n_prod, expanded, reachable = None, 1, 1, 0, (p0[1],)
        else:
            found = best_first(p0, product.successors, product.is_accepting, h, max_nodes=max_nodes)
            path = found.path
            n_abs = len({v for v, _ in found.reached})
            n_prod, expanded = found.generated, found.expanded
            reachable = tuple(sorted({z for _, z in found.reached}))
    seconds = time.perf_counter() - t0

    if path is None:
        if max_nodes is not None and n_prod > max_nodes:
            reason = f"gave up after {n_prod} product nodes (node budget {max_nodes})"
        elif proof:
            reason = f"no accepting DFA state is reachable: {proof}; accepting: {sorted(dfa.accepting)}"
        else:
            reason = (f"no accepting DFA state is reachable: searched all {n_prod} reachable product "
                      f"nodes ({expanded} expanded); DFA states reached: {list(reachable)}, "
                      f"accepting: {sorted(dfa.accepting)}")
        return PlanResult(False, None, reason, abstraction_nodes=n_abs, product_nodes=n_prod,
                          expanded=expanded, seconds=seconds, reachable_dfa_states=reachable, **common)
    return PlanResult(True, _plan_from(path, product, cost, task), "", abstraction_nodes=n_abs,
                      product_nodes=n_prod, expanded=expanded, seconds=seconds,
                      reachable_dfa_states=reachable, **common)
