"""DFA drawings: one circle per state (two for accepting), an initial arrow, every guard."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle, FancyArrowPatch  # noqa: E402

from labkit.ltl import to_dfa  # noqa: E402
from labkit.ltl.draw import FIGURES, draw_dfa, short_names  # noqa: E402
from labkit.paper import PHI2  # noqa: E402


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


def test_labels_do_not_overlap_much():
    fig = draw_dfa(to_dfa("E p0 & E p1 & E p2"))
    fig.canvas.draw()
    ax = fig.axes[0]
    boxes = [t.get_window_extent() for t in ax.texts if "p" in t.get_text() or t.get_text() == "true"]
    overlaps = sum(a.overlaps(b) for i, a in enumerate(boxes) for b in boxes[i + 1:])
    assert overlaps <= 2
    plt.close(fig)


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
