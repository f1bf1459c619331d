"""Every registered figure of stages 5-6 renders headless; the Jacobian check in it is tight."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from labkit.control import viz  # noqa: E402


@pytest.mark.parametrize("name", list(viz.FIGURES))
def test_figure_renders_with_a_caption(name):
    make = viz.FIGURES[name]
    assert make.__doc__ and make.__doc__.strip().splitlines()[0]
    fig = make()
    assert fig.axes
    plt.close(fig)


def test_jacobian_check_data_agrees():
    for J, fd in viz.jacobian_check_data().values():
        assert np.abs(J - fd).max() <= 1e-6


def test_planar_run_enters_the_region_over_the_object():
    log = viz.planar_run()
    goal = viz.planar_goal()
    assert goal.region.contains(log["position"][-1]) and abs(log["task_error"][-1]) < 0.005
    over = [p for p in log["position"] if abs(p[0] - 0.62) < 0.08]
    assert over and min(p[2] for p in over) >= 0.30 - 1e-3  # never inside the object's zone


def test_every_clearance_row_of_the_response_figure_has_its_own_colour_and_style():
    log = viz.planar_run(duration=0.5)
    fig = viz.plot_response(log, eta=2.0, show_down=False)
    lines = [ln for ln in fig.axes[1].get_lines() if not ln.get_label().startswith("_")]
    looks = {(matplotlib.colors.to_hex(ln.get_color()), ln.get_linestyle()) for ln in lines}
    assert len(lines) > 10 and len(looks) == len(lines)   # more rows than a colour cycle has colours
    by_name = {ln.get_label(): ln for ln in lines}
    for name, ln in by_name.items():   # a control points' row: dashed, in its primitive's colour
        if name.startswith("links:") and name.removeprefix("links:") in by_name:
            assert ln.get_linestyle() == "--" and ln.get_color() == by_name[name.removeprefix("links:")].get_color()
    plt.close(fig)


def test_the_approach_figure_names_each_run_by_its_start_and_goal():
    fig = viz.fig_exponential_approach()
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels == [f"start {k}, goal z = {h} cm: table" for k, h in ((1, "-5.0"), (2, "+0.0"), (3, "+1.5"))]
    plt.close(fig)
