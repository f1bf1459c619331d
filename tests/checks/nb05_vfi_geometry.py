"""Hidden checks of notebook 05 (VFI geometry, paper §2.2 / Marinho et al.): the signed
plane distance, the squared line distance and their Jacobians, and the switch of the
semi-infinite cylinder (eq. 4-6), against :mod:`labkit.control`."""
import numpy as np

from labkit.grading.checks import case, close, exercise

NOTEBOOK = "05_vfi_geometry.ipynb"
TOL = close(atol=1e-9, rtol=1e-9)


def unit(rng, k=3):
    v = rng.normal(size=k)
    return v / np.linalg.norm(v)


@exercise("05-plane-distance", points=2,
          reference={"plane_distance_jacobian": "labkit.control.distances:point_plane_distance"})
def plane(rng):
    f = "plane_distance_jacobian"
    yield case("the notebook's wall, identity Jacobian", f, [0.9, 0.1, 0.2], np.eye(3), [-1.0, 0.0, 0.0], -1.05,
               compare=TOL)
    yield case("a point on the table plane", f, [0.3, -0.2, 0.75], np.eye(3), [0.0, 0.0, 1.0], 0.75, compare=TOL)
    yield case("below the plane: negative distance", f, [0.0, 0.0, 0.5], np.eye(3), [0.0, 0.0, 1.0], 0.75,
               compare=TOL)
    yield case("a one-joint Jacobian", f, [1.0, 2.0, 3.0], [[0.5], [0.0], [-1.0]], [0.0, 0.6, 0.8], 1.0,
               compare=TOL)
    for i, n in enumerate((2, 3, 6, 7, 6)):
        yield case(f"random point, plane and {n}-joint Jacobian #{i}", f, rng.normal(size=3),
                   rng.normal(size=(3, n)), unit(rng), float(rng.normal()), compare=TOL)


@exercise("05-line-distance", points=2,
          reference={"line_distance_jacobian": "labkit.control.distances:point_line_distance"})
def line(rng):
    f = "line_distance_jacobian"
    yield case("the notebook's vertical line", f, [0.3, 0.4, 2.0], np.eye(3), [0.0, 0.0, 0.0], [0.0, 0.0, 1.0],
               compare=TOL)
    yield case("a point on the line: D = 0, J_D = 0", f, [0.62, 0.0, 1.3], np.eye(3), [0.62, 0.0, 0.0],
               [0.0, 0.0, 1.0], compare=TOL)
    yield case("a horizontal line, the point beside it", f, [1.0, 1.0, 1.0], np.arange(9.0).reshape(3, 3),
               [0.0, 0.0, 1.0], [1.0, 0.0, 0.0], compare=TOL)
    for i, n in enumerate((2, 3, 6, 7, 6)):
        yield case(f"random point, line and {n}-joint Jacobian #{i}", f, rng.normal(size=3),
                   rng.normal(size=(3, n)), rng.normal(size=3), unit(rng), compare=TOL)


@exercise("05-cylinder-switch", points=3,
          reference={"cylinder_switch_rows": "labkit.control.vfi:semi_cylinder_rows"},
          forbid=["labkit.control.vfi:cylinder_rows"])
def cylinder(rng):
    f = "cylinder_switch_rows"
    J1, J2 = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    yield case("beside the object, below its top: side row only", f, 0.04, J1, 0.01, -0.2, J2, 2.0, compare=TOL)
    yield case("above the top, within the radius: top row only", f, 0.0025, J1, 0.01, 0.1, J2, 2.0, compare=TOL)
    yield case("above the top, outside the radius: both off", f, 0.04, J1, 0.01, 0.1, J2, 2.0, compare=TOL)
    yield case("inside the forbidden zone: both rows on", f, 0.0025, J1, 0.01, -0.05, J2, 2.0, compare=TOL)
    yield case("exactly on the cutting plane: side row off", f, 0.04, J1, 0.01, 0.0, J2, 1.0, compare=TOL)
    yield case("exactly on the radius: top row off", f, 0.01, J1, 0.01, 0.1, J2, 1.0, compare=TOL)
    for i in range(8):
        n = int(rng.integers(2, 8))
        R2 = float(rng.uniform(0.001, 0.05))
        D = float(R2 * rng.uniform(0.2, 2.0))
        d_top = float(rng.uniform(-0.3, 0.3))
        yield case(f"random point, cylinder and {n}-joint Jacobians #{i}", f, D, rng.normal(size=n), R2, d_top,
                   rng.normal(size=n), float(rng.uniform(0.5, 10.0)), compare=TOL)
