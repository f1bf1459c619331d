"""The paper's tasks executed on the simulated JACO, judged from the simulator."""
import json
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from labkit.errors import LabkitError, SceneError, SimulationError
from labkit.execution import DisplaceError, Params, PlanStepError, motion_phases, parse_displace
from labkit.planning import load_scene, plan_task
from labkit.robot.jaco import jaco
from labkit.sim import Executor, execute, execute_plan, run_task
from labkit.sim.world import build_world


@pytest.fixture(scope="module")
def scene():
    return load_scene()


@pytest.fixture(scope="module", params=["task1", "task2"])
def paper_run(request):
    return run_task(None, request.param, progress=False)


def test_plan_steps_map_to_controller_goals():
    kinds = lambda action, ee: [(ph.kind, ph.height) for ph in motion_phases(action, ee)]  # noqa: E731
    assert kinds("MOVE", "inter") == [("reach", "inter")]
    assert kinds("HOLD", "heat") == [("reach", "travel")]
    assert kinds("GRASP", "prep") == [("reach", "grasp"), ("close", None), ("reach", "travel")]
    assert kinds("PLACE", "heat") == [("reach", "place"), ("open", None), ("reach", "travel")]
    with pytest.raises(PlanStepError, match="only at locations"):
        motion_phases("GRASP", "inter")


def test_paper_task_succeeds_as_judged_by_the_simulator(paper_run, scene):
    report, ex = paper_run.report, paper_run.execution
    plan = paper_run.plan
    assert report["success"] and report["completed"] and report["error"] is None
    assert report["failure_reasons"] == [] and paper_run.verdict.success
    # the run was judged with the very DFA the plan was searched with
    assert plan is paper_run.planning.plan and plan.task.dfa is paper_run.planning.dfa
    assert [s["status"] for s in report["steps"]] == ["done"] * len(plan)
    # the observed letters drive the DFA through the same states as the plan
    assert report["trace_accepted"] and report["observed_dfa_run"] == report["planned_dfa_run"]
    # final positions, read back from the simulator's log, lie in the planned regions
    final = plan.final_arrangement
    for j, name in enumerate(ex.object_names):
        assert scene.locate(ex.objects[-1, j]) == final[name]
    assert report["final_arrangement"] == final


def test_paper_task_keeps_clear_and_within_limits(paper_run):
    report, ex = paper_run.report, paper_run.execution
    assert report["min_clearance_m"] >= 0.0
    assert np.nanmin(np.where(np.isfinite(ex.clearance), ex.clearance, np.nan)) == report["min_clearance_m"]
    arm = jaco()
    assert np.all(np.abs(ex.qd) <= arm.qd_max + 1e-9)
    assert arm.within_limits(ex.q.min(axis=0)) and arm.within_limits(ex.q.max(axis=0))
    # the log is an exact Euler integration of the commanded velocities
    assert np.allclose(np.diff(ex.q, axis=0), 0.01 * ex.qd[1:], atol=1e-12)


def test_held_object_travels_with_the_gripper(paper_run, scene):
    ex, plan = paper_run.execution, paper_run.plan
    arm = jaco(base=scene.robot.pose())
    for k, node in enumerate(plan.nodes[1:], start=1):
        if node.action != "HOLD":
            continue
        rows = np.flatnonzero(ex.step_of == k)
        j = ex.object_names.index(node.held)
        # a rigid grasp: in the hand's frame the object keeps its offset (to 1 mm)
        local = np.array([arm.ee_pose(ex.q[i])[:3, :3].T @ (ex.objects[i, j] - ex.ee[i]) for i in rows])
        assert np.ptp(local, axis=0).max() < 1e-3
        assert np.all(ex.ee[rows, 2] - ex.objects[rows, j, 2] > 0.01)  # below the hand


def test_displaced_object_is_followed_and_the_run_succeeds(scene):
    # the salad is pushed 4 cm in x and y while the arm is on its way to it
    run = run_task(None, "E salad@pers", displace="salad:-0.04,0.04@200", progress=False)
    report, ex = run.report, run.execution
    assert report["success"] and report["displace"]["applied"]
    wait = np.array(scene.location("wait").centre[:2])
    j = ex.object_names.index("salad")
    assert np.allclose(ex.objects[250, j, :2], wait + (-0.04, 0.04), atol=2e-3)
    closing = np.flatnonzero(np.diff(ex.fingers[:, 0]) > 0)[0]
    grasp_xy = ex.ee[closing, :2]
    assert np.linalg.norm(grasp_xy - (wait + (-0.04, 0.04))) < 0.006   # over the salad where it is
    assert np.linalg.norm(grasp_xy - wait) > 0.045                       # not where the plan put it


