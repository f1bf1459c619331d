"""Eq. (2): the three backends agree, rows hold, failures give a safe, readable command; control points."""
import numpy as np
import pytest

from labkit.control import Controller, Goal, Plane, Region, solve_eq2
from labkit.control import qp as qpmod
from labkit.control.qp import QP, CvxpyQP, DaqpQP, OsqpQP
from labkit.errors import ControlError
from labkit.robot.dh import ControlPoint


def random_states(paper, count, seed):
    rng = np.random.default_rng(seed)
    names = paper.scene.location_names
    ctl = Controller(paper.arm)
    for _ in range(count):
        q = paper.q_ready + rng.uniform(-1.0, 1.0, 6)
        goal = paper.goal(names[rng.integers(len(names))], paper.top + rng.uniform(0.05, 0.3))
        yield ctl.assemble(q, goal)[0]


def test_backends_agree_and_osqp_respects_every_row(paper):
    osqp_solvers, cvx_solvers = {}, {}
    worst_dx, worst_violation, active, compared = 0.0, 0.0, 0, 0
    for qp in random_states(paper, 300, seed=5):
        shape = (6, qp.A.shape[0], qp.W.shape[0])
        a = osqp_solvers.setdefault(shape, OsqpQP(*shape)).solve(qp)
        b = cvx_solvers.setdefault(shape, CvxpyQP(*shape)).solve(qp)
        assert a.status == b.status, (a.detail, b.detail)
        if a.status != "optimal":
            continue
        compared += 1
        worst_dx = max(worst_dx, np.abs(a.x - b.x).max())
        worst_violation = max(worst_violation, qp.violation(a.x))
        active += int(np.any(qp.W @ a.x - qp.w > -1e-6))
    assert compared >= 250 and active >= 100  # many states with active VFI rows
    assert worst_dx <= 1e-4, worst_dx
    assert worst_violation <= 1e-4, worst_violation


def test_step_results_are_consistent(paper):
    ctl = Controller(paper.arm)
    goal = paper.goal("heat", paper.top + 0.15)
    r = ctl.step(paper.q_ready, goal)
    assert r.status == "optimal" and r.ok and r.qdot.shape == (6,)
    assert r.names == goal.row_names() and len(r.names) == len(r.clearance) == len(r.residual)
    assert r.task_error == pytest.approx(r.position[2] - goal.height)
    assert np.all(r.residual >= -1e-6)
    assert np.all(np.abs(r.qdot) <= paper.arm.qd_max + 1e-12)


def test_deliberately_infeasible_rows_give_a_safe_stop(paper):
    ctl = Controller(paper.arm)
    pose = paper.arm.ee_pose(paper.q_ready)
    z = pose[2, 3]
    # Two keep-out planes whose allowed sides do not meet around the end effector: it is
    # inside both margins, so one row demands moving up and the other moving down.
    squeeze = (Plane.horizontal(z - 0.01, "floor"), Plane([0, 0, -1.0], -(z + 0.01), "ceiling"))
    goal = Goal(Region(pose[:3, 3], [0.3, 0.3, 0.3]), z, squeeze)
    for backend in ("daqp", "osqp", "cvxpy"):
        for points in ((), paper.arm.points):
            r = Controller(paper.arm, d_safe=0.05, backend=backend, points=points).step(paper.q_ready, goal)
            assert r.status == "infeasible-safe-stop" and not r.ok, (backend, r.detail)
            assert np.array_equal(r.qdot, np.zeros(6))
            assert "infeasible" in r.detail
    del ctl


def test_solver_failure_gives_a_safe_stop(paper, monkeypatch):
    class Broken:
        def __init__(self, n, k, m):
            pass

        def solve(self, qp):
            return qpmod.Solution(None, "failed", "broken: NaN", 0.0)

    monkeypatch.setitem(qpmod.BACKENDS, "broken", Broken)
    monkeypatch.setattr("labkit.control.controller.BACKENDS", qpmod.BACKENDS)
    r = Controller(paper.arm, backend="broken").step(paper.q_ready, paper.goal("heat", paper.top + 0.1))
    assert r.status == "solver-failed" and np.array_equal(r.qdot, np.zeros(6)) and "NaN" in r.detail


