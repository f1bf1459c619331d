"""Benchmarks of the sim stage (see labkit.bench): Task 2 on the simulated JACO.

- ``sim_task2_headless``: Task 2 (eq. 8) planned, then executed headless with no frames;
  simulated time over wall time of the execution, target >= 40x real time; and the same
  run with the clearance monitor in this process, alternately (a ratio row).
- ``sim_task2_split``: where a headless control step's wall time goes, from one more run
  with a timer around each part (so it adds a few microseconds a call): the controller
  (kinematics, rows, QP), the physics step, the PyBullet state written and read (arm and
  finger resets, object poses and finger angles, the carried object), the clearance monitor
  (what the control loop spends on it: handing each plan step's batch to the worker process
  of :mod:`labkit.sim.background` and waiting for the last one; or all of it, in one process),
  and the rest (the executor's own Python and the log).
- ``sim_task2_gif``: the same run rendering an overview frame every 20 control steps at
  320x240 (``ER_TINY_RENDERER``, in two layers: :class:`labkit.sim.camera.Layers`), then
  the GIF written with Pillow: render time, write time and their sum (target <= 5 s);
  and one frame rendered whole beside one in two layers, alternately (a ratio row).
- ``sim_task2_video``: the same run rendering a 640x480 frame every 10 control steps (the
  cadence of ``labkit run --video``: 10 fps, the video lasts as long as the simulated run),
  then the H.264 MP4 written (imageio-ffmpeg's ffmpeg): render, encode and their sum.
- ``sim_replan``: one replan (:func:`labkit.execution.replan`: the observed word read, the
  start node built, the product searched from it) in the paper's scene, for the events of
  ``tests/sim/test_replan.py`` rebuilt from the paper tasks' plans (no simulator): an
  object taken back before and after it was needed, one dropped where the robot goes,
  and events that make the task impossible. Target ≤ 50 ms per replan.
"""
from __future__ import annotations

import statistics
import time

from labkit.benchmarks.timing import ratio_row, row


def _run(frame_every: int = 0, frame_size=(320, 240), background: bool = True):
    from labkit.planning import load_scene
    from labkit.planning.plan import plan_task
    from labkit.sim.executor import execute
    from labkit.sim.world import build_world

    scene = load_scene()
    plan = plan_task(scene, "task2").plan
    world = build_world(scene)
    try:
        t0 = time.perf_counter()
        ex = execute(world, plan, frame_every=frame_every, frame_size=frame_size, background=background)
        wall = time.perf_counter() - t0
    finally:
        world.close()
    if ex.error:
        raise RuntimeError(f"task2 failed in the benchmark: {ex.error}")
    return ex, wall


class _Timers:
    """Wall time per part of a run, summed: ``wrap(obj, name, part)`` times ``obj.name`` calls."""

    def __init__(self):
        self.seconds = {}

    def wrap(self, obj, name: str, part: str) -> None:
        fn, clock, seconds = getattr(obj, name), time.perf_counter, self.seconds
        seconds.setdefault(part, 0.0)

        def timed(*args, **kwargs):
            t0 = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                seconds[part] += clock() - t0

        vars(obj)[name] = timed  # an instance attribute (also on a frozen dataclass) shadows the method


#: The parts of a control step of :func:`task2_split`: (part, where, methods).
SPLIT = (
    ("controller", "controller", ("step",)),
    ("physics step", "world", ("step",)),
    ("PyBullet state in/out", "world", ("set_arm", "set_fingers")),
    ("PyBullet state in/out", "executor", ("_read_objects", "_carry", "_finger_angles")),
    ("clearance monitor", "executor", ("_measure", "_finish_measures")),
)


