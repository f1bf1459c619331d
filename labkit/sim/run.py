"""Plan a task and execute it on the simulated JACO: the whole pipeline of the paper's Figure 1.

:func:`run_task` plans (``labkit.planning.plan_task``), builds the world, executes the
plan (:func:`labkit.sim.executor.execute`) and judges the run **from the simulator**:

- ``final_arrangement``: the region box holding each object at the end, read from
  PyBullet, must equal the plan's final arrangement;
- ``trace_accepted``: the letters observed in the simulation (one at the start, one at
  the end of every plan step, each computed from the objects' simulated positions) must
  be accepted by the task's DFA;
- ``min_clearance_m`` >= 0: the gripper and the held object never touched a
  non-manipulated object, a wall or the table (fcl, every control step; ``None`` if
  nothing was measured, e.g. an empty plan);
- no joint position or velocity limit was exceeded by the commanded motion.

``success`` is all four together and a run that finished every step.
"""
from __future__ import annotations

import json
import re
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from labkit.errors import LabkitError, SceneError
from labkit.planning import INTER, load_scene
from labkit.sim.executor import CONTROL_PERIOD, Displacement, Params, execute

_DISPLACE = re.compile(r"^\s*([A-Za-z_][\w\-]*)\s*:\s*([-+]?[\d.]+(?:[eE][-+]?\d+)?)\s*,"
                       r"\s*([-+]?[\d.]+(?:[eE][-+]?\d+)?)\s*@\s*(\d+)\s*$")


def parse_displace(text: str, scene) -> Displacement:
    """Parse ``OBJECT:DX,DY@STEP`` (metres, control step index) against ``scene``.

    >>> parse_displace("book:0.05,-0.02@300", load_scene())
    Displacement(name='book', dx=0.05, dy=-0.02, step=300)

    Raises
    ------
    LabkitError
        malformed text; SceneError for an object the scene does not have.
    """
    m = _DISPLACE.match(text or "")
    if m is None:
        raise LabkitError(f"--displace {text!r}: expected OBJECT:DX,DY@STEP, e.g. book:0.05,-0.02@300 "
                          f"(DX, DY in metres, STEP a control step, {CONTROL_PERIOD * 1000:g} ms each)")
    name, dx, dy, step = m.groups()
    try:
        scene.object(name)
    except SceneError as exc:
        raise SceneError(f"--displace {text!r}: {exc}") from None
    dx, dy = float(dx), float(dy)
    if max(abs(dx), abs(dy)) > 0.5:
        raise LabkitError(f"--displace {text!r}: a shift of more than 0.5 m would push {name} off the table")
    return Displacement(name, dx, dy, int(step))


def observed_letter(arrangement: dict, scene, aps) -> frozenset:
    """The letter Π(L) of an observed arrangement: every ``obj@label`` in ``aps`` that holds."""
    out = set()
    for obj, loc in arrangement.items():
        if loc is not None and loc != INTER:
            ap = f"{obj}@{scene.label_of(loc)}"
            if ap in aps:
                out.add(ap)
    return frozenset(out)


@dataclass(frozen=True)
class TaskRun:
    """A finished run: the JSON ``report``, the :class:`~labkit.sim.executor.Execution` log,
    the ``plan_result`` and the ``scene``."""

    report: dict
    execution: object
    plan_result: object
    scene: object


def run_task(scene=None, task: str = "task2", out=None, gif: bool = False, displace=None,
             progress=None, **options) -> dict:
    """Plan and execute ``task``; the report of :func:`execute_task` (what run.json holds).

    >>> report = run_task(task="E pen@pen")  # already true: the plan is v0 alone
    >>> report["success"], report["steps"], report["trace_accepted"]
    (True, [], True)
    """
    return execute_task(scene, task, out, gif, displace, progress, **options).report


