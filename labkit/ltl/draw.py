"""Drawings of DFAs and the construction-cost curve; course figures for ``labkit render``.

States sit in columns by breadth-first depth from the initial state; the initial state
has an incoming arrow, accepting states a double circle, every edge its guard.
Propositions ``obj@label`` are abbreviated as in the paper (``meat@heat`` → ``pmh``)
with a legend; parallel edges in opposite directions curve apart.
"""
from __future__ import annotations

import math
import time

import matplotlib.pyplot as plt
from matplotlib.patches import Circle, FancyArrowPatch

from labkit import fast_mode
from labkit.paper import FIG3, FIG3_EXCLUSIVE, PHI1, PHI2, PHI2_OBJECTS
from labkit.ltl.automata import to_dfa
from labkit.ltl.syntax import And, Const, Not, Prop, parse
from labkit.registry import Figure

__all__ = ["draw_dfa", "short_names", "coverage_curve", "FIGURES"]

_RADIUS = 0.32


def short_names(ap) -> dict:
    """Paper-style short names: ``meat@heat`` → ``pmh``; other names are kept.

    >>> short_names(["meat@heat", "salad@pers", "book@book", "p0"])
    {'meat@heat': 'pmh', 'salad@pers': 'psp', 'book@book': 'pbb', 'p0': 'p0'}
    """
    out, used = {}, set(n for n in ap if "@" not in n)
    for name in ap:
        if "@" not in name:
            out[name] = name
            continue
        obj, label = name.split("@", 1)
        for k in range(1, max(len(obj), len(label)) + 1):
            cand = f"p{obj[:k]}{label[:k]}"
            if cand not in used:
                break
        else:
            cand = name
        used.add(cand)
        out[name] = cand
    return out


def _text(f, names, need=0) -> str:
    if isinstance(f, Const):
        return "true" if f.value else "false"
    if isinstance(f, Prop):
        return names.get(f.name, f.name)
    if isinstance(f, Not):
        return "!" + _text(f.arg, names, 3)
    level = 2 if isinstance(f, And) else 1
    s = (" & " if isinstance(f, And) else " | ").join(_text(a, names, level + 1) for a in f.args)
    return f"({s})" if level < need else s


def _layout(dfa) -> dict:
    """Columns by longest path from the initial state (self-loops ignored) when the
    automaton has no other cycles, as co-safe DFAs usually do; else by BFS depth."""
    order = [dfa.initial]
    depth = {dfa.initial: 0}
    for s in order:
        for d in dfa.successors[s]:
            if d not in depth:
                depth[d] = depth[s] + 1
                order.append(d)
    longest = dict(depth)
    for _ in range(len(order) + 1):
        changed = False
        for s in order:
            for d in dfa.successors[s]:
                if d != s and longest[d] < longest[s] + 1:
                    longest[d], changed = longest[s] + 1, True
                    if longest[d] > len(order):
                        break
        if not changed:
            depth = longest
            break
    for s in range(dfa.n_states):       # unreachable states (imported automata)
        if s not in depth:
            depth[s] = max(depth.values()) + 1
            order.append(s)
    columns: dict = {}
    for s in sorted(order, key=lambda s: (depth[s], order.index(s))):
        columns.setdefault(depth[s], []).append(s)
    pos = {}
    for col, states in columns.items():
        for k, s in enumerate(states):
            pos[s] = (col * 3.4, (len(states) - 1) / 2 * 2.4 - k * 2.4)
    return pos


def _bezier(p1, p2, rad, t):
    """A point of matplotlib's arc3 curve from p1 to p2 (connectionstyle rad = -rad)."""
    (x1, y1), (x2, y2) = p1, p2
    cx, cy = (x1 + x2) / 2 - rad * (y2 - y1), (y1 + y2) / 2 + rad * (x2 - x1)
    return ((1 - t) ** 2 * x1 + 2 * t * (1 - t) * cx + t * t * x2,
            (1 - t) ** 2 * y1 + 2 * t * (1 - t) * cy + t * t * y2)


def _clear_rad(p1, p2, rad, obstacles):
    """The curvature nearest ``rad`` whose curve keeps clear of ``obstacles``, a list of
    ``(x, y, clearance)`` (other states, self-loop labels)."""
    def slack(r):
        pts = [_bezier(p1, p2, r, t / 10) for t in range(1, 10)]
        return min((math.hypot(x - ox, y - oy) - c for x, y in pts for ox, oy, c in obstacles),
                   default=9.0)

    options = [rad, rad + 0.15, rad - 0.3, rad + 0.3, rad - 0.45]
    for r in options:
        if slack(r) >= 0:
            return r
    return max(options, key=slack)