def test_osqp_stall_falls_back_and_nan_is_reported_not_returned():
    rng = np.random.default_rng(0)
    W = rng.normal(size=(30, 6))
    x0 = rng.uniform(-0.5, 0.5, 6)
    qp = QP(rng.normal(size=(4, 6)), 5 * rng.normal(size=4), 1e-3, W, W @ x0 + 0.01, -np.ones(6), np.ones(6))
    sol = OsqpQP(6, 4, 30, max_iter=3).solve(qp)  # ADMM cannot converge in 3 iterations
    assert sol.status == "optimal" and "fallback" in sol.detail and qp.violation(sol.x) <= 1e-6
    exact = CvxpyQP(6, 4, 30).solve(qp)
    assert np.allclose(sol.x, exact.x, atol=1e-6)
    bad = QP(qp.A, qp.b * np.nan, 1e-3, W, qp.w, -np.ones(6), np.ones(6))
    for solver in (OsqpQP(6, 4, 30), CvxpyQP(6, 4, 30)):
        sol = solver.solve(bad)
        assert sol.x is None and sol.status == "failed"


def test_relaxation_keeps_moving_when_the_region_demand_is_too_fast(paper):
    # A far region and a huge approach cap: eq. (2) is infeasible under the velocity limits.
    goal, commands = paper.goal("cool", paper.top + 0.1), {}
    for backend in ("daqp", "osqp", "cvxpy"):
        r = Controller(paper.arm, eta=10.0, max_approach=5.0, backend=backend).step(paper.q_ready, goal)
        assert r.status == "relaxed" and r.ok and np.any(r.qdot != 0), backend
        assert np.all(r.residual[4:] >= -1e-6)  # only the region rows are softened
        commands[backend] = r.qdot
    assert np.abs(commands["daqp"] - commands["cvxpy"]).max() <= 1e-4
    assert np.abs(commands["osqp"] - commands["cvxpy"]).max() <= 1e-4


def test_daqp_failure_falls_back_and_nan_is_reported_not_returned():
    rng = np.random.default_rng(0)
    W = rng.normal(size=(30, 6))
    qp = QP(rng.normal(size=(4, 6)), 5 * rng.normal(size=4), 1e-3, W, W @ rng.uniform(-0.5, 0.5, 6) + 0.01,
            -np.ones(6), np.ones(6))
    sol = DaqpQP(6, 4, 30, iter_limit=1).solve(qp)  # the active set cannot be found in one iteration
    assert sol.status == "optimal" and "fallback" in sol.detail and qp.violation(sol.x) <= 1e-6
    exact = DaqpQP(6, 4, 30).solve(qp)
    assert exact.detail == "daqp: optimal" and np.abs(sol.x - exact.x).max() <= 1e-6
    bad = QP(qp.A, qp.b * np.nan, 1e-3, W, qp.w, -np.ones(6), np.ones(6))
    sol = DaqpQP(6, 4, 30).solve(bad)
    assert sol.x is None and sol.status == "failed" and "finite" in sol.detail


def random_goals(paper, rng):
    names = paper.scene.location_names
    return paper.goal(names[rng.integers(len(names))], paper.top + rng.uniform(0.05, 0.3))


@pytest.mark.parametrize("with_points", [False, True])
def test_daqp_agrees_with_cvxpy_on_1000_random_states(paper, with_points):
    """Whole steps (status and command) on 1000 random states, with and without the arm's points."""
    points = paper.arm.points if with_points else ()
    fast, exact = Controller(paper.arm, points=points), Controller(paper.arm, backend="cvxpy", points=points)
    rng = np.random.default_rng(13)
    worst_dx, worst_row, statuses, active = 0.0, 0.0, {}, 0
    for _ in range(1000):
        q, goal = paper.q_ready + rng.uniform(-1.0, 1.0, 6), random_goals(paper, rng)
        a, b = fast.step(q, goal), exact.step(q, goal)
        assert a.status == b.status, (a.detail, b.detail)
        statuses[a.status] = statuses.get(a.status, 0) + 1
        worst_dx = max(worst_dx, np.abs(a.qdot - b.qdot).max())
        if a.status == "optimal":
            worst_row = max(worst_row, a.qp.violation(a.qdot))
            active += bool(a.active.any())
    print(f"\n{len(points)} points: statuses {statuses}; max |qdot_daqp - qdot_cvxpy| = {worst_dx:.1e} rad/s; "
          f"max row violation {worst_row:.1e}; {active} optimal steps with an active row")
    assert worst_dx <= 1e-4 and worst_row <= 1e-6
    assert statuses["optimal"] >= 800 and statuses.get("relaxed", 0) >= 20 and active >= 300


