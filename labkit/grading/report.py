"""The grader's reports: ``grades.csv``, ``feedback/<student>.md``, ``<student>/results.json``.

``results.json`` follows Gradescope's autograder format: ``{"score", "tests": [{"name",
"score", "max_score", "output"}]}``, one test per exercise. Nothing in a report depends on
timing or on temporary paths, so grading the same submissions twice gives the same files.
"""
from __future__ import annotations

import csv
import io
import json
from pathlib import Path


def points(x: float) -> str:
    """A score as text: ``2``, ``1.5``, ``0.6667``.

    >>> points(2.0), points(1.5), points(2 / 3)
    ('2', '1.5', '0.6667')
    """
    return f"{round(x, 4):g}" if abs(x) < 1e6 else str(round(x, 4))


def exercise_text(ex) -> str:
    """The feedback of one exercise as plain text lines (also Gradescope's ``output``)."""
    lines = []
    if ex.note:
        lines.append(f"Note: {ex.note}")
    for c in ex.cases:
        lines.append(f"{'✓' if c.passed else '✗'} {c.name}" + ("" if c.passed else f": {c.message}"))
        if c.detail:
            lines.extend("    " + ln for ln in c.detail.splitlines())
    return "\n".join(lines)


def csv_text(results, suite) -> str:
    """``grades.csv``: student, the points of every exercise, total, max."""
    ids = [p.exercise.id for nc in suite for p in nc.exercises]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["student", *ids, "total", "max"])
    for r in results:
        scores = {e.id: e.score for e in r.exercises}
        w.writerow([r.student, *(points(scores[i]) for i in ids), points(r.total), points(r.max)])
    return buf.getvalue()


def feedback_markdown(result) -> str:
    """The feedback page of one student: every notebook, exercise and case."""
    lines = [f"# Feedback for {result.student}", "",
             f"**Total: {points(result.total)} / {points(result.max)}**", "",
             "| exercise | notebook | points |", "|---|---|---|"]
    lines += [f"| {ex.id} | {ex.notebook} | {points(ex.score)} / {points(ex.points)} |" for ex in result.exercises]
    lines.append("")
    by_notebook = {}
    for ex in result.exercises:
        by_notebook.setdefault(ex.notebook, []).append(ex)
    for notebook, exercises in by_notebook.items():
        got, out_of = sum(e.score for e in exercises), sum(e.points for e in exercises)
        lines += [f"## {notebook}: {points(got)} / {points(out_of)}", ""]
        for ex in exercises:
            lines += [f"### {ex.id}: {points(ex.score)} / {points(ex.points)}", ""]
            if ex.note:
                lines += [f"> {ex.note}", ""]
            for c in ex.cases:
                lines.append(f"- {'✓ passed' if c.passed else '✗'}: {c.name}"
                             + ("" if c.passed else f": {c.message}"))
                if c.detail:
                    lines += ["", "  ```", *("  " + ln for ln in c.detail.splitlines()), "  ```", ""]
            lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def gradescope(result) -> dict:
    """One student's ``results.json`` in Gradescope's format."""
    return {
        "score": result.total,
        "output": f"{points(result.total)} / {points(result.max)} points",
        "tests": [{"name": f"{ex.id} ({ex.notebook})", "score": ex.score, "max_score": ex.points,
                   "output": exercise_text(ex)} for ex in result.exercises],
    }


def write_all(out: Path, results, suite) -> list[Path]:
    """Write every report of a grading run into ``out``; returns the paths written."""
    out = Path(out)
    (out / "feedback").mkdir(parents=True, exist_ok=True)
    written = [out / "grades.csv"]
    written[0].write_text(csv_text(results, suite), encoding="utf-8")
    for r in results:
        page = out / "feedback" / f"{r.student}.md"
        page.write_text(feedback_markdown(r), encoding="utf-8")
        (out / r.student).mkdir(exist_ok=True)
        res = out / r.student / "results.json"
        res.write_text(json.dumps(gradescope(r), indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
        written += [page, res]
    return written
