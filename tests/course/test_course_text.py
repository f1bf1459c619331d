"""The course is cited, drawn and explained: the paper cited in full in notebook 00 and the
README, the pipeline of its Figure 1 drawn and registered, eq. (2)-(6) written as equations,
and every term the course leans on defined where it is first used."""
import json
import re
from pathlib import Path

import numpy as np
import pytest

from labkit import figures
from labkit.grading.course import check_course, shape_problems
from labkit.paper import CITATION

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))

#: term -> words that define it; the first course cell naming the term must hold them.
TERMS = {
    "Spot": "a C++ library and set of command-line tools for LTL",
    "HOA": "the Hanoi Omega-Automata format",
    "autfilt": "its command-line tool that reads",
    "DPP": "disciplined parametrized programming",
    "polishing": "guesses which constraints are active",
    "FCL": "the Flexible Collision Library",
    "relaxed product": "*relaxed* because rules are dropped",
    "OSQP": "a quadratic-program solver",
    "DAQP": "a dual active-set solver for small dense QPs",
    "cvxpy": "a\nmodelling language for convex optimisation problems",
    "URDF": "the Unified Robot\nDescription Format",
    "co-safe": "a *finite* sequence of\nactions can satisfy",
}


def cells():
    """(notebook, index, cell type, source) of every cell of the course, in course order."""
    for path in NOTEBOOKS:
        for i, cell in enumerate(json.loads(path.read_text())["cells"]):
            yield path.name, i, cell["cell_type"], "".join(cell["source"])


def test_the_paper_is_cited_in_full_in_notebook_00_and_the_readme():
    assert CITATION.startswith("Marcos S. Pereira and Bruno V. Adorno") and "2020" in CITATION
    assert CITATION in (ROOT / "README.md").read_text()
    first = next(src for name, _, kind, src in cells() if name.startswith("00") and kind == "markdown")
    assert CITATION in first  # in the notebook's opening text, not in code only


def test_figure_1_is_drawn_registered_and_shown_in_notebook_00():
    fig = figures.get("pipeline")
    assert fig.notebook == "00_tour" and "Figure 1" in fig.caption
    drawn = fig()
    texts = {t.get_text() for ax in drawn.axes for t in ax.texts}
    for box in ("task specification φ", "DFA A_φ", "abstraction R", "product P = R × A_φ", "task plan",
                "constrained controller", "JACO in PyBullet"):
        assert box in texts, box
    code = [src for name, _, kind, src in cells() if name.startswith("00") and kind == "code"]
    assert any('show("pipeline")' in src for src in code)


def test_no_text_of_figure_1_is_drawn_across_an_arrow():
    drawn = figures.get("pipeline")()
    drawn.canvas.draw()
    ax = drawn.axes[0]
    arrows = [t.arrow_patch for t in ax.texts if getattr(t, "arrow_patch", None) is not None]
    assert len(arrows) == 8  # seven hand-overs and the feedback loop
    samples = np.linspace(0, 1, 50)
    points = [np.vstack([curve(samples) for curve, _ in a.get_path().iter_bezier()]) for a in arrows]  # display px
    boxes = [(t.get_text(), t.get_window_extent()) for t in ax.texts if t.get_text()]
    crossed = [(text, i) for text, box in boxes for i, p in enumerate(points)
               if ((p >= box.min) & (p <= box.max)).all(axis=1).any()]
    assert crossed == []


def test_the_tour_lists_every_notebook_of_the_course():
    table = next(src for name, _, kind, src in cells()
                 if name.startswith("00") and kind == "markdown" and src.startswith("## The course"))
    listed = set(re.findall(r"^\| (\d\d) \|", table, flags=re.M))
    assert listed == {path.name[:2] for path in NOTEBOOKS} - {"00"}


@pytest.mark.parametrize("number", [2, 3, 4, 5, 6])
def test_each_of_eq_2_to_6_is_written_as_an_equation_where_it_is_used(number):
    """A notebook that uses eq. (N) writes it out, or comes after the one that does, or
    points to that notebook in the same cell."""
    written = sorted(name for name, _, kind, src in cells() if kind == "markdown" and re.search(
        rf"\$\$[^$]*\\tag\{{{number}\}}[^$]*\$\$", src))
    assert written, f"eq. ({number}) is never written as a display equation"
    first = written[0]
    for name, i, kind, src in cells():
        if kind == "markdown" and re.search(rf"\beqs?\. \(?(\d[–-])?{number}\b", src) and name < first:
            assert f"notebook {first[:2]}" in src, f"{name} cell {i} uses eq. ({number}) before {first} writes it"


