"""Course figures of stages 3–4, registered for ``labkit render`` (see labkit.figures).

Figure 2a (motion graph), Figure 2b (location graph over the scene), the scene seen from
above, |V_R| growth, a product graph small enough to read, the Task 1 and Task 2
plans, Table 1 and the scale study. Every function returns a matplotlib Figure.
"""
from __future__ import annotations

import math
import textwrap

import matplotlib.pyplot as plt
from matplotlib.patches import Circle, FancyArrowPatch, Rectangle

from labkit import fast_mode
from labkit.planning.abstraction import MOTION_EDGES, abstraction, location_graph
from labkit.planning.experiments import abstraction_size, hard_study, scale_study, table1
from labkit.planning.plan import plan_task
from labkit.planning.product import Product, explicit_product
from labkit.planning.scene import load_scene, make_scene
from labkit.planning.task import task_of
from labkit.registry import Figure


def _node_circle(ax, xy, text, colour="#dde8f6", r=0.32, fs=9):
    ax.add_patch(Circle(xy, r, fc=colour, ec="k", lw=1.2, zorder=3))
    ax.text(*xy, text, ha="center", va="center", fontsize=fs, zorder=4)


def _arrow(ax, a, b, r=0.32, colour="k", rad=0.0, lw=1.2, zorder=2, label=None):
    (x0, y0), (x1, y1) = a, b
    d = math.hypot(x1 - x0, y1 - y0) or 1.0
    ux, uy = (x1 - x0) / d, (y1 - y0) / d
    arrow = FancyArrowPatch((x0 + r * ux, y0 + r * uy), (x1 - r * ux, y1 - r * uy),
                            connectionstyle=f"arc3,rad={rad}", arrowstyle="-|>", mutation_scale=14,
                            color=colour, lw=lw, zorder=zorder)
    ax.add_patch(arrow)
    if label:
        ax.text((x0 + x1) / 2, (y0 + y1) / 2, label, fontsize=8, color=colour, ha="center",
                va="center", zorder=5, bbox=dict(fc="white", ec="none", alpha=0.8, pad=0.5))


def _self_loop(ax, xy, r=0.32, angle=90):
    t = math.radians(angle)
    cx, cy = xy[0] + 1.35 * r * math.cos(t), xy[1] + 1.35 * r * math.sin(t)
    ax.add_patch(Circle((cx, cy), 0.55 * r, fc="none", ec="k", lw=1.2, zorder=1))


def motion_graph_figure():
    """Figure 2a: the motion graph M over GRASP, PLACE, HOLD, MOVE (edges E_M)."""
    pos = {"MOVE": (0, 0), "GRASP": (2, 0), "HOLD": (2, -2), "PLACE": (0, -2)}
    fig, ax = plt.subplots(figsize=(4.2, 4.2))
    for a, xy in pos.items():
        _node_circle(ax, xy, a, r=0.45, fs=9)
    for a, b in MOTION_EDGES:
        if a == b:
            _self_loop(ax, pos[a], r=0.45, angle=135 if a == "MOVE" else -45)
        else:
            _arrow(ax, pos[a], pos[b], r=0.45)
    ax.set_xlim(-1.1, 3.1)
    ax.set_ylim(-3.1, 1.1)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title("motion graph M (Figure 2a)")
    return fig


