"""The planning experiments behind the benchmarks and figures: Table 1, the scale study, |V_R| growth.

Pure computation (no plotting, no printing); :mod:`labkit.benchmarks.planning` turns the
results into benchmark rows and :mod:`labkit.planning.viz` into figures.
"""
from __future__ import annotations

import math
import statistics
import time

from labkit.paper import TABLE1
from labkit.planning.plan import plan_task
from labkit.planning.scene import load_scene, make_scene

SEARCHES = {
    "explicit": dict(method="explicit", heuristic="none"),
    "dijkstra": dict(method="onthefly", heuristic="none"),
    "astar_distance": dict(method="onthefly", heuristic="distance"),
    "astar_dfa": dict(method="onthefly", heuristic="dfa"),
}
"""The four ways of searching P compared everywhere: name → :func:`plan_task` arguments."""


def timed(fn, reps: int) -> dict:
    """Run ``fn()`` ``reps`` times; seconds as median, mean, s.d., and the last result."""
    samples, result = [], None
    for _ in range(reps):
        t0 = time.perf_counter()
        result = fn()
        samples.append(time.perf_counter() - t0)
    return {"median": statistics.median(samples), "mean": statistics.fmean(samples),
            "sd": statistics.stdev(samples) if reps > 1 else 0.0, "reps": reps, "result": result}


def table1(reps: int = 50, reps_explicit: int | None = None, cost: str = "unit", progress=None) -> list:
    """Table 1 rebuilt: per paper task, the DFA size and, per search, time and node counts.

    Returns one dict per task: ``task``, ``states``, ``edges`` (of A_φ over the scene's
    physical alphabet), ``paper`` (the paper's row) and ``searches`` (name → ``median``,
    ``mean``, ``sd`` seconds, ``reps``, ``cost``, ``product_nodes``, ``expanded``,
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


def abstraction_size(n_objects: int, n_locations: int) -> dict:
    """|V_R| per action in closed form for n objects and k > n locations (plus ``inter``).

    With P(k, n) = k!/(k−n)! placements: MOVE (k+1)·P(k,n), GRASP n·P(k,n), PLACE
    n·P(k,n), HOLD n·(k+1)·P(k,n−1). (With k = n no object can change place: then R is
    smaller, see the tests.)

    >>> abstraction_size(4, 8)
    {'MOVE': 15120, 'GRASP': 6720, 'PLACE': 6720, 'HOLD': 12096, 'total': 40656}
    """
    n, k, P = n_objects, n_locations, math.perm
    sizes = {"MOVE": (k + 1) * P(k, n), "GRASP": n * P(k, n), "PLACE": n * P(k, n),
             "HOLD": n * (k + 1) * P(k, n - 1)}
    sizes["total"] = sum(sizes.values())
    return sizes
