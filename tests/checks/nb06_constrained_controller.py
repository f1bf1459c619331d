"""Hidden checks of notebook 06 (the constrained kinematic controller, eq. 2-3): the W, w
of eq. (3) for a list of planes, and the QP of eq. (2), against :mod:`labkit.control`.
A QP answer is judged by feasibility and optimality (any correct solver passes)."""
import warnings

import numpy as np

from labkit.control.geometry import Plane
from labkit.control.qp import solve_eq2
from labkit.control.vfi import plane_rows
from labkit.grading.checks import close, describe, each, exercise, raises, same_motions

NOTEBOOK = "06_constrained_controller.ipynb"


def reference_rows(p, J_t, planes, d_safe, eta):
    if not planes:
        return np.zeros((0, np.shape(J_t)[1])), np.zeros(0)
    return plane_rows(p, J_t, [Plane(np.asarray(n, dtype=float), c) for n, c in planes], d_safe, eta)


def unit(rng):
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


@exercise("06-assemble", points=1, reference={"assemble_plane_rows": "labkit.control.vfi:plane_rows"},
          forbid=["labkit.control.vfi:region_rows"])
def assemble(rng):
    f, tol = "assemble_plane_rows", close(atol=1e-9, rtol=1e-9)
    named = [([0.0, 0.0, 1.0], np.eye(3), [((0.0, 0.0, 1.0), 0.5)], 0.1, 1.0),   # one plane below the point
             ([0.9, 0.0, 0.3], np.eye(3), [((-1.0, 0.0, 0.0), -1.05), ((0.0, 0.0, 1.0), -0.15)], 0.02, 2.0)]
    yield each("one plane below the point; the notebook's wall and floor, in order", f, named,
               expect=[reference_rows(*a) for a in named], compare=tol)
    randoms = []
    for _ in range(16):
        k, n = int(rng.integers(1, 6)), int(rng.integers(2, 8))
        planes = [(tuple(unit(rng)), float(rng.normal())) for _ in range(k)]
        randoms.append((rng.normal(size=3), rng.normal(size=(3, n)), planes, float(rng.uniform(0.005, 0.05)),
                        float(rng.uniform(0.5, 10))))
    yield each("random points, 1 to 5 planes, 2 to 7 joints", f, randoms, expect=[reference_rows(*a) for a in randoms],
               compare=tol, weight=2)


def objective(x, J, x_tilde, eta, lam):
    r = J @ x + eta * x_tilde
    return float(r @ r + lam * x @ x)