def _free_spot(candidates, size, placed):
    """The first candidate centre whose box does not overlap a box already placed."""
    w, h = size
    for x, y in candidates:
        if all(abs(x - px) > (w + pw) / 2 or abs(y - py) > (h + ph) / 2 for px, py, pw, ph in placed):
            break
    else:
        x, y = candidates[0]
    placed.append((x, y, w, h))
    return x, y


def draw_dfa(dfa, ax=None, names=None, title=None, fontsize=7.5):
    """Draw a DFA; returns the matplotlib Figure.

    Parameters
    ----------
    dfa : DFA
    ax : matplotlib Axes, optional
    names : dict, optional
        Display names of the propositions (default :func:`short_names`, with a legend).
    title : str, optional
    """
    names = short_names(dfa.ap) if names is None else names
    pos = _layout(dfa)
    xs = [p[0] for p in pos.values()]
    ys = [p[1] for p in pos.values()]
    if ax is None:
        width = max(4.5, (max(xs) - min(xs)) * 1.25 + 3)
        height = max(3.0, (max(ys) - min(ys)) * 1.05 + 2.8)
        fig, ax = plt.subplots(figsize=(width, height))
    fig = ax.figure
    ax.set_aspect("equal")
    ax.axis("off")
    for s, (x, y) in pos.items():
        ax.add_patch(Circle((x, y), _RADIUS, fill=True, fc="white", ec="black", lw=1.2, zorder=3))
        if s in dfa.accepting:
            ax.add_patch(Circle((x, y), _RADIUS * 0.8, fill=False, ec="black", lw=1.0, zorder=4))
        ax.text(x, y, str(s), ha="center", va="center", fontsize=10, zorder=5)
    x0, y0 = pos[dfa.initial]
    ax.add_patch(FancyArrowPatch((x0 - 1.1, y0), (x0 - _RADIUS, y0), arrowstyle="-|>",
                                 mutation_scale=12, lw=1.2, color="black"))
    box = dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.85)
    char_w, line_h = 0.085 * fontsize / 7.5, 0.3 * fontsize / 7.5
    placed = [(x, y, 2 * _RADIUS, 2 * _RADIUS) for x, y in pos.values()]
    curve_y = list(ys)
    edges = sorted(dfa.edges.items(), key=lambda e: e[0][0] != e[0][1])   # self-loops first
    for (s, d), guard in edges:
        label = _text(guard, names)
        size = (len(label) * char_w, line_h)
        (x1, y1), (x2, y2) = pos[s], pos[d]
        if s == d:
            ax.add_patch(FancyArrowPatch((x1 - 0.2, y1 + _RADIUS * 0.8), (x1 + 0.2, y1 + _RADIUS * 0.8),
                                         connectionstyle="arc3,rad=-1.9", arrowstyle="-|>",
                                         mutation_scale=10, lw=0.9, color="0.25"))
            lx, ly = _free_spot([(x1, y1 + _RADIUS + 0.62), (x1, y1 + _RADIUS + 0.95)], size, placed)
            ax.text(lx, ly, label, ha="center", va="center", fontsize=fontsize, bbox=box, zorder=6)
            continue
        span = abs(x2 - x1) / 3.4
        rad = 0.12 + 0.1 * max(0.0, span - 1)
        if x1 == x2:
            rad = 0.45
        if (d, s) in dfa.edges:
            rad = 0.25
        else:
            others = [(x, y, 2 * _RADIUS) for q, (x, y) in pos.items() if q not in (s, d)]
            others += [(x, y + _RADIUS + 0.62, 0.3) for q, (x, y) in pos.items() if (q, q) in dfa.edges]
            rad = _clear_rad(pos[s], pos[d], rad, others)
            curve_y += [_bezier(pos[s], pos[d], rad, t / 10)[1] for t in range(11)]
        ax.add_patch(FancyArrowPatch((x1, y1), (x2, y2), connectionstyle=f"arc3,rad={-rad}",
                                     arrowstyle="-|>", mutation_scale=11, lw=0.9, color="0.25",
                                     shrinkA=_RADIUS * 72 / 2.6, shrinkB=_RADIUS * 72 / 2.6))
        spots = [_bezier(pos[s], pos[d], rad, t) for t in (0.5, 0.4, 0.6, 0.32, 0.68, 0.25, 0.75)]
        lx, ly = _free_spot(spots, size, placed)
        ax.text(lx, ly, label, ha="center", va="center", fontsize=fontsize, bbox=box, zorder=6)
    legend = [f"{v} = {k}" for k, v in names.items() if k != v]
    head = title or (str(dfa.formula) if dfa.formula is not None else "DFA")
    sub = f"{dfa.n_states} states, {dfa.n_edges} edges"
    ax.set_title(f"{head}\n{sub}" + ("\n" + ",  ".join(legend) if legend else ""), fontsize=9)
    ax.set_xlim(min(xs) - 1.3, max(xs) + 1.0)
    ax.set_ylim(min(min(curve_y) - 0.4, min(ys) - 1.0), max(max(curve_y) + 0.4, max(ys) + 1.5))
    return fig


