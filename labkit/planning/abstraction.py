"""The manipulation abstraction R = (V, E, L) of paper §3.2 (after He et al. 2015).

A node is ``v = (action, ee, held, arrangement)``: the motion primitive just performed
(GRASP, PLACE, HOLD or MOVE), the end-effector location, the object in the gripper
(``None`` when empty) and the location of every object (a tuple in the scene's object
order; the held object is at ``inter``, the intermediate location loc_inter).

Motion graph M (Figure 2a), the allowed sequences of primitives::

    MOVE → MOVE,  MOVE → GRASP,  GRASP → HOLD,  HOLD → HOLD,  HOLD → PLACE,  PLACE → MOVE

Location graph (Figure 2b): a star through loc_inter. The end effector travels from a
location loc_i to ``inter`` and from ``inter`` to any loc_j: E_𝓛 = {(loc_i, inter),
(inter, loc_i)}.

Edge rules (the paper defers them to He et al. 2015; these are ours, stated exactly).
With (l, l') ∈ E_𝓛 and a[o ↦ x] the arrangement a with object o moved to x:

* R1 ``(MOVE, l, ∅, a)  → (MOVE, l', ∅, a)``            travel with the gripper empty;
* R2 ``(MOVE, l, ∅, a)  → (GRASP, l, o, a[o ↦ inter])`` if l ≠ inter and a[o] = l;
* R3 ``(GRASP, l, o, a) → (HOLD, l', o, a)``            lift o and carry it away;
* R4 ``(HOLD, l, o, a)  → (HOLD, l', o, a)``            carry o;
* R5 ``(HOLD, l, o, a)  → (PLACE, l, ∅, a[o ↦ l])``     if l ≠ inter and no object is at l;
* R6 ``(PLACE, l, ∅, a) → (MOVE, l', ∅, a)``            retreat with the gripper empty.

Every edge respects M; only GRASP and PLACE change the arrangement, one object at a
time; a location never holds two objects. R is built incrementally from
``v0 = (MOVE, inter, ∅, a0)`` over the nodes these rules reach (all of them valid by
:func:`is_valid`), as §3.2 does, instead of filtering the Cartesian product
M × 𝓛 × (O ∪ {∅}) × O_𝓛.

Examples
--------
>>> from labkit.planning.scene import load_scene
>>> scene = load_scene()
>>> v0 = initial_node(scene)
>>> v0
Node(action='MOVE', ee='inter', held=None, arrangement=('prep', 'wait', 'pers-1', 'pen'))
>>> [(v.action, v.ee) for v in successors(v0, scene.object_names, star(scene.location_names))][:3]
[('MOVE', 'prep'), ('MOVE', 'heat'), ('MOVE', 'cool')]
"""
from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from typing import NamedTuple

from labkit.errors import LabkitError
from labkit.planning.scene import INTER

GRASP, PLACE, HOLD, MOVE = "GRASP", "PLACE", "HOLD", "MOVE"
ACTIONS = (GRASP, PLACE, HOLD, MOVE)
MOTION_EDGES = ((MOVE, MOVE), (MOVE, GRASP), (GRASP, HOLD), (HOLD, HOLD), (HOLD, PLACE), (PLACE, MOVE))
"""E_M, the edges of the motion graph (Figure 2a)."""


class GraphTooLarge(LabkitError):
    """A graph (R or P) grew past its budget: ``kind`` is ``"nodes"`` (its node budget) or
    ``"time"`` (its deadline), ``nodes`` how many it had then."""

    def __init__(self, message: str, kind: str = "nodes", nodes: int = 0):
        super().__init__(message)
        self.kind, self.nodes = kind, nodes


class Node(NamedTuple):
    """An abstraction node v = (α, loc, o, o_𝓛) of §3.2."""

    action: str
    ee: str
    held: str | None
    arrangement: tuple


def motion_graph():
    """The motion graph M = (M, E_M) of Figure 2a as a networkx ``DiGraph``."""
    import networkx as nx

    g = nx.DiGraph()
    g.add_nodes_from(ACTIONS)
    g.add_edges_from(MOTION_EDGES)
    return g


def star(locations) -> dict:
    """Adjacency of the location graph (Figure 2b): every location ↔ ``inter``."""
    locations = tuple(locations)
    adjacency = {loc: (INTER,) for loc in locations}
    adjacency[INTER] = locations
    return adjacency


def location_graph(scene):
    """The location graph 𝓛 = (𝓛, E_𝓛) of Figure 2b as a networkx ``DiGraph``."""
    import networkx as nx

    g = nx.DiGraph()
    for loc, neighbours in star(scene.location_names).items():
        g.add_node(loc, label=scene.label_of(loc))
        g.add_edges_from((loc, n) for n in neighbours)
    return g


def initial_node(scene) -> Node:
    """v0 = (MOVE, inter, ∅, a0): gripper empty above the table, objects as the scene says."""
    return Node(MOVE, INTER, None, scene.arrangement0)