def test_control_point_rows_are_named_and_measure_the_spheres(paper):
    """Each point row against an independent distance: sphere centre to plane / axis / top, less the radius."""
    arm, d_safe = paper.arm, 0.02
    ctl = Controller(arm, d_safe=d_safe, points=arm.points)
    goal = paper.goal("heat", paper.top + 0.1)
    own = len(goal.keep_out) + 2 * len(goal.cylinders)  # a point's rows: planes, sides, tops
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = paper.q_ready + rng.uniform(-0.8, 0.8, 6)
        r = ctl.step(q, goal)
        names = dict(zip(r.names, zip(r.clearance, r.on)))
        assert len(r.names) == len(r.clearance) == len(r.qp.w) == 4 + own * (1 + len(arm.points))
        for point, centre in zip(arm.points, arm.point_positions(q)):
            for plane in goal.keep_out:
                assert names[f"{point.name}:{plane.name}"][0] == pytest.approx(
                    plane.distance(centre) - d_safe - point.radius, abs=1e-12)
            for cyl in goal.cylinders:
                radial = np.hypot(*(centre[:2] - cyl.axis.point[:2]))  # vertical axes
                side, side_on = names[f"{point.name}:{cyl.name}:side"]
                top, top_on = names[f"{point.name}:{cyl.name}:top"]
                assert side == pytest.approx(radial - cyl.radius - point.radius, abs=1e-12)
                assert top == pytest.approx(cyl.top.distance(centre) - point.radius, abs=1e-12)
                assert side_on == (top < 0) and top_on == (side < 0)
    assert "elbow:table" in r.names and "wrist:salad:side" in r.names and "hand:pen:top" in r.names
    assert r.names[:4 + own] == goal.row_names()  # the end effector's rows first, as without points


def test_bad_control_points_raise_control_error(paper):
    with pytest.raises(ControlError, match="link 9"):
        Controller(paper.arm, points=[ControlPoint("x", 9)])
    with pytest.raises(ControlError, match="ControlPoint"):
        Controller(paper.arm, points=["elbow"])


def test_bad_inputs_raise_control_error(paper):
    ctl = Controller(paper.arm)
    goal = paper.goal("heat", paper.top + 0.1)
    with pytest.raises(ControlError, match="finite"):
        ctl.step(np.full(6, np.nan), goal)
    with pytest.raises(ControlError, match="too small"):
        ctl.step(paper.q_ready, Goal(Region([0, 0, 1], [0.03, 0.2, 0.1]), 1.0))
    with pytest.raises(ControlError, match="backend"):
        Controller(paper.arm, backend="quadprog")
    with pytest.raises(ControlError):
        Controller(paper.arm, eta=-1.0)


def test_solve_eq2_reference():
    qdot = solve_eq2([[1.0, 0.0, 0.0]], [0.4], [[-1.0, 0.0, 0.0]], [0.1], eta=1.0, lam=0.0)
    assert qdot[0] == pytest.approx(-0.1, abs=1e-6)
    with pytest.raises(ValueError):  # InfeasibleQP is a ControlError and a ValueError
        solve_eq2([[1.0, 0.0]], [0.4], [[1.0, 0.0], [-1.0, 0.0]], [-1.0, -1.0], eta=1.0, lam=0.1)


