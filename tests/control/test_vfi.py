"""VFI rows: sign conventions, the cylinder switch, joint rows vs the joint box."""
import numpy as np
import pytest

from labkit.control import Cylinder, Plane, Region
from labkit.control.vfi import (cylinder_rows, joint_box, joint_limit_rows, joint_velocity_rows, keep_in,
                                keep_out, plane_rows, region_rows, semi_cylinder_rows)
from labkit.robot import jaco

I3 = np.eye(3)  # a robot whose point moves with q_dot directly (J_t = I)


def test_keep_out_bounds_the_approach_rate_by_eta():
    table = Plane.horizontal(0.0)
    W, w = plane_rows([0, 0, 0.12], I3, [table], d_safe=0.02, eta=2.0)
    # Moving down at 0.2 m/s is exactly eta (d - d_safe) = 0.2: allowed; faster is not.
    assert W @ [0, 0, -0.2] <= w + 1e-12 and not W @ [0, 0, -0.21] <= w
    assert W @ [0, 0, 5.0] <= w  # receding is always allowed
    # Already inside the margin: the row demands moving out at eta * violation.
    W, w = plane_rows([0, 0, 0.01], I3, [table], d_safe=0.02, eta=2.0)
    assert not W @ [0, 0, 0.0] <= w and W @ [0, 0, 0.02] <= w + 1e-12


def test_keep_in_bounds_the_departure_rate():
    D, J = 0.04, np.array([[2 * 0.2, 0, 0]])  # squared distance 0.2^2 to a point, safe 0.3^2
    W, w = keep_in(D, J, 0.09, eta=1.0)
    assert W @ [0.05 / 0.4, 0, 0] <= w + 1e-12 and not W @ [0.06 / 0.4, 0, 0] <= w
    Wo, wo = keep_out(D, J, 0.09, eta=1.0)
    assert np.allclose(Wo, -W) and np.allclose(wo, -w)


def test_region_rows_pull_in_and_cap_the_demand():
    box = Region([1.0, 0.0, 0.0], [0.2, 0.2, 0.2])
    W, w = region_rows([0.0, 0.0, 0.0], I3, box, d_safe=0.02, eta=1.0)
    assert w[1] == pytest.approx(-(0.9 + 0.02)) and not np.all(W @ np.zeros(3) <= w)
    W, w = region_rows([0.0, 0.0, 0.0], I3, box, d_safe=0.02, eta=1.0, max_approach=0.1)
    assert w[1] == pytest.approx(-0.1) and np.all(W @ [0.1, 0, 0] <= w + 1e-12)
    W, w = region_rows([1.0, 0.0, 0.5], I3, box, d_safe=0.02, eta=1.0)
    assert np.all(w > 0)  # inside: q_dot = 0 is feasible


@pytest.mark.parametrize("p, side_on, top_on", [
    ([0.3, 0.0, 0.2], True, False),   # beside the object, below the top
    ([0.05, 0.0, 0.8], False, True),  # above the object, within the radius
    ([0.3, 0.0, 0.8], False, False),  # above and outside: free
    ([0.05, 0.0, 0.2], True, True),   # inside the forbidden zone: both push out
])
def test_cylinder_switch(p, side_on, top_on):
    cyl = Cylinder.vertical([0.0, 0.0], radius=0.1, top_height=0.5)
    W, w = cylinder_rows(p, I3, [cyl], eta=1.0)
    assert W.shape == (2, 3)
    assert np.any(W[0] != 0) == side_on and np.any(W[1] != 0) == top_on
    if not side_on:
        assert w[0] == 0.0
    if side_on:
        r2 = p[0] ** 2 + p[1] ** 2
        assert w[0] == pytest.approx(r2 - 0.01) and np.allclose(W[0], [-2 * p[0], -2 * p[1], 0])
    if top_on:
        assert w[1] == pytest.approx(p[2] - 0.5) and np.allclose(W[1], [0, 0, -1])


def test_semi_cylinder_rows_stack_several_cylinders():
    D, JD = np.array([0.04, 0.0001]), np.array([[1.0, 0.0], [0.0, 1.0]])
    W, w = semi_cylinder_rows(D, JD, np.array([0.01, 0.01]), np.array([-0.1, 0.2]), np.ones((2, 2)), 1.0)
    assert W.shape == (4, 2)
    assert np.any(W[0]) and not np.any(W[1])        # sides: first below, second above
    assert not np.any(W[2]) and np.any(W[3])        # tops: first outside, second within


def test_joint_box_is_the_intersection_of_the_joint_rows():
    arm, rng = jaco(), np.random.default_rng(2)
    for _ in range(50):
        q = arm.random_q(rng)
        lower, upper = joint_box(arm, q, eta=1.5)
        W = np.vstack([joint_velocity_rows(arm)[0], joint_limit_rows(arm, q, 1.5)[0]])
        w = np.concatenate([joint_velocity_rows(arm)[1], joint_limit_rows(arm, q, 1.5)[1]])
        # Each bound is the tightest row on that joint.
        for i in range(arm.n):
            up = min(w[k] for k in range(len(w)) if W[k, i] == 1)
            lo = max(-w[k] for k in range(len(w)) if W[k, i] == -1)
            assert upper[i] == pytest.approx(up) and lower[i] == pytest.approx(lo)
    assert joint_limit_rows(arm, q, 1.0)[0].shape == (4, 6)  # only J2, J3 have limits


