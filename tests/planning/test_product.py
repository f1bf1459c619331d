"""Product P = R × A_φ and the searches: explicit (networkx) vs on the fly (Dijkstra, A*)."""
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from labkit.ltl import holds
from labkit.planning.abstraction import abstraction
from labkit.planning.plan import plan_task
from labkit.planning.product import Product, explicit_product
from labkit.planning.scene import load_scene, make_scene
from labkit.planning.search import best_first
from labkit.planning.task import task_of
from labkit.planning.validate import replay

METHODS = [("explicit", "none"), ("onthefly", "none"), ("onthefly", "distance"), ("onthefly", "dfa")]


def check_plan(scene, result):
    """A found plan is physical, its DFA run is the DFA's, its word satisfies the formula."""
    plan = result.plan
    assert replay(scene, plan.nodes) == []
    formula, dfa = result.formula, result.dfa           # the automaton the product was searched with
    assert plan.task is result.task
    assert dfa.run(plan.letters) == list(plan.dfa_run)
    assert dfa.accepts(plan.letters)
    assert holds(formula, plan.letters)                     # independent of the DFA
    assert not any(dfa.accepts(plan.letters[:k]) for k in range(1, len(plan.letters)))


@st.composite
def scenes_and_tasks(draw):
    n = draw(st.integers(1, 3))
    k = draw(st.integers(n, 5) if n < 3 else st.integers(3, 5))
    labels = [draw(st.sampled_from("abc")) for _ in range(k)]
    scene = make_scene(n, k, labels=labels)
    props = [f"o{i}@{lab}" for i in range(n) for lab in sorted(set(labels))]
    lit = st.sampled_from(props).flatmap(lambda p: st.sampled_from([p, f"!{p}"]))

    def grow(inner):
        return st.one_of(
            inner.map(lambda f: f"E({f})"), inner.map(lambda f: f"X({f})"),
            st.tuples(inner, inner).map(lambda t: f"({t[0]}) & ({t[1]})"),
            st.tuples(inner, inner).map(lambda t: f"({t[0]}) | ({t[1]})"),
            st.tuples(inner, inner).map(lambda t: f"({t[0]}) U ({t[1]})"))

    pos = st.sampled_from(props)
    goal = st.lists(pos, min_size=1, max_size=2, unique_by=lambda p: p.split("@")[0]).map(" & ".join)
    chain = st.lists(goal, min_size=1, max_size=3).map(          # E(g1 & X E(g2 & X E g3))
        lambda gs: "".join(f"E({g} & X " for g in gs[:-1]) + f"E({gs[-1]})" + ")" * (len(gs) - 1))
    free = st.recursive(lit, grow, max_leaves=4).map(lambda f: f"E({f})")
    formula = draw(st.one_of(free, chain, st.tuples(chain, free).map(lambda t: f"({t[0]}) & ({t[1]})")))
    return scene, formula


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes_and_tasks(), st.sampled_from(["unit", "metric"]))
def test_all_methods_agree_on_random_scenes_and_tasks(case, cost):
    scene, formula = case
    results = [plan_task(scene, formula, method=m, cost=cost, heuristic=h) for m, h in METHODS]
    assert len({r.found for r in results}) == 1, [r.reason for r in results]
    if results[0].found:
        costs = [r.cost for r in results]
        assert max(costs) - min(costs) < 1e-9, costs
        for r in results:
            check_plan(scene, r)
    else:
        assert all("no accepting DFA state" in r.reason for r in results)


@pytest.mark.parametrize("task", ["task1", "task2"])
def test_paper_tasks_all_methods(task):
    scene = load_scene()
    fly = {h: plan_task(scene, task, "onthefly", "unit", h) for h in ("none", "distance", "dfa")}
    for r in fly.values():
        assert r.found and r.cost == 23 and len(r.plan) == 23
        check_plan(scene, r)
    # A* expands fewer product nodes than Dijkstra, the relaxed heuristic fewest
    assert fly["dfa"].expanded < fly["distance"].expanded < fly["none"].expanded
    metric = [plan_task(scene, task, "onthefly", "metric", h) for h in ("none", "dfa")]
    assert metric[0].cost == pytest.approx(metric[1].cost)
    check_plan(scene, metric[1])