def test_the_backends_agree_along_the_benchmark_loop():
    """The 300 states of labkit bench's control loop: every backend gives the same status and command."""
    from labkit.benchmarks.control import _setup

    arm, goal, states, _ = _setup()
    ctls = {b: Controller(arm, backend=b) for b in ("daqp", "osqp", "cvxpy")}
    worst, retried = {"osqp": 0.0, "cvxpy": 0.0}, 0
    for q in states:
        r = {b: c.step(q, goal) for b, c in ctls.items()}
        assert r["daqp"].status == r["osqp"].status == r["cvxpy"].status == "optimal", [x.detail for x in r.values()]
        for b in worst:
            worst[b] = max(worst[b], np.abs(r[b].qdot - r["daqp"].qdot).max())
        retried += "default tolerances" in r["cvxpy"].detail
    print(f"\nbenchmark loop: max |qdot - qdot_daqp| {worst}; cvxpy retried at 1e-8 on {retried} states")
    assert max(worst.values()) <= 1e-6


def test_step_reports_the_yaw_error_of_a_grip_axis_goal():
    """``StepResult.yaw_error`` is the sine of the angle about the vertical from the tool's x axis
    (by the arm's own forward kinematics) to the grip axis; None for a goal without one."""
    from labkit.robot import jaco

    arm, rng = jaco(), np.random.default_rng(5)
    controller = Controller(arm)
    region = Region([0.0, -0.5, 0.8], [0.2, 0.2, 0.2])
    for _ in range(20):
        q, u = arm.random_q(rng, margin=0.2), np.append(rng.normal(size=2), 0.0)
        x = arm.ee_pose(q)[:3, 0]
        v = np.cross([0.0, 0.0, 1.0], u / np.linalg.norm(u))
        assert controller.step(q, Goal(region, grip_axis=u)).yaw_error == pytest.approx(x @ v, abs=1e-12)
        assert controller.step(q, Goal(region)).yaw_error is None


def test_the_yaw_row_is_the_last_cost_row_and_the_limit_rows_stay_in_place():
    """A grip axis adds :func:`yaw_row` of the arm's own kinematics as the last row of ``A``, ``b``;
    the joint-limit rows before it are those of the same goal without a grip axis."""
    from labkit.control.controller import yaw_row
    from labkit.robot import jaco

    arm, rng = jaco(), np.random.default_rng(7)
    controller = Controller(arm, w_yaw=4.0)
    region = Region([0.0, -0.5, 0.8], [0.2, 0.2, 0.2])
    for _ in range(20):
        q, u = arm.random_q(rng), np.append(rng.normal(size=2), 0.0)  # no margin: some joints in their bands
        with_axis, without = controller.step(q, Goal(region, grip_axis=u)).qp, controller.step(q, Goal(region)).qp
        row, value, _ = yaw_row(*arm.kinematics(q), u, 2.0, controller.eta)
        assert np.allclose(with_axis.A[-1], row, atol=1e-12) and with_axis.b[-1] == pytest.approx(value, abs=1e-12)
        assert np.array_equal(with_axis.A[:-1], without.A) and np.array_equal(with_axis.b[:-1], without.b)


def test_region_clearance_is_the_first_four_clearances(paper):
    arm = paper.arm
    controller = Controller(arm, points=arm.points)
    goal = paper.goal(paper.scene.location_names[0], paper.top + 0.1)
    for q in (paper.q_ready, paper.q_ready + 0.3):
        result = controller.step(q, goal)
        assert np.array_equal(result.region_clearance, result.clearance[:4])


def test_the_backends_agree_on_a_grip_axis_goal():
    """The yaw row is part of the compiled problem's shape: cvxpy solves it as DAQP does (before, its
    solver was compiled one cost row short, failed, and the step came back ``"relaxed"``)."""
    from labkit.robot import jaco
    from labkit.robot.jaco import Q_HOME

    goal = Goal(Region([0.3, -0.3, 0.3], [0.2, 0.2, 0.2]), grip_axis=[1.0, 0.0, 0.0])
    results = {b: Controller(jaco(), backend=b).step(Q_HOME, goal) for b in ("daqp", "cvxpy")}
    assert [r.status for r in results.values()] == ["optimal", "optimal"]
    assert np.abs(results["cvxpy"].qdot - results["daqp"].qdot).max() <= 1e-6
