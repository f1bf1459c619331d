"""Tasks executed end to end, physically honest: both paper tasks and tasks labkit was not tuned to.

Each task runs once and is checked for everything at once: success as judged by the
simulator, no robot link deeper than 1 mm in any body at any control step, every link
group clear of every body, no limit exceeded, every grasp holding with opposing finger
contacts, every placed object settled within 1 mm of where it was let go, and the held
object rigid in the hand.
"""
import numpy as np
import pytest

from labkit.planning import load_scene
from labkit.resources import scene_file
from labkit.robot.jaco import jaco
from labkit.sim import run_task
from labkit.sim.world import pose_matrices

BREAKFAST = scene_file("breakfast")

TASKS = {
    "paper task 1": (None, "task1"),
    "paper task 2": (None, "task2"),
    # both regions are taken: one object must wait elsewhere (a swap)
    "swap meat and salad": (None, "E(meat@wait & salad@prep)"),
    # the book stands in a person region: it must be moved out of the way
    "serve salad and meat": (None, "E(salad@pers & meat@pers)"),
    # one object through three regions in order (a chain)
    "meat heated, cooled, served": (None, "E(meat@heat & X E(meat@cool & X E meat@pers))"),
    # an until-ordering: the salad is not served before the meat is heated
    "heat, then serve": (None, "(!salad@pers U meat@heat) & E salad@pers"),
    # every object moves
    "every object": (None, "E(meat@cool & salad@prep & book@book & pen@wait)"),
    # the second scene: a taller bottle, a flat toast, a long thin spoon, a wide tray
    "breakfast: serve": (BREAKFAST, "serve"),
    "breakfast: tidy": (BREAKFAST, "tidy"),
}


def check_physically_honest(run, scene):
    report, ex, plan = run.report, run.execution, run.plan
    assert report["success"], report["failure_reasons"]
    assert report["completed"] and report["trace_accepted"] and report["failure_reasons"] == []
    assert report["observed_dfa_run"] == report["planned_dfa_run"]
    # final positions, read back from the simulator's log, lie in the planned regions
    for j, name in enumerate(ex.object_names):
        assert scene.locate(ex.objects[-1, j]) == plan.final_arrangement[name]
    # no robot link ever deeper than 1 mm in any body, at any control step
    assert report["max_penetration_m"] <= 1e-3 and ex.penetration.max() == report["max_penetration_m"]
    # every link group clear of every body, and the report's minima are the log's
    by_link = report["min_clearance_by_link_m"]
    assert set(by_link) >= {"base", "shoulder", "upper_arm", "forearm", "wrist", "hand", "fingers", "held_object"}
    assert min(by_link.values()) >= 0.0 and report["min_clearance_m"] == min(by_link.values())
    for g, name in enumerate(ex.link_names):
        assert np.min(ex.link_clearance[:, g]) == pytest.approx(by_link[name], abs=1e-12)
    assert set(report["min_clearance_by_obstacle_m"]) == {"table", *(w.name for w in scene.walls), "person",
                                                          *scene.object_names}
    # no joint position or velocity limit exceeded; the log integrates the commands exactly
    arm = jaco()
    assert report["limits_ok"] and np.all(np.abs(ex.qd) <= arm.qd_max + 1e-9)
    assert arm.within_limits(ex.q.min(axis=0)) and arm.within_limits(ex.q.max(axis=0))
    assert np.allclose(np.diff(ex.q, axis=0), 0.01 * ex.qd[1:], atol=1e-12)
    # every grasp: the thumb and both fingers touch, none goes into the object
    grasps = [s["grasp"] for s in report["steps"] if s["action"] == "GRASP"]
    assert len(grasps) == sum(1 for s in plan.steps if s.action == "GRASP") > 0
    for g in grasps:
        assert g["finger_contacts"] == 3 and all(abs(d) <= 1e-3 for d in g["contact_distances_m"])
        assert 0.0 < min(g["finger_angles_rad"]) and g["max_penetration_m"] <= 1e-3
    # every placed object settles within 1 mm of where it was let go
    places = [s["place"] for s in report["steps"] if s["action"] == "PLACE"]
    assert places and max(p["settle_error_m"] for p in places) <= 1e-3
    # the held object is rigid in the hand (to 0.1 mm) and hangs below it
    arm = jaco(base=scene.robot.pose())
    for k, node in enumerate(plan.nodes[1:], start=1):
        if node.action != "HOLD":
            continue
        rows = np.flatnonzero(ex.step_of == k)
        j = ex.object_names.index(node.held)
        T = pose_matrices(ex.objects[rows, j], ex.object_quats[rows, j])
        local = np.array([np.linalg.solve(arm.ee_pose(ex.q[i]), Ti)[:3, 3] for i, Ti in zip(rows, T)])
        assert np.ptp(local, axis=0).max() < 1e-4
        assert np.all(ex.ee[rows, 2] > ex.objects[rows, j, 2])


@pytest.mark.parametrize("name", list(TASKS))
def test_task_runs_physically_honest(name):
    scene_path, task = TASKS[name]
    scene = load_scene(scene_path)
    run = run_task(scene, task, progress=False)
    check_physically_honest(run, scene)


def test_the_hand_turns_to_close_across_the_narrow_side():
    # the book (6 x 12 cm) lies with its long side along y; the hand must close along x
    scene = load_scene()
    run = run_task(scene, "E book@book", progress=False)
    ex = run.execution
    grasp = next(s for s in run.report["steps"] if s["action"] == "GRASP")
    rows = np.flatnonzero(ex.step_of == grasp["index"])
    closing = rows[np.flatnonzero(np.diff(ex.fingers[rows, 0]) > 0)[0]]
    arm = jaco(base=scene.robot.pose())
    x_hand = arm.ee_pose(ex.q[closing])[:3, 0]
    j = ex.object_names.index("book")
    R_book = pose_matrices(ex.objects[closing, j], ex.object_quats[closing, j])[0, :3, :3]
    assert abs(x_hand @ R_book[:, 0]) > np.cos(np.radians(2.0))      # fingers close across the 6 cm side
    # and it turned before it descended: at the travel height already aligned
    start = run.plan.steps[grasp["index"]]
    lowering = rows[np.flatnonzero(ex.ee[rows, 2] < scene.table.top + 0.19)[0]]
    assert abs(arm.ee_pose(ex.q[lowering])[:3, 0] @ R_book[:, 0]) > np.cos(np.radians(3.0)), start
    assert grasp["grasp"]["finger_contacts"] == 3 and min(grasp["grasp"]["finger_angles_rad"]) > 0.1
