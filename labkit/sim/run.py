"""A plan executed and judged in the simulator; a task planned and then run (paper Figure 1).

- :func:`execute_plan` builds the PyBullet world in the plan's initial arrangement,
  executes every step (:class:`~labkit.sim.executor.Executor`) and judges the run **from
  the simulator** with the DFA the plan was searched with
  (:func:`labkit.execution.judge`): the observed word (one letter at the start, one at
  the end of every step, from where the objects are) must be accepted, every object must
  end where the plan put it, the gripper and the held object must never touch anything
  else (fcl clearances, every control step) and no joint limit may be exceeded. After an
  event (an object moved by a person, noticed every control step) the executor replans
  from the observed state; the run is then judged on the whole observed trace and against
  the last plan (``run.json``'s ``events`` and ``replans`` say what happened).
- :func:`run_task` is the thin task-level function: :func:`labkit.planning.plan_task`,
  then :func:`execute_plan`.

Both return a :class:`Run`, whose ``report`` is what ``labkit run`` writes to
``run.json`` (:func:`labkit.sim.files.write_run` writes it with the GIF and plots).
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from labkit.errors import LabkitError
from labkit.execution import CONTROL_PERIOD, Params, judge, limit_report, parse_displace, parse_move
from labkit.planning import load_scene, plan_task
from labkit.progress import bar
from labkit.robot.jaco import jaco
from labkit.sim.executor import Executor
from labkit.sim.world import build_world


@dataclass(frozen=True, eq=False)
class Run:
    """A finished run: the JSON ``report``, the :class:`~labkit.sim.record.Execution` log,
    the ``plan`` executed, its ``scene``, the :class:`~labkit.execution.judge.Verdict`, from
    :func:`run_task` the ``planning`` result, and the :class:`~labkit.execution.Replan`
    records of the replans after events."""

    report: dict
    execution: object
    plan: object
    scene: object
    verdict: object
    planning: object = None
    replans: tuple = ()


def execute_plan(scene, plan, *, params: Params = Params(), displace=None, frame_every: int = 0,
                 frame_size=(320, 240), q0=None, progress=None, on_step=None, closeups: bool = False,
                 moves=(), replan: bool = True, max_nodes: int | None = None, timeout: float | None = None) -> Run:
    """Execute ``plan`` on the simulated JACO in ``scene`` and judge it from the simulator.

    Parameters
    ----------
    scene : Scene, path or None
        ``None``: the paper's assistive scene.
    plan : Plan
        from :func:`labkit.planning.plan_task` in this scene.
    params : Params
    displace : str or Displacement, optional
        ``OBJECT:DX,DY@STEP``: move an object mid-run (the reactivity demo).
    frame_every : int
        render an overview frame every this many control steps (0: none).
    frame_size : (int, int)
        frame width and height (pixels).
    q0 : array (6,), optional
        start configuration (default: gripper down at ``inter``).
    progress : bool or None
        a progress bar over the plan steps (None: on a terminal / in Jupyter).
    on_step : callable, optional
        called as ``on_step(k, n)`` when step ``k`` of the plan's ``n`` has finished
        (e.g. to say "executing step k + 1 of n" in a widget).
    closeups : bool
        render the hand from nearby at every grasp (``run.execution.closeups``).
    moves : sequence of str or Move
        ``OBJECT:LOCATION@STEP``: put an object into another region mid-run (a person
        changing the task's state; the robot notices and replans).
    replan : bool
        notice events and replan (default); ``False``: execute the plan once, as the paper.
    max_nodes, timeout : optional
        the budgets of every replan (:func:`~labkit.planning.plan_task`).

    Returns
    -------
    Run
    """
    t_wall = time.perf_counter()
    scene = load_scene(scene)
    if isinstance(displace, str):
        displace = parse_displace(displace, scene)
    moves = tuple(parse_move(m, scene) if isinstance(m, str) else m for m in moves)
    pbar = bar(None, total=len(plan), desc=f"run {plan.task.name}"[:30], enabled=progress)
    update = pbar.update if hasattr(pbar, "update") else None
    world = build_world(scene, plan.initial_arrangement)
    t_exec = time.perf_counter()
    try:
        planner = {k: v for k, v in (("max_nodes", max_nodes), ("timeout", timeout)) if v is not None}
        executor = Executor(world, params, q0, frame_every, frame_size, displace, closeups, moves, replan, planner)

        done = {}

        def finished(record):
            if update:
                update(1)
            done[record.plan] = done.get(record.plan, 0) + 1
            if on_step is not None:   # step k of the plan being executed (after a replan, of the new one)
                on_step(done[record.plan], len(executor.plans[record.plan]))

        ex = executor.execute(plan, on_step=finished)
    finally:
        world.close()
        if update:
            pbar.close()
    exec_wall = time.perf_counter() - t_exec
    limits = limit_report(jaco(), ex.q, ex.qd)
    by_link = {n: _finite(v) for n, v in ex.min_by_link.items()}
    by_body = {n: _finite(v) for n, v in ex.min_by_body.items()}
    verdict = judge(plan, scene, executor.trace, completed=executor.completed,
                    min_clearance=_finite(ex.min_clearance), limits_ok=limits["limits_ok"], error=ex.error,
                    max_penetration=ex.max_penetration, penetration_tol=params.grip_tolerance,
                    moved_by_hand=executor.moved_by_hand, clearance_at=_closest(ex), replans=executor.plans[1:])
    report = {
        "task": plan.task.name,
        "formula": str(plan.task.formula),
        "scene": scene.name,
        "success": verdict.success,
        "failure_reasons": verdict.reasons(),
        "completed": verdict.completed,
        "error": ex.error,
        "trace_accepted": verdict.trace_accepted,
        "observed_word": [sorted(letter) for letter in verdict.word],
        "observed_dfa_run": list(verdict.dfa_run),
        "planned_dfa_run": list(plan.dfa_run),
        "final_arrangement": verdict.final,
        "planned_final_arrangement": verdict.planned_final,
        "arrangement_matches": verdict.arrangement_matches,
        "moved_by_plan": list(verdict.moved),
        "moved_by_hand": list(verdict.moved_by_hand),
        "min_clearance_m": verdict.min_clearance,
        "min_clearance_at": verdict.clearance_at,
        "min_clearance_by_link_m": {n: v for n, v in by_link.items() if v is not None},
        "min_clearance_by_obstacle_m": {n: v for n, v in by_body.items() if v is not None},
        "max_penetration_m": ex.max_penetration,
        "grip_tolerance_m": params.grip_tolerance,
        **limits,
        "steps": [s.to_json() for s in ex.steps],
        "plan": plan.narration()[1:],
        "control_period_s": CONTROL_PERIOD,
        "control_steps": int(len(ex.t)),
        "sim_seconds": ex.sim_seconds,
        "wall_seconds": time.perf_counter() - t_wall,
        "execution_wall_seconds": exec_wall,
        "realtime_factor": ex.sim_seconds / exec_wall if exec_wall > 0 else None,
        "displace": None if displace is None else {**displace.to_json(), "applied": displace.step < len(ex.t)},
        "moves": [{**m.to_json(), "applied": m.step < len(ex.t)} for m in moves],
        "events": [e.to_json() for e in executor.events],
        "replans": [r.to_json() for r in executor.replans],
        "files": [],
    }
    return Run(report, ex, plan, scene, verdict, replans=tuple(executor.replans))


def run_task(scene=None, task: str = "task2", *, params: Params = Params(), displace=None, frame_every: int = 0,
             frame_size=(320, 240), progress=None, on_step=None, max_nodes: int | None = None,
             timeout: float | None = None, closeups: bool = False, moves=(), replan: bool = True) -> Run:
    """Plan ``task`` in ``scene`` (:func:`~labkit.planning.plan_task`), then :func:`execute_plan`.

    ``task`` is a task name of the scene, a co-safe formula over ``obj@label``, or a
    :class:`~labkit.planning.Task`; ``max_nodes`` and ``timeout`` are the planner's budgets
    (of the first plan and of every replan).
    The other arguments are :func:`execute_plan`'s.

    >>> run = run_task(task="E pen@pen")  # already true: the plan is v0 alone
    >>> run.report["success"], run.report["steps"], run.report["trace_accepted"]
    (True, [], True)

    Raises
    ------
    LabkitError
        a bad scene, task or ``displace`` text, or a task without a plan.
    """
    t0 = time.perf_counter()
    scene = load_scene(scene)
    if isinstance(displace, str):
        displace = parse_displace(displace, scene)
    result = plan_task(scene, task, max_nodes=max_nodes, timeout=timeout)
    if not result.found:
        raise LabkitError(f"task {result.task.name!r} has no plan in scene {scene.name!r}: {result.reason}")
    run = execute_plan(scene, result.plan, params=params, displace=displace, frame_every=frame_every,
                       frame_size=frame_size, progress=progress, on_step=on_step, closeups=closeups, moves=moves,
                       replan=replan, max_nodes=max_nodes, timeout=timeout)
    run.report["wall_seconds"] = time.perf_counter() - t0
    return Run(run.report, run.execution, run.plan, run.scene, run.verdict, result, run.replans)


def _finite(x) -> float | None:
    """A float for JSON, None when nothing was measured (+inf)."""
    return float(x) if np.isfinite(x) else None


def _closest(ex) -> str | None:
    """Which link group came closest to which body (text), from the per-step log; None if nothing was measured."""
    if not len(ex.t) or not np.isfinite(ex.min_clearance):
        return None
    group = min(ex.min_by_link, key=ex.min_by_link.get)
    body = min(ex.min_by_body, key=ex.min_by_body.get)
    return f"{group.replace('_', ' ')} to {body}"
