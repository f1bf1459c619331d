"""DFA drawings: one circle per state (two for accepting), an initial arrow, every guard."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle, FancyArrowPatch  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from labkit.ltl import all_words, to_dfa  # noqa: E402
from labkit.ltl.draw import FIGURES, draw_dfa, numbered_like, short_names  # noqa: E402
from labkit.paper import FIG3, FIG3_EXCLUSIVE, PHI2, PHI2_OBJECTS  # noqa: E402


def test_drawing_shows_states_acceptance_and_guards():
    dfa = to_dfa(PHI2)
    fig = draw_dfa(dfa)
    ax = fig.axes[0]
    circles = [p for p in ax.patches if isinstance(p, Circle)]
    arrows = [p for p in ax.patches if isinstance(p, FancyArrowPatch)]
    assert len(circles) == dfa.n_states + len(dfa.accepting)
    assert len(arrows) == dfa.n_edges + 1                 # + the initial arrow
    texts = {t.get_text() for t in ax.texts}
    assert "pmh & pmp & psp" in texts and "true" in texts
    assert "pbb = book@book" in ax.get_title()
    plt.close(fig)


def _label_problems(fig):
    """Guards whose box overlaps another text (a guard or a state number) or is crossed by
    more than one arrow (its own edge may run through it), measured on the drawn figure."""
    fig.canvas.draw()
    ax = fig.axes[0]
    texts = [(t.get_text(), t.get_window_extent()) for t in ax.texts]
    samples = np.linspace(0, 1, 40)
    arrows = [np.vstack([c(samples) for c, _ in p.get_transform().transform_path(p.get_path()).iter_bezier()])
              for p in ax.patches if isinstance(p, FancyArrowPatch)]          # display pixels
    problems = []
    for i, (text, box) in enumerate(texts):
        if not text.isdigit():                                                # a guard
            problems += [(text, other) for j, (other, b) in enumerate(texts) if j != i and box.overlaps(b)]
            crossing = sum(((pts >= box.min) & (pts <= box.max)).all(axis=1).any() for pts in arrows)
            if crossing > 1:
                problems.append((text, f"crossed by {crossing} arrows"))
    return problems


@pytest.mark.parametrize("name", ["dfa_phi1", "dfa_phi2", "dfa_phi2_exclusive", "dfa_fig3", "dfa_fig3_exclusive"])
def test_every_guard_is_clear_of_other_texts_and_other_edges(name):
    fig = FIGURES[name]()
    assert _label_problems(fig) == []
    plt.close(fig)


@pytest.mark.parametrize("formula, groups", [(FIG3, FIG3_EXCLUSIVE), (PHI2, PHI2_OBJECTS)])
def test_a_state_has_one_number_over_both_alphabets(formula, groups):
    full, possible = to_dfa(formula), to_dfa(formula, exclusive=groups)
    number = numbered_like(possible, full)
    assert sorted(number.values()) == list(range(full.n_states))
    words = [w for w in all_words(sorted(full.ap), 3) if all(len(set(a) & set(g)) <= 1 for a in w for g in groups)]
    for s, n in number.items():     # the same future: the same possible continuations accepted
        for w in words:
            assert (_end(possible, s, w) in possible.accepting) == (_end(full, n, w) in full.accepting), (s, n, w)


def _end(dfa, state, word):
    for letter in word:
        state = dfa.step(state, letter)
    return state


@pytest.mark.parametrize("name", ["dfa_fig3", "dfa_phi2"])
def test_both_drawings_give_each_state_its_number_and_place(name):
    def numbers(fig):
        return sorted((t.get_text(), t.get_position()) for t in fig.axes[0].texts if t.get_text().isdigit())

    full, possible = FIGURES[name](), FIGURES[f"{name}_exclusive"]()
    assert numbers(full) == numbers(possible)
    plt.close(full)
    plt.close(possible)
    # Figure 3: the state after p0 alone is 4 over every letter, and drawn 4 over the possible ones
    x = to_dfa(FIG3, exclusive=FIG3_EXCLUSIVE)
    assert to_dfa(FIG3).step(0, {"p0"}) == 4 == numbered_like(x, to_dfa(FIG3))[x.step(0, {"p0"})]


def test_numbering_like_another_language_is_refused():
    with pytest.raises(ValueError, match="not the same language"):
        numbered_like(to_dfa(FIG3), to_dfa("F p0"))


def test_short_names_are_distinct():
    names = short_names(["meat@heat", "meat@home", "milk@heat", "p"])
    assert len(set(names.values())) == 4


def test_figures_are_registered_with_captions():
    assert {"dfa_phi1", "dfa_phi2", "dfa_phi2_exclusive", "dfa_fig3", "dfa_fig3_exclusive",
            "dfa_coverage_curve"} <= set(FIGURES)
    assert all(f.__doc__ for f in FIGURES.values())
    fig = FIGURES["dfa_fig3_exclusive"]()
    assert "20 edges" in fig.axes[0].get_title()
    plt.close(fig)


def test_every_figure_renders_to_png(tmp_path):
    from labkit.figures import save

    for name, make in FIGURES.items():
        path = save(make(), tmp_path / f"{name}.png")
        assert path.stat().st_size > 10_000, name