def task2_split(quick: bool) -> list:
    """Task 2 headless with a timer around each part of the control step: wall time per step."""
    from labkit.execution import Params
    from labkit.planning import load_scene
    from labkit.planning.plan import plan_task
    from labkit.sim.executor import Executor
    from labkit.sim.world import build_world

    scene = load_scene()
    plan = plan_task(scene, "task2").plan
    world = build_world(scene)
    try:
        executor = Executor(world, Params())
        timers, where = _Timers(), {"controller": executor.controller, "world": world, "executor": executor,
                                    "monitor": executor.monitor}
        for part, obj, names in SPLIT:
            for name in names:
                timers.wrap(where[obj], name, part)
        t0 = time.perf_counter()
        ex = executor.execute(plan)
        wall = time.perf_counter() - t0
    finally:
        world.close()
    steps = len(ex.t)
    parts = dict(timers.seconds, rest=wall - sum(timers.seconds.values()))
    rows = [row("sim task2 split: one control step, timed run (wall)", wall / steps, 1, unit="us",
                note=f"{steps} steps, {ex.sim_seconds / wall:.1f}x real time with the timers")]
    for part, seconds in parts.items():
        rows.append(row(f"sim task2 split: {part}", seconds / steps, 1, unit="us",
                        note=f"{100 * seconds / wall:.0f} % of the step"))
    return rows


def task2_headless(quick: bool) -> list:
    """Task 2 headless: execution wall time, simulated time and the real-time factor."""
    reps = 1 if quick else 3
    runs, alone = [], []
    for _ in range(reps):   # alternately: the monitor in its worker process, and in this one
        runs.append(_run())
        alone.append(_run(background=False)[1])
    wall = statistics.median(w for _, w in runs)
    sim = runs[0][0].sim_seconds
    steps = len(runs[0][0].t)
    return [
        row("sim task2 headless: execution (wall)", wall, reps, unit="s",
            note=f"{steps} control steps of 10 ms, {sim:.1f} s simulated"),
        row("sim task2 headless: one control step (wall)", wall / steps, reps, unit="ms",
            note="QP + geometry from PyBullet + fcl clearances of every link to every body + physics step"),
        ratio_row("sim task2 headless: simulated / wall time", sim, wall, reps,
                  target=">= 40 x", ok=sim / wall >= 40.0),
        ratio_row("sim task2 headless: monitor in this process / in its worker", statistics.median(alone), wall, reps,
                  note=f"{sim / statistics.median(alone):.1f}x real time with the monitor in this process, alternately"),
    ]


def _film(label: str, frame_every: int, frame_size, writer: str, suffix: str, write, note) -> list:
    """Task 2 rendering a frame every ``frame_every`` steps, then ``write(frames, path)``: three rows."""
    import tempfile
    from pathlib import Path

    ex, _ = _run(frame_every=frame_every, frame_size=frame_size)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        path = write(ex.frames, Path(tmp) / f"task2.{suffix}")
        seconds = time.perf_counter() - t0
        size = path.stat().st_size
    n = len(ex.frames)
    whole, layered = _frame_times(frame_size)
    return [
        row(f"sim task2 {label}: render frames", ex.render_seconds, 1, unit="s",
            note=f"{n} frames, {ex.render_seconds / n * 1e3:.1f} ms each (tiny renderer, in two layers)"),
        row(f"sim task2 {label}: write {writer}", seconds, 1, unit="s",
            note=f"{size / 1e6:.1f} MB, {note(n, ex.sim_seconds)}"),
        row(f"sim task2 {label}: render + write", ex.render_seconds + seconds, 1, unit="s",
            **({"target": "<= 5 s", "ok": ex.render_seconds + seconds <= 5.0} if frame_size == (320, 240) else {})),
        ratio_row(f"sim task2 {label}: one frame whole / in two layers", whole, layered, 20,
                  note=f"{whole * 1e3:.1f} ms vs {layered * 1e3:.1f} ms, the overview at the start of Task 2"),
    ]


def _frame_times(frame_size) -> tuple:
    """Median seconds of one overview frame rendered whole and in two layers, alternately in one world."""
    from labkit.planning import load_scene
    from labkit.sim.camera import overview_camera, render
    from labkit.sim.world import build_world

    scene = load_scene()
    world = build_world(scene)
    try:
        camera, times = overview_camera(scene), ([], [])
        render(world.client, camera, *frame_size)  # its first frame: the layers are made from the second on
        for _ in range(20):
            for layered, out in ((False, times[0]), (True, times[1])):
                t0 = time.perf_counter()
                render(world.client, camera, *frame_size, layered=layered)
                out.append(time.perf_counter() - t0)
    finally:
        world.close()
    return statistics.median(times[0]), statistics.median(times[1])


