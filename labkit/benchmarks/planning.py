"""Benchmarks of the planning stage (see labkit.bench): Table 1 and the scale study.

``planning.table1``: for the paper's task1 and task2, |A_φ|, |E_A|, |V_P| and the
planning time mean (s.d.) of the explicit method (whole product in networkx, then
Dijkstra — the paper's) and of the on-the-fly searches (Dijkstra, A* with the DFA
distance, A* with the relaxed-DFA heuristic), all measured in the same run, beside the
paper's numbers. Targets: on the fly (A*, the default) ≤ 50 ms median per task; A*
expands fewer nodes than Dijkstra.

``planning.scale``: sorting problems with 2…6 objects and 4…12 locations; the
6-object, 12-location one must be solved on the fly in ≤ 10 s, where the explicit
product exceeds its node budget.

``planning.hard``: the instances where the labels' capacity binds
(:data:`labkit.planning.experiments.HARD`: swaps, a reversal, a cycle with one usable
buffer, each object in turn at one location, two objects at a one-location label),
planned with the default A*, beside the same A* without capacity reasoning (the DFA over
the exclusive alphabet only, the relaxation without occupancy or capacities) in the same
run. Targets: each solved or refused in ≤ 1 s; in the swap and reversal rows at most 10
nodes expanded per action of the plan.
"""
from __future__ import annotations

from labkit.benchmarks.timing import ratio_row, row

SCALE_POINTS = [(2, 4), (2, 8), (2, 12), (3, 4), (3, 8), (3, 12), (4, 6), (4, 8), (4, 12),
                (5, 8), (5, 12), (6, 8), (6, 12)]
QUICK_POINTS = [(2, 4), (3, 8), (4, 8), (6, 12)]
BUDGET = 200_000


def bench_table1(quick: bool) -> list:
    """Table 1 rows (see the module docstring)."""
    from labkit.planning.experiments import table1

    reps = 5 if quick else 50
    rows = []
    for t in table1(reps=reps, reps_explicit=2 if quick else 50):
        task, s, paper = t["task"], t["searches"], t["paper"]
        rows.append({"name": f"planning.{task}.dfa", "median": t["states"], "unit": "states", "reps": 1,
                     "note": f"{t['edges']} edges (physical alphabet); paper {paper['states']} / {paper['edges']}"})
        vp = s["explicit"]["product_nodes"]
        rows.append({"name": f"planning.{task}.V_P", "median": vp, "unit": "nodes", "reps": 1,
                     "note": f"whole reachable product; paper explored {paper['product_nodes']}"})
        for name, stats in s.items():
            extra = {}
            if name == "astar_dfa":
                extra = {"target": "<= 50 ms", "ok": stats["median"] <= 0.050}
            note = (f"mean {stats['mean'] * 1e3:.2f} ms (s.d. {stats['sd'] * 1e3:.2f}); "
                    f"{stats['expanded']} expanded / {stats['product_nodes']} product nodes; cost {stats['cost']:g}")
            if name == "explicit":
                note += f"; paper {paper['mean_s']:.3f} s (s.d. {paper['sd_s']:.3f})"
            rows.append(row(f"planning.{task}.{name}", stats["median"], stats["reps"], "ms", note=note, **extra))
        rows.append(ratio_row(f"planning.{task}.explicit_vs_astar", s["explicit"]["median"],
                              s["astar_dfa"]["median"], reps, note="explicit / on-the-fly A* (same run)"))
        rows.append(ratio_row(f"planning.{task}.expanded_dijkstra_vs_astar", s["dijkstra"]["expanded"],
                              s["astar_dfa"]["expanded"], 1, target="> 1",
                              ok=s["astar_dfa"]["expanded"] < s["astar_distance"]["expanded"] < s["dijkstra"]["expanded"],
                              note=f"expanded: Dijkstra {s['dijkstra']['expanded']}, A* distance "
                                   f"{s['astar_distance']['expanded']}, A* relaxed {s['astar_dfa']['expanded']}"))
    return rows


def bench_scale(quick: bool) -> list:
    """Scale-study rows: on-the-fly A* time per point; explicit/Dijkstra when within budget."""
    from labkit.planning.experiments import scale_study

    rows = []
    for e in scale_study(QUICK_POINTS if quick else SCALE_POINTS, budget=BUDGET):
        tag = f"planning.scale.n{e['objects']}_k{e['locations']}"
        a = e["astar_dfa"]
        extra = {"target": "<= 10 s", "ok": a["found"] and a["median"] <= 10.0} \
            if (e["objects"], e["locations"]) == (6, 12) else {}
        parts = []
        for name in ("explicit", "dijkstra"):
            m = e[name]
            parts.append(f"{name}: over budget ({BUDGET} nodes)" if m["over_budget"]
                         else f"{name} {m['median'] * 1e3:.0f} ms / {m['product_nodes']} nodes")
        rows.append(row(f"{tag}.astar", a["median"], a["reps"], "ms",
                        note=f"|V_R| {e['R_nodes']['total']}; A* {a['expanded']} expanded, cost {a['cost']:g}; "
                             + "; ".join(parts), **extra))
    return rows


def bench_hard(quick: bool) -> list:
    """Hard-instance rows: time, nodes and heuristic of A*, beside A* without capacity reasoning."""
    from labkit.planning.experiments import hard_study

    nodes, seconds = (20_000, 2.0) if quick else (200_000, 15.0)
    rows = []
    for e in hard_study(reps=1 if quick else 5, max_nodes=nodes, timeout=seconds):
        tag, b = f"planning.hard.{e['name']}", e["before"]
        outcome = f"{e['length']} actions" if e["found"] else "refused: no plan"
        before = (f"{b['length']} actions, {b['expanded']} expanded in {b['seconds'] * 1e3:.0f} ms" if b["found"]
                  else f"stopped at the {nodes}-node budget after {b['expanded']} expanded, {b['seconds']:.1f} s"
                  if b["stopped"] == "nodes" else f"stopped at the {seconds:g} s budget" if b["stopped"]
                  else f"no plan after {b['expanded']} expanded")
        solved = e["found"] or e["expanded"] == 0
        how = (f"{e['expanded']} expanded / {e['generated']} generated, heuristic {e['heuristic']}"
               if e["heuristic"] else "before any search")
        rows.append(row(tag, e["seconds"], 1 if quick else 5, "ms", target="<= 1 s", ok=solved and e["seconds"] <= 1.0,
                        note=f"{e['what']}: {outcome}, {how}; without capacity reasoning ({b['heuristic']}): {before}"))
        if e["name"].startswith(("swaps", "reversal")):
            per = e["expanded"] / e["length"] if e["found"] else float("inf")
            rows.append({"name": f"{tag}.expanded_per_action", "median": per, "unit": "nodes", "reps": 1,
                         "target": "<= 10", "ok": per <= 10,
                         "note": f"{e['expanded']} expanded for {e['length']} actions"})
        rows.append(ratio_row(f"{tag}.expanded_without_vs_with", b["expanded"], max(e["expanded"], 1), 1,
                              note="nodes expanded without / with capacity reasoning (same run)"
                                   + ("" if b["found"] else "; without: stopped at its budget, so at least this")))
    return rows


BENCHMARKS = {"planning.table1": bench_table1, "planning.scale": bench_scale, "planning.hard": bench_hard}