def qp_compare(got, problem):
    """Feasible (to 1e-4, what a QP solver at its default tolerances reaches) and as good
    as labkit's minimiser (to 1e-4 relative); a wrong formulation misses by far more."""
    x_ref, J, x_tilde, W, w, eta, lam, qd_max = problem
    try:
        x = np.asarray(got, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        return f"returned {describe(got)}, which is not a vector"
    if x.shape != x_ref.shape:
        return f"returned shape {x.shape}, expected shape {x_ref.shape}"
    if not np.all(np.isfinite(x)):
        return f"returned {describe(x)}, which is not finite"
    slack = max(float(np.max(W @ x - w, initial=-np.inf)), float(np.max(np.abs(x) - qd_max)))
    if slack > 1e-4:
        return f"returned {describe(x)}, which violates a constraint by {slack:.3g}"
    f, f_ref = objective(x, J, x_tilde, eta, lam), objective(x_ref, J, x_tilde, eta, lam)
    if f > f_ref + 1e-4 * (1.0 + abs(f_ref)):
        return f"returned {describe(x)}, which is feasible but not the minimiser (its cost is too high)"
    return None


def problem(J, x_tilde, W, w, eta, lam, qd_max):
    J, W = np.atleast_2d(np.asarray(J, dtype=float)), np.asarray(W, dtype=float).reshape(-1, np.shape(J)[-1])
    qd_max, w, x_tilde = (np.asarray(v, dtype=float) for v in (qd_max, w, x_tilde))
    x_ref = solve_eq2(J, x_tilde, W, w, eta, lam, lower=-qd_max, upper=qd_max)
    return (x_ref, J, x_tilde, W, w, eta, lam, qd_max)


def plainly_solvable(J, x_tilde, W, w, eta, lam, qd_max) -> bool:
    """Does cvxpy's default solver, on the notebook's plain formulation, solve it? (A
    hidden case must not hinge on a solver's iteration limit.)"""
    import cvxpy as cp

    x = cp.Variable(np.shape(J)[1])
    cost = cp.sum_squares(J @ x + eta * x_tilde) + lam * cp.sum_squares(x)
    problem = cp.Problem(cp.Minimize(cost), [x <= qd_max, x >= -qd_max, W @ x <= w])
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "solution may be inaccurate": then it is not OPTIMAL
            problem.solve()
    except cp.SolverError:
        return False
    return problem.status == cp.OPTIMAL


@exercise("06-qp", points=2, reference={"solve_qp": "labkit.control.qp:solve_eq2"},
          forbid=["labkit.control.qp:CvxpyQP", "labkit.control.qp:OsqpQP", "labkit.control.controller:Controller"])
def qp(rng):
    f = "solve_qp"
    named = [([[1.0, 0.0]], [0.5], [[1.0, 0.0]], [-0.6], 1.0, 0.01, [1.0, 1.0]),          # a binding VFI row
             ([[1.0, 0.0]], [5.0], np.zeros((0, 2)), np.zeros(0), 1.0, 0.0, [1.0, 1.0]),   # the velocity limit binds
             (np.eye(3), [0.1, -0.2, 0.05], np.zeros((0, 3)), np.zeros(0), 2.0, 0.0, [1.0, 1.0, 1.0]),  # inside
             ([[1.0, 1.0]], [1.0], np.zeros((0, 2)), np.zeros(0), 1.0, 2.0, [5.0, 5.0])]   # heavy damping
    yield each("a binding VFI row, the velocity limit, an inner optimum, heavy damping", f, named,
               expect=[problem(*a) for a in named], compare=qp_compare)
    randoms = []
    while len(randoms) < 12:
        k, n, m = int(rng.integers(1, 4)), int(rng.integers(2, 7)), int(rng.integers(1, 6))
        lam = float(rng.uniform(0.001, 0.05)) if len(randoms) % 2 else float(rng.uniform(0.5, 3.0))
        args = (rng.normal(size=(k, n)), rng.normal(size=k), rng.normal(size=(m, n)),
                rng.uniform(0.01, 0.5, size=m), float(rng.uniform(0.5, 5)), lam,
                rng.uniform(0.3, 1.0, size=n))
        if plainly_solvable(*args):
            randoms.append(args)
    yield each("random eq. (2): 1-3 task rows, 2-6 joints, 1-5 VFI rows, light and heavy damping", f, randoms,
               expect=[problem(*a) for a in randoms], compare=qp_compare, weight=2)
    yield raises("contradictory rows: infeasible", f, [[1.0, 0.0]], [0.0], [[1.0, 0.0], [-1.0, 0.0]],
                 [-0.5, -0.5], 1.0, 0.1, [1.0, 1.0], error=ValueError)
    yield raises("a row beyond the velocity limits: infeasible", f, [[0.0, 1.0]], [0.0], [[1.0, 0.0]],
                 [-2.0], 1.0, 0.01, [1.0, 1.0], error=ValueError)


def link_ends_rows(q, link, normal, offset, d_safe, eta):
    """Eq. (3) at the two ends of a planar link and the velocity limits: the motions that keep
    every point of the straight link safe (the distance is affine along it)."""
    from labkit.robot import planar

    arm = planar()
    frames, n = arm.frames(q), np.asarray(normal, dtype=float)
    ends = [frames[e][:3, 3] for e in (link - 1, link)]
    W = [-n @ arm.jacobian(q, point=p, link=link)[:3] for p in ends]
    return np.array(W), np.array([eta * (n @ p - offset - d_safe) for p in ends]), -arm.qd_max, arm.qd_max


def closed_loop_states(shelf, every: int = 40):
    """States of the planar arm's runs to the notebook's goal with its control points: without
    the shelf's rows (link 2 goes below the shelf from t = 4.5 s) and with them for link 2."""
    from labkit.control import Controller, viz
    from labkit.control.qp import QP
    from labkit.robot import planar

    arm, goal, states = planar(), viz.planar_goal(), []
    for with_rows in (False, True):
        ctl = Controller(arm, eta=2.0, lam=0.01, d_safe=0.02, point_down=False, max_approach=0.3, points=arm.points)
        q = viz.PLANAR_Q0.copy()
        for k in range(600):
            qp, _ = ctl.assemble(q, goal)
            if with_rows:
                W, w, *_ = link_ends_rows(q, 2, *shelf, 0.02, 2.0)
                qp = QP(qp.A, qp.b, qp.lam, np.vstack([qp.W, W]), np.concatenate([qp.w, w]), qp.lower, qp.upper)
            if k % every == 0:
                states.append(q.copy())
            sol = ctl.solve(qp)
            q = q + 0.01 * (sol.x if sol.status == "optimal" else 0.0)
    return states


@exercise("06-link-shelf", points=2)
def link_shelf(rng):
    """A design graded by what the rows allow (labkit.grading.checks.same_motions): exactly the
    joint velocities with which no point of the link approaches the plane faster than eq. (3)."""
    from labkit.robot import planar

    f, shelf = "link_shelf_rows", ((0.0, 0.0, 1.0), 0.34)
    runs = [(q, 2, *shelf, 0.02, 2.0) for q in closed_loop_states(shelf)]
    yield each("the notebook's shelf and link 2, along closed-loop runs (above and below the shelf)", f, runs,
               expect=[link_ends_rows(*a) for a in runs], compare=same_motions, weight=2)
    arm, randoms = planar(), []
    while len(randoms) < 24:
        q, link = arm.random_q(rng), int(rng.integers(1, 4))
        normal = unit(rng)
        normal[1] = 0.0                       # planes across the arm's x-z plane
        normal /= np.linalg.norm(normal)
        offset = float(rng.uniform(-0.6, -0.05))   # the base (frame 0, the origin) stays on the allowed side
        randoms.append((q, link, tuple(normal), offset, float(rng.uniform(0.0, 0.05)), float(rng.uniform(0.5, 8.0))))
    yield each("random states, links 1-3, tilted planes, d_safe and eta", f, randoms,
               expect=[link_ends_rows(*a) for a in randoms], compare=same_motions, weight=2)