def task2_gif(quick: bool) -> list:
    """Task 2 with frames at 320x240: rendering and GIF writing times."""
    from labkit.sim.camera import write_gif

    return _film("GIF 320x240", 20, (320, 240), "GIF (Pillow)", "gif",
                 lambda frames, path: write_gif(frames, path, frame_ms=100), lambda n, sim: "100 ms per frame")


def task2_video(quick: bool) -> list:
    """Task 2 with 640x480 frames every 10 control steps: rendering and H.264 encoding times."""
    from labkit.execution import CONTROL_PERIOD
    from labkit.sim.camera import frame_rate, write_video

    fps = frame_rate(10, CONTROL_PERIOD)
    return _film("video 640x480", 10, (640, 480), "MP4 (H.264)", "mp4",
                 lambda frames, path: write_video(frames, path, fps),
                 lambda n, sim: f"{float(fps):g} fps, {float(n / fps):.1f} s of video for {sim:.1f} s simulated")


#: The events of the replanning tests: (task, plan steps done before it, object, its new location or
#: None for no region, what it is).
EVENTS = (
    ("task1", 7, "meat", "prep", "meat taken back before it was needed"),
    ("task1", 12, "salad", "wait", "salad taken back after it was needed"),
    ("task1", 9, "book", "pers-2", "book dropped where the salad goes"),
    ("task1", 0, "salad", None, "salad pushed out of every region (no plan)"),
    ("task2", 12, "book", "pers-1", "book taken back while it is needed"),
    ("task2", 18, "salad", "wait", "salad taken back after it was needed"),
    ("task2", 21, "pen", "heat", "pen dropped where the meat goes"),
    ("task2_tightened", 0, "meat", "pers-2", "raw meat served by a person (no plan)"),
)


def replan_states(scene, events=EVENTS) -> list:
    """Per event: ``(task, trace, held, ee, what)`` — the arrangements the run observed (the
    plan's, step by step; the event's; the end of the step it stopped, the same) and the
    hand — rebuilt from the task's plan."""
    from labkit.planning import plan_task, task_of

    out = []
    for name, done, obj, where, what in events:
        task = task_of(scene, name)
        steps = plan_task(scene, task).plan.steps
        trace = [dict(s.arrangement) for s in steps[:done + 1]]
        trace += [{**trace[-1], obj: where}] * 2
        held = steps[done].held
        ee = steps[done].ee if done else "inter"
        out.append((task, trace, held, ee, f"{name}: {what}"))
    return out


def replan_time(quick: bool) -> list:
    """The time of one replan for each event of :data:`EVENTS` (median), and the largest."""
    from labkit.benchmarks.timing import measure
    from labkit.execution import replan
    from labkit.planning import load_scene

    scene = load_scene()
    reps = 5 if quick else 30
    rows, worst = [], 0.0
    for task, trace, held, ee, what in replan_states(scene):
        result = replan(scene, task, trace, held, ee)
        stats = measure(lambda: replan(scene, task, trace, held, ee), reps=reps, warmup=1)
        worst = max(worst, stats["median"])
        outcome = f"{result.length} actions from DFA state {result.dfa_state}" if result.found else \
            f"no plan ({result.reason[:60]}…)"
        rows.append(row(f"sim replan: {what}", stats["median"], reps, "ms", target="<= 50 ms",
                        ok=stats["median"] <= 0.050, note=outcome))
    rows.append(row("sim replan: slowest of the events", worst, reps, "ms", target="<= 50 ms", ok=worst <= 0.050,
                    note=f"{len(EVENTS)} events of both paper tasks, paper scene"))
    return rows


BENCHMARKS = {"sim_task2_headless": task2_headless, "sim_task2_split": task2_split, "sim_task2_gif": task2_gif,
              "sim_task2_video": task2_video, "sim_replan": replan_time}