def test_explicit_matches_onthefly_on_paper_task1():
    scene = load_scene()
    ex = plan_task(scene, "task1", method="explicit")
    fly = plan_task(scene, "task1")
    assert ex.cost == fly.cost == 23
    assert ex.abstraction_nodes == 40656                # the whole R
    assert ex.product_nodes > fly.product_nodes * 50
    check_plan(scene, ex)


def test_heuristics_are_admissible_on_every_reached_node():
    """h(p) <= true cost-to-go, computed exactly by a backward Dijkstra on the explicit P."""
    import networkx as nx

    scene = make_scene(2, 4, labels=["a", "b", "b", "c"])
    for text in ["E(o0@b & X E o1@b)", "(!o1@a U o0@c) & E o1@c", "E(o1@b & X E(o0@b & X o0@b)) & E o1@a"]:
        dfa = task_of(scene, text).dfa
        for cost in ("unit", "metric"):
            product = Product(scene, dfa, cost, prune_sinks=False)
            P = explicit_product(product)
            acc = [p for p in P if product.is_accepting(p)]
            assert acc, text
            togo = nx.multi_source_dijkstra_path_length(P.reverse(copy=False), acc, weight="cost")
            for kind in ("distance", "dfa"):
                h = product.heuristic(kind)
                for p in P:
                    assert h(p) <= togo.get(p, float("inf")) + 1e-9, (text, cost, kind, p)


def test_unsatisfiable_gives_no_plan_with_reason():
    full = make_scene(2, 2)                                     # no free location: no swap
    for method, h in METHODS:
        r = plan_task(full, "E(o0@l1 & o1@l0)", method=method, heuristic=h)
        assert not r.found and r.plan is None and r.cost is None and r.budget is None
        assert "no accepting DFA state" in r.reason and "searched all" in r.reason
        assert r.product_nodes > 0 and r.reachable_dfa_states
        assert r.to_json()["plan"] == [] and "no plan" in r.describe()
    r = plan_task(load_scene(), "E(meat@heat & meat@pers)")      # an object in two places
    assert not r.found and r.expanded == 0 and "unsatisfiable" in r.reason


@pytest.mark.parametrize("method", ["onthefly", "explicit"])
def test_more_objects_than_a_label_holds_is_refused_before_any_search(method):
    """Capacity: a label with k locations holds k objects, so the DFA has no such letter."""
    scene = make_scene(3, 5, labels=["a", "b", "b", "c", "d"])   # a: 1 location, b: 2
    for text in ["E(o0@a & o1@a)", "E(o0@b & o1@b & o2@b)", "E(o0@c & X E(o1@a & o2@a))"]:
        r = plan_task(scene, text, method=method)
        assert not r.found and r.expanded == 0 and r.product_nodes == 1, text
        assert r.heuristic_used is None and "no search needed" in r.describe()
        assert "more objects at a label than it has locations" in r.reason, r.reason
    assert plan_task(scene, "E(o0@b & o1@b)", method=method).found    # two fit at b


def test_node_budget_stops_the_search():
    r = plan_task(load_scene(), "task2", method="explicit", max_nodes=5000)
    assert not r.found and "budget" in r.reason
    r = plan_task(load_scene(), "task1", heuristic="none", max_nodes=1000)
    assert not r.found and "budget" in r.reason


