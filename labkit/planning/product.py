"""The product graph P = R × A_φ of paper §3.2, explicit and on the fly.

A product node is ``p = (v, z)``: an abstraction node and a DFA state. There is an edge
``(v, z) → (v', z')`` iff ``(v, v') ∈ E`` and ``δ(z, Π(L(v'))) = z'``. The start node is
``p0 = (v0, δ(z0, Π(L(v0))))``: the DFA also reads the letter of v0, so the label
sequence of a plan, v0 included, is a word of the formula's finite-trace semantics
(the paper writes ``(v0, z0)`` and leaves v0's letter implicit). An accepting node has
z ∈ F.

* :func:`explicit_product` builds the whole reachable P as a networkx ``DiGraph`` from R
  (the paper's method), then :func:`explicit_search` runs networkx's Dijkstra on it;
* :class:`Product` generates successors during the search (on the fly), never
  entering a non-accepting DFA sink state (no accepting node lies beyond it).

Edge costs: ``"unit"`` (1 per action) or ``"metric"`` (end-effector travel in m between
the positions of the locations, :func:`labkit.planning.abstraction.travel`).
"""
from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field

from labkit.errors import LabkitError
from labkit.planning.abstraction import GraphTooLarge, abstraction, initial_node, star, successors
from labkit.planning.labeling import letter_function
from labkit.planning.scene import INTER

COSTS = ("unit", "metric")


ProductTooLarge = GraphTooLarge
"""The explicit product (or the R it is built from) exceeded its node budget."""