def coverage_curve(n_max=None, reps=None) -> list:
    """Build ``F p1 & ... & F pn`` for n = 1..n_max; rows ``(n, states, edges, classes, s)``."""
    n_max = n_max or (7 if fast_mode() else 10)
    reps = reps or (1 if fast_mode() else 3)
    rows = []
    for n in range(1, n_max + 1):
        f = parse(" & ".join(f"F p{i}" for i in range(1, n + 1)))
        times = []
        for _ in range(reps):
            t0 = time.perf_counter()
            dfa = to_dfa(f)
            _ = dfa.edges
            times.append(time.perf_counter() - t0)
        rows.append((n, dfa.n_states, dfa.n_edges, dfa.n_letter_classes, sorted(times)[len(times) // 2]))
    return rows


def _coverage_figure():
    """Cost of the DFA of the coverage family F p1 & ... & F pn: time and size against n."""
    rows = coverage_curve()
    n = [r[0] for r in rows]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9, 3.6))
    ax1.semilogy(n, [r[1] for r in rows], "o-", label="states (2^n)")
    ax1.semilogy(n, [r[2] for r in rows], "s-", label="edges (3^n)")
    ax1.semilogy(n, [r[3] for r in rows], "x--", label="letter classes examined")
    ax1.semilogy(n, [r[1] * 2 ** r[0] for r in rows], ":", color="0.5", label="states x 2^n letters")
    ax1.set_xlabel("n")
    ax1.set_title("automaton size")
    ax1.legend(fontsize=7)
    ax2.semilogy(n, [r[4] * 1e3 for r in rows], "o-", color="C3")
    ax2.set_xlabel("n")
    ax2.set_ylabel("build time incl. guards (ms)")
    ax2.set_title("construction time")
    for ax in (ax1, ax2):
        ax.grid(True, which="both", alpha=0.3)
        ax.set_xticks(n)
    fig.tight_layout()
    return fig


def _figure(formula, exclusive=None, caption=""):
    def make():
        dfa = to_dfa(formula, exclusive=exclusive)
        extra = "  (exclusive alphabet)" if exclusive else ""
        return draw_dfa(dfa, title=f"{dfa.formula}{extra}")
    make.__doc__ = caption
    return make


#: Every figure of stage 2 is taught in notebook 02.
FIGURES = {name: Figure(draw, "02_dfa_construction") for name, draw in {
    "dfa_phi1": _figure(PHI1, caption="DFA of the paper's phi1 (Task 1): 3 states, 5 edges."),
    "dfa_phi2": _figure(PHI2, caption="DFA of the paper's phi2 (Task 2, eq. 8): 8 states, 20 edges."),
    "dfa_phi2_exclusive": _figure(PHI2, PHI2_OBJECTS, caption="DFA of phi2 over the physically possible "
                                                         "letters (meat in one place): 8 states, 19 edges."),
    "dfa_fig3": _figure(FIG3, caption="DFA of Figure 3, E p0 & E p1 & E p2: 8 states, 27 edges."),
    "dfa_fig3_exclusive": _figure(FIG3, FIG3_EXCLUSIVE, caption="DFA of Figure 3 when one "
                                  "object is in one place (p0, p1, p2 exclusive): 8 states, 20 edges."),
    "dfa_coverage_curve": _coverage_figure,
}.items()}
