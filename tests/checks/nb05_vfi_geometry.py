"""Hidden checks of notebook 05 (VFI geometry, paper §2.2 / Marinho et al.): the signed
plane distance, the squared line distance and their Jacobians, and the switch of the
semi-infinite cylinder (eq. 4-6), against :mod:`labkit.control`."""
import numpy as np

from labkit.grading.checks import close, each, exercise, respects_vfi

NOTEBOOK = "05_vfi_geometry.ipynb"
TOL = close(atol=1e-9, rtol=1e-9)


def unit(rng, k=3):
    v = rng.normal(size=k)
    return v / np.linalg.norm(v)


@exercise("05-plane-distance", points=1,
          reference={"plane_distance_jacobian": "labkit.control.distances:point_plane_distance"})
def plane(rng):
    f = "plane_distance_jacobian"
    named = [([0.9, 0.1, 0.2], np.eye(3), [-1.0, 0.0, 0.0], -1.05),   # the notebook's wall
             ([0.3, -0.2, 0.75], np.eye(3), [0.0, 0.0, 1.0], 0.75),   # a point on the table plane
             ([0.0, 0.0, 0.5], np.eye(3), [0.0, 0.0, 1.0], 0.75),     # below the plane: negative distance
             ([1.0, 2.0, 3.0], [[0.5], [0.0], [-1.0]], [0.0, 0.6, 0.8], 1.0)]  # a one-joint Jacobian
    yield each("the notebook's wall, the table plane, below it, one joint", f, named, compare=TOL)
    randoms = [(rng.normal(size=3), rng.normal(size=(3, n)), unit(rng), float(rng.normal()))
               for n in rng.integers(1, 8, size=20)]
    yield each("random points, planes and Jacobians of 1 to 7 joints", f, randoms, compare=TOL, weight=2)


@exercise("05-line-distance", points=2,
          reference={"line_distance_jacobian": "labkit.control.distances:point_line_distance"})
def line(rng):
    f = "line_distance_jacobian"
    named = [([0.3, 0.4, 2.0], np.eye(3), [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]),          # the notebook's vertical line
             ([0.62, 0.0, 1.3], np.eye(3), [0.62, 0.0, 0.0], [0.0, 0.0, 1.0]),        # on the line: D = 0, J_D = 0
             ([1.0, 1.0, 1.0], np.arange(9.0).reshape(3, 3), [0.0, 0.0, 1.0], [1.0, 0.0, 0.0])]  # a horizontal line
    yield each("the notebook's vertical line, a point on a line, a horizontal line", f, named, compare=TOL)
    randoms = [(rng.normal(size=3), rng.normal(size=(3, n)), rng.normal(size=3), unit(rng))
               for n in rng.integers(1, 8, size=20)]
    yield each("random points, lines and Jacobians of 1 to 7 joints", f, randoms, compare=TOL, weight=2)


@exercise("05-cylinder-switch", points=2,
          reference={"cylinder_switch_rows": "labkit.control.vfi:semi_cylinder_rows"},
          forbid=["labkit.control.vfi:cylinder_rows"])
def cylinder(rng):
    f = "cylinder_switch_rows"
    J1, J2 = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    named = [(0.04, J1, 0.01, -0.2, J2, 2.0),     # beside the object, below its top: side row only
             (0.0025, J1, 0.01, 0.1, J2, 2.0),    # above the top, within the radius: top row only
             (0.04, J1, 0.01, 0.1, J2, 2.0),      # above the top, outside the radius: both off
             (0.0025, J1, 0.01, -0.05, J2, 2.0),  # inside the forbidden zone: both rows on
             (0.04, J1, 0.01, 0.0, J2, 1.0),      # exactly on the cutting plane: side row off
             (0.01, J1, 0.01, 0.1, J2, 1.0)]      # exactly on the radius: top row off
    yield each("beside, above within and outside the radius, inside; exactly on the plane and on the radius", f,
               named, compare=TOL)
    randoms = []
    for _ in range(40):
        n, R2 = int(rng.integers(2, 8)), float(rng.uniform(0.001, 0.05))
        D = R2 if rng.random() < 0.15 else float(R2 * rng.uniform(0.2, 2.0))   # now and then exactly on the radius
        d_top = 0.0 if rng.random() < 0.15 else float(rng.uniform(-0.3, 0.3))  # ... or on the cutting plane
        randoms.append((D, rng.normal(size=n), R2, d_top, rng.normal(size=n), float(rng.uniform(0.5, 10.0))))
    yield each("random points, cylinders and Jacobians (some exactly on the radius or the plane)", f, randoms,
               compare=TOL, weight=2)


def ball_vfi(p, J_t, centre, radius, d_safe, eta):
    """Eq. (3) for the plain distance d = |p - centre| to a ball: (J_d, d - radius - d_safe, eta)
    and the velocity box |q_dot| <= 1 (what :func:`labkit.grading.checks.respects_vfi` needs)."""
    r = np.asarray(p, dtype=float) - np.asarray(centre, dtype=float)
    d, n = float(np.linalg.norm(r)), np.shape(J_t)[1]
    return r @ np.asarray(J_t, dtype=float) / d, d - radius - d_safe, eta, -np.ones(n), np.ones(n)


@exercise("05-sphere-row", points=2)
def sphere(rng):
    """A design graded by what the rows allow: safe (eq. 3 on the plain distance) and, at a safe
    point, not blocking any motion that does not approach the ball (plain or squared rows pass)."""
    f = "sphere_rows"
    named = [([0.4, 0.0, 0.67], np.eye(3), [0.55, 0.0, 0.95], 0.1, 0.02, 2.0),       # well outside
             ([0.55, 0.0, 0.83], np.eye(3), [0.55, 0.0, 0.95], 0.1, 0.02, 2.0),      # on the margin
             ([0.6, 0.0, 0.92], np.eye(3), [0.55, 0.0, 0.95], 0.1, 0.02, 2.0)]       # inside the ball
    yield each("well outside, on the margin, inside the ball (identity Jacobian)", f, named,
               expect=[ball_vfi(*a) for a in named], compare=respects_vfi)
    randoms = []
    for k in range(30):
        n, radius, d_safe = int(rng.integers(2, 8)), float(rng.uniform(0.05, 0.3)), float(rng.uniform(0.0, 0.05))
        centre = rng.normal(size=3)
        # outside, just outside the margin, and inside the ball, in turn
        d = (radius + d_safe) * (float(rng.uniform(1.2, 4.0)), float(rng.uniform(1.0, 1.1)), float(rng.uniform(0.3, 0.95)))[k % 3]
        p = centre + d * unit(rng)
        randoms.append((p, rng.normal(size=(3, n)), centre, radius, d_safe, float(rng.uniform(0.5, 10.0))))
    yield each("random balls, points outside, near the margin and inside, Jacobians of 2 to 7 joints", f, randoms,
               expect=[ball_vfi(*a) for a in randoms], compare=respects_vfi, weight=2)