def test_search_on_explicit_graph_equals_networkx():
    scene = make_scene(2, 3)
    dfa = task_of(scene, "E(o0@l2 & X E o1@l0)").dfa
    product = Product(scene, dfa, "unit", prune_sinks=False)
    P = explicit_product(product)
    mine = best_first(product.initial(), lambda p: [(q, d["cost"]) for q, d in P[p].items()],
                      product.is_accepting)
    fly = best_first(product.initial(), product.successors, product.is_accepting)
    assert mine.cost == fly.cost == plan_task(scene, "E(o0@l2 & X E o1@l0)", "explicit").cost
    assert abstraction(scene).n_nodes == len({v for v, _ in P})


@pytest.mark.parametrize("n, k", [(2, 3), (3, 4), (3, 6)])
def test_sorting_tasks_all_methods_agree(n, k):
    """The scale study's cyclic sorting task needs a buffer location; every search agrees."""
    from labkit.planning.experiments import sorting_task

    scene = make_scene(n, k)
    results = [plan_task(scene, sorting_task(n), method=m, heuristic=h) for m, h in METHODS]
    assert len({r.cost for r in results}) == 1 and results[0].found
    assert results[0].cost == 6 * (n + 1) - 1                   # n + 1 transfers, no final MOVE
    for r in results:
        check_plan(scene, r)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes_and_tasks(), st.sampled_from(["unit", "metric"]))
def test_heuristics_admissible_on_random_scenes_and_tasks(case, cost):
    import networkx as nx

    scene, formula = case
    dfa = task_of(scene, formula).dfa
    product = Product(scene, dfa, cost, prune_sinks=False)
    P = explicit_product(product)
    acc = [p for p in P if product.is_accepting(p)]
    togo = nx.multi_source_dijkstra_path_length(P.reverse(copy=False), acc, weight="cost") if acc else {}
    for kind in ("distance", "dfa"):
        h = product.heuristic(kind)
        assert all(h(p) <= togo.get(p, float("inf")) + 1e-9 for p in P), (formula, kind)
    weak, strong = product.heuristic("distance"), product.heuristic("dfa")
    assert all(strong(p) >= weak(p) for p in P)               # the relaxation dominates d(z)


def test_relaxation_too_large_falls_back_to_dfa_distance_and_says_so():
    from labkit.planning.product import relaxed_distances

    scene = make_scene(8, 9)
    task = " & ".join(f"E o{i}@l{i + 1}" for i in range(8))       # 256 DFA states
    dfa = task_of(scene, task).dfa
    product = Product(scene, dfa)
    assert "could reach" in relaxed_distances(product)
    h = product.heuristic("dfa")
    assert h.name == "distance" and "with occupancy" in h.fallback and "without occupancy" in h.fallback
    p0 = product.initial()
    assert h(p0) == product.heuristic("distance")(p0) == 1   # one letter can do it
    small = Product(make_scene(2, 3), task_of(make_scene(2, 3), "E o0@l2").dfa)
    assert isinstance(relaxed_distances(small, max_states=5), str) and callable(relaxed_distances(small))


@pytest.mark.parametrize("limit, used", [(10**6, "relaxed-capacity"), (60, "relaxed"), (5, "distance")])
def test_the_heuristic_actually_used_is_named(monkeypatch, limit, used):
    """`--json` and the text name the heuristic the search ran with, and the fallback."""
    import labkit.planning.product as product

    monkeypatch.setattr(product, "RELAXED_LIMIT", limit)
    scene = make_scene(3, 5)
    r = plan_task(scene, "E(o0@l1 & o1@l0 & o2@l3)")              # a swap: occupancy matters
    j = r.to_json()
    assert r.found and r.cost == 23 and j["heuristic"] == "dfa" and j["heuristic_used"] == used
    assert product.HEURISTIC_NAMES[used] in r.describe()
    if used == "relaxed-capacity":
        assert j["heuristic_fallback"] is None and "fallback" not in r.describe()
    else:
        assert "could reach" in j["heuristic_fallback"] and "fallback: the relaxed product" in r.describe()
    assert plan_task(scene, "E o0@l1", heuristic="none").to_json()["heuristic_used"] == "none"
