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

import math
import time
from dataclasses import dataclass
from types import MappingProxyType

from labkit.errors import LabkitError
from labkit.ltl import to_dfa
from labkit.planning.abstraction import GRASP, HOLD, MOVE, PLACE, Node, abstraction_size, is_valid
from labkit.planning.product import (HEURISTIC_NAMES, Product, ProductTooLarge, explicit_product,
                                     explicit_search)
from labkit.planning.scene import INTER, load_scene
from labkit.planning.search import best_first
from labkit.planning.task import Task, capacity_groups, task_of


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
        """The transfers in order: ``(object, from, to)`` per PLACE (from ``inter`` for an object
        already in the hand at the first node, as a replan may start)."""
        first = self.nodes[0]
        out, source = [], ({first.held: INTER} if first.held is not None else {})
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
    (why no plan), and the search statistics printed by ``labkit plan --json``.

    ``heuristic`` is the one asked for; ``heuristic_used`` the one the search ran with
    (:data:`labkit.planning.product.HEURISTIC_NAMES`; ``None`` when no search was needed)
    and ``heuristic_fallback`` why a stronger one was not used. ``budget`` names the budget that stopped the search
    (``"nodes"``, ``"time"``, ``"memory"``; ``None`` when it ended by itself), and
    ``bound`` is then the least cost any plan can still have."""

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
    heuristic_used: str | None = "none"
    heuristic_fallback: str = ""
    budget: str | None = None
    bound: float | None = None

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

    @property
    def summary(self) -> str:
        """The outcome in one sentence: how many actions, that the task already holds or asks
        for nothing, or why there is no plan."""
        if not self.found:
            return self.reason if self.budget else f"no plan: {self.reason}"
        if len(self.plan):
            unit = "actions" if self.cost_kind == "unit" else "m of end-effector travel"
            return f"{len(self.plan)} actions, cost {self.plan.cost:.3f} {unit}"
        dfa = self.dfa
        if all(z in dfa.accepting for z in dfa.successors[dfa.initial]):
            return "the task asks for nothing: it holds once anything is observed, so the plan is the start alone"
        return "the task already holds at the start: the plan is the start alone, no action"

    @property
    def search(self) -> str:
        """How P was searched, in words: the method and the heuristic actually used."""
        if self.heuristic_used is None:
            return "no search needed"
        if self.method == "explicit":
            return "explicit product, networkx Dijkstra"
        if self.heuristic_used == "none":
            return "on the fly, Dijkstra"
        text = f"on the fly, A* ({HEURISTIC_NAMES[self.heuristic_used]})"
        return f"{text[:-1]}; fallback: {self.heuristic_fallback})" if self.heuristic_fallback else text

    def to_json(self) -> dict:
        """The ``labkit plan --json`` object (keys listed in the issue, plus context)."""
        return {
            "found": self.found, "task": self.task.name, "formula": str(self.formula),
            "summary": self.summary, "method": self.method, "cost_kind": self.cost_kind,
            "heuristic": self.heuristic, "heuristic_used": self.heuristic_used,
            "heuristic_fallback": self.heuristic_fallback or None,
            "plan": self.plan.to_json() if self.plan is not None else [],
            "cost": self.cost, "abstraction_nodes": self.abstraction_nodes,
            "product_nodes": self.product_nodes, "expanded": self.expanded,
            "seconds": self.seconds, "labels": dict(self.labels),
            "dfa": {"states": self.dfa.n_states, "edges": self.dfa.n_edges},
            "reason": self.reason, "budget": self.budget, "bound": self.bound,
            "reachable_dfa_states": list(self.reachable_dfa_states),
        }

    def describe(self) -> str:
        """A human summary: the narrated plan, or the reason there is none."""
        name = f"task {self.task.name}: " if self.task.named else "task: "
        head = (f"{name}{self.formula}\n"
                f"DFA {self.dfa.n_states} states / {self.dfa.n_edges} edges; {self.search}, "
                f"{self.cost_kind} cost: {self.product_nodes} product nodes, {self.expanded} "
                f"expanded, {self.abstraction_nodes} abstraction nodes, {self.seconds * 1e3:.1f} ms")
        if not self.found:
            return f"{head}\n{self.summary}"
        lines = [f"{k:3d}. {s.text}  [z={s.dfa_state}]" for k, s in enumerate(self.plan.steps)]
        return f"{head}\nplan: {self.summary}\n" + "\n".join(lines)


METHODS = ("onthefly", "explicit")
"""Search methods of :func:`plan_task` (the CLI's ``--method`` choices): on the fly, or the
paper's explicit product + networkx Dijkstra."""
HEURISTICS = ("dfa", "distance", "none")
"""A* heuristics of the on-the-fly search (``--heuristic``): relaxed-DFA distance, plain
DFA distance, or none (Dijkstra)."""
NODE_BYTES = {"onthefly": 400, "explicit": 2000}
"""Memory per product node (bytes, measured; the explicit product holds networkx graphs)."""


def _plan_from(path, product, cost_kind: str, task: Task) -> Plan:
    nodes = tuple(v for v, _ in path)
    letters = tuple(product.letter(v) for v in nodes)
    run = (product.dfa.initial if product.start is None else product.start[1],) + tuple(z for _, z in path)
    cost = sum(product.edge_cost(u, w) for u, w in zip(nodes, nodes[1:]))
    return Plan(nodes, run, letters, product.scene.object_names, cost, cost_kind, task)


def memory_room() -> float:
    """Bytes this process may still allocate: the system's available memory, or less when an
    address-space limit (``ulimit -v``) is nearer; ``inf`` where neither can be read."""
    room = math.inf
    try:
        import resource

        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    room = int(line.split()[1]) * 1024
        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
        if soft != resource.RLIM_INFINITY:
            with open("/proc/self/statm") as f:
                used = int(f.read().split()[0]) * resource.getpagesize()
            room = min(room, soft - used)
    except (ImportError, OSError, ValueError, IndexError):
        pass
    return max(room, 0)


def _never(task: Task, scene) -> str:
    """Why the DFA has no accepting state reachable from its initial state, in words."""
    groups = [(label, sorted(g & task.aps), k) for label, (g, k) in zip(scene.labels, capacity_groups(scene))
              if len(g & task.aps) > k]
    if groups:
        loose = to_dfa(task.formula, exclusive=scene.exclusive_groups())
        if loose.distance_to_accepting()[loose.initial] != math.inf:
            full = "; ".join(f"{' and '.join(g)} at once, but {label} has {k} location{'s' * (k != 1)}"
                             for label, g, k in groups)
            return f"the task needs more objects at a label than it has locations: {full}"
    return "the formula is unsatisfiable over the scene's physically possible letters"


def _check_start(scene, dfa, start, method: str) -> None:
    """Refuse a replanning start that is not a valid node of ``scene`` with a DFA state."""
    if method != "onthefly":
        raise LabkitError("a plan from a given start node is searched on the fly (method 'onthefly')")
    try:
        v, z = start
        action, ee, held, arrangement = v
        placed = [(o, loc) for o, loc in zip(scene.object_names, arrangement) if loc is not None]
        valid = len(arrangement) == len(scene.object_names) and is_valid(
            Node(action, ee, held, tuple(loc for _, loc in placed)), [o for o, _ in placed], scene.location_names)
    except (TypeError, ValueError):
        valid, v, z = False, start, None
    if not valid:
        raise LabkitError(f"start {start!r}: not a valid abstraction node of scene {scene.name!r} "
                          f"with a DFA state")
    if not (isinstance(z, int) and 0 <= z < dfa.n_states):
        raise LabkitError(f"start DFA state {z!r}: the task's DFA has states 0 to {dfa.n_states - 1}")


def plan_task(scene=None, task: str = "task1", method: str = "onthefly", cost: str = "unit",
              heuristic: str = "dfa", max_nodes: int | None = None, timeout: float | None = None,
              start=None) -> PlanResult:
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
        product node budget. The explicit method refuses before building when its size
        bound (|V_R| in closed form times the DFA states) exceeds it.
    timeout : float, optional
        wall-clock budget (s) of the search.
    start : (Node, int), optional
        replan: search from abstraction node ``v`` (in ``scene``'s object order) with the
        DFA in state ``z`` before ``v``'s letter is read, as z0 is before v0's:
        p0 = (v, δ(z, Π(L(v)))). The plan's ``nodes`` then begin with ``v`` and its
        ``dfa_run`` with ``z``. An object at ``None`` in ``v``'s arrangement stands in no
        region: no plan grasps it and its propositions stay false. On the fly only.

    A task that no physically possible word satisfies — a contradiction, or more objects at
    a label at once than it has locations — gets "no plan" before any search. Past a budget,
    or when memory would run out (:data:`NODE_BYTES` per node against :func:`memory_room`,
    checked before building; or a ``MemoryError``), the result is "no plan" with ``budget``
    set and the reason saying how far the search got.

    Returns
    -------
    PlanResult

    Examples
    --------
    >>> r = plan_task(None, "E meat@heat")
    >>> r.found, len(r.plan), r.plan.narration()[-1], r.heuristic_used
    (True, 5, 'PLACE meat at heat', 'relaxed-capacity')
    >>> print(plan_task(None, "E(meat@heat & salad@heat)").summary)   # heat has one location
    no plan: the task needs more objects at a label than it has locations: meat@heat and salad@heat at once, but heat has 1 location; no accepting DFA state is reachable from the start (DFA state 0)
    """
    if method not in METHODS:
        raise LabkitError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if heuristic not in HEURISTICS:
        raise LabkitError(f"heuristic must be one of {', '.join(HEURISTICS)}, got {heuristic!r}")
    for name, value in (("max_nodes", max_nodes), ("timeout", timeout)):
        if value is not None and not value > 0:
            raise LabkitError(f"{name} must be positive, got {value!r}")
    scene = load_scene(scene)
    t0 = time.perf_counter()
    deadline = None if timeout is None else t0 + timeout
    task = task_of(scene, task)
    dfa = task.dfa
    if start is not None:
        _check_start(scene, dfa, start, method)
    product = Product(scene, dfa, cost, prune_sinks=(method == "onthefly"), start=start)
    common = dict(task=task, method=method, cost_kind=cost,
                  heuristic=heuristic if method == "onthefly" else "none",
                  labels=MappingProxyType(scene.label_map))
    p0 = product.initial()
    room = memory_room()
    cap = math.inf if max_nodes is None else max_nodes
    limit = min(cap, room // NODE_BYTES[method])         # past it, memory would run out
    budget = "nodes" if limit == cap else "memory"

    def stop(kind, n_prod, expanded, n_abs=0, bound=None, refused="", error=False):
        """The "no plan" of a search that ``kind`` (a budget; ``error``: a MemoryError) stopped,
        or that was ``refused`` before building."""
        if kind == "nodes":
            what = f"the node budget of {max_nodes} product nodes"
        elif kind == "time":
            what = f"the time budget of {timeout:g} s"
        elif error:
            what = "the memory (MemoryError)"
        else:
            what = (f"the memory: {room / 2**30:.2f} GiB free holds about {int(limit)} product nodes "
                    f"(≈ {NODE_BYTES[method]} bytes each)")
        seconds = time.perf_counter() - t0
        if refused:
            reason = f"refused before building: {refused}, over {what}"
        else:
            reason = (f"search stopped at {what}: {n_prod} product nodes generated, {expanded} expanded "
                      f"in {seconds:.3g} s" + ("" if bound is None else f"; every plan costs at least {bound:g}"))
        return PlanResult(False, None, reason, abstraction_nodes=n_abs, product_nodes=n_prod,
                          expanded=expanded, seconds=seconds, budget=kind, bound=bound, **common)

    if dfa.distance_to_accepting()[p0[1]] == math.inf:   # no search can help
        why = _never(task, scene) if start is None else "what has happened so far rules the task out"
        reason = f"{why}; no accepting DFA state is reachable from the start (DFA state {p0[1]})"
        return PlanResult(False, None, reason, abstraction_nodes=1, product_nodes=1, expanded=0,
                          seconds=time.perf_counter() - t0, reachable_dfa_states=(p0[1],),
                          heuristic_used=None, **common)

    if method == "explicit":
        size = abstraction_size(len(scene.object_names), len(scene.location_names))["total"] * dfa.n_states
        if size > limit:
            return stop(budget, 0, 0, refused=f"the explicit product may have up to {size} nodes "
                                              f"(|V_R| ≤ {size // dfa.n_states} in closed form × "
                                              f"{dfa.n_states} DFA states)")
        try:
            P = explicit_product(product, max_nodes=None if limit == math.inf else int(limit), deadline=deadline)
        except ProductTooLarge as exc:
            return stop(budget if exc.kind == "nodes" else exc.kind, exc.nodes, exc.nodes)
        except MemoryError:
            return stop("memory", 0, 0, error=True)
        path, _ = explicit_search(P, product)
        n_abs = len({v for v, _ in P})
        n_prod, expanded = P.number_of_nodes(), P.number_of_nodes()
        reachable = tuple(sorted({z for _, z in P}))
    else:
        h = product.heuristic(heuristic) if heuristic != "none" else None
        used, fallback = (h.name, h.fallback) if h is not None else ("none", "")
        common.update(heuristic_used=used, heuristic_fallback=fallback)
        if h is not None and h(p0) == math.inf:
            reason = (f"no accepting DFA state is reachable: the {HEURISTIC_NAMES[used]} heuristic is "
                      f"infinite at p0 (no accepting state lies beyond it); accepting: {sorted(dfa.accepting)}")
            return PlanResult(False, None, reason, abstraction_nodes=1, product_nodes=1, expanded=0,
                              seconds=time.perf_counter() - t0, reachable_dfa_states=(p0[1],), **common)
        found = best_first(p0, product.successors, product.is_accepting, h and h.fn,
                           max_nodes=None if limit == math.inf else int(limit), deadline=deadline)
        if found.stopped:
            kind = budget if found.stopped == "nodes" else found.stopped
            return stop(kind, found.generated, found.expanded, len({v for v, _ in found.reached}),
                        found.bound, error=found.stopped == "memory")
        path = found.path
        n_abs = len({v for v, _ in found.reached})
        n_prod, expanded = found.generated, found.expanded
        reachable = tuple(sorted({z for _, z in found.reached}))
    seconds = time.perf_counter() - t0

    if path is None:
        reason = (f"no accepting DFA state is reachable: searched all {n_prod} reachable product "
                  f"nodes ({expanded} expanded); DFA states reached: {list(reachable)}, "
                  f"accepting: {sorted(dfa.accepting)}")
        return PlanResult(False, None, reason, abstraction_nodes=n_abs, product_nodes=n_prod,
                          expanded=expanded, seconds=seconds, reachable_dfa_states=reachable, **common)
    return PlanResult(True, _plan_from(path, product, cost, task), "", abstraction_nodes=n_abs,
                      product_nodes=n_prod, expanded=expanded, seconds=seconds,
                      reachable_dfa_states=reachable, **common)