@pytest.mark.parametrize("term", sorted(TERMS))
def test_every_term_is_defined_where_it_is_first_used(term):
    pattern = re.compile(rf"(?<![\w-]){re.escape(term)}(?![\w-])")
    first = next(((name, i, src) for name, i, kind, src in cells() if pattern.search(src)), None)
    assert first is not None, f"{term} is not used in the course"
    name, i, src = first
    assert " ".join(TERMS[term].split()) in " ".join(src.split()), \
        f"{term}: first used in {name} cell {i}, without its definition"


# ----------------------------------------------------------------------------- opening and closing
#: The notebooks that open and close in the course's shape (labkit.grading.course.shape_problems).
SHAPED = sorted(p.stem for p in NOTEBOOKS)

OPENING_TEXT = """## What you will be able to do

- state what a word is;
- evaluate a formula on a finite word,
  position by position;
- write a formula for an English task.

**Assumes:** notebook 00; sets and Boolean logic.
**Time:** about 40 min"""

CLOSING_TEXT = ["""## Summary

Formulas are read on finite words; co-safe ones are those a finite plan can satisfy.""",
                """## What you rebuilt from the paper

- the semantics of §2.1 on finite words;
- Task 1, eq. (7).""",
                """## Check your understanding

1. Why is `X` strong here?

<details><summary>Answer</summary>

Because a plan ends: the letter after the last one does not exist.

</details>

2. What does `G a` ask of a plan?

<details><summary>Answer</summary>

Steps:

1. that `a` holds now;
2. and at every later step.

</details>

3. Is `F a` co-safe?

<details><summary>Answer</summary>
Yes.
</details>"""]


def shaped_cells(opening=OPENING_TEXT, closing=CLOSING_TEXT, middle=("print(1)",)):
    """A small notebook's cells: title, opening, code, closing (each markdown text a cell)."""
    from nbformat.v4 import new_code_cell, new_markdown_cell

    return ([new_markdown_cell("# 01 · A small notebook"), new_markdown_cell(opening)]
            + [new_code_cell(c) for c in middle] + [new_markdown_cell(t) for t in closing])


def messages(cells):
    return " | ".join(m for _, m in shape_problems(cells))


def test_the_shape_holds_for_a_notebook_that_has_it():
    assert shape_problems(shaped_cells()) == []
    # one closing cell holding the three sections, after a discussion cell, is the same closing
    assert shape_problems(shaped_cells(closing=["## A last word\n\nMore.", "\n\n".join(CLOSING_TEXT)])) == []


def _replace(text, old, new):
    assert old in text, old
    return text.replace(old, new)


BAD_OPENINGS = {  # what is wrong -> (the opening cell's text, words of the problem)
    "no opening cell": ("print('code first')", "no markdown cell right after the title"),
    "another heading": (_replace(OPENING_TEXT, "## What you will be able to do", "## Goals"),
                        "no markdown cell right after the title"),
    "the heading below other text": ("Welcome.\n\n" + OPENING_TEXT, "no markdown cell right after the title"),
    "two objectives": (_replace(OPENING_TEXT, "- write a formula for an English task.\n", ""), "has 2 objectives"),
    "six objectives": (_replace(OPENING_TEXT, "- state what a word is;\n", "- a;\n- b;\n- c;\n- d;\n"),
                       "has 6 objectives"),
    "objectives as a numbered list": (OPENING_TEXT.replace("- ", "1. "), "has 0 objectives"),
    "no Assumes": (_replace(OPENING_TEXT, "**Assumes:** notebook 00; sets and Boolean logic.\n", ""),
                   "no '**Assumes:** …' line"),
    "an empty Assumes": (_replace(OPENING_TEXT, " notebook 00; sets and Boolean logic.", ""),
                         "no '**Assumes:** …' line"),
    "no Time": (_replace(OPENING_TEXT, "\n**Time:** about 40 min", ""), "no '**Time:** about N min' line"),
    "a Time without minutes": (_replace(OPENING_TEXT, "about 40 min", "a while"), "no '**Time:** about N min'"),
}


@pytest.mark.parametrize("what", sorted(BAD_OPENINGS))
def test_a_notebook_missing_part_of_its_opening_is_reported(what):
    text, words = BAD_OPENINGS[what]
    cells = shaped_cells(opening=text)
    if what == "no opening cell":
        cells[1] = shaped_cells(middle=(text,))[2]
    found = shape_problems(cells)
    assert found and all(i == 1 for i, _ in found), found
    assert words in messages(cells), messages(cells)


