"""The abstraction R: motion/location graphs, rules R1–R6, counts, against brute force."""
import itertools
import math
import random

import pytest

from labkit.planning.abstraction import (ACTIONS, MOTION_EDGES, Node, abstraction, initial_node,
                                         is_valid, location_graph, motion_graph, star, successors)
from labkit.planning.scene import INTER, load_scene, make_scene
from labkit.planning.validate import replay


def closed_form(n, k):
    """|V_R| per action for n objects, k locations (+ inter): P(k, n) placements."""
    P = math.perm
    return {"MOVE": (k + 1) * P(k, n), "GRASP": n * P(k, n), "PLACE": n * P(k, n),
            "HOLD": n * (k + 1) * P(k, n - 1)}


def test_motion_and_location_graphs():
    M = motion_graph()
    assert set(M.edges) == set(MOTION_EDGES) and set(M.nodes) == set(ACTIONS)
    assert not M.has_edge("HOLD", "MOVE")             # the paper's example (§3.2)
    scene = load_scene()
    L = location_graph(scene)
    assert L.number_of_nodes() == 9 and L.number_of_edges() == 16
    assert all(INTER in (a, b) for a, b in L.edges)


def test_paper_scene_counts():
    R = abstraction(load_scene())
    c = R.counts()
    assert c["nodes"] == closed_form(4, 8)
    assert R.n_nodes == 40656 and R.n_edges == 75264
    assert c["edges"] == {"MOVE→MOVE": 26880, "MOVE→GRASP": 6720, "GRASP→HOLD": 6720,
                          "HOLD→HOLD": 21504, "HOLD→PLACE": 6720, "PLACE→MOVE": 6720}


@pytest.mark.parametrize("n, k", [(1, 1), (1, 3), (2, 3), (2, 4), (3, 4), (3, 5)])
def test_reachable_nodes_are_exactly_the_valid_cartesian_product(n, k):
    """Brute force: V = M × 𝓛 × (O ∪ {∅}) × 𝓛^n filtered by validity equals R built from v0."""
    scene = make_scene(n, k)
    objs, locs = scene.object_names, scene.location_names
    places = locs + (INTER,)
    brute = {Node(a, ee, held, arr)
             for a in ACTIONS for ee in places for held in (None,) + objs
             for arr in itertools.product(places, repeat=n) if is_valid(Node(a, ee, held, arr), objs, locs)}
    R = abstraction(scene)
    assert set(R.graph.nodes) == brute
    assert {a: sum(v.action == a for v in brute) for a in ACTIONS} == closed_form(n, k)


def test_full_scene_cannot_swap_objects():
    """With as many objects as locations no place is ever free except the one just emptied:
    valid nodes exist that R never reaches, which is why R is grown from v0 (§3.2)."""
    scene = make_scene(2, 2)
    R = abstraction(scene)
    arrangements = {tuple(loc for loc in v.arrangement if loc != INTER) for v in R.graph}
    assert ("loc1", "loc0") not in arrangements
    assert all(v.arrangement in {("loc0", "loc1"), (INTER, "loc1"), ("loc0", INTER)} for v in R.graph)
    assert all(is_valid(v, scene.object_names, scene.location_names) for v in R.graph)


def test_every_edge_respects_motion_graph_and_physics():
    scene = make_scene(3, 4, labels=["a", "a", "b", "c"])
    R = abstraction(scene)
    M = motion_graph()
    for v, w in R.graph.edges:
        assert M.has_edge(v.action, w.action)
        assert is_valid(w, scene.object_names, scene.location_names)
        if v.action == "HOLD" and w.action == "PLACE":
            assert v.ee == w.ee != INTER               # the paper's HOLD → PLACE example
    # random walks of R pass the independent validator
    rng = random.Random(0)
    adj = star(scene.location_names)
    for _ in range(30):
        walk = [initial_node(scene)]
        for _ in range(40):
            walk.append(rng.choice(successors(walk[-1], scene.object_names, adj)))
        assert replay(scene, walk) == []


def test_rules_by_example():
    scene = load_scene()
    objs, adj = scene.object_names, star(scene.location_names)
    a0 = scene.arrangement0
    at_wait = Node("MOVE", "wait", None, a0)
    succ = successors(at_wait, objs, adj)
    assert Node("GRASP", "wait", "salad", ("prep", INTER, "pers-1", "pen")) in succ
    assert Node("MOVE", INTER, None, a0) in succ and len(succ) == 2
    holding = Node("HOLD", "pers-1", "salad", ("prep", INTER, "pers-1", "pen"))
    assert all(w.action == "HOLD" for w in successors(holding, objs, adj))   # pers-1 occupied
    holding2 = holding._replace(ee="pers-2")
    assert Node("PLACE", "pers-2", None, ("prep", "pers-2", "pers-1", "pen")) in successors(holding2, objs, adj)
    assert [w.ee for w in successors(Node("GRASP", "wait", "salad", holding.arrangement), objs, adj)] == [INTER]
