"""Eq. (2): the two backends agree, rows hold, and failures give a safe, readable command."""
import numpy as np
import pytest

from labkit.control import Controller, Goal, Plane, Region, solve_eq2
from labkit.control import qp as qpmod
from labkit.control.qp import QP, CvxpyQP, OsqpQP
from labkit.errors import ControlError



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
    for backend in ("osqp", "cvxpy"):
        r = Controller(paper.arm, d_safe=0.05, backend=backend).step(paper.q_ready, goal)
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
    ctl = Controller(paper.arm, eta=10.0, max_approach=5.0)
    r = ctl.step(paper.q_ready, paper.goal("cool", paper.top + 0.1))
    assert r.status == "relaxed" and r.ok and np.any(r.qdot != 0)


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
