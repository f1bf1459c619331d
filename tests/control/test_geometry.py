"""Primitives: the sign conventions of labkit.control.geometry."""
import numpy as np
import pytest

from labkit.control import Cylinder, Line, Plane, Region
from labkit.errors import ControlError


def test_plane_normalises_and_measures_signed_distance():
    plane = Plane([0.0, 0.0, 2.0], 1.4, "table")  # 2 z = 1.4, i.e. z = 0.7
    assert np.allclose(plane.normal, [0, 0, 1]) and plane.offset == pytest.approx(0.7)
    assert plane.distance([5.0, -3.0, 0.9]) == pytest.approx(0.2)
    assert plane.distance([0.0, 0.0, 0.6]) == pytest.approx(-0.1)
    wall = Plane.through([0.0, 0.5, 0.0], [0.0, -1.0, 0.0])
    assert wall.distance([0.0, 0.2, 1.0]) == pytest.approx(0.3)


def test_region_lateral_planes_point_inwards():
    box = Region([0.4, -0.2, 0.8], [0.2, 0.1, 0.3])
    rng = np.random.default_rng(0)
    for _ in range(200):
        p = rng.uniform([0.2, -0.35, 0.0], [0.6, -0.05, 1.5])
        inside = abs(p[0] - 0.4) < 0.1 and abs(p[1] + 0.2) < 0.05
        assert box.contains(p) == inside
        d = [plane.distance(p) for plane in box.lateral_planes()]
        assert np.allclose(sorted(d)[:1], [min(0.1 - abs(p[0] - 0.4), 0.05 - abs(p[1] + 0.2))])
    assert box.height_plane().distance([0, 0, 1.0]) == pytest.approx(0.2)
    assert box.height_plane(0.9).offset == pytest.approx(0.9)


def test_cylinder_forbidden_zone_is_within_radius_and_below_top():
    c = Cylinder.vertical([0.0, 0.0], radius=0.1, top_height=0.5)
    assert c.forbids([0.05, 0.0, 0.2]) and c.forbids([0.0, 0.05, -3.0])
    assert not c.forbids([0.05, 0.0, 0.6]) and not c.forbids([0.2, 0.0, 0.2])
    tilted = Cylinder(Line([0, 0, 0], [1.0, 0.0, 1.0]), 0.1, Plane.horizontal(1.0))
    assert np.allclose(tilted.axis.direction, np.array([1, 0, 1]) / np.sqrt(2))


@pytest.mark.parametrize("make", [
    lambda: Plane([0.0, 0.0, 0.0], 1.0),
    lambda: Region([0, 0, 0], [0.1, -0.1, 0.1]),
    lambda: Cylinder.vertical([0, 0], radius=0.0, top_height=1.0),
    lambda: Line([0, 0], [0, 0, 1]),
])
def test_bad_primitives_raise_control_error(make):
    with pytest.raises(ControlError):
        make()
