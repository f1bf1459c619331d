"""Benchmarks of the ltl stage (see labkit.bench): DFA construction and stepping.

- ``dfa``: the paper's automata (Table 1, Figure 3), built with guards; φ2 must take
  at most 20 ms (median).
- ``dfa_coverage``: ``F p1 & ... & F pn``, n = 1..10. Its minimal DFA has 2^n states and
  3^n edges — inherent to the language (every subset of visited goals is a state).
  The construction examines one letter class per edge-cube, not 2^n letters per state;
  the ``note`` gives both counts.
- ``dfa_cold``: φ2 built once in a fresh process (nothing cached), also <= 20 ms.
- ``dfa_step``: ``DFA.step`` as the planner calls it (cached) and uncached.
- ``dfa_vs_mona``: side by side with ltlf2dfa + MONA when both are installed (``mona``
  on PATH and the ``ltlf2dfa`` package); a note row otherwise. Neither is a dependency.
"""
from __future__ import annotations

import importlib.util
import re
import shutil
import time

from labkit.benchmarks.timing import measure, ratio_row, row
from labkit.ltl import parse, to_dfa

from labkit.paper import FORMULAS, PHI2, SIZES


def _build(formula, exclusive=None):
    dfa = to_dfa(formula, exclusive=exclusive)
    _ = dfa.edges        # guards included
    return dfa


def bench_dfa(quick: bool) -> list:
    rows = []
    for name, (formula, exclusive) in FORMULAS.items():
        expected = SIZES[name]
        f = parse(formula)
        stats = measure(lambda: _build(f, exclusive), reps=10 if quick else 50)
        dfa = _build(f, exclusive)
        got = (dfa.n_states, dfa.n_edges)
        extra = {"target": "<= 20 ms", "ok": stats["median"] <= 0.020 and got == expected} \
            if name == "phi2" else {"ok": got == expected}
        rows.append(row(f"dfa {name}", stats["median"], stats["reps"],
                        note=f"{got[0]} states, {got[1]} edges (paper: {expected[0]}, {expected[1]})",
                        **extra))
    return rows


_COLD = """
import time
from labkit.ltl import parse, to_dfa
t0 = time.perf_counter()
dfa = to_dfa(parse({formula!r}))
_ = dfa.edges
print(time.perf_counter() - t0)
"""


def bench_cold(quick: bool) -> list:
    """φ2 built once in a fresh Python process: no formula is interned or cached yet."""
    import statistics
    import subprocess
    import sys

    samples = []
    for _ in range(3 if quick else 9):
        out = subprocess.run([sys.executable, "-c", _COLD.format(formula=PHI2)],
                             capture_output=True, text=True, check=True)
        samples.append(float(out.stdout))
    median = statistics.median(samples)
    return [row("dfa phi2, first build in a fresh process", median, len(samples),
                target="<= 20 ms", ok=median <= 0.020, note="import time excluded")]


def coverage(n: int) -> str:
    return " & ".join(f"F p{i}" for i in range(1, n + 1))


def bench_coverage(quick: bool) -> list:
    rows = []
    for n in range(1, (8 if quick else 10) + 1):
        f = parse(coverage(n))
        reps = 1 if n >= 8 else (3 if quick else 10)
        stats = measure(lambda: _build(f), reps=reps, warmup=0 if n >= 8 else 1)
        dfa = _build(f)
        rows.append(row(f"dfa coverage n={n}", stats["median"], stats["reps"],
                        unit="ms" if stats["median"] < 2 else "s",
                        ok=(dfa.n_states, dfa.n_edges) == (2 ** n, 3 ** n),
                        note=f"{dfa.n_states} states (2^n), {dfa.n_edges} edges (3^n); "
                             f"{dfa.n_letter_classes} letter classes examined vs "
                             f"{dfa.n_states * 2 ** n} letters listed state by state"))
    return rows


