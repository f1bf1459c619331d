"""The stage 3-4 figures are registered and render headless."""
import matplotlib.pyplot as plt
import pytest

from labkit.figures import caption
from labkit.planning.viz import FIGURES

CHEAP = ["planning_motion_graph", "planning_location_graph", "planning_scene",
         "planning_small_product", "planning_task1_plan"]


def test_registered_with_captions():
    assert set(CHEAP) <= set(FIGURES) and {"planning_table1", "planning_scale"} <= set(FIGURES)
    assert all(caption(f) for f in FIGURES.values())


@pytest.mark.parametrize("name", CHEAP)
def test_renders(name):
    fig = FIGURES[name]()
    assert fig.axes
    plt.close(fig)
