"""The planning experiments behind the benchmarks and figures: Table 1, the scale study, |V_R|
growth, and the hard instances where the labels' capacity binds.

Pure computation (no plotting, no printing); :mod:`labkit.benchmarks.planning` turns the
results into benchmark rows and :mod:`labkit.planning.viz` into figures.
"""
from __future__ import annotations

import statistics
import time

from labkit.ltl import to_dfa
from labkit.paper import TABLE1
from labkit.planning.abstraction import abstraction_size
from labkit.planning.plan import plan_task
from labkit.planning.product import Product, relaxed_distances
from labkit.planning.scene import load_scene, make_scene
from labkit.planning.search import best_first

SEARCHES = {
    "explicit": dict(method="explicit", heuristic="none"),
    "dijkstra": dict(method="onthefly", heuristic="none"),
    "astar_distance": dict(method="onthefly", heuristic="distance"),
    "astar_dfa": dict(method="onthefly", heuristic="dfa"),
}
"""The four ways of searching P compared everywhere: name → :func:`plan_task` arguments."""


def timed(fn, reps: int) -> dict:
    """Run ``fn()`` ``reps`` times; seconds as median, quartiles ``q1``/``q3``, mean, s.d., and the
    last result."""
    samples, result = [], None
    for _ in range(reps):
        t0 = time.perf_counter()
        result = fn()
        samples.append(time.perf_counter() - t0)
    q1, _, q3 = statistics.quantiles(samples, n=4, method="inclusive") if reps > 1 else samples * 3
    return {"median": statistics.median(samples), "q1": q1, "q3": q3, "mean": statistics.fmean(samples),
            "sd": statistics.stdev(samples) if reps > 1 else 0.0, "reps": reps, "result": result}


def table1(reps: int = 50, reps_explicit: int | None = None, cost: str = "unit", progress=None) -> list:
    """Table 1 rebuilt: per paper task, the DFA size and, per search, time and node counts.

    Returns one dict per task: ``task``, ``states``, ``edges`` (of A_φ over the scene's
    physical alphabet), ``paper`` (the paper's row) and ``searches`` (name → ``median``,
    ``q1``, ``q3``, ``mean``, ``sd`` seconds, ``reps``, ``cost``, ``product_nodes``, ``expanded``,
    ``abstraction_nodes``). For ``explicit``, ``product_nodes`` is |V_P|, the whole
    reachable product graph. ``progress``: a bar over the searches (None: on a terminal
    or in Jupyter).
    """
    from labkit.progress import bar

    scene = load_scene()
    searches = {task: {} for task in ("task1", "task2")}
    dfas = {}
    for task, name in bar([(t, s) for t in searches for s in SEARCHES], desc="Table 1", enabled=progress):
        n = reps_explicit if (name == "explicit" and reps_explicit is not None) else reps
        t = timed(lambda: plan_task(scene, task, cost=cost, **SEARCHES[name]), n)
        r = t.pop("result")
        searches[task][name] = {**t, "cost": r.cost, "product_nodes": r.product_nodes,
                                "expanded": r.expanded, "abstraction_nodes": r.abstraction_nodes}
        dfas[task] = r.dfa
    rows = [{"task": task, "states": dfas[task].n_states, "edges": dfas[task].n_edges,
             "paper": TABLE1[task], "searches": s} for task, s in searches.items()]
    return rows


def sorting_task(n_objects: int) -> str:
    """Every object to its own label: o_i to the label l_{(i+1) mod n} of its neighbour's
    start location — a cyclic permutation, so one object must wait in a free location."""
    goal = " & ".join(f"o{i}@l{(i + 1) % n_objects}" for i in range(n_objects))
    return f"E({goal})"


def scale_study(points, budget: int = 200_000, reps: int = 1, progress=None) -> list:
    """Time and nodes of every search on synthetic sorting problems (:func:`sorting_task`).

    ``points`` are ``(n_objects, n_locations)``; each location has its own label.
    Explicit search and plain Dijkstra stop at ``budget`` product nodes (reported as
    not solved, ``over_budget=True``); |V_R| is given in closed form. ``progress``: a bar
    over the points (None: on a terminal or in Jupyter).
    """
    from labkit.progress import bar

    out = []
    for n, k in bar(points, desc="scale study", enabled=progress):
        scene = make_scene(n, k)
        task = sorting_task(n)
        entry = {"objects": n, "locations": k, "task": task, "R_nodes": abstraction_size(n, k), "budget": budget}
        for name, kwargs in SEARCHES.items():
            if name == "astar_distance":
                continue
            t = timed(lambda: plan_task(scene, task, max_nodes=budget, **kwargs), reps)
            r = t.pop("result")
            entry[name] = {**t, "found": r.found, "cost": r.cost, "product_nodes": r.product_nodes,
                           "expanded": r.expanded, "over_budget": (not r.found) and "budget" in r.reason}
        out.append(entry)
    return out




