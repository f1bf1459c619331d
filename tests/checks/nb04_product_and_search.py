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


def random_node(scene, rng):
    """A valid node of ``scene`` with a random arrangement: the gripper empty (MOVE) or holding
    an object (HOLD), mostly at a location, so that its successors may GRASP or PLACE."""
    objects, places = scene.object_names, scene.location_names
    arrangement = [places[int(j)] for j in rng.choice(len(places), size=len(objects), replace=False)]
    ee = places[int(rng.integers(len(places)))] if rng.random() < 0.85 else "inter"
    if rng.random() < 0.5:
        held = int(rng.integers(len(objects)))
        arrangement[held] = "inter"
        if ee in arrangement:
            ee = next(loc for loc in places if loc not in arrangement)
        return ("HOLD", ee, objects[held], tuple(arrangement))
    if rng.random() < 0.5:
        ee = arrangement[int(rng.integers(len(objects)))]  # above an object: it can be grasped
    return ("MOVE", ee, None, tuple(arrangement))


def telling_inputs(scene, dfa, rng, k):
    """``k`` random (node, DFA state) pairs whose successors reach different DFA states: the
    letter of the node *entered* decides (most random pairs would not tell)."""
    out = []
    while len(out) < k:
        p = (random_node(scene, rng), int(rng.integers(dfa.n_states)))
        if len({z for _, z in reference_product(p, dfa, scene)}) > 1:
            out.append(p)
    return out


def reference_product(p, dfa, scene):
    product = Product(scene, dfa, "unit", prune_sinks=False)
    return [(tuple(w), z) for (w, z), _ in product.successors((Node(*p[0]), p[1]))]


@exercise("04-product-successors", points=2,
          reference={"product_successors": "labkit.planning.product:Product"},
          forbid=["labkit.planning.product:explicit_product", "labkit.planning.product:explicit_search"])
def product_successors(rng):
    f = "product_successors"
    tiny = make_scene(2, 3, labels=["a", "b", "c"])
    dfa = to_dfa(tiny.resolve_task("E(o1@c & X E o0@b)"), exclusive=tiny.exclusive_groups())
    nodes = sorted(((tuple(v), z) for v, z in explicit_product(Product(tiny, dfa, "unit", prune_sinks=False)).nodes),
                   key=repr)
    yield each("the notebook's tiny scene, every reachable node", f,
               [(p, dfa, tiny.object_names, tiny.location_names, tiny.label_map) for p in nodes],
               expect=[reference_product(p, dfa, tiny) for p in nodes], compare=unordered)
    scene, inputs, want = load_scene(), [], []
    for task, exclusive in (("task1", True), ("task2", False)):
        dfa = to_dfa(scene.resolve_task(task), exclusive=scene.exclusive_groups() if exclusive else None)
        pairs = telling_inputs(scene, dfa, rng, 30) + [(random_node(scene, rng), int(rng.integers(dfa.n_states)))
                                                       for _ in range(10)]
        for p in pairs:
            inputs.append((p, dfa, scene.object_names, scene.location_names, scene.label_map))
            want.append(reference_product(p, dfa, scene))
    yield each("the paper's scene, Task 1 and Task 2 (full alphabet): random nodes in random DFA states, most "
               "where the letter entered decides", f,
               inputs, expect=want, compare=unordered, weight=2)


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


@exercise("04-search", points=2, reference={"shortest_path": "labkit.planning.search:best_first"},
          forbid=["labkit.planning.product:explicit_search"])
def search(rng):
    f = "shortest_path"
    graph = {"a": [("b", 1), ("c", 4)], "b": [("c", 1), ("d", 5)], "c": [("d", 1)], "d": []}
    zero = {0: [(1, 0), (2, 1)], 1: [(2, 0)], 2: [(3, 0)], 3: []}
    named = [graph_case(graph, {"d"}, "a"), graph_case(graph, {"a"}, "d"), graph_case(graph, {"a"}, "a"),
             graph_case(graph, {"c", "d"}, "a"), graph_case(zero, {3}, 0)]
    yield each("the notebook's graph: the shortest path, no path, the start a goal, the nearer goal; zero-cost "
               "edges", f, [args for args, _ in named], expect=[want for _, want in named], compare=shortest)
    tiny = make_scene(2, 3, labels=["a", "b", "c"])
    product = Product(tiny, task_of(tiny, "E(o1@c & X E o0@b)").dfa, "unit")
    P = explicit_product(product)
    adjacency = {p: [(q, 1.0) for q in P.successors(p)] for p in P.nodes}
    args, want = graph_case(adjacency, {p for p in P.nodes if product.is_accepting(p)}, product.initial())
    yield case("the tiny scene's product (the notebook's task plan)", f, *args, expect=want, compare=shortest)
    graphs = []
    while len(graphs) < 30:
        i = len(graphs)
        n = int(rng.integers(5, 60))
        names = (int, str, lambda u: ("node", u % 7, u))[i % 3]
        adjacency = random_graph(rng, n, integer=i % 2 == 0, names=names)
        reach = reachable(adjacency, names(0))
        # goals the start can reach (every tenth graph: goals it cannot reach); else draw again
        pool = sorted(reach - {names(0)}, key=repr) if i % 10 else sorted(set(adjacency) - reach, key=repr)
        if pool:
            k = min(len(pool), int(rng.integers(1, 4)))
            goals = {pool[int(j)] for j in rng.choice(len(pool), size=k, replace=False)}
            graphs.append(graph_case(adjacency, goals, names(0)))
    yield each("30 random weighted graphs: reachable goals (every tenth: none reachable)", f,
               [args for args, _ in graphs], expect=[want for _, want in graphs], compare=shortest, weight=4)