def execute_task(scene=None, task: str = "task2", out=None, gif: bool = False, displace=None,
                 progress=None, params: Params = Params(), frame_size=(320, 240),
                 frame_every=None) -> TaskRun:
    """Plan and execute ``task``, judge it from the simulator, write ``out/run.json``.

    Parameters
    ----------
    scene : Scene, path or None
        ``None``: the paper's assistive scene.
    task : str
        a task name of the scene or a co-safe formula over ``obj@label``.
    out : path, optional
        output folder: ``run.json``; with ``gif`` also ``run.gif``, ``ee_path.png``,
        ``clearance.png``. ``None`` writes nothing.
    gif : bool
        render overview frames (``frame_size`` pixels, one every ``frame_every`` control
        steps; default 20, or 50 under ``LABKIT_FAST``) and write the GIF and the plots.
    displace : str or Displacement, optional
        ``OBJECT:DX,DY@STEP``: move an object mid-run (the reactivity demo).
    progress : bool or None
        a progress bar over the plan steps (None: on a terminal / in Jupyter).

    Returns
    -------
    TaskRun
        ``report`` is the content of run.json.

    Raises
    ------
    LabkitError
        a bad scene, task or ``displace`` text, or a task without a plan.
    """
    from labkit import fast_mode
    from labkit.ltl import to_dfa
    from labkit.planning.plan import plan_task
    from labkit.progress import bar
    from labkit.sim.world import build_world

    t_wall = time.perf_counter()
    scene = load_scene(scene) if not hasattr(scene, "objects") else scene
    if isinstance(displace, str):
        displace = parse_displace(displace, scene)
    result = plan_task(scene, task)
    if not result.found:
        raise LabkitError(f"task {task!r} has no plan in scene {scene.name!r}: {result.reason}")
    plan = result.plan
    formula = scene.resolve_task(task)
    dfa = to_dfa(formula, exclusive=scene.exclusive_groups())
    if frame_every is None:
        frame_every = (50 if fast_mode() else 20) if gif else 0
    pbar = bar(None, total=len(plan), desc=f"run {task}"[:30], enabled=progress)
    update = pbar.update if hasattr(pbar, "update") else None
    world = build_world(scene, dict(zip(plan.objects, plan.nodes[0].arrangement)))
    t_exec = time.perf_counter()
    try:
        arrangement0 = {o: loc for o, loc in zip(plan.objects, plan.nodes[0].arrangement)}
        ex = execute(world, plan, params, frame_every=frame_every, frame_size=frame_size,
                     displace=displace, on_step=(lambda r: update(1)) if update else None)
    finally:
        world.close()
        if update:
            pbar.close()
    sim_seconds = ex.sim_seconds
    exec_wall = time.perf_counter() - t_exec
    word = [observed_letter(arrangement0, scene, formula.aps)]
    word += [observed_letter(s.observed, scene, formula.aps) for s in ex.steps]
    completed = ex.error is None and len(ex.steps) == len(plan)
    final = dict(ex.steps[-1].observed) if ex.steps else dict(arrangement0)
    planned = dict(zip(plan.objects, plan.nodes[-1].arrangement))
    arm_limits = _limit_check(ex, scene)
    report = {
        "task": task,
        "formula": str(formula),
        "scene": scene.name,
        "success": False,
        "completed": completed,
        "error": ex.error,
        "trace_accepted": bool(completed and dfa.accepts(word)),
        "observed_word": [sorted(letter) for letter in word],
        "observed_dfa_run": dfa.run(word),
        "planned_dfa_run": list(plan.dfa_run),
        "final_arrangement": final,
        "planned_final_arrangement": planned,
        "arrangement_matches": final == planned,
        "min_clearance_m": _finite(ex.min_clearance),
        "min_clearance_by_obstacle_m": {n: _finite(v) for n, v in zip(ex.clearance_names, _col_min(ex.clearance))},
        **arm_limits,
        "steps": [s.to_json() for s in ex.steps],
        "plan": plan.narration()[1:],
        "control_period_s": CONTROL_PERIOD,
        "control_steps": int(len(ex.t)),
        "sim_seconds": sim_seconds,
        "wall_seconds": 0.0,
        "execution_wall_seconds": exec_wall,
        "realtime_factor": sim_seconds / exec_wall if exec_wall > 0 else None,
        "displace": None if displace is None else {"object": displace.name, "dx": displace.dx,
                                                   "dy": displace.dy, "step": displace.step,
                                                   "applied": displace.step < len(ex.t)},
        "files": [],
    }
    report["success"] = bool(completed and report["trace_accepted"] and report["arrangement_matches"]
                             and (report["min_clearance_m"] is None or report["min_clearance_m"] >= 0.0)
                             and arm_limits["limits_ok"])
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        if gif and ex.frames:
            from labkit.sim import viz
            from labkit.sim.camera import write_gif

            report["files"].append(str(write_gif(ex.frames, out / "run.gif", frame_ms=100)))
            report["files"] += [str(path) for path in viz.save_run_plots(ex, scene, out, title=task)]
        report["wall_seconds"] = time.perf_counter() - t_wall
        report["files"].insert(0, str(out / "run.json"))
        (out / "run.json").write_text(json.dumps(report, indent=2) + "\n")
    else:
        report["wall_seconds"] = time.perf_counter() - t_wall
    return TaskRun(report, ex, result, scene)


def _finite(x) -> float | None:
    """A float for JSON, None when nothing was measured (+inf)."""
    return float(x) if np.isfinite(x) else None


def _col_min(a: np.ndarray) -> np.ndarray:
    return a.min(axis=0) if len(a) else np.full(a.shape[1], np.inf)


def _limit_check(ex, scene) -> dict:
    """Joint position and velocity limits over the commanded motion of a run."""
    from labkit.robot.jaco import jaco

    arm = jaco()
    if not len(ex.q):
        return {"limits_ok": True, "max_speed_ratio": 0.0, "joint_limit_margin_rad": None}
    ratio = float(np.max(np.abs(ex.qd) / arm.qd_max))
    finite = np.isfinite(arm.q_min)
    margin = float(np.min(np.r_[(ex.q[:, finite] - arm.q_min[finite]).ravel(),
                                (arm.q_max[finite] - ex.q[:, finite]).ravel()]))
    return {"limits_ok": bool(ratio <= 1.0 + 1e-6 and margin >= -1e-9),
            "max_speed_ratio": ratio, "joint_limit_margin_rad": margin}
