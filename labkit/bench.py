"""The benchmark table of ``labkit bench``: every stage adds its rows.

A stage's benchmarks live in a module listed in :data:`SOURCES` that defines
``BENCHMARKS``: a dict from a benchmark name to a function ``f(quick: bool) -> list
of rows``. A row is a dict with at least ``name``, ``median``, ``unit`` and ``reps``
(repetitions); optional keys: ``target`` (a text such as ``"<= 20 ms"``), ``ok``
(bool, whether the target holds), ``note``. A side-by-side comparison adds a row of
its own whose unit is ``"x"`` (a ratio of two medians measured in the same run).
"""
from __future__ import annotations

from labkit.registry import collect, select

SOURCES = (
    "labkit.benchmarks.ltl",
    "labkit.benchmarks.planning",
    "labkit.benchmarks.control",
    "labkit.benchmarks.sim",
    "labkit.benchmarks.grading",
)


def registry() -> dict:
    """All benchmarks, name -> function, in stage order (a name declared twice is an error)."""
    return collect(SOURCES, "BENCHMARKS")


def run(names=None, quick=False, progress=None) -> list[dict]:
    """Run the named benchmarks (default: all) and return their rows."""
    from labkit.progress import bar

    benches = registry()
    names = select(benches, names, "benchmark")
    rows = []
    for name in bar(names, desc="bench", enabled=progress):
        for row in benches[name](quick):
            rows.append({"benchmark": name, **row})
    return rows


def table(rows) -> str:
    """The rows as a plain-text table."""
    lines = [f"{'name':<58} {'median':>12} {'unit':<6} {'reps':>5}  target / note"]
    for r in rows:
        median = r["median"]
        shown = f"{median:.4g}" if isinstance(median, (int, float)) else str(median)
        extra = " ".join(
            str(x) for x in (r.get("target", ""), {True: "ok", False: "MISSED"}.get(r.get("ok"), ""), r.get("note", "")) if x
        )
        lines.append(f"{r['name']:<58} {shown:>12} {r['unit']:<6} {r['reps']:>5}  {extra}")
    return "\n".join(lines)
