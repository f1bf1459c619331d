"""Benchmarks of the control stage (see labkit.bench): one full control step of eq. (2).

The JACO in the paper's scene with the paper's constraint set (§3.3): 7 planes (4 region
faces, table, 2 walls), 3 object cylinders (6 rows), joint limits and velocity limits.
The OSQP step is split into kinematics (pose + Jacobian), rows (VFI rows, task, joint
box) and solve, each timed on its own; the cvxpy backend is timed on the same states in
the same run, with the ratio as its own row.
"""
from __future__ import annotations

import numpy as np

from labkit.benchmarks.timing import measure, ratio_row, row

#: A gripper-down configuration above the table centre of the paper's scene.
Q_READY = np.array([3.413, 3.458, 1.142, 3.397, -0.963, 1.309])


def _setup():
    from labkit.control import Controller, Goal, simulate
    from labkit.execution import arrangement_positions, location_goal
    from labkit.planning import load_scene
    from labkit.robot import jaco

    scene = load_scene()
    arm = jaco(base=scene.robot.pose())
    # Over the meat in prep, as the executor builds it: the other three objects are cylinders.
    goal = location_goal(scene, "prep", scene.table.top + 0.10, arrangement_positions(scene), skip={"meat"})
    # the paper's planes: labkit's keep-out plane in front of the person is left out here
    goal = Goal(goal.region, goal.height, [p for p in goal.keep_out if p.name != "person"], goal.cylinders)
    assert len(goal.keep_out) + 4 == 7 and len(goal.cylinders) == 3
    # The states of a real control loop (100 Hz), so that warm starts are as in use.
    log = simulate(Controller(arm), Q_READY + 0.2, goal, duration=3.0, dt=0.01)
    return arm, goal, list(log["q"]), Controller


def _cycle(states):
    """A zero-argument function that walks through ``states`` in order, one per call, cyclically."""
    it = iter(())

    def next_state():
        nonlocal it
        try:
            return next(it)
        except StopIteration:
            it = iter(states)
            return next(it)

    return next_state


def control_step(quick: bool) -> list:
    """Median time of one control step on each backend, and the OSQP split."""
    arm, goal, states, Controller = _setup()
    reps = 300 if quick else 3000
    fast, slow = Controller(arm, backend="osqp"), Controller(arm, backend="cvxpy")
    fast.step(states[0], goal), slow.step(states[0], goal)  # compile / set up both
    nxt = _cycle(states)
    step = measure(lambda: fast.step(nxt(), goal), reps=reps, warmup=50)
    kin = measure(lambda: arm.kinematics(nxt()), reps=reps, warmup=50)
    kinematics = {id(q): arm.kinematics(q) for q in states}
    nq = _cycle(states)

    def rows_only():
        q = nq()
        return fast.assemble(q, goal, kinematics[id(q)])

    rows = measure(rows_only, reps=reps, warmup=50)
    qps = [fast.assemble(q, goal)[0] for q in states]
    by_osqp = sum(fast.solve(qp).detail.startswith("osqp") for qp in qps)
    nqp = _cycle(qps)
    solve = measure(lambda: fast.solve(nqp()), reps=reps, warmup=50)
    slow_reps = max(30, reps // 20)
    cvx = measure(lambda: slow.step(nxt(), goal), reps=slow_reps, warmup=5)
    return [
        row("control step, OSQP (kinematics + rows + solve)", step["median"], reps, unit="us",
            target="<= 150 us", ok=step["median"] <= 150e-6, note="7 planes, 3 cylinders, joint limits"),
        row("  kinematics (pose + 6x6 Jacobian)", kin["median"], reps, unit="us"),
        row("  rows (VFI rows, task, joint box)", rows["median"], reps, unit="us"),
        row("  solve (OSQP, warm, eps 1e-6 + polish)", solve["median"], reps, unit="us",
            note=f"{by_osqp}/{len(qps)} states need OSQP itself (active rows)"),
        row("control step, cvxpy (DPP, Clarabel)", cvx["median"], slow_reps, unit="us"),
        ratio_row("cvxpy step / OSQP step", cvx["median"], step["median"], slow_reps),
    ]


BENCHMARKS = {"control_step": control_step}
