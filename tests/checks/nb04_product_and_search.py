"""Hidden checks of notebook 04 (the product graph and the task plan, paper §3.2): product
successors against :class:`labkit.planning.Product`, Dijkstra against
:func:`labkit.planning.best_first` (any shortest path to a goal passes), and plan
extraction and narration against :func:`labkit.planning.plan.narrate`."""
import math

from labkit.grading.checks import case, describe, each, exercise, unordered
from labkit.grading.wire import Table
from labkit.ltl import to_dfa
from labkit.planning import Product, best_first, explicit_product, load_scene, make_scene, task_of
from labkit.planning.abstraction import Node, initial_node, star, successors
from labkit.planning.plan import narrate

NOTEBOOK = "04_product_and_search.ipynb"


def walk(scene, dfa, rng, steps):
    """Product nodes (v, z) along a random walk from p0 (v as a plain tuple)."""
    product = Product(scene, dfa, "unit", prune_sinks=False)
    p, out = product.initial(), []
    for _ in range(steps):
        out.append((tuple(p[0]), p[1]))
        nxt = product.successors(p)
        p = nxt[int(rng.integers(len(nxt)))][0]
    return out


def reference_product(p, dfa, scene):
    product = Product(scene, dfa, "unit", prune_sinks=False)
    return [(tuple(w), z) for (w, z), _ in product.successors((Node(*p[0]), p[1]))]


@exercise("04-product-successors", points=3,
          reference={"product_successors": "labkit.planning.product:Product"},
          forbid=["labkit.planning.product:explicit_product", "labkit.planning.product:explicit_search"])
def product_successors(rng):
    f = "product_successors"
    tiny = make_scene(2, 3, labels=["a", "b", "c"])
    for scene, task, exclusive, how in [
            (tiny, "E(o1@c & X E o0@b)", True, "the notebook's tiny scene"),
            (load_scene(), "task1", True, "the paper's scene, Task 1"),
            (load_scene(), "task2", False, "the paper's scene, Task 2, full alphabet")]:
        dfa = to_dfa(scene.resolve_task(task), exclusive=scene.exclusive_groups() if exclusive else None)
        if scene is tiny:  # every reachable product node
            nodes = sorted(((tuple(v), z) for v, z in explicit_product(Product(scene, dfa, "unit",
                                                                               prune_sinks=False)).nodes), key=repr)
            how = how + ", every reachable node"
        else:
            nodes = walk(scene, dfa, rng, 40)
        inputs = [(p, dfa, scene.object_names, scene.location_names, scene.label_map) for p in nodes]
        yield each(f"{how}" if scene is tiny else f"{how}: product nodes of a random walk", f, inputs,
                   expect=[reference_product(p, dfa, scene) for p in nodes], compare=unordered, weight=2)
    dfa = to_dfa(tiny.resolve_task("E(o1@c & X E o0@b)"))
    v1 = (("HOLD", "loc2", "o1", ("loc0", "inter")), dfa.initial)
    yield case("placing o1 in c moves the DFA", f, v1, dfa, tiny.object_names, tiny.location_names,
               tiny.label_map, expect=reference_product(v1, dfa, tiny), compare=unordered)


# --------------------------------------------------------------------------- Dijkstra
def graph_case(adjacency, goals, start):
    """The arguments (start, successor table, goal table) and what the checker needs."""
    ref = best_first(start, lambda n: adjacency.get(n, []), lambda n: n in goals)
    args = (start, Table(adjacency, default=[]), Table({g: True for g in goals}, default=False))
    return args, (ref.cost, adjacency, frozenset(goals), start)


def shortest(got, expected):
    cost_ref, adjacency, goals, start = expected
    if not isinstance(got, (tuple, list)) or len(got) != 2:
        return f"returned {describe(got)}, not a (path, cost) pair"
    path, cost = got
    if cost_ref is None:
        return None if path is None and cost is None else \
            f"returned {describe(got)}, but no goal is reachable: expected (None, None)"
    if path is None or not isinstance(path, (list, tuple)) or not path:
        return f"returned {describe(got)}, but a goal is reachable"
    if path[0] != start:
        return f"returned a path that starts at {describe(path[0])}, not at the start"
    if path[-1] not in goals:
        return f"returned a path that ends at {describe(path[-1])}, which is not a goal"
    total = 0.0
    for u, v in zip(path, path[1:]):
        steps = [c for w, c in adjacency.get(u, []) if w == v]
        if not steps:
            return f"returned a path with the step {describe(u)} -> {describe(v)}, which is not an edge"
        total += min(steps)
    if not isinstance(cost, (int, float)) or not math.isclose(cost, total, rel_tol=1e-9, abs_tol=1e-9):
        return f"returned cost {describe(cost)}, but the path it returned costs {total:g}"
    if not math.isclose(total, cost_ref, rel_tol=1e-9, abs_tol=1e-9):
        return f"returned a path of cost {total:g}, which is not the shortest"
    return None