def _scene_axes(scene, ax, objects=True, arrangement=None):
    """Draw the scene from above on ``ax``: table, walls, regions, robot reach, objects."""
    (tx, ty, _), (sx, sy, _) = scene.table.centre, scene.table.size
    ax.add_patch(Rectangle((tx - sx / 2, ty - sy / 2), sx, sy, fc=scene.table.rgba[:3], alpha=0.25, ec="k"))
    for w in scene.walls:
        ax.add_patch(Rectangle((w.centre[0] - w.size[0] / 2, w.centre[1] - w.size[1] / 2), w.size[0], w.size[1],
                               fc="0.55", ec="k"))
    for loc in scene.locations:
        (x0, y0, _), (x1, y1, _) = loc.box()
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fc=loc.rgba[:3], alpha=0.55, ec="k", lw=0.8))
        ax.text(loc.centre[0], y0 - 0.012, f"{loc.name} ({loc.label})", ha="center", va="top", fontsize=7)
    bx, by, _ = scene.robot.base
    planar = math.sqrt(max(scene.robot.reach ** 2 - scene.robot.shoulder_height ** 2, 0.0))
    ax.add_patch(Circle((bx, by), planar, fc="none", ec="purple", ls="--", lw=0.8))
    ax.add_patch(Circle((bx, by), 0.05, fc="0.2", ec="k"))
    ax.text(bx, by + 0.07, "JACO", ha="center", fontsize=8)
    if scene.person is not None:
        ax.add_patch(Circle(scene.person[:2], 0.16, fc="#f2c9a0", ec="k"))
        ax.text(*scene.person[:2], "person", ha="center", va="center", fontsize=8)
    ax.plot(*scene.inter[:2], marker="x", color="k")
    ax.text(scene.inter[0] + 0.02, scene.inter[1] + 0.02, "inter", fontsize=7)
    if objects:
        where = dict(zip(scene.object_names, arrangement or scene.arrangement0))
        for obj in scene.objects:
            if where[obj.name] == "inter":
                continue
            cx, cy, _ = scene.location(where[obj.name]).centre
            ax.add_patch(Rectangle((cx - obj.size[0] / 2, cy - obj.size[1] / 2), obj.size[0], obj.size[1],
                                   fc=obj.rgba[:3], ec="k", lw=0.8, zorder=4))
            ax.text(cx, cy, obj.name, ha="center", va="center", fontsize=6, color="white", zorder=5)
    ax.set_xlim(tx - sx / 2 - 0.1, tx + sx / 2 + 0.1)
    ax.set_ylim(min(ty - sy / 2, scene.person[1] - 0.2 if scene.person else 0) - 0.05, ty + sy / 2 + 0.1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def scene_figure():
    """The paper's assistive scene (Figure 5) from above: regions, objects, reach, person."""
    fig, ax = plt.subplots(figsize=(7, 6))
    _scene_axes(load_scene(), ax)
    ax.set_title("assistive scene (§4, Figure 5): initial arrangement\ndashed: JACO reach at table height")
    return fig


def location_graph_figure():
    """Figure 2b: the location graph, a star through loc_inter, drawn over the scene."""
    scene = load_scene()
    fig, ax = plt.subplots(figsize=(7, 6))
    _scene_axes(scene, ax, objects=False)
    g = location_graph(scene)
    for a, b in g.edges:
        if a == "inter":
            (x0, y0), (x1, y1) = scene.position(a)[:2], scene.position(b)[:2]
            ax.annotate("", (x1, y1), (x0, y0), arrowprops=dict(arrowstyle="<|-|>", color="navy", lw=1.2))
    ax.set_title("location graph (Figure 2b): every location ↔ inter")
    return fig


def growth_figure():
    """|V_R| against the number of locations for 1…6 objects (closed form; dots: built R)."""
    fig, ax = plt.subplots(figsize=(6, 4))
    for n in range(1, 7):
        ks = list(range(n + 1, 13))
        ax.semilogy(ks, [abstraction_size(n, k)["total"] for k in ks], marker=".", label=f"{n} objects")
    built = [(1, 4), (2, 4), (2, 6), (3, 5), (3, 7)] if fast_mode() else [(1, 4), (2, 4), (2, 6), (3, 5), (3, 7), (4, 6), (4, 8)]
    for n, k in built:
        ax.plot(k, abstraction(make_scene(n, k)).n_nodes, "ko", mfc="none", ms=9)
    ax.plot([], [], "ko", mfc="none", label="built from v0")
    ax.axhline(40656, color="0.5", ls=":")
    ax.text(2.1, 40656 * 1.3, "paper scene: 4 objects, 8 locations → 40656", fontsize=8, color="0.3")
    ax.set_xlabel("locations k (plus inter)")
    ax.set_ylabel("|V_R|")
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("growth of the abstraction graph")
    return fig


def small_product_figure():
    """A product graph small enough to read: 1 object, 2 locations, φ = E o0@b (sinks kept)."""
    import networkx as nx

    scene = make_scene(1, 2, labels=["a", "b"])
    dfa = task_of(scene, "E o0@b").dfa
    product = Product(scene, dfa, "unit", prune_sinks=False)
    P = explicit_product(product)
    p0 = product.initial()
    depth = nx.single_source_shortest_path_length(P, p0)   # column k: the nodes k edges from p0
    columns = {}
    for p in sorted(P, key=str):
        columns.setdefault(depth[p], []).append(p)
    pos = {p: (k, i - (len(col) - 1) / 2) for k, col in columns.items() for i, p in enumerate(col)}
    fig, ax = plt.subplots(figsize=(14, 4.5))
    fig.subplots_adjust(left=0.01, right=0.99, bottom=0.02, top=0.9)
    short = {"MOVE": "MV", "GRASP": "GR", "HOLD": "HD", "PLACE": "PL"}
    labels = {p: f"{short[p[0].action]} {p[0].ee}\n{p[0].arrangement[0]} z{p[1]}" for p in P}
    colours = ["#9fd49f" if product.is_accepting(p) else ("#f6d28b" if p == p0 else "#dde8f6") for p in P]
    nx.draw_networkx(P, pos, ax=ax, labels=labels, node_color=colours, node_size=1100, font_size=6,
                     edgecolors="k", arrowsize=10)
    ax.set_title(f"P = R × A_φ for one object, locations a, b; φ = E o0@b: {P.number_of_nodes()} nodes, "
                 "columns by the number of edges from p0 (orange: p0, green: accepting, blue: not yet)", fontsize=9)
    ax.axis("off")
    return fig


def _plan_figure(task: str):
    scene = load_scene()
    result = plan_task(scene, task)
    fig, ax = plt.subplots(figsize=(7, 6))
    _scene_axes(scene, ax)
    colours = {o.name: o.rgba[:3] for o in scene.objects}
    for k, (obj, src, dst) in enumerate(result.plan.moved(), 1):
        (x0, y0, _), (x1, y1, _) = scene.location(src).centre, scene.location(dst).centre
        ax.annotate("", (x1, y1), (x0, y0), arrowprops=dict(arrowstyle="-|>", color=colours[obj], lw=2.2,
                                                           connectionstyle="arc3,rad=0.2"), zorder=6)
        ax.text((x0 + x1) / 2, (y0 + y1) / 2 + 0.02, f"{k}", fontsize=10, weight="bold", color=colours[obj],
                zorder=7, bbox=dict(fc="white", ec=colours[obj], boxstyle="circle", pad=0.2))
    ax.set_title(f"{task}: {len(result.plan)} actions, {len(result.plan.moved())} transfers "
                 f"(numbered); {result.expanded} product nodes expanded", fontsize=9)
    return fig


def task1_plan_figure():
    """The Task 1 plan (eq. 7) on the scene: transfers in order."""
    return _plan_figure("task1")


def task2_plan_figure():
    """The Task 2 plan (eq. 8) on the scene: transfers in order."""
    return _plan_figure("task2")


def table1_figure(rows=None):
    """Table 1 reproduced: planning time (the paper: mean ± s.d.; ours: median and quartiles, which
    one slow run on a shared machine does not drag) and product nodes, paper vs explicit vs on the fly."""
    rows = rows or (table1(reps=3, reps_explicit=1) if fast_mode() else table1(reps=10, reps_explicit=3))
    names = ["paper (C++)", "explicit", "dijkstra", "astar_distance", "astar_dfa"]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    width = 0.16
    for i, name in enumerate(names):
        times, errs, nodes = [], [], []
        for r in rows:
            if name == "paper (C++)":
                times.append(r["paper"]["mean_s"])
                errs.append((r["paper"]["sd_s"], r["paper"]["sd_s"]))
                nodes.append(r["paper"]["product_nodes"])
            else:
                s = r["searches"][name]
                times.append(s["median"])
                errs.append((s["median"] - s["q1"], s["q3"] - s["median"]))
                nodes.append(s["product_nodes"])
        xs = [j + (i - 2) * width for j in range(len(rows))]
        ax1.bar(xs, times, width, yerr=list(zip(*errs)), label=name)
        ax2.bar(xs, nodes, width, label=name)
        for x, t, (_, e) in zip(xs, times, errs):
            ax1.text(x, (t + e) * 1.12, f"{t:.3g} s" if t >= 0.1 else f"{t * 1e3:.2g} ms",
                     ha="center", va="bottom", fontsize=6)
    for ax in (ax1, ax2):
        ax.set_xticks(range(len(rows)))
        ax.set_xticklabels([f"{r['task']}\n|A|={r['states']}, |E|={r['edges']}" for r in rows])
        ax.set_yscale("log")
    ax1.set_ylabel("planning time (s)\npaper: mean ± s.d.; ours: median, quartiles", fontsize=9)
    ax2.set_ylabel("product nodes\n(paper: explored; explicit: |V_P|; on the fly: generated)", fontsize=9)
    ax1.set_ylim(top=ax1.get_ylim()[1] * 20)  # headroom for the legend above the bars
    ax1.legend(fontsize=7, ncol=3, loc="upper center")
    ax1.set_title("Table 1: planning time", fontsize=9)
    ax2.set_title("Table 1: product nodes", fontsize=9)
    fig.tight_layout()
    return fig


def scale_figure(study=None, hard=None):
    """Scale study and hard instances: every search on sorting tasks, A* where a label's capacity binds.

    Top: time and nodes of every search on sorting n objects among k locations. Bottom: the
    hard instances (:func:`labkit.planning.experiments.hard_study`), nodes expanded by A*
    with and without capacity reasoning."""
    points = [(2, 4), (3, 6), (4, 8), (6, 12)] if fast_mode() else \
        [(2, 4), (2, 8), (3, 6), (3, 12), (4, 8), (4, 12), (5, 10), (6, 8), (6, 12)]
    budget = 60_000 if fast_mode() else 200_000
    study = sorted(study or scale_study(points, budget=budget), key=lambda e: e["R_nodes"]["total"])
    budget = study[0].get("budget", budget)
    nodes, seconds = (10_000, 1.0) if fast_mode() else (30_000, 3.0)
    hard = hard or hard_study(reps=1, max_nodes=nodes, timeout=seconds)
    fig = plt.figure(figsize=(11, 8.6))
    grid = fig.add_gridspec(2, 2, height_ratios=[1, 1.05])
    ax1, ax2, ax3 = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1]), fig.add_subplot(grid[1, :])
    style = {"explicit": ("s-", "explicit (networkx, paper)"), "dijkstra": ("^-", "on the fly, Dijkstra"),
             "astar_dfa": ("o-", "on the fly, A* relaxed DFA")}
    xs = [e["R_nodes"]["total"] for e in study]
    for name, (marker, label) in style.items():
        ok = [(x, e[name]) for x, e in zip(xs, study) if e[name]["found"]]
        ax1.loglog([x for x, _ in ok], [m["median"] for _, m in ok], marker, label=label)
        ax2.loglog([x for x, _ in ok], [m["product_nodes"] for _, m in ok], marker, label=label)
        for x, e in zip(xs, study):
            if e[name]["over_budget"]:
                ax2.plot(x, max(e[name]["product_nodes"], budget), "rx", ms=10)   # at least the budget
    for x, e in zip(xs, study):
        ax1.annotate(f"{e['objects']}/{e['locations']}", (x, e["astar_dfa"]["median"]), fontsize=7,
                     textcoords="offset points", xytext=(3, -10))
    big = max(study, key=lambda e: e["R_nodes"]["total"])
    ax2.set_ylim(top=ax2.get_ylim()[1] * 30)
    ax2.text(0.02, 0.97, f"red x: explicit / Dijkstra over the {budget}-node budget (stopped,\nor refused before building)\n"
                         f"{big['objects']} objects, {big['locations']} locations: |V_R| = {big['R_nodes']['total']:,}:\n"
                         f"explicit product too large to build; on the fly A*\n"
                         f"{big['astar_dfa']['median'] * 1e3:.0f} ms, {big['astar_dfa']['expanded']} expanded",
             transform=ax2.transAxes, va="top", fontsize=7,
             bbox=dict(fc="white", ec="0.7", alpha=0.9))
    ax1.set_xlabel("|V_R| (closed form)")
    ax2.set_xlabel("|V_R| (closed form)")
    ax1.set_ylabel("planning time (s)")
    ax2.set_ylabel("product nodes generated")
    ax1.set_ylim(top=ax1.get_ylim()[1] * 20)  # headroom for the legend above the lines
    ax1.legend(fontsize=7, loc="upper left")
    ax1.set_title("sorting task, labels objects/locations", fontsize=9)
    _hard_axes(ax3, hard, nodes)
    fig.tight_layout()
    return fig