def _labels(n: int, *extra: str) -> list:
    """``l0 … l{n-1}``, then ``extra`` labels for the remaining locations."""
    return [f"l{i}" for i in range(n)] + list(extra)


def _swaps(pairs) -> str:
    return "E(" + " & ".join(f"o{a}@l{b} & o{b}@l{a}" for a, b in pairs) + ")"


_IN_TURN = "E(" + "".join(f"o{i}@spot & X E(" for i in range(5)) + "o5@spot" + ")" * 6
_CYCLE = " & ".join(f"o{i}@l{(i + 1) % 6}" for i in range(6))

HARD = (
    # name, what, objects, locations, labels (None: each location its own), task
    ("reversal6", "reversal of 6 objects", 6, 12, None,
     "E(" + " & ".join(f"o{i}@l{5 - i}" for i in range(6)) + ")"),
    ("swaps3", "three swaps", 6, 12, None, _swaps([(0, 1), (2, 3), (4, 5)])),
    ("cycle6_buffer", "6-cycle with one usable buffer", 6, 12,
     _labels(6, "buf", *["x"] * 5),
     "(" + " & ".join(f"(!o{i}@x U o{i}@l{(i + 1) % 6})" for i in range(6)) + f") & E({_CYCLE})"),
    ("in_turn_7", "each object in turn at one location", 6, 7, _labels(6, "spot"), _IN_TURN),
    ("in_turn_12", "each object in turn at one location", 6, 12, _labels(6, "spot") + _labels(12)[7:], _IN_TURN),
    ("swaps4", "four swaps", 8, 16, None, _swaps([(0, 1), (2, 3), (4, 5), (6, 7)])),
    ("two_at_one_10", "two objects at a one-location label (unsatisfiable)", 6, 10,
     _labels(6, "spot") + _labels(10)[7:], "E(o0@spot & o1@spot)"),
    ("two_at_one_12", "two objects at a one-location label (unsatisfiable)", 6, 12,
     _labels(6, "spot") + _labels(12)[7:], "E(o0@spot & o1@spot)"),
)
"""Tasks where the one-object-per-location capacity binds: name, what, objects,
locations, labels and task of each (objects o_i start in loc_i, labelled l_i). In
``cycle6_buffer`` five of the six free locations are labelled x, and no object may enter
x before it has reached its goal: one free location is usable."""


def hard_instances() -> list:
    """:data:`HARD` as ``(name, what, scene, task)``, each scene built by :func:`make_scene`.

    >>> [(name, what, len(scene.objects)) for name, what, scene, _ in hard_instances()][-1]
    ('two_at_one_12', 'two objects at a one-location label (unsatisfiable), 6/12', 6)
    """
    return [(name, f"{what}, {n}/{k}", make_scene(n, k, labels=labels), task)
            for name, what, n, k, labels, task in HARD]


def without_capacity(scene, task: str, max_nodes: int, timeout: float) -> dict:
    """A* as it was before capacity reasoning, for comparison: the DFA over the exclusive
    alphabet only, the relaxation without occupancy or capacities (falling back to the DFA
    distance when too large), stopped at ``max_nodes`` or ``timeout`` seconds."""
    t0 = time.perf_counter()
    dfa = to_dfa(scene.resolve_task(task), exclusive=scene.exclusive_groups())
    product = Product(scene, dfa)
    h = relaxed_distances(product, occupancy=False, capacity=False)
    name = "relaxed"
    if isinstance(h, str):
        name, d = "distance", dfa.distance_to_accepting()
        h = lambda p: d[p[1]]  # noqa: E731
    found = best_first(product.initial(), product.successors, product.is_accepting, h,
                       max_nodes=max_nodes, deadline=t0 + timeout)
    return {"seconds": time.perf_counter() - t0, "found": found.found, "stopped": found.stopped,
            "expanded": found.expanded, "generated": found.generated, "heuristic": name,
            "length": len(found.path) - 1 if found.found else None}


def hard_study(reps: int = 3, max_nodes: int = 200_000, timeout: float = 15.0, compare: bool = True) -> list:
    """Every hard instance planned with :func:`plan_task` (A*, the default), median of ``reps``
    runs, and — with ``compare`` — once :func:`without_capacity`, in the same run.

    Returns per instance ``name``, ``what``, ``task``, ``seconds`` (median), ``found``,
    ``length`` (actions, or None), ``expanded``, ``generated``, ``heuristic`` (used),
    ``reason`` and ``before`` (the comparison's dict, or None).
    """
    out = []
    for name, what, scene, task in hard_instances():
        t = timed(lambda: plan_task(scene, task, max_nodes=max_nodes, timeout=timeout), reps)
        r = t["result"]
        out.append({"name": name, "what": what, "task": task, "seconds": t["median"], "found": r.found,
                    "length": len(r.plan) if r.found else None, "expanded": r.expanded,
                    "generated": r.product_nodes, "heuristic": r.heuristic_used, "reason": r.reason,
                    "before": without_capacity(scene, task, max_nodes, timeout) if compare else None})
    return out
