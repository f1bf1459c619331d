"""Plans executed on the simulated JACO: files, displacements, failures that say why.

The task runs themselves (success, penetration, clearances, limits) are in test_tasks.py."""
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
from labkit.resources import scene_file
from labkit.sim import Executor, execute, execute_plan, run_task
from labkit.sim.files import TRAJECTORY_COLUMNS
from labkit.sim.world import build_world


@pytest.fixture(scope="module")
def scene():
    return load_scene()


def test_plan_steps_map_to_controller_goals():
    kinds = lambda action, ee: [(ph.kind, ph.height) for ph in motion_phases(action, ee)]  # noqa: E731
    assert kinds("MOVE", "inter") == [("reach", "inter")]
    assert kinds("HOLD", "heat") == [("reach", "travel")]
    assert kinds("GRASP", "prep") == [("reach", "grasp"), ("close", None), ("reach", "travel")]
    assert kinds("PLACE", "heat") == [("reach", "place"), ("open", None), ("reach", "travel")]
    with pytest.raises(PlanStepError, match="only at locations"):
        motion_phases("GRASP", "inter")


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
    assert names == ["clearance.png", "ee_path.png", "run.gif", "run.json", "trajectory.npz"]
    grasp = report["steps"][1]["grasp"]
    assert grasp["object"] == "meat" and grasp["finger_contacts"] == 3 and len(grasp["finger_angles_rad"]) == 3
    assert report["max_penetration_m"] <= 1e-3 and report["moved_by_hand"] == []
    gif = Image.open(tmp_path / "run.gif")
    assert gif.n_frames > 5 and gif.info["duration"] == 100 and gif.size == (320, 240)
    # the trajectory replays the run outside labkit: its columns as documented, its last poses the verdict's
    data = np.load(tmp_path / "trajectory.npz")
    assert set(data.files) == set(TRAJECTORY_COLUMNS)
    n = report["control_steps"]
    assert data["t"].shape == (n,) and data["q"].shape == (n, 6) and data["fingers"].shape == (n, 3)
    assert data["object_pose"].shape == (n, 4, 7) and list(data["objects"]) == ["meat", "salad", "book", "pen"]
    assert data["t"][-1] == pytest.approx(report["sim_seconds"])
    scene = load_scene()
    final = {str(name): scene.locate(pose[:3]) for name, pose in zip(data["objects"], data["object_pose"][-1])}
    assert final == report["final_arrangement"]
    assert np.allclose(np.linalg.norm(data["object_pose"][:, :, 3:], axis=2), 1.0)
    arm = jaco(base=scene.robot.pose())
    assert np.allclose(arm.ee_pose(data["q"][-1])[:3, 3], data["ee"][-1], atol=1e-6)


def test_a_blocked_region_fails_at_once_naming_the_object_in_the_way():
    # the meat is pushed into heat (control step 100) before the salad is brought there; the plan is
    # executed as the paper does, once (with replanning the robot clears heat first: test_replan.py)
    report = run_task(None, "E salad@heat", displace="meat:0.02,-0.28@100", progress=False, replan=False).report
    assert not report["success"] and report["moved_by_hand"] == ["meat"]
    failed = report["steps"][-1]
    assert failed["status"] == "failed" and failed["action"] == "HOLD" and failed["ee"] == "heat"
    assert failed["duration"] < 0.05  # refused when the step begins, not after a timeout
    assert "region 'heat' has no free spot for salad: meat is in the way" in report["error"]
    assert report["error"].startswith("step 4 (HOLD salad inter -> heat)")


def test_a_region_is_used_where_it_is_free():
    # the apple is pushed into the middle of the tray (40 cm wide); the toast goes beside it (the plan
    # executed once: a replan would first take the apple out, the abstraction holds one object per location)
    scene = load_scene(scene_file("breakfast"))
    run = run_task(scene, "E toast@tray", displace="apple:0.13,0.22@100", progress=False, replan=False)
    report, ex = run.report, run.execution
    assert report["success"], report["failure_reasons"]
    assert report["moved_by_hand"] == ["apple"] and report["final_arrangement"]["apple"] == "tray"
    toast, apple = (ex.objects[-1, ex.object_names.index(n)] for n in ("toast", "apple"))
    tray = np.array(scene.location("tray").centre[:2])
    assert np.linalg.norm(apple[:2] - tray) < 0.01                  # the usual spot is taken
    assert scene.locate(toast) == "tray" and abs(toast[0] - apple[0]) > 0.08
    assert report["max_penetration_m"] <= 1e-3 and report["min_clearance_m"] >= 0.0


def test_a_stall_ends_the_step_with_its_reason():
    # the salad is pushed next to the meat: its cylinder covers the meat, the hand cannot descend
    report = run_task(None, "E meat@heat", displace="salad:-0.86,0@100", progress=False).report
    assert not report["success"]
    failed = report["steps"][-1]
    assert failed["action"] == "GRASP" and failed["status"] == "failed"
    assert "stalled: no progress for 2 s" in report["error"] and "held back by salad" in report["error"]
    assert failed["duration"] < 10.0  # the stall, not the 25 s timeout


def test_an_object_moved_by_hand_that_the_task_never_touches_does_not_fail_it():
    # the pen is pushed out of its region; the task (meat to heat) is still done as asked
    report = run_task(None, "E meat@heat", displace="pen:-0.15,0@100", progress=False).report
    assert report["success"], report["failure_reasons"]
    assert report["moved_by_hand"] == ["pen"] and report["final_arrangement"]["pen"] is None
    assert report["moved_by_plan"] == ["meat"]
    # noticed and replanned for: the last plan knows the pen is in no region, so everything ended where it says
    assert [e["object"] for e in report["events"]] == ["pen"] and report["arrangement_matches"]
    static = run_task(None, "E meat@heat", displace="pen:-0.15,0@100", progress=False, replan=False).report
    assert static["success"] and static["events"] and not static["replans"] and not static["arrangement_matches"]


@pytest.mark.parametrize("displace, message", [
    ("meat:0.96,0@50", r"refused at control step 50: meat would end \d+ mm inside salad"),
    ("pen:-0.30,-0.06@50", r"refused at control step 50: pen would end \d+ mm inside the robot's base"),
    ("pen:0,0.2@50", r"refused: pen would stand at \(0.300, 0.560\) m, off the table"),
])
def test_a_displacement_into_a_body_or_off_the_table_is_refused(displace, message):
    with pytest.raises(DisplaceError, match=message) as info:
        run_task(None, "E meat@heat", displace=displace, progress=False)
    assert "np.float64" not in str(info.value)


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
