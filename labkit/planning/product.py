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

import itertools
import math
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
    """

    scene: object
    dfa: object
    cost: str = "unit"
    prune_sinks: bool = True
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
        """p0 = (v0, δ(z0, Π(L(v0))))."""
        v0 = initial_node(self.scene)
        return (v0, self.dfa.step(self.dfa.initial, self.letter(v0)))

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

    def heuristic(self, kind: str = "dfa"):
        """An admissible A* heuristic ``p -> float`` (a lower bound on the remaining cost).

        ``kind="distance"``: the DFA distance to acceptance d(z) — every product edge
        advances the DFA by at most one transition. ``kind="dfa"``: the distance to
        acceptance in a relaxed product of the DFA with what its letters can do
        (:func:`relaxed_distances`), never below d(z) and usually much closer to the truth.

        Both count edges N. With ``metric`` cost only GRASP and PLACE edges are free and
        no two of them are consecutive (a GRASP is followed by a HOLD, a PLACE by a MOVE,
        both travel), so at least ⌊N/2⌋ of the next N edges travel, each by at least
        :meth:`min_travel`: the bound becomes ⌊N/2⌋ · min_travel.
        """
        if kind == "distance":
            d = _distances(self.dfa)
            edges = lambda p: d[p[1]]  # noqa: E731
        elif kind == "dfa":
            edges = relaxed_distances(self)
            if edges is None:                                  # relaxation too large: fall back
                return self.heuristic("distance")
        else:
            raise LabkitError(f"unknown heuristic {kind!r} (dfa, distance)")
        if self.cost == "unit":
            return edges
        c = self.min_travel()

        def metric(p):
            n = edges(p)
            return n if n == math.inf else (n // 2) * c

        return metric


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


RELAXED_LIMIT = 300_000
"""Largest relaxed product :func:`relaxed_distances` builds; beyond it A* uses d(z)."""


def relaxed_distances(product: Product, max_states: int = RELAXED_LIMIT):
    """The ``"dfa"`` heuristic: edges to acceptance in a relaxation of P, as ``p -> int``.

    The relaxed state keeps what the DFA can see plus what limits how fast its letter
    can change: ``(z, pattern, held, gap)``, where ``pattern`` gives, per object the
    formula mentions, which of its propositions is true (at most one; none when it is
    in the gripper or at a label the formula does not mention), ``held`` is the mentioned
    object in the gripper (or none) and ``gap`` the edges that must pass before the next
    GRASP or PLACE. Its moves, each one edge:

    * wait — the letter stays: ``z ← δ(z, σ)``, ``gap ← max(gap − 1, 0)``;
    * when ``gap = 0`` and nothing mentioned is held — GRASP object o: its pattern
      becomes none, ``held ← o``, ``gap ← 2``;
    * when ``gap = 0`` and o is held — PLACE o with any of its patterns (or none),
      ``held ← none``, ``gap ← 2``.

    Every path of P maps onto a path of this relaxation with as many edges (a GRASP is
    at least three edges after a PLACE and vice versa, rules R1–R6; locations become
    labels, unmentioned objects and the ``one object per location`` capacity are
    dropped), so the relaxed distance, found once by a backward breadth-first search
    from the accepting states, is an admissible heuristic for unit cost.

    Returns ``None`` when the relaxation would have more than ``max_states`` states
    (many mentioned objects and a large DFA); :meth:`Product.heuristic` then falls back
    to the plain DFA distance.
    """
    dfa, scene = product.dfa, product.scene
    mentioned: dict = {}
    for ap in sorted(dfa.ap):
        obj, _, lab = ap.partition("@")
        mentioned.setdefault(obj, []).append((lab, ap))
    objs = tuple(sorted(mentioned))
    options = [tuple([None] + [lab for lab, _ in mentioned[o]]) for o in objs]
    patterns = math.prod(len(o) for o in options)
    size = 3 * dfa.n_states * (patterns + sum(patterns // len(o) for o in options))
    if size > max_states:
        return None
    apname = {(i, lab): ap for i, o in enumerate(objs) for lab, ap in mentioned[o]}
    letters: dict = {}

    def sigma(pats) -> frozenset:
        got = letters.get(pats)
        if got is None:
            got = letters[pats] = frozenset(apname[i, lab] for i, lab in enumerate(pats) if lab is not None)
        return got

    step_cache: dict = {}

    def step(z, pats):
        key = (z, pats)
        got = step_cache.get(key)
        if got is None:
            got = step_cache[key] = dfa.step(z, sigma(pats))
        return got

    def moves(state):
        z, pats, held, gap = state
        yield (step(z, pats), pats, held, max(gap - 1, 0))
        if gap:
            return
        if held < 0:
            for i in range(len(objs)):
                new = pats[:i] + (None,) + pats[i + 1:]
                yield (step(z, new), new, i, 2)
        else:
            for lab in options[held]:
                new = pats[:held] + (lab,) + pats[held + 1:]
                yield (step(z, new), new, -1, 2)

    accepting = set(dfa.accepting)
    reverse: dict = {}
    goals = []
    for pats in itertools.product(*options):
        helds = [-1] + [i for i, lab in enumerate(pats) if lab is None]
        for z in range(dfa.n_states):
            for held in helds:
                for gap in (0, 1, 2):
                    state = (z, pats, held, gap)
                    if z in accepting:
                        goals.append(state)
                    for succ in moves(state):
                        reverse.setdefault(succ, []).append(state)
    dist = {state: 0 for state in goals}
    frontier = goals
    while frontier:
        nxt = []
        for state in frontier:
            d = dist[state] + 1
            for pred in reverse.get(state, ()):
                if pred not in dist:
                    dist[pred] = d
                    nxt.append(pred)
        frontier = nxt

    index = {o: i for i, o in enumerate(scene.object_names)}
    slots = tuple((index[o], {lab for lab, _ in mentioned[o]}) for o in objs)
    label_map = scene.label_map
    rel = {o: i for i, o in enumerate(objs)}
    cache: dict = {}

    def h(p):
        v, z = p
        arr = v.arrangement
        pats = cache.get(arr)
        if pats is None:
            pats = cache[arr] = tuple(lab if lab in labs else None
                                      for lab, labs in ((label_map.get(arr[i]), labs) for i, labs in slots))
        held = rel.get(v.held, -1)
        return dist.get((z, pats, held, _gap(v, v.ee in arr)), math.inf)

    return h


def explicit_product(product: Product, R=None, max_nodes: int | None = None):
    """The whole reachable product P as a networkx ``DiGraph`` (the paper's method).

    Built breadth first from p0 along the edges of an already built abstraction graph
    ``R`` (:func:`labkit.planning.abstraction.abstraction`), without sink pruning; edges
    carry ``cost``. Raises :class:`ProductTooLarge` past ``max_nodes`` product nodes.
    """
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
                raise ProductTooLarge(f"explicit product exceeds the budget of {max_nodes} nodes")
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