def reachable(adjacency, start) -> set:
    """The nodes reachable from ``start`` (``start`` included)."""
    seen, todo = {start}, [start]
    while todo:
        for v, _ in adjacency.get(todo.pop(), []):
            if v not in seen:
                seen.add(v)
                todo.append(v)
    return seen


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
    trees = [({"a": None, "b": "a", "c": "b"}, "c"), ({"a": None}, "a"), ({"a": None, "b": "a"}, "b")]
    yield each("a chain, the root alone, one edge", "extract_path", trees, expect=[path_to(*t) for t in trees])
    trees = []
    for i in range(12):
        n = int(rng.integers(3, 40))
        parent = {("n", 0): None}
        for k in range(1, n):
            parent[("n", k)] = ("n", int(rng.integers(k)))
        trees.append((parent, ("n", int(rng.integers(1, n)))))
    yield each("random search trees", "extract_path", trees, expect=[path_to(*t) for t in trees], weight=2)
    scene = load_scene()
    v, pairs = initial_node(scene), [(None, tuple(initial_node(scene)))]
    for _ in range(60):
        nxt = successors(v, scene.object_names, star(scene.location_names))
        w = nxt[int(rng.integers(len(nxt)))]
        pairs.append((tuple(v), tuple(w)))
        v = w
    first = {}
    for p in pairs:
        first.setdefault(p[1][0] if p[0] is not None else "START", p)
    yield each("the start and one step of each action", "narrate_step", list(first.values()),
               expect=[reference_narrate(*p) for p in first.values()])
    yield each("every step of a random walk in the paper's scene (and the start)", "narrate_step", pairs,
               expect=[reference_narrate(*p) for p in pairs], weight=2)


# --------------------------------------------------------------------------- a designed heuristic
def heuristic_instance(scene, formula):
    """The arguments (every node of the product, the DFA, objects, labels) and what the comparer
    needs: the true remaining cost of every node that can reach acceptance (Dijkstra backwards),
    the product, and the nodes A* expands with the DFA distance."""
    import networkx as nx

    dfa = to_dfa(scene.resolve_task(formula), exclusive=scene.exclusive_groups())
    product = Product(scene, dfa, "unit")
    graph = explicit_product(product)
    nodes = sorted(((tuple(v), z) for v, z in graph.nodes), key=repr)
    true = {(tuple(v), z): c for (v, z), c in nx.multi_source_dijkstra_path_length(
        graph.reverse(copy=False), [p for p in graph if product.is_accepting(p)]).items()}
    baseline = best_first(product.initial(), product.successors, product.is_accepting,
                          heuristic=product.heuristic("distance"))
    return (nodes, dfa, scene.object_names, scene.label_map), (nodes, true, product, baseline)


def admissible_and_better(got, expected):
    """Never above the true remaining cost at any node, and A* with it expands fewer nodes than
    with the DFA distance (any admissible design that is better passes) -- no more, where A* with
    the DFA distance already expands only the cost + 1 nodes of one shortest plan."""
    nodes, true, product, baseline = expected
    if not isinstance(got, (list, tuple)) or len(got) != len(nodes):
        return f"returned {describe(got)}, not a list of {len(nodes)} numbers"
    try:
        table = {p: float(h) for p, h in zip(nodes, got)}
    except (TypeError, ValueError):
        return f"returned {describe(got)}, whose items are not all numbers"
    if any(math.isnan(h) or h < 0 for h in table.values()):
        return "returned a negative or NaN bound"
    over = sum(table[p] > c + 1e-9 for p, c in true.items())
    if over:
        return f"returned bounds above the true remaining cost at {over} of {len(true)} nodes (not admissible)"
    h = (lambda p: table[(tuple(p[0]), p[1])])  # noqa: E731
    expanded = best_first(product.initial(), product.successors, product.is_accepting, heuristic=h).expanded
    floor = baseline.cost + 1 >= baseline.expanded   # the DFA distance leaves nothing to save
    if expanded > baseline.expanded or (expanded == baseline.expanded and not floor):
        return f"is admissible, but A* expands {expanded} nodes with it, with the DFA distance {baseline.expanded}"
    return None


#: none starts accepting, and on each the DFA distance leaves nodes to save (it expands more than cost + 1)
HEURISTIC_TASKS = ("E(o1@c & X E o0@b)", "E(o0@b & o1@c)", "E(o0@c & X X o1@a)", "E(o1@a & X E(o0@c & X E o1@a))")


@exercise("04-heuristic", points=2,
          forbid=["labkit.planning.product:Product", "labkit.planning.product:relaxed_distances",
                  "labkit.planning.product:explicit_product"])
def heuristic(rng):
    f = "better_heuristic"
    for (n, k), tasks, weight in (((2, 3), HEURISTIC_TASKS, 1), ((2, 4), HEURISTIC_TASKS + ("E o0@b & E o1@a",), 2),
                                  ((3, 4), HEURISTIC_TASKS + ("E o0@b & E o1@a",), 1)):
        scene = make_scene(n, k, labels=["a", "b", "c", "d"][:k])
        instances = [heuristic_instance(scene, task) for task in tasks]
        yield each(f"every node of the products of {len(tasks)} tasks, {n} objects and {k} locations: admissible, "
                   f"fewer nodes expanded than with the DFA distance", f, [a for a, _ in instances],
                   expect=[want for _, want in instances], compare=admissible_and_better, weight=weight)
