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


BENCHMARKS = {"planning.table1": bench_table1, "planning.scale": bench_scale}
