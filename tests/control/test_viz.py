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