def _hard_axes(ax, hard, budget):
    """Nodes expanded per hard instance, with and without capacity reasoning (log scale)."""
    ys = range(len(hard))[::-1]
    for y, e in zip(ys, hard):
        b = e["before"]
        ax.barh(y + 0.2, max(e["expanded"], 1), 0.38, color="tab:blue",
                label="A* with capacity reasoning" if y == ys[0] else None)
        ax.barh(y - 0.2, b["expanded"], 0.38, color="0.6", hatch="" if b["found"] else "//",
                label="without (hatched: stopped at the budget)" if y == ys[0] else None)
        told = (f"{e['length']} actions, {e['expanded']} exp., {e['seconds'] * 1e3:.0f} ms" if e["found"]
                else f"refused before any search, {e['seconds'] * 1e3:.1f} ms" if e["heuristic"] is None
                else "no plan")
        ax.text(max(e["expanded"], 1) * 1.3, y + 0.2, told, va="center", fontsize=6.5)
        was = f"{b['seconds']:.1f} s" + ("" if b["found"] else f", stopped at the {budget}-node budget")
        ax.text(b["expanded"] * 1.3, y - 0.2, was, va="center", fontsize=6.5, color="0.3")
    ax.set_yticks(list(ys))
    ax.set_yticklabels([textwrap.fill(e["what"], 34) for e in hard], fontsize=7)
    ax.set_xscale("log")
    ax.set_xlim(0.8, budget * 60)
    ax.set_ylim(-0.6, len(hard) + 0.6)
    ax.set_xlabel("product nodes expanded")
    ax.legend(fontsize=7, loc="upper right", ncol=2)
    ax.set_title("hard instances: a label's capacity binds", fontsize=9)


FIGURES = {
    "planning_motion_graph": Figure(motion_graph_figure, "03_abstraction"),
    "planning_location_graph": Figure(location_graph_figure, "03_abstraction"),
    "planning_scene": Figure(scene_figure, "03_abstraction"),
    "planning_growth": Figure(growth_figure, "03_abstraction"),
    "planning_small_product": Figure(small_product_figure, "04_product_and_search"),
    "planning_task1_plan": Figure(task1_plan_figure, "04_product_and_search"),
    "planning_task2_plan": Figure(task2_plan_figure, "04_product_and_search"),
    "planning_table1": Figure(table1_figure, "04_product_and_search"),
    "planning_scale": Figure(scale_figure, "04_product_and_search"),
}
