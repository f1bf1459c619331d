"""Every search method and both heuristics against a brute force written here.

The brute force knows nothing of the abstraction graph, the DFA or the relaxation: it
walks the tabletop world itself (where each object is, what the gripper holds, where the
end effector is: the motion graph of Figure 2a over the star of locations of Figure 2b)
and tracks the formula by progression (:func:`labkit.ltl.progress`), accepting where the
word read so far satisfies the formula (:func:`labkit.ltl.holds` on its last letter).
Its exact costs to go check that every plan is optimal, every "no plan" right, and that
both heuristics are admissible on every reachable node — with labels whose capacity binds
(a label with one location wanted by two objects), swaps and cycles.
"""
import heapq
import math
import random

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from labkit.ltl import FALSE, holds, progress
from labkit.planning import make_scene, plan_task
from labkit.planning.abstraction import Node
from labkit.planning.product import Product
from labkit.planning.task import task_of

INTER = "inter"
METHODS = [("explicit", "none"), ("onthefly", "none"), ("onthefly", "distance"), ("onthefly", "dfa")]


def world_moves(scene, state):
    """The next world states and their end-effector travel (m), from the rules of motion alone."""
    action, ee, held, where = state
    objects, places = scene.object_names, scene.location_names
    reach = places if ee == INTER else (INTER,)            # the star: inter <-> every location
    out = []
    if held is None:
        if action in ("MOVE", "PLACE"):                     # travel with the gripper empty
            out += [("MOVE", t, None, where) for t in reach]
        if action == "MOVE" and ee in where:                # grasp what lies here
            i = where.index(ee)
            out.append(("GRASP", ee, objects[i], where[:i] + (INTER,) + where[i + 1:]))
    else:                                                   # after GRASP or HOLD: carry it
        out += [("HOLD", t, held, where) for t in reach]
        if action == "HOLD" and ee != INTER and ee not in where:   # put it down in a free place
            i = where.index(INTER)
            out.append(("PLACE", ee, None, where[:i] + (ee,) + where[i + 1:]))
    return [(w, math.dist(scene.position(ee), scene.position(w[1]))) for w in out]


def letter(scene, state) -> frozenset:
    return frozenset(f"{o}@{scene.label_of(loc)}" for o, loc in zip(scene.object_names, state[3]) if loc != INTER)


def brute_force(scene, formula, cost: str):
    """Exact cost to go of every reachable (world state, formula still to satisfy) node.

    Returns ``(start, togo, dfa_state)``: ``togo`` maps each node to its least cost to an
    accepting node (absent: none), ``dfa_state`` each node to the state of the task's DFA
    after its letter (only to name the node in the planner's terms)."""
    dfa = task_of(scene, str(formula)).dfa
    w0 = ("MOVE", INTER, None, scene.arrangement0)
    start = (w0, formula)
    edges, accepting, dfa_state = {}, set(), {start: dfa.step(dfa.initial, letter(scene, w0))}
    stack = [start]
    while stack:
        node = stack.pop()
        world, psi = node
        a = letter(scene, world)
        if holds(psi, [a]):
            accepting.add(node)
        rest = progress(psi, a)
        edges[node] = []
        if rest == FALSE:
            continue
        for w, travel in world_moves(scene, world):
            nxt = (w, rest)
            edges[node].append((nxt, 1.0 if cost == "unit" else travel))
            if nxt not in dfa_state:
                dfa_state[nxt] = dfa.step(dfa_state[node], letter(scene, w))
                stack.append(nxt)
    back = {}
    for node, out in edges.items():
        for nxt, c in out:
            back.setdefault(nxt, []).append((node, c))
    togo = {n: 0.0 for n in accepting}
    queue = [(0.0, i, n) for i, n in enumerate(accepting)]
    tie = len(queue)
    heapq.heapify(queue)
    while queue:
        d, _, n = heapq.heappop(queue)
        if d > togo[n]:
            continue
        for m, c in back.get(n, ()):
            if d + c < togo.get(m, math.inf):
                togo[m] = d + c
                tie += 1
                heapq.heappush(queue, (d + c, tie, m))
    return start, togo, dfa_state