def is_valid(v: Node, objects, locations) -> bool:
    """True iff ``v`` is physically meaningful (the nodes R keeps, §3.2).

    The arrangement names a location of ``locations`` (or ``inter``) per object, no two
    objects share a location, exactly the held object is at ``inter``; GRASP and HOLD
    have an object in the gripper, MOVE and PLACE do not; GRASP and PLACE happen at a
    real location (not ``inter``): after a GRASP it is free, after a PLACE it is occupied.

    >>> is_valid(Node("HOLD", "inter", "a", ("inter", "l2")), ("a", "b"), ("l1", "l2"))
    True
    >>> is_valid(Node("HOLD", "l1", "a", ("l1", "l2")), ("a", "b"), ("l1", "l2"))
    False
    """
    action, ee, held, arr = v
    objects, places = tuple(objects), set(locations) | {INTER}
    if action not in ACTIONS or ee not in places or len(arr) != len(objects):
        return False
    if any(loc not in places for loc in arr) or len(set(arr)) != len(arr):
        return False
    at_inter = [o for o, loc in zip(objects, arr) if loc == INTER]
    if at_inter != ([held] if held is not None else []):
        return False
    if (held is not None) != (action in (GRASP, HOLD)):
        return False
    if action in (GRASP, PLACE) and ee == INTER:
        return False
    if action == GRASP and ee in arr:
        return False
    if action == PLACE and ee not in arr:
        return False
    return True


def successors(v: Node, objects, adjacency) -> list:
    """The R-successors of ``v`` by the rules R1–R6 of this module's docstring.

    ``objects`` are the object names (order of the arrangement tuple); ``adjacency``
    maps a location to its neighbours in the location graph (see :func:`star`).
    """
    action, ee, held, arr = v
    out = []
    if action == MOVE or action == PLACE:                              # R1, R6
        out.extend(Node(MOVE, loc, None, arr) for loc in adjacency[ee])
        if action == MOVE and ee != INTER and ee in arr:               # R2
            i = arr.index(ee)
            out.append(Node(GRASP, ee, objects[i], arr[:i] + (INTER,) + arr[i + 1:]))
    else:                                                              # GRASP, HOLD
        out.extend(Node(HOLD, loc, held, arr) for loc in adjacency[ee])  # R3, R4
        if action == HOLD and ee != INTER and ee not in arr:           # R5
            i = arr.index(INTER)
            out.append(Node(PLACE, ee, None, arr[:i] + (ee,) + arr[i + 1:]))
    return out


def travel(scene, v: Node, w: Node) -> float:
    """Metric cost of the edge v → w: end-effector travel (m) between location positions."""
    return math.dist(scene.position(v.ee), scene.position(w.ee))


@dataclass(frozen=True)
class Abstraction:
    """The reachable abstraction graph R from v0: ``graph`` is a networkx ``DiGraph``."""

    graph: object
    v0: Node

    @property
    def n_nodes(self) -> int:
        """|V_R|."""
        return self.graph.number_of_nodes()

    @property
    def n_edges(self) -> int:
        """|E_R|."""
        return self.graph.number_of_edges()

    def counts(self) -> dict:
        """``{"nodes": {action: n}, "edges": {"A→B": n}}`` over the reachable R."""
        nodes = Counter(v.action for v in self.graph)
        edges = Counter(f"{u.action}→{w.action}" for u, w in self.graph.edges)
        return {"nodes": {a: nodes[a] for a in ACTIONS},
                "edges": {f"{a}→{b}": edges[f"{a}→{b}"] for a, b in MOTION_EDGES}}


def abstraction(scene, max_nodes: int | None = None) -> Abstraction:
    """Build R incrementally from v0 (§3.2): breadth first over the rules R1–R6.

    Parameters
    ----------
    scene : Scene
    max_nodes : int, optional
        raise :class:`GraphTooLarge` past this many nodes.

    Examples
    --------
    >>> from labkit.planning.scene import load_scene
    >>> R = abstraction(load_scene())
    >>> R.n_nodes, R.n_edges
    (40656, 75264)
    """
    import networkx as nx

    objects, adjacency = scene.object_names, star(scene.location_names)
    v0 = initial_node(scene)
    g = nx.DiGraph()
    g.add_node(v0)
    frontier = [v0]
    while frontier:
        nxt = []
        for v in frontier:
            for w in successors(v, objects, adjacency):
                if w not in g:
                    g.add_node(w)
                    nxt.append(w)
                g.add_edge(v, w)
        if max_nodes is not None and g.number_of_nodes() > max_nodes:
            raise GraphTooLarge(f"abstraction R exceeds the budget of {max_nodes} nodes",
                                nodes=g.number_of_nodes())
        frontier = nxt
    return Abstraction(g, v0)


def abstraction_size(n_objects: int, n_locations: int) -> dict:
    """|V_R| per action in closed form for n objects and k > n locations (plus ``inter``).

    With P(k, n) = k!/(k−n)! placements: MOVE (k+1)·P(k,n), GRASP n·P(k,n), PLACE
    n·P(k,n), HOLD n·(k+1)·P(k,n−1) — every valid node, so an upper bound on R for any
    k ≥ n (with k = n no object can change place, and R is smaller).

    >>> abstraction_size(4, 8)
    {'MOVE': 15120, 'GRASP': 6720, 'PLACE': 6720, 'HOLD': 12096, 'total': 40656}
    """
    n, k, P = n_objects, n_locations, math.perm
    sizes = {"MOVE": (k + 1) * P(k, n), "GRASP": n * P(k, n), "PLACE": n * P(k, n),
             "HOLD": n * (k + 1) * P(k, n - 1)}
    sizes["total"] = sum(sizes.values())
    return sizes