def bench_step(quick: bool) -> list:
    dfa = to_dfa(PHI2)
    letters = [frozenset(s) for s in ({"book@book"}, {"book@book", "salad@pers", "robot@x"},
                                      {"meat@heat", "book@book"}, set(), {"meat@pers", "salad@pers"})]
    n = 10_000

    def cached():
        step = dfa.step
        for _ in range(n // 5):
            for a in letters:
                step(0, a)

    masks = [dfa.letter_mask(a) for a in letters]

    def uncached():
        for _ in range(n // 5):
            for m in masks:
                dfa.step_mask(4, m)

    a = measure(cached, reps=5 if quick else 20)
    b = measure(uncached, reps=5 if quick else 20)
    return [row("dfa step (cached, frozenset letter)", a["median"] / n, a["reps"], unit="us",
                note=f"per call, {n} calls per rep"),
            row("dfa step_mask (diagram walk)", b["median"] / n, b["reps"], unit="us",
                note=f"per call, {n} calls per rep")]


def _mona_available() -> bool:
    return shutil.which("mona") is not None and importlib.util.find_spec("ltlf2dfa") is not None


def _dot_counts(dot: str):
    """States and (source, target) pairs of ltlf2dfa's DOT output (its state 0 is MONA's
    pre-initial dummy and is not drawn)."""
    pairs = set(re.findall(r"^\s*(\d+) -> (\d+)", dot, re.M))
    states = {s for p in pairs for s in p}
    return len(states), len(pairs)


def bench_vs_mona(quick: bool) -> list:
    if not _mona_available():
        return [{"name": "dfa vs ltlf2dfa+MONA", "median": float("nan"), "unit": "x", "reps": 0,
                 "note": "skipped: needs `mona` on PATH (Debian package mona) and the PyPI "
                         "package ltlf2dfa; neither is a labkit dependency"}]
    from ltlf2dfa.parser.ltlf import LTLfParser

    parser = LTLfParser()
    cases = [  # ltlf2dfa's syntax: lowercase atoms, F/X/U
        ("phi1", "F(pmh & psp & X(F(pmp)))"),
        ("phi2", "F(pob & !psp & !pmh & X(F(pob & F(psp) & F(pmh) & X(F(pob & psp & X(F(psp & pmp)))))))"),
        ("fig3", "F(p0) & F(p1) & F(p2)"),
        ("coverage n=6", " & ".join(f"F(p{i})" for i in range(1, 7))),
    ]
    if not quick:   # n = 7 takes ltlf2dfa about 30 s, n = 8 more than 5 minutes
        cases.append(("coverage n=7", " & ".join(f"F(p{i})" for i in range(1, 8))))
    rows = []
    for name, text in cases:
        ours_f = parse(text)
        reps = 1 if name.startswith("coverage") else 3 if quick else 10
        ours = measure(lambda: _build(ours_f), reps=reps, warmup=1)
        t0 = time.perf_counter()
        dot = parser(text).to_dfa()           # also the warm-up run
        first = time.perf_counter() - t0
        theirs = {"median": first, "reps": 1} if reps == 1 else \
            measure(lambda: parser(text).to_dfa(), reps=reps, warmup=0)
        dfa = _build(ours_f)
        states, edges = _dot_counts(dot)
        rows.append(row(f"dfa {name}: ltlf2dfa+MONA", theirs["median"], theirs["reps"],
                        unit="s" if theirs["median"] > 2 else "ms",
                        note=f"{states} states, {edges} edges (incl. MONA's subprocess)"))
        rows.append(row(f"dfa {name}: labkit", ours["median"], ours["reps"],
                        note=f"{dfa.n_states} states, {dfa.n_edges} edges"))
        rows.append(ratio_row(f"dfa {name}: ltlf2dfa+MONA / labkit", theirs["median"], ours["median"],
                              reps, note="> 1: labkit is faster"))
    return rows


BENCHMARKS = {
    "dfa": bench_dfa,
    "dfa_coverage": bench_coverage,
    "dfa_cold": bench_cold,
    "dfa_step": bench_step,
    "dfa_vs_mona": bench_vs_mona,
}
