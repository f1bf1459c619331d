"""The grader's reports: ``grades.csv`` and, per student, ``students/<student>/feedback.md``
and ``students/<student>/results.json``.

Student ids are only ever names *inside* ``students/``, so no student folder (one
called ``grades.csv`` or ``students``, say) can collide with a report. ``results.json``
follows Gradescope's autograder format: ``{"score", "tests": [{"name", "score",
"max_score", "output"}]}``, one test per exercise. Nothing in a report depends on the
run: memory addresses and the sandbox's temporary paths are taken out of every text
(:func:`stable_text`), so grading the same submissions twice gives the same files. In
``grades.csv`` a text that a spreadsheet would evaluate as a formula is neutralised
(:func:`csv_cell`).
"""
from __future__ import annotations

import csv
import io
import json
import re
import unicodedata
from pathlib import Path

_ADDRESS = re.compile(r"\b0x[0-9a-fA-F]{6,}\b")
_SANDBOX = re.compile(r"/\S*?labkit-(?:grade|exercise)-[A-Za-z0-9_]+(?:/[^\s'\",:)]*)?")


def points(x: float) -> str:
    """A score as text: ``2``, ``1.5``, ``0.6667``.

    >>> points(2.0), points(1.5), points(2 / 3)
    ('2', '1.5', '0.6667')
    """
    return f"{round(x, 4):g}" if abs(x) < 1e6 else str(round(x, 4))


def stable_text(text: str) -> str:
    """``text`` without what differs between runs: memory addresses become ``0x…``, paths
    in the sandbox's temporary folders ``<sandbox>``.

    >>> stable_text("returned <object object at 0x7f3a2b1c9d40> from /tmp/labkit-grade-ab12/work/x.py")
    'returned <object object at 0x…> from <sandbox>'
    """
    return _SANDBOX.sub("<sandbox>", _ADDRESS.sub("0x…", text or ""))


def student_id(name: str) -> str:
    """A folder name as printable text: bytes that are not UTF-8 and control characters
    written as escapes (``\\xff``, ``\\n``).

    >>> student_id("ann\\nbob"), student_id(b"caf\\xff".decode("utf-8", "surrogateescape"))
    ('ann\\\\nbob', 'caf\\\\xff')
    """
    text = name.encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace")
    return "".join(ch if unicodedata.category(ch) != "Cc" else ch.encode("unicode_escape").decode()
                   for ch in text)


def csv_cell(text: str) -> str:
    """A text cell of ``grades.csv`` that no spreadsheet evaluates: one starting with
    ``=``, ``+``, ``-``, ``@``, a tab or a carriage return gets a leading ``'``.

    >>> csv_cell('=HYPERLINK("http://x", "y")'), csv_cell("alice")
    ('\\'=HYPERLINK("http://x", "y")', 'alice')
    """
    return "'" + text if text[:1] in ("=", "+", "-", "@", "\t", "\r") else text


def exercise_text(ex) -> str:
    """The feedback of one exercise as plain text lines (also Gradescope's ``output``)."""
    lines = []
    if ex.note:
        lines.append(f"Note: {stable_text(ex.note)}")
    for c in ex.cases:
        lines.append(f"{'✓' if c.passed else '✗'} {c.name}" + ("" if c.passed else f": {stable_text(c.message)}"))
        if c.detail:
            lines.extend("    " + ln for ln in stable_text(c.detail).splitlines())
    return "\n".join(lines)


def csv_text(results, suite) -> str:
    """``grades.csv``: student, the points of every exercise, total, max."""
    ids = [p.exercise.id for nc in suite for p in nc.exercises]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["student", *map(csv_cell, ids), "total", "max"])
    for r in results:
        scores = {e.id: e.score for e in r.exercises}
        w.writerow([csv_cell(r.student), *(points(scores[i]) for i in ids), points(r.total), points(r.max)])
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
                lines += [f"> {stable_text(ex.note)}", ""]
            for c in ex.cases:
                lines.append(f"- {'✓ passed' if c.passed else '✗'}: {c.name}"
                             + ("" if c.passed else f": {stable_text(c.message)}"))
                if c.detail:
                    lines += ["", "  ```", *("  " + ln for ln in stable_text(c.detail).splitlines()), "  ```", ""]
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


def student_dir(out: Path, student: str) -> Path:
    """Where one student's reports go."""
    return Path(out) / "students" / student


def write_all(out: Path, results, suite) -> tuple[list[Path], list[str]]:
    """Write every report of a grading run into ``out``; the paths written and, for a
    student whose reports could not be written, why (the others are written anyway)."""
    out = Path(out)
    (out / "students").mkdir(parents=True, exist_ok=True)
    written, failed = [out / "grades.csv"], []
    written[0].write_text(csv_text(results, suite), encoding="utf-8")
    for r in results:
        folder = student_dir(out, r.student)
        try:
            folder.mkdir(exist_ok=True)
            page, res = folder / "feedback.md", folder / "results.json"
            page.write_text(feedback_markdown(r), encoding="utf-8")
            res.write_text(json.dumps(gradescope(r), indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
        except OSError as exc:
            failed.append(f"the reports of {r.student} could not be written ({exc.strerror})")
            continue
        written += [page, res]
    return written, failed