@st.composite
def instances(draw):
    """A small scene and a task, often one where a label's capacity binds."""
    n = draw(st.integers(1, 3))
    k = draw(st.integers(max(n, 2), 5))
    kind = draw(st.sampled_from(["permutation", "crowd", "sequence", "free"]))
    if kind == "permutation":                               # swaps, cycles: each place its own label
        scene = make_scene(n, k)
        perm = draw(st.permutations(range(k)))
        goal = " & ".join(f"o{i}@l{perm[i]}" for i in range(n))
        return scene, f"E({goal})"
    labels = [draw(st.sampled_from("abc")) for _ in range(k)]
    scene = make_scene(n, k, labels=labels)
    props = [f"o{i}@{lab}" for i in range(n) for lab in sorted(set(labels))]
    if kind == "crowd":                                     # several objects at one label at once
        lab = draw(st.sampled_from(sorted(set(labels))))
        many = draw(st.integers(2, max(2, n))) if n > 1 else 1
        return scene, "E(" + " & ".join(f"o{i}@{lab}" for i in range(many)) + ")"
    if kind == "sequence":                                  # E(g1 & X E(g2 & ...)): in turn
        goals = draw(st.lists(st.sampled_from(props), min_size=1, max_size=3))
        return scene, "".join(f"E({g} & X " for g in goals[:-1]) + f"E({goals[-1]})" + ")" * (len(goals) - 1)
    lit = st.sampled_from(props).flatmap(lambda p: st.sampled_from([p, f"!{p}"]))
    grow = lambda inner: st.one_of(                         # noqa: E731
        inner.map(lambda f: f"E({f})"), inner.map(lambda f: f"X({f})"),
        st.tuples(inner, inner).map(lambda t: f"({t[0]}) & ({t[1]})"),
        st.tuples(inner, inner).map(lambda t: f"({t[0]}) U ({t[1]})"))
    return scene, draw(st.recursive(lit, grow, max_leaves=4).map(lambda f: f"E({f})"))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(instances(), st.sampled_from(["unit", "metric"]))
def test_every_method_finds_the_brute_force_optimum(case, cost):
    scene, text = case
    start, togo, _ = brute_force(scene, scene.resolve_task(text), cost)
    best = togo.get(start)
    for method, h in METHODS:
        r = plan_task(scene, text, method=method, cost=cost, heuristic=h)
        assert r.budget is None
        if best is None:
            assert not r.found, (text, method, h, r.cost)
        else:
            assert r.found and r.cost == pytest.approx(best, abs=1e-9), (text, method, h, r.cost, best)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(instances(), st.sampled_from(["unit", "metric"]))
def test_heuristics_never_exceed_the_brute_force_cost_to_go(case, cost):
    scene, text = case
    formula = scene.resolve_task(text)
    _, togo, dfa_state = brute_force(scene, formula, cost)
    product = Product(scene, task_of(scene, text).dfa, cost, prune_sinks=False)
    heuristics = [product.heuristic(kind) for kind in ("distance", "dfa")]
    for node, z in dfa_state.items():
        p = (Node(*node[0]), z)
        exact = togo.get(node, math.inf)
        weak, strong = (h(p) for h in heuristics)
        assert weak <= strong <= exact + 1e-9, (text, node, weak, strong, exact)


@pytest.mark.parametrize("n, k, perm", [(2, 3, (1, 0)), (3, 4, (1, 2, 0)), (3, 5, (1, 0, 2)), (3, 4, (2, 1, 0))])
def test_the_relaxation_is_exact_where_occupancy_decides(n, k, perm):
    """Swaps and cycles: one object must wait elsewhere first; the relaxation knows it."""
    scene = make_scene(n, k)
    text = "E(" + " & ".join(f"o{i}@l{perm[i]}" for i in range(n)) + ")"
    start, togo, _ = brute_force(scene, scene.resolve_task(text), "unit")
    product = Product(scene, task_of(scene, text).dfa)
    h = product.heuristic("dfa")
    assert h.name == "relaxed-capacity" and h(product.initial()) == togo[start]
    r = plan_task(scene, text)
    assert r.cost == togo[start] and r.expanded <= 10 * len(r.plan)


def test_a_random_walk_never_meets_a_node_the_heuristic_calls_hopeless():
    """h = inf only where the brute force finds no way to acceptance (a long walk, not BFS)."""
    rng = random.Random(7)
    scene = make_scene(3, 4, labels=["a", "a", "b", "c"])
    text = "E(o0@a & o1@a & X E(o2@a & o0@b))"
    _, togo, dfa_state = brute_force(scene, scene.resolve_task(text), "unit")
    h = Product(scene, task_of(scene, text).dfa, prune_sinks=False).heuristic("dfa")
    nodes = list(dfa_state)
    for node in rng.sample(nodes, min(400, len(nodes))):
        assert (h((Node(*node[0]), dfa_state[node])) == math.inf) == (node not in togo), node
