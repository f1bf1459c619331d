"""The clearance monitor in its worker process (labkit.sim.background): the numbers of the
monitor in-process bit for bit, and the run goes on when the worker cannot be had or dies."""
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from labkit.execution.bodies import static_parts
from labkit.planning import load_scene
from labkit.planning.plan import plan_task
from labkit.sim import background
from labkit.sim.clearance import ClearanceMonitor
from labkit.sim.executor import Executor
from labkit.sim.world import build_world

COLUMNS = ("t", "q", "ee", "clearance", "link_clearance", "penetration", "grip", "objects", "object_quats")


@pytest.fixture(scope="module")
def scene():
    return load_scene()


@pytest.fixture(scope="module")
def plan(scene):
    return plan_task(scene, "E meat@heat").plan


def _run(scene, plan, background=True, on_step=None):
    world = build_world(scene)
    try:
        executor = Executor(world, background=background)
        return executor, executor.execute(plan, on_step=on_step)
    finally:
        world.close()


@pytest.fixture(scope="module")
def alone(scene, plan):
    return _run(scene, plan, background=False)[1]


def _same(a, b):
    for key in COLUMNS:
        assert np.array_equal(getattr(a, key), getattr(b, key)), key
    assert a.min_by_link == b.min_by_link and a.min_by_body == b.min_by_body
    assert [str(s) for s in a.steps] == [str(s) for s in b.steps]


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="one core: the executor measures in its own process")
def test_the_worker_gives_the_numbers_of_the_monitor_in_this_process(scene, plan, alone):
    executor, ex = _run(scene, plan)
    assert ex.error is None and executor._measures.failure is None
    assert np.isinf(executor.monitor.minima()[0]).all()   # this process's monitor measured nothing
    _same(alone, ex)
    assert np.isfinite(ex.clearance).all() and ex.steps[1].grasp["max_penetration_m"] >= 0.0


def test_a_worker_that_dies_mid_run_is_taken_over(scene, plan, alone):
    killed = []

    def kill(record):
        if record.index == 3:
            worker = background._worker()
            killed.append(worker.process.pid)
            os.kill(worker.process.pid, signal.SIGKILL)
            worker.process.wait()

    executor, ex = _run(scene, plan, on_step=kill)
    assert killed and "ended" in executor._measures.failure
    _same(alone, ex)
    assert background._worker().process.pid != killed[0]   # the next run gets a new worker


def test_without_processes_the_executor_measures_itself(scene, plan, alone, monkeypatch):
    def refuse(*args, **kwargs):
        raise PermissionError("no new processes in this sandbox")

    monkeypatch.setattr(background.subprocess, "Popen", refuse)
    monkeypatch.setattr(background, "_WORKER", None)
    executor, ex = _run(scene, plan)
    assert "no new processes" in executor._measures.failure
    _same(alone, ex)


def test_a_batch_the_worker_cannot_measure_fails_here_with_the_monitors_error(scene):
    world = build_world(scene)
    try:
        executor = Executor(world)
    finally:
        world.close()
    measuring = executor._measures
    k = len(scene.objects)
    bad = (np.zeros((2, 5)), np.zeros((2, 3)), np.zeros((2, k, 7)), (None, None), (None, None), (False, False))
    measuring.submit(bad)   # five joint angles a step for a six-joint arm
    with pytest.raises(ValueError, match="reshape"):
        measuring.finish()
    if (os.cpu_count() or 1) > 1:   # the worker said what failed, and this process measured again
        assert measuring.failure.startswith("ValueError")


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="one core: the executor measures in its own process")
def test_a_stuck_worker_is_stopped_and_taken_over(scene, monkeypatch):
    world = build_world(scene)
    try:
        executor = Executor(world)
        executor.world.step()
        q, fingers = executor.q, [0.0, 0.0, 0.0]
        executor._read_objects()
    finally:
        world.close()
    batch = (np.array([q, q]), np.array([fingers, fingers]), np.array([executor.states] * 2),
             (None, None), (None, None), (False, False))
    fresh = ClearanceMonitor(static_parts(scene), {o.name: o.size for o in scene.objects}, base=scene.robot.pose())
    reference = background.measure(fresh, executor.arm, *batch)
    measuring, worker = executor._measures, background._worker()
    os.kill(worker.process.pid, signal.SIGSTOP)
    monkeypatch.setattr(background, "PATIENCE", 0.5)
    measuring.submit(batch)
    results, minima = measuring.finish()
    assert "no answer for 0.5 s" in measuring.failure and worker.process.poll() is not None
    (index, (measures, ee)), = results
    assert index == 0 and np.array_equal(measures.by_body, reference[0].by_body) and np.array_equal(ee, reference[1])


def _ended(process, within: float = 10.0) -> bool:
    deadline = time.monotonic() + within
    while process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    return process.poll() is not None


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="one core: the executor measures in its own process")
def test_an_idle_worker_is_stopped_and_the_next_run_starts_another(scene, plan, alone, monkeypatch):
    monkeypatch.setattr(background, "IDLE", 0.5)
    executor, ex = _run(scene, plan)
    worker = background._WORKER
    assert executor._measures.failure is None and worker.process.poll() is None   # kept for the next run
    _same(alone, ex)
    assert _ended(worker.process) and not worker.alive   # stopped once idle
    executor, ex = _run(scene, plan)
    assert executor._measures.failure is None and background._WORKER is not worker
    _same(alone, ex)


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="one core: the executor measures in its own process")
def test_a_worker_is_not_stopped_while_a_run_is_open(scene, monkeypatch):
    monkeypatch.setattr(background, "IDLE", 0.2)
    world = build_world(scene)
    try:
        executor = Executor(world)
        executor._read_objects()
    finally:
        world.close()
    batch = (np.array([executor.q]), np.zeros((1, 3)), np.array([executor.states]), (None,), (None,), (False,))
    parts, sizes = static_parts(scene), {o.name: o.size for o in scene.objects}
    first, second = (background.Measuring(ClearanceMonitor(parts, sizes, base=scene.robot.pose()), executor.arm,
                                          parts, sizes, scene.robot.pose()) for _ in range(2))
    first.submit(batch)
    worker = background._WORKER
    second.submit(batch)
    second.finish()     # one run ends while the first is still open
    time.sleep(1.0)     # five idle periods
    first.submit(batch)
    results, _ = first.finish()
    assert first.failure is None and second.failure is None and [i for i, _ in results] == [0, 1]
    assert _ended(worker.process)   # both runs closed: now it is stopped


def test_a_script_without_a_main_guard_runs_once(tmp_path):
    """The worker is a fresh interpreter: it does not import the user's script again."""
    log = tmp_path / "ran.txt"
    script = tmp_path / "student.py"
    script.write_text(textwrap.dedent(f"""
        from labkit.planning import load_scene
        from labkit.planning.plan import plan_task
        from labkit.sim.executor import execute
        from labkit.sim.world import build_world
        with open({str(log)!r}, "a") as f:
            f.write("ran\\n")
        scene = load_scene()
        world = build_world(scene)
        ex = execute(world, plan_task(scene, "E meat@heat").plan)
        print("error", ex.error)
    """))
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "error None" in out.stdout
    assert log.read_text() == "ran\n"