SUMMARY, REBUILT, QUESTIONS = CLOSING_TEXT
BAD_CLOSINGS = {  # what is wrong -> (the closing cells' texts, words of the problem)
    "no summary": ([REBUILT, QUESTIONS], "does not end with the sections"),
    "no rebuilt section": ([SUMMARY, QUESTIONS], "does not end with the sections"),
    "no questions": ([SUMMARY, REBUILT], "does not end with the sections"),
    "sections out of order": ([REBUILT, SUMMARY, QUESTIONS], "does not end with the sections"),
    "a section after the questions": ([SUMMARY, REBUILT, QUESTIONS, "## What's next\n\nNotebook 02."],
                                      "does not end with the sections"),
    "an empty summary": (["## Summary\n", REBUILT, QUESTIONS], "'## Summary' is empty"),
    "the paper cited without a section": ([SUMMARY, _replace(REBUILT, "§2.1", "the paper"), QUESTIONS],
                                          "cites no section of the paper"),
    "two questions": ([SUMMARY, REBUILT, QUESTIONS[:QUESTIONS.index("3. ")]], "has 2 numbered questions"),
    "six questions": ([SUMMARY, REBUILT, QUESTIONS + "".join(
        f"\n\n{n}. Q?\n\n<details><summary>Answer</summary>\nA.\n</details>" for n in (4, 5, 6))],
        "has 6 numbered questions"),
    "questions misnumbered": ([SUMMARY, REBUILT, _replace(QUESTIONS, "2. What", "3. What")],
                              "numbers its questions [1, 3, 3]"),
    "an answer not folded": ([SUMMARY, REBUILT, _replace(QUESTIONS, "<details><summary>Answer</summary>\n\n"
                                                         "Because", "Answer: because").replace(
        "a plan ends: the letter after the last one does not exist.\n\n</details>", "ends.")],
        "question 1 of '## Check your understanding' has no folded answer"),
    "an empty answer": ([SUMMARY, REBUILT, _replace(QUESTIONS, "Yes.\n", "")], "question 3 of"),
    "an answer folded under another summary": ([SUMMARY, REBUILT, _replace(
        QUESTIONS, "<summary>Answer</summary>\nYes.", "<summary>Hint</summary>\nYes.")], "question 3 of"),
}


@pytest.mark.parametrize("what", sorted(BAD_CLOSINGS))
def test_a_notebook_missing_part_of_its_closing_is_reported(what):
    texts, words = BAD_CLOSINGS[what]
    cells = shaped_cells(closing=texts)
    assert words in messages(cells), messages(cells)
    assert all(i == 3 for i, _ in shape_problems(cells))  # the first cell after the last code cell


def test_the_closing_must_come_after_the_last_code_cell():
    from nbformat.v4 import new_code_cell

    cells = shaped_cells() + [new_code_cell("print('after the questions')")]
    assert "does not end with the sections" in messages(cells)
    assert shape_problems(shaped_cells(closing=[])) == [
        (None, "the markdown after the last code cell does not end with the sections '## Summary', "
               "'## What you rebuilt from the paper', '## Check your understanding' (in this order)")]


def test_labkit_course_check_reports_the_shape_with_notebook_and_cell(tmp_path):
    from nbformat.v4 import new_notebook

    from labkit.grading.release import notebook_text

    (tmp_path / "nb").mkdir()
    (tmp_path / "checks").mkdir()
    (tmp_path / "checks" / "nb00.py").write_text('NOTEBOOK = "00_small.ipynb"\n')
    path = tmp_path / "nb" / "00_small.ipynb"
    cells = shaped_cells()
    cells[0]["source"] = "# 00 · A small notebook"
    path.write_text(notebook_text(new_notebook(cells=cells)))
    assert [str(p) for p in check_course(tmp_path / "nb", tmp_path / "checks")] == []
    cells[1]["source"] = _replace(OPENING_TEXT, "\n**Time:** about 40 min", "")
    path.write_text(notebook_text(new_notebook(cells=cells)))
    assert [str(p) for p in check_course(tmp_path / "nb", tmp_path / "checks")] == [
        "00_small.ipynb cell 1: the opening has no '**Time:** about N min' line"]


@pytest.mark.parametrize("stem", SHAPED)
def test_every_course_notebook_opens_and_closes_in_the_course_shape(stem):
    nb = json.loads((ROOT / "notebooks" / f"{stem}.ipynb").read_text())
    assert shape_problems(nb["cells"]) == []


