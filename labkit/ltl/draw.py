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
import numpy as np
from matplotlib.patches import Circle, FancyArrowPatch

from labkit import fast_mode
from labkit.paper import FIG3, FIG3_EXCLUSIVE, PHI1, PHI2, PHI2_OBJECTS
from labkit.ltl.automata import to_dfa
from labkit.ltl.samples import all_letters
from labkit.ltl.syntax import And, Const, Not, Prop, parse
from labkit.registry import Figure

__all__ = ["draw_dfa", "numbered_like", "short_names", "coverage_curve", "FIGURES"]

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


def _layout(dfa, number) -> dict:
    """Columns by longest path from the initial state (self-loops ignored) when the
    automaton has no other cycles, as co-safe DFAs usually do; else by BFS depth; in a
    column, states top to bottom by the ``number`` they are drawn with."""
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
    for s in sorted(order, key=lambda s: (depth[s], number[s])):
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


def _free_spot(candidates, size, placed, lines=None):
    """The first candidate centre whose box overlaps no box already placed and no point of
    ``lines`` (an (n, 2) array sampling the other edges); failing that, the free box that
    the fewest of those points fall in."""
    w, h = size
    best, fewest = candidates[0], None
    for x, y in candidates:
        if any(abs(x - px) <= (w + pw) / 2 and abs(y - py) <= (h + ph) / 2 for px, py, pw, ph in placed):
            continue
        hits = 0 if lines is None else int(((abs(lines[:, 0] - x) <= w / 2 + 0.06)
                                            & (abs(lines[:, 1] - y) <= h / 2 + 0.06)).sum())
        if fewest is None or hits < fewest:
            best, fewest = (x, y), hits
        if hits == 0:
            break
    x, y = best
    placed.append((x, y, w, h))
    return x, y


def _samples(p1, p2, rad):
    """Points along an edge's arc, about 0.03 apart (data units)."""
    n = max(12, int(math.dist(p1, p2) / 0.03))
    return np.array([_bezier(p1, p2, rad, t / n) for t in range(n + 1)])


def numbered_like(dfa, like) -> dict:
    """State of ``dfa`` -> the state of ``like`` that the same words reach.

    ``like`` is an automaton of the same language over a larger alphabet, e.g. the DFA of
    the same formula over every letter when ``dfa`` reads only the physically possible
    ones (§3.2): the minimal ``dfa``'s states then meet distinct states of ``like``, and
    both drawings can give a state the same number.

    >>> from labkit.paper import FIG3, FIG3_EXCLUSIVE
    >>> numbered_like(to_dfa(FIG3, exclusive=FIG3_EXCLUSIVE), to_dfa(FIG3))   # p0 alone: 3, and 4 in the full DFA
    {0: 0, 1: 1, 2: 2, 3: 4, 4: 3, 5: 5, 6: 6, 7: 7}

    Raises
    ------
    ValueError
        If two states of ``dfa`` meet one state of ``like`` (not the same language).
    """
    letters = [a for a in all_letters(dfa.ap) if all(len(a & g) <= 1 for g in dfa.exclusive)
               and all(len(a & g) <= k for g, k in dfa.capacity)]
    number, queue = {dfa.initial: like.initial}, [dfa.initial]
    for s in queue:                      # breadth first over the words dfa can read
        for a in letters:
            t = dfa.step(s, a)
            if t not in number:
                number[t] = like.step(number[s], a)
                queue.append(t)
    if len(set(number.values())) < len(number):
        raise ValueError(f"{like!r} does not tell the states of {dfa!r} apart: not the same language")
    return dict(sorted(number.items()))


