"""Benchmarks of the control stage (see labkit.bench): one full control step of eq. (2).

The JACO in the paper's scene with the paper's constraint set (§3.3): 7 planes (4 region
faces, table, 2 walls), 3 object cylinders (6 rows), joint limits and velocity limits,
on the 300 states of a 3 s control loop (100 Hz), so that every backend sees the QPs of
real use. Each backend's step is split into kinematics (end effector, control points and
tool axis with their Jacobians), rows (what the step builds from them: VFI rows, task
rows, joint box; the logged clearances are computed when read) and solve, each timed on
its own; the backends are measured side by side in one run (their calls
interleaved), with the ratios of their medians as rows of their own. The same split is
measured for the default backend with the JACO's control points on the links
(:data:`labkit.robot.jaco.CONTROL_POINTS`), whose rows guard the whole arm.
"""
from __future__ import annotations

import statistics
import time

import numpy as np

from labkit.benchmarks.timing import ratio_row, row

#: A gripper-down configuration above the table centre of the paper's scene.
Q_READY = np.array([3.413, 3.458, 1.142, 3.397, -0.963, 1.309])

#: Targets of issue 13 (us): the whole step, the rows and the solve of the default backend.
TARGETS = {"step": 40.0, "rows": 12.0, "solve": 12.0}

NAMES = {"daqp": "DAQP", "osqp": "OSQP", "cvxpy": "cvxpy"}
SOLVERS = {"daqp": "dense active set", "osqp": "warm, eps 1e-6 + polish", "cvxpy": "DPP, Clarabel"}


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


def _cycle(items):
    """A zero-argument function returning ``items`` in order, one per call, cyclically."""
    state = {"i": -1}

    def next_item():
        state["i"] = (state["i"] + 1) % len(items)
        return items[state["i"]]

    return next_item


def _interleaved(fns: dict, reps: dict, warmup: int = 20, rounds: int = 5) -> dict:
    """Median seconds per call of each zero-argument function, measured in ``rounds`` blocks of
    consecutive calls each, the blocks of all the functions interleaved (side by side in time,
    each in its own warm loop as in use)."""
    for name, fn in fns.items():
        for _ in range(min(warmup, reps[name])):
            fn()
    samples = {name: [] for name in fns}
    for _ in range(rounds):
        for name, fn in fns.items():
            for _ in range(max(1, reps[name] // rounds)):
                t0 = time.perf_counter()
                fn()
                samples[name].append(time.perf_counter() - t0)
    return {name: statistics.median(s) for name, s in samples.items()}


def _split(controller, goal, states) -> dict:
    """Zero-argument functions timing one step of ``controller`` and its parts on ``states``."""
    kinematics = [controller.kinematics(q) for q in states]
    qps = [controller.assemble(q, goal)[0] for q in states]
    nq, nk, nqp = _cycle(states), _cycle(list(zip(states, kinematics))), _cycle(qps)

    def rows():
        q, kin = nk()
        return controller._assemble(q, goal, kin)

    return {"step": lambda: controller.step(nq(), goal), "kinematics": lambda: controller.kinematics(nq()),
            "rows": rows, "solve": lambda: controller.solve(nqp())}


def control_step(quick: bool) -> list:
    """Median time of one control step and its split on each backend, side by side; ratios."""
    arm, goal, states, Controller = _setup()
    reps = 300 if quick else 3000
    controllers = {backend: Controller(arm, backend=backend) for backend in NAMES}
    controllers["points"] = Controller(arm, points=arm.points)  # the default backend + link points
    for c in controllers.values():
        c.step(states[0], goal)  # compile / set up
    fns, counts = {}, {}
    for key, c in controllers.items():
        for part, fn in _split(c, goal, states).items():
            fns[key, part] = fn
            counts[key, part] = max(75, reps // 20) if key == "cvxpy" else reps
    median = _interleaved(fns, counts)
    us = {key: v * 1e6 for key, v in median.items()}
    default = controllers["points"].backend
    qps = [controllers[default].assemble(q, goal)[0] for q in states]
    active = sum(bool(np.any(qp.W @ controllers[default].solve(qp).x - qp.w > -1e-9)) for qp in qps)
    out = []
    for key in (default, *[b for b in NAMES if b != default], "points"):
        backend = controllers[key].backend
        label = NAMES[backend] + (f" + {len(arm.points)} link points" if key == "points" else "")
        rows_of = len(qps[0].w) if key != "points" else len(controllers[key].assemble(states[0], goal)[0].w)
        targets = TARGETS if backend == default else {}
        extra = lambda part: ({"target": f"<= {targets[part]:g} us", "ok": us[key, part] <= targets[part]}  # noqa: E731
                              if part in targets else {})
        n = counts[key, "step"]
        note = f"{rows_of} VFI rows" + (" (7 planes, 3 cylinders), joint limits" if key != "points" else
                                        f" ({', '.join(c.name for c in arm.points)} too), joint limits")
        out += [
            row(f"control step, {label} (kinematics + rows + solve)", median[key, "step"], n, unit="us",
                **extra("step"), note=note),
            row(f"  kinematics, {label} (points + Jacobians)", median[key, "kinematics"], n, unit="us"),
            row(f"  rows, {label} (VFI rows, task, joint box)", median[key, "rows"], n, unit="us", **extra("rows")),
            row(f"  solve, {label} ({SOLVERS[backend]})", median[key, "solve"], n, unit="us", **extra("solve"),
                **({"note": f"{active}/{len(qps)} states with an active row"} if key == default else {})),
        ]
    for other in (b for b in NAMES if b != default):
        n = min(counts[other, "step"], counts[default, "step"])
        out += [ratio_row(f"{NAMES[other]} step / {NAMES[default]} step", median[other, "step"],
                          median[default, "step"], n),
                ratio_row(f"{NAMES[other]} solve / {NAMES[default]} solve", median[other, "solve"],
                          median[default, "solve"], n)]
    out.append(ratio_row(f"{NAMES[default]} step with / without link points", median["points", "step"],
                         median[default, "step"], counts[default, "step"]))
    return out


BENCHMARKS = {"control_step": control_step}
