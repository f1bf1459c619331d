"""The course is cited, drawn and explained: the paper cited in full in notebook 00 and the
README, the pipeline of its Figure 1 drawn and registered, eq. (2)-(6) written as equations,
and every term the course leans on defined where it is first used."""
import json
import re
from pathlib import Path

import pytest

from labkit import figures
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