def draw_dfa(dfa, ax=None, names=None, title=None, fontsize=7.5, like=None):
    """Draw a DFA; returns the matplotlib Figure.

    Parameters
    ----------
    dfa : DFA
    ax : matplotlib Axes, optional
    names : dict, optional
        Display names of the propositions (default :func:`short_names`, with a legend).
    title : str, optional
    like : DFA, optional
        Number each state as this automaton numbers the state the same words reach
        (:func:`numbered_like`), so that the drawing of an automaton over the physically
        possible letters matches the drawing over every letter; default: ``dfa``'s numbers.
    """
    names = short_names(dfa.ap) if names is None else names
    number = numbered_like(dfa, like) if like is not None else {s: s for s in range(dfa.n_states)}
    pos = _layout(dfa, number)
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
        ax.text(x, y, str(number[s]), ha="center", va="center", fontsize=10, zorder=5)
    x0, y0 = pos[dfa.initial]
    ax.add_patch(FancyArrowPatch((x0 - 1.1, y0), (x0 - _RADIUS, y0), arrowstyle="-|>",
                                 mutation_scale=12, lw=1.2, color="black"))
    box = dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.85)
    char_w, line_h = 0.085 * fontsize / 7.5, 0.3 * fontsize / 7.5
    placed = [(x, y, 2 * _RADIUS, 2 * _RADIUS) for x, y in pos.values()]
    curve_y = list(ys)
    edges = sorted(dfa.edges.items(), key=lambda e: e[0][0] != e[0][1])   # self-loops first
    arcs, spots = {}, {}   # per edge: points along its arc; where its label may go, best first
    for (s, d), _ in edges:
        (x1, y1), (x2, y2) = pos[s], pos[d]
        if s == d:
            a, b = (x1 - 0.2, y1 + _RADIUS * 0.8), (x1 + 0.2, y1 + _RADIUS * 0.8)
            ax.add_patch(FancyArrowPatch(a, b, connectionstyle="arc3,rad=-1.9", arrowstyle="-|>",
                                         mutation_scale=10, lw=0.9, color="0.25"))
            arcs[(s, d)] = _samples(a, b, 1.9)
            spots[(s, d)] = [(x1, y1 + _RADIUS + 0.62), (x1, y1 + _RADIUS + 0.95)]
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
        arcs[(s, d)] = _samples(pos[s], pos[d], rad)
        spots[(s, d)] = [_bezier(pos[s], pos[d], rad, t / 20) for t in (10, 8, 12, 6, 14, 9, 11, 7, 13, 5, 15, 4, 16)]
    for (s, d), guard in edges:   # each label on its own arc, clear of the other arcs where it can be
        label = _text(guard, names)
        lines = np.vstack([pts for e, pts in arcs.items() if e != (s, d)] or [np.empty((0, 2))])
        lx, ly = _free_spot(spots[(s, d)], (len(label) * char_w, line_h), placed, lines)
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
        return draw_dfa(dfa, title=f"{dfa.formula}{extra}", like=to_dfa(formula) if exclusive else None)
    make.__doc__ = caption
    return make


#: Every figure of stage 2 is taught in notebook 02.
FIGURES = {name: Figure(draw, "02_dfa_construction") for name, draw in {
    "dfa_phi1": _figure(PHI1, caption="DFA of the paper's phi1 (Task 1): 3 states, 5 edges."),
    "dfa_phi2": _figure(PHI2, caption="DFA of the paper's phi2 (Task 2, eq. 8): 8 states, 20 edges."),
    "dfa_phi2_exclusive": _figure(PHI2, PHI2_OBJECTS, caption="DFA of phi2 over the physically possible "
                                                         "letters (meat in one place): 8 states, 19 edges, "
                                                         "numbered as over every letter."),
    "dfa_fig3": _figure(FIG3, caption="DFA of Figure 3, E p0 & E p1 & E p2: 8 states, 27 edges."),
    "dfa_fig3_exclusive": _figure(FIG3, FIG3_EXCLUSIVE, caption="DFA of Figure 3 when one "
                                  "object is in one place (p0, p1, p2 exclusive): 8 states, 20 edges, "
                                  "numbered as over every letter."),
    "dfa_coverage_curve": _coverage_figure,
}.items()}