@dataclass(frozen=True)
class Product:
    """P = R × A_φ for one scene, one DFA and one cost model, explored on the fly.

    Parameters
    ----------
    scene : Scene
    dfa : labkit.ltl DFA
    cost : {"unit", "metric"}
    prune_sinks : bool
        drop successors whose DFA state is a non-accepting sink.
    start : (Node, int), optional
        the abstraction node to search from and the DFA state before its letter is read
        (default: v0 and z0); a replan starts from the node observed mid-run.
    """

    scene: object
    dfa: object
    cost: str = "unit"
    prune_sinks: bool = True
    start: tuple | None = None
    _objects: tuple = field(init=False, repr=False)
    _adjacency: dict = field(init=False, repr=False)
    _letter: object = field(init=False, repr=False)
    _dist: dict = field(init=False, repr=False)
    _dead: frozenset = field(init=False, repr=False)

    def __post_init__(self):
        if self.cost not in COSTS:
            raise LabkitError(f"cost must be one of {', '.join(COSTS)}, got {self.cost!r}")
        scene = self.scene
        put = object.__setattr__
        put(self, "_objects", scene.object_names)
        put(self, "_adjacency", star(scene.location_names))
        put(self, "_letter", letter_function(self.dfa.ap, scene.object_names, scene.label_map))
        dist = {}
        for a, neighbours in self._adjacency.items():
            for b in neighbours:
                dist[a, b] = 1.0 if self.cost == "unit" else math.dist(scene.position(a), scene.position(b))
        put(self, "_dist", dist)
        accepting = set(self.dfa.accepting)
        put(self, "_dead", frozenset(z for z in range(self.dfa.n_states)
                                     if self.prune_sinks and z not in accepting and self.dfa.is_sink(z)))

    def letter(self, v) -> frozenset:
        """Π(L(v)) over the DFA's propositions."""
        return self._letter(v.arrangement)

    def initial(self):
        """p0 = (v0, δ(z0, Π(L(v0)))), or (v, δ(z, Π(L(v)))) from ``start = (v, z)``."""
        v0, z0 = self.start if self.start is not None else (initial_node(self.scene), self.dfa.initial)
        return (v0, self.dfa.step(z0, self.letter(v0)))

    def is_accepting(self, p) -> bool:
        """True iff the DFA state of ``p`` is accepting."""
        return p[1] in self.dfa.accepting

    def is_dead(self, p) -> bool:
        """True iff ``p``'s DFA state is a pruned (non-accepting sink) state."""
        return p[1] in self._dead

    def edge_cost(self, v, w) -> float:
        """Cost of the R edge v → w: 1, or the end-effector travel (0 for GRASP, PLACE)."""
        if self.cost == "unit":
            return 1.0
        return self._dist.get((v.ee, w.ee), 0.0)

    def successors(self, p) -> list:
        """``[((v', z'), cost), ...]``: the product edges out of ``p`` (§3.2)."""
        v, z = p
        step, letter, dead, dist = self.dfa.step, self._letter, self._dead, self._dist
        unit = self.cost == "unit"
        out = []
        for w in successors(v, self._objects, self._adjacency):
            z2 = step(z, letter(w.arrangement))
            if z2 in dead:
                continue
            out.append(((w, z2), 1.0 if unit else dist.get((v.ee, w.ee), 0.0)))
        return out

    def min_travel(self) -> float:
        """The smallest positive edge cost (each non-GRASP/PLACE edge costs at least this)."""
        return min(self._dist.values()) if self._dist else 0.0

    def heuristic(self, kind: str = "dfa") -> "Heuristic":
        """An admissible A* heuristic ``p -> float`` (a lower bound on the remaining cost).

        ``kind="distance"``: the DFA distance to acceptance d(z) — every product edge
        advances the DFA by at most one transition. ``kind="dfa"``: the distance to
        acceptance in a relaxed product of the DFA with what its letters can do and what
        the labels can hold (:func:`relaxed_distances`), never below d(z) and usually
        close to the truth; when that relaxation would be too large, the one without the
        occupancy of the start (``"relaxed"``), then d(z). The :class:`Heuristic` says which
        was used and why.

        Both count edges N. With ``metric`` cost only GRASP and PLACE edges are free and
        no two of them are consecutive (a GRASP is followed by a HOLD, a PLACE by a MOVE,
        both travel), so at least ⌊N/2⌋ of the next N edges travel, each by at least
        :meth:`min_travel`: the bound becomes ⌊N/2⌋ · min_travel.
        """
        if kind not in ("dfa", "distance"):
            raise LabkitError(f"unknown heuristic {kind!r} (dfa, distance)")
        found, why = None, []
        if kind == "dfa":
            for occupancy in (True, False):
                found = relaxed_distances(self, occupancy=occupancy)
                if isinstance(found, str):
                    why.append(found)
                    found = None
                else:
                    break
        if found is None:
            d = _distances(self.dfa)
            name, edges = "distance", (lambda p: d[p[1]])  # noqa: E731
        else:
            name, edges = ("relaxed-capacity" if occupancy else "relaxed"), found
        fallback = "; ".join(why)
        if self.cost == "unit":
            return Heuristic(edges, name, fallback)
        c = self.min_travel()

        def metric(p):
            n = edges(p)
            return n if n == math.inf else (n // 2) * c

        return Heuristic(metric, name, fallback)


@dataclass(frozen=True)
class Heuristic:
    """An A* heuristic as :meth:`Product.heuristic` built it: ``fn`` (``p -> float``), the
    ``name`` of what it computes (:data:`HEURISTIC_NAMES`) and ``fallback``, why a stronger
    one was not used ("" when none was skipped)."""

    fn: object
    name: str
    fallback: str = ""

    def __call__(self, p) -> float:
        return self.fn(p)


HEURISTIC_NAMES = {
    "relaxed-capacity": "relaxed DFA with label capacities",
    "relaxed": "relaxed DFA, without the start's occupancy",
    "distance": "DFA distance",
    "none": "none (Dijkstra)",
}
"""What each heuristic :meth:`Product.heuristic` can end up using computes, in words."""


def _distances(dfa) -> dict:
    """``dfa.distance_to_accepting()`` as a dict state → number of transitions (inf if none)."""
    raw = dfa.distance_to_accepting()
    items = raw.items() if isinstance(raw, dict) else enumerate(raw)
    return {z: (math.inf if d is None else d) for z, d in items}


def _gap(v, occupied: bool) -> int:
    """Fewest edges from v to the next GRASP or PLACE node, minus one (rules R1–R6)."""
    if v.action == "GRASP" or v.action == "PLACE":
        return 2
    if v.ee == INTER:
        return 1
    if v.action == "MOVE":
        return 0 if occupied else 2
    return 2 if occupied else 0                                        # HOLD


RELAXED_LIMIT = 150_000
"""Largest bound on the (DFA state, pattern) pairs for which :func:`relaxed_distances` builds
the relaxation (|Q| times the patterns within capacity; the pairs explored are fewer)."""


def relaxed_distances(product: Product, max_states: int | None = None, occupancy: bool = True,
                      capacity: bool = True):
    """The ``"dfa"`` heuristic: edges to acceptance in a relaxation of P, as ``p -> int``.

    The relaxed state keeps what the DFA can see, what the labels can hold, and what
    limits how fast the letter can change: ``(z, pattern, gap)``. ``pattern`` gives each
    *tracked* object its place among its *options* — one of its labels the formula
    names, "in the gripper", or "elsewhere"; ``gap`` is the number of edges that must pass
    before the next GRASP or PLACE. With ``occupancy``, an object that starts at a label
    the formula names for another object is tracked there too (options: its own labels
    and its start label), so the relaxation knows that the label is full until it leaves.
    Its moves, each one edge:

    * wait — the letter stays: ``z ← δ(z, σ)``, ``gap ← max(gap − 1, 0)``;
    * when ``gap = 0`` and nothing tracked is held — GRASP object o: o goes to the
      gripper, ``gap ← 2``;
    * when ``gap = 0`` and o is held — PLACE o at one of its options or elsewhere, if the
      label then holds at most as many tracked objects as it has locations; ``gap ← 2``.

    Why it is admissible (unit cost): map a product node to the relaxed state of its z,
    of where each tracked object is (its label if that is one of its options, else
    elsewhere; the gripper) and of :func:`_gap`. Along a path of P, :func:`_gap` drops by at
    most one per edge and is 0 before every GRASP and PLACE (a GRASP is at least three
    edges after a PLACE and vice versa, rules R1–R6); MOVE and HOLD leave the letter as it
    is; a real placement fills a label with at most as many objects as it has locations,
    hence with at most as many tracked ones. So the relaxation can copy every accepting
    path of P from a node, move for move and with as many edges, from the node's image,
    its gap never above the node's (a smaller gap never delays a move); untracked objects
    and where exactly "elsewhere" is are dropped. The relaxed distance — a backward
    breadth-first search from the accepting states, over the (z, pattern) pairs that
    p0's image reaches, with every gap — is therefore a lower bound on the remaining
    cost. It never falls below d(z): each move reads one letter.

    ``capacity=False`` (and ``occupancy=False``) drops the capacities from the moves: the
    relaxation as it was before capacity reasoning, kept to measure the difference
    (:func:`labkit.planning.experiments.hard_study`).

    Returns a string (why) instead when the relaxation could have more than
    ``max_states`` (default :data:`RELAXED_LIMIT`) (z, pattern) pairs — |Q| times the
    patterns within capacity; :meth:`Product.heuristic` then tries the relaxation without
    occupancy, then falls back to the plain DFA distance.
    """
    max_states = RELAXED_LIMIT if max_states is None else max_states
    dfa, scene = product.dfa, product.scene
    labels = scene.label_map
    own: dict = {}
    for ap in dfa.ap:
        obj, _, lab = ap.partition("@")
        own.setdefault(obj, set()).add(lab)
    named = set().union(*own.values()) if own else set()
    v0, z0 = product.initial()
    start = dict(zip(scene.object_names, v0.arrangement))
    objs, options = [], []
    for o in scene.object_names:
        if start[o] is None:       # in no region (a replan's start): never moved, its propositions stay false
            continue
        first = labels.get(start[o])
        extra = {first} if occupancy and first in named else set()
        if o in own or extra:
            objs.append(o)
            options.append(tuple(sorted(own.get(o, set()) | extra)))
    # a pattern: per tracked object 0 (elsewhere), 1 (in the gripper) or 2 + j (option j)
    index = {name: i for i, name in enumerate(dfa.ap)}
    bits = [(0, 0) + tuple(1 << index[f"{o}@{lab}"] if f"{o}@{lab}" in index else 0 for lab in opts)
            for o, opts in zip(objs, options)]
    capacity = Counter(labels.values()) if capacity else Counter({lab: len(objs) for lab in labels.values()})
    holders: dict = {}                                     # label -> [(object, digit)]
    for i, opts in enumerate(options):
        for j, lab in enumerate(opts):
            holders.setdefault(lab, []).append((i, j + 2))
    nz = dfa.n_states
    bound = nz * _patterns(options, holders, capacity)
    if bound > max_states:
        return (f"the relaxed product {'with' if occupancy else 'without'} occupancy could reach "
                f"{bound} (DFA state, pattern) pairs ({nz} DFA states, {len(objs)} tracked objects; "
                f"limit {max_states})")
    room = {(i, d): (capacity[lab], tuple(e for e in holders[lab] if e[0] != i))
            for i, opts in enumerate(options) for d, lab in enumerate(opts, start=2)}
    nodes, roots, accepting = dfa.nodes, dfa.roots, dfa.accepting
    dead = {z for z in range(nz) if z not in accepting and dfa.is_sink(z)}
    masks: dict = {}
    steps: dict = {}

    def step(z, P):
        mask = masks.get(P)
        if mask is None:
            mask = masks[P] = sum(b[d] for b, d in zip(bits, P))
        got = steps.get((z, mask))
        if got is None:
            n = roots[z]
            while n >= 0:
                var, lo, hi = nodes[n]
                n = hi if mask >> var & 1 else lo
            got = steps[z, mask] = ~n
        return got

    position = {o: scene.object_names.index(o) for o in objs}

    def image(arrangement, held):
        """The pattern of a node: where each tracked object is, among its options."""
        out = []
        for o, opts in zip(objs, options):
            lab = labels.get(arrangement[position[o]])
            out.append(1 if o == held else opts.index(lab) + 2 if lab in opts else 0)
        return tuple(out)

    first = (image(v0.arrangement, v0.held), z0)
    ids = {first: 0}
    order = [first]
    wait_pred: list = [[]]
    act_pred: list = [[]]
    tracked = range(len(objs))
    stop = dead | {z for z in accepting if dfa.successors[z] == (z,)}      # nothing to learn beyond
    for k, (P, z) in enumerate(order):                    # forward: the pairs p0's image reaches
        if z in stop:
            continue
        moves = [P]                                        # wait, then GRASP or PLACE
        if 1 not in P:                                     # GRASP any tracked object
            moves += [P[:i] + (1,) + P[i + 1:] for i in tracked]
        else:                                              # PLACE it where it fits, or elsewhere
            i = P.index(1)
            moves.append(P[:i] + (0,) + P[i + 1:])
            for d in range(2, len(options[i]) + 2):
                cap, others = room[i, d]
                if sum(P[j] == e for j, e in others) < cap:
                    moves.append(P[:i] + (d,) + P[i + 1:])
        preds = wait_pred
        for Q in moves:
            key = (Q, step(z, Q))
            j = ids.get(key)
            if j is None:
                j = ids[key] = len(order)
                order.append(key)
                wait_pred.append([])
                act_pred.append([])
            preds[j].append(k)
            preds = act_pred

    # backward breadth-first search over (pair, gap); see the docstring for the moves
    n = len(order)
    dist = [[math.inf] * n for _ in range(3)]
    frontier = []
    for k, (_, z) in enumerate(order):
        if z in accepting:
            for g in range(3):
                dist[g][k] = 0
                frontier.append((k, g))
    while frontier:
        nxt = []
        for k, g in frontier:
            d = dist[g][k] + 1
            if g < 2:                                      # wait: gap g + 1 → g, and 0 → 0
                for j in wait_pred[k]:
                    for g0 in ((0, 1) if g == 0 else (2,)):
                        if dist[g0][j] > d:
                            dist[g0][j] = d
                            nxt.append((j, g0))
            else:                                          # GRASP / PLACE: gap 0 → 2
                for j in act_pred[k]:
                    if dist[0][j] > d:
                        dist[0][j] = d
                        nxt.append((j, 0))
        frontier = nxt

    table = {key: (dist[0][k], dist[1][k], dist[2][k]) for k, key in enumerate(order)}
    cache: dict = {}

    def h(p):
        v, z = p
        arr = v.arrangement
        P = cache.get((arr, v.held))
        if P is None:
            P = cache[arr, v.held] = image(arr, v.held)
        row = table.get((P, z))
        if row is None:                                    # beyond an absorbing state, or dead
            return 0 if z in accepting else math.inf
        return row[_gap(v, v.ee in arr)]

    return h


def _patterns(options, holders, capacity) -> int:
    """How many patterns (:func:`relaxed_distances`) have at most one object in the gripper
    and no label holding more tracked objects than it has locations (a dynamic program)."""
    tight = sorted(lab for lab, hs in holders.items() if len(hs) > capacity[lab])
    column = {lab: j for j, lab in enumerate(tight)}
    counts = {(False, (0,) * len(tight)): 1}
    for opts in options:
        new: dict = {}
        for (held, used), n in counts.items():
            nexts = [(held, used)]                                 # elsewhere
            if not held:
                nexts.append((True, used))                         # in the gripper
            for lab in opts:
                j = column.get(lab)
                if j is None:
                    nexts.append((held, used))
                elif used[j] < capacity[lab]:
                    nexts.append((held, used[:j] + (used[j] + 1,) + used[j + 1:]))
            for key in nexts:
                new[key] = new.get(key, 0) + n
        counts = new
    return sum(counts.values())


def explicit_product(product: Product, R=None, max_nodes: int | None = None, deadline: float | None = None):
    """The whole reachable product P as a networkx ``DiGraph`` (the paper's method).

    Built breadth first from p0 along the edges of an already built abstraction graph
    ``R`` (:func:`labkit.planning.abstraction.abstraction`), without sink pruning; edges
    carry ``cost``. Raises :class:`ProductTooLarge` past ``max_nodes`` product nodes (or
    R nodes), or once :func:`time.perf_counter` passes ``deadline``.
    """
    import time

    import networkx as nx

    if R is None:
        R = abstraction(product.scene, max_nodes=max_nodes)
    graph, step, letter = R.graph, product.dfa.step, product.letter
    p0 = product.initial()
    P = nx.DiGraph()
    P.add_node(p0)
    frontier = [p0]
    while frontier:
        nxt = []
        for v, z in frontier:
            for w in graph.successors(v):
                q = (w, step(z, letter(w)))
                if q not in P:
                    P.add_node(q)
                    nxt.append(q)
                P.add_edge((v, z), q, cost=product.edge_cost(v, w))
            if max_nodes is not None and P.number_of_nodes() > max_nodes:
                raise ProductTooLarge(f"explicit product exceeds the budget of {max_nodes} nodes",
                                      nodes=P.number_of_nodes())
            if deadline is not None and time.perf_counter() > deadline:
                raise ProductTooLarge("explicit product: past the deadline", "time", P.number_of_nodes())
        frontier = nxt
    return P


GOAL = "⊤"
"""The virtual node every accepting product node points to in :func:`explicit_search`."""


def explicit_search(P, product: Product):
    """networkx Dijkstra on the explicit product from p0 to the nearest accepting node.

    Returns ``(path, cost)`` with ``path`` a tuple of product nodes, or ``(None, None)``.
    """
    import networkx as nx

    accepting = [p for p in P if product.is_accepting(p)]
    if not accepting:
        return None, None
    P.add_edges_from(((p, GOAL) for p in accepting), cost=0.0)
    try:
        cost, path = nx.single_source_dijkstra(P, product.initial(), target=GOAL, weight="cost")
    finally:
        P.remove_node(GOAL)
    return tuple(path[:-1]), cost