def test_joint_box_shortcut_equals_the_clipped_dampers_near_and_far_from_the_limits():
    """JointBox skips the clip where neither damper binds; on a sweep through every limit, its
    free-range edges and beyond, it equals ``clip(eta (limit - q), -qd_max, qd_max)`` computed here."""
    from labkit.control.vfi import JointBox

    arm, eta = jaco(), 1.5
    box, limited = JointBox(arm, eta), np.isfinite(arm.q_min)
    mid = np.zeros(arm.n)
    mid[limited] = (arm.q_min[limited] + arm.q_max[limited]) / 2
    for j in np.flatnonzero(limited):
        edges = [arm.q_min[j], arm.q_max[j], arm.q_min[j] + arm.qd_max[j] / eta, arm.q_max[j] - arm.qd_max[j] / eta]
        for x in np.concatenate([np.linspace(arm.q_min[j] - 0.3, arm.q_max[j] + 0.3, 401), edges,
                                 np.nextafter(edges, np.inf), np.nextafter(edges, -np.inf)]):
            q = mid.copy()
            q[j] = x
            lower, upper = box(q.tolist())
            np.testing.assert_allclose(lower, np.clip(eta * (arm.q_min - q), -arm.qd_max, arm.qd_max), rtol=0, atol=1e-15)
            np.testing.assert_allclose(upper, np.clip(eta * (arm.q_max - q), -arm.qd_max, arm.qd_max), rtol=0, atol=1e-15)
    lower, upper = box(mid.tolist())
    with pytest.raises(ValueError):  # the shared arrays of the free range cannot be changed by a caller
        lower[0] = 1.0
    lower, _ = joint_box(arm, np.zeros(arm.n) + 3.0, 1.5)
    lower[0] = 1.0  # the function's answer is the caller's own


def test_damper_stops_at_the_limit():
    arm = jaco()
    q = arm.q_max.copy()
    q[np.isinf(q)] = 0.0
    lower, upper = joint_box(arm, q, eta=1.0)
    assert upper[1] == 0.0 and upper[2] == 0.0 and lower[1] < 0


def test_row_pass_equals_the_row_builders_point_by_point():
    """The vectorised pass against region_rows / plane_rows / cylinder_rows applied to each point,
    with the primitives inflated by the point's radius (planes moved out, cylinders widened and raised)."""
    from labkit.control import Line
    from labkit.control.vfi import RowPass

    rng = np.random.default_rng(1)
    region = Region([0.3, 0.1, 0.5], [0.2, 0.3, 0.2])
    keep = [Plane.horizontal(0.2, "table"), Plane([0, 1.0, 0], -0.5, "wall")]
    cylinders = [Cylinder.vertical([0.4, 0.0], 0.07, 0.35, "a"), Cylinder.vertical([0.0, 0.3], 0.05, 0.4, "b"),
                 Cylinder(Line([0, 0, 0], [0.3, 0.1, 1.0]), 0.04, Plane([0.1, 0, 1.0], 0.5), "tilted")]
    radii = [0.05, 0.03, 0.08]
    # extra rows: the end effector's height (gain 2) and two rows on the axis (stacked row 4), one with an offset
    extra = [(0, np.array([0, 0, 1.0]), 0.45, 2.0), (4, np.array([1.0, 0, 0]), 0.0, 3.0),
             (4, np.array([0, 0, 0.5]), -0.5, 2.0)]
    rows = RowPass(region, keep, cylinders, radii, 0.02, 2.0, 0.15, extra)
    worst, switched = 0.0, 0
    for _ in range(300):
        P = rng.uniform([-0.2, -0.3, 0.0], [0.6, 0.5, 0.7], (4, 3))
        J = rng.normal(size=(5, 3, 6))
        a = rng.normal(size=3)
        a /= np.linalg.norm(a)
        W, w, A, b, gap, on = rows(np.vstack([np.hstack([P, np.ones((4, 1))]), [*a, 0.0]]), J)
        blocks = [region_rows(P[0], J[0], region, 0.02, 2.0, 0.15)]
        for k, r in enumerate([0.0] + radii):
            blocks.append(plane_rows(P[k], J[k], [Plane(p.normal, p.offset + r) for p in keep], 0.02, 2.0))
            inflated = [Cylinder(c.axis, c.radius + r, Plane(c.top.normal, c.top.offset + r), c.name) for c in cylinders]
            blocks.append(cylinder_rows(P[k], J[k], inflated, 2.0))
        W_ref, w_ref = np.vstack([x for x, _ in blocks]), np.concatenate([y for _, y in blocks])
        A_ref = np.array([J[0, 2], J[4, 0], 0.5 * J[4, 2]])
        b_ref = np.array([2.0 * (P[0, 2] - 0.45), 3.0 * a[0], 2.0 * (0.5 * a[2] + 0.5)])
        worst = max(worst, np.abs(W - W_ref).max(), np.abs(w - w_ref).max(), np.abs(A - A_ref).max(),
                    np.abs(b - b_ref).max())
        is_plane = np.array([True] * 4 + ([True] * len(keep) + [False] * 2 * len(cylinders)) * (1 + len(radii)))
        assert np.array_equal(on, is_plane | np.any(W_ref != 0, axis=1))  # a cylinder row is on where it binds
        switched += int((~on).sum())
    assert worst <= 1e-12 and switched > 1000