def random_graph(rng, n, integer=True, names=int):
    adjacency = {}
    for u in range(n):
        targets = rng.choice(n, size=int(rng.integers(0, 5)), replace=False)
        adjacency[names(u)] = [(names(int(v)), int(rng.integers(0, 10)) if integer else float(rng.uniform(0, 3)))
                               for v in targets if int(v) != u]
    return adjacency


@exercise("04-search", points=3, reference={"shortest_path": "labkit.planning.search:best_first"},
          forbid=["labkit.planning.product:explicit_search"])
def search(rng):
    f = "shortest_path"
    graph = {"a": [("b", 1), ("c", 4)], "b": [("c", 1), ("d", 5)], "c": [("d", 1)], "d": []}
    for name, goals, start in [("the notebook's graph", {"d"}, "a"), ("an unreachable goal", {"a"}, "d"),
                               ("the start is a goal", {"a"}, "a"), ("two goals, the farther first", {"c", "d"}, "a")]:
        args, want = graph_case(graph, goals, start)
        yield case(name, f, *args, expect=want, compare=shortest)
    zero = {0: [(1, 0), (2, 1)], 1: [(2, 0)], 2: [(3, 0)], 3: []}
    args, want = graph_case(zero, {3}, 0)
    yield case("zero-cost edges", f, *args, expect=want, compare=shortest)
    for i in range(8):
        n = int(rng.integers(5, 60))
        names = (int, str, lambda u: ("node", u % 7, u))[i % 3]
        adjacency = random_graph(rng, n, integer=i % 2 == 0, names=names)
        goals = {names(int(g)) for g in rng.choice(n, size=int(rng.integers(0, 4)), replace=False)}
        args, want = graph_case(adjacency, goals, names(0))
        yield case(f"a random graph of {n} nodes #{i}", f, *args, expect=want, compare=shortest)
    tiny = make_scene(2, 3, labels=["a", "b", "c"])
    product = Product(tiny, task_of(tiny, "E(o1@c & X E o0@b)").dfa, "unit")
    P = explicit_product(product)
    adjacency = {p: [(q, 1.0) for q in P.successors(p)] for p in P.nodes}
    args, want = graph_case(adjacency, {p for p in P.nodes if product.is_accepting(p)}, product.initial())
    yield case("the tiny scene's product (the notebook's task plan)", f, *args, expect=want, compare=shortest,
               weight=2)


# --------------------------------------------------------------------------- plan extraction
def path_to(parent, goal):
    path = [goal]
    while parent[path[-1]] is not None:
        path.append(parent[path[-1]])
    return path[::-1]


def reference_narrate(previous, node):
    return narrate(None if previous is None else Node(*previous), Node(*node))


@exercise("04-plan-extraction", points=2, reference={"narrate_step": "labkit.planning.plan:narrate"})
def extraction(rng):
    chain = {"a": None, "b": "a", "c": "b"}
    yield case("a chain", "extract_path", chain, "c", expect=["a", "b", "c"])
    yield case("the goal is the root", "extract_path", {"a": None}, "a", expect=["a"])
    trees = []
    for i in range(5):
        n = int(rng.integers(2, 40))
        parent = {("n", 0): None}
        for k in range(1, n):
            parent[("n", k)] = ("n", int(rng.integers(k)))
        trees.append((parent, ("n", int(rng.integers(n)))))
    yield each("random search trees", "extract_path", trees, expect=[path_to(*t) for t in trees], weight=2)
    scene = load_scene()
    v, pairs = initial_node(scene), [(None, tuple(initial_node(scene)))]
    for _ in range(60):
        nxt = successors(v, scene.object_names, star(scene.location_names))
        w = nxt[int(rng.integers(len(nxt)))]
        pairs.append((tuple(v), tuple(w)))
        v = w
    yield each("every step of a random walk in the paper's scene (and the start)", "narrate_step", pairs,
               expect=[reference_narrate(*p) for p in pairs], weight=3)