def test_runs_are_bit_for_bit_repeatable(scene):
    plan = plan_task(scene, "E meat@heat").plan
    logs = []
    for _ in range(2):
        world = build_world(scene)
        try:
            logs.append(execute(world, plan))
        finally:
            world.close()
    assert np.array_equal(logs[0].q, logs[1].q) and np.array_equal(logs[0].objects, logs[1].objects)


def test_a_step_that_cannot_finish_times_out_with_a_clear_error(scene):
    plan = plan_task(scene, "E meat@heat").plan
    world = build_world(scene)
    try:
        with pytest.raises(SimulationError, match=r"step 1 \(MOVE inter -> prep\).*not reached within 0.5 s"):
            execute(world, plan, Params(timeout=0.5), raise_on_failure=True)
    finally:
        world.close()
    report = execute_plan(scene, plan, params=Params(timeout=0.5), progress=False).report
    assert not report["success"] and "not reached within 0.5 s" in report["error"]
    assert report["failure_reasons"][0].startswith("not every step completed: step 1 (MOVE inter -> prep)")
    assert report["steps"][0]["status"] == "failed"


def test_bad_displace_text_is_a_clear_error(scene):
    with pytest.raises(LabkitError, match="expected OBJECT:DX,DY@STEP"):
        parse_displace("salad@3", scene)
    with pytest.raises(SceneError, match="unknown object 'salat'.*salad"):
        parse_displace("salat:0.1,0@10", scene)
    r = subprocess.run([sys.executable, "-m", "labkit.cli", "run", "--task", "task1", "--out", "/tmp/x",
                        "--displace", "pen:1,2"], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.startswith("labkit: error: --displace 'pen:1,2'")
    assert "Traceback" not in r.stderr


def test_cli_run_writes_report_gif_and_plots(tmp_path):
    r = subprocess.run([sys.executable, "-m", "labkit.cli", "run", "--task", "E meat@heat", "--out",
                        str(tmp_path), "--gif"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    def no_infinity(name):
        raise AssertionError(f"run.json is not strict JSON: {name}")

    report = json.loads((tmp_path / "run.json").read_text(), parse_constant=no_infinity)
    for key in ("success", "trace_accepted", "final_arrangement", "min_clearance_m", "steps",
                "sim_seconds", "wall_seconds", "files"):
        assert key in report
    assert report["success"] and report["final_arrangement"]["meat"] == "heat"
    assert [s["action"] for s in report["steps"]] == ["MOVE", "GRASP", "HOLD", "HOLD", "PLACE"]
    assert all(set(s) >= {"action", "duration", "status"} for s in report["steps"])
    names = sorted(p.rsplit("/", 1)[-1] for p in report["files"])
    assert names == ["clearance.png", "ee_path.png", "run.gif", "run.json"]
    gif = Image.open(tmp_path / "run.gif")
    assert gif.n_frames > 5 and gif.info["duration"] == 100 and gif.size == (320, 240)


def test_displacing_the_held_object_is_refused_with_a_clear_message():
    # control step 1300 (13 s) falls in "HOLD meat from prep to inter"
    with pytest.raises(DisplaceError, match="refused: meat is in the gripper at control step 1300"):
        run_task(None, "E meat@heat", displace="meat:0.02,0@1300", progress=False)


def test_goal_cylinders_come_from_the_simulator_not_the_plan(scene):
    from labkit.execution import Phase

    plan = plan_task(scene, "E meat@heat").plan
    world = build_world(scene)
    try:
        world.move_object("pen", 0.03, -0.02)
        world.step()
        executor = Executor(world)
        goal = executor.goal(Phase("reach", "travel"), plan.steps[4], None)  # HOLD meat to heat
        axes = {c.name: c.axis.point[:2] for c in goal.cylinders}
        pen = np.array(scene.location("pen").centre[:2]) + (0.03, -0.02)
        assert set(axes) == set(scene.object_names) and np.allclose(axes["pen"], pen, atol=1e-3)
        assert plan.steps[4].ee == "heat" and goal.region.name == "heat"
        assert goal.height == pytest.approx(scene.table.top + 0.20)
    finally:
        world.close()


def test_another_arrangement_and_task_run_too(scene):
    moved = scene.with_arrangement({"meat": "cool", "salad": "prep", "book": "pen", "pen": "pers-2"})
    report = run_task(moved, "E(pen@heat & book@book)", progress=False).report
    assert report["success"], report["error"]
    assert report["final_arrangement"]["pen"] == "heat" and report["final_arrangement"]["book"] == "book"
