"""A person changes the task's state mid-run; the robot notices and replans (both paper tasks).

For each paper task: an object taken back before it was needed (or while still needed),
one taken back after it was needed, an object dropped into the region the robot is going
to, and a move that makes the task impossible. Every run is simulated once; its checks
compare what the robot did with independent computations: the replay validator on every
replan's plan, the finite-trace semantics of the formula on the observed word, and the
abstract state read back from the trajectory."""
import json

import pytest

from labkit.benchmarks.sim import replan_states
from labkit.execution import DisplaceError, replan, replan_start
from labkit.ltl.semantics import holds
from labkit.planning import INTER, load_scene, replay
from labkit.sim import run_task, write_run


@pytest.fixture(scope="module")
def scene():
    return load_scene()


def _observed_at(run, scene, k: int, held) -> dict:
    """The arrangement the trajectory shows after control step ``k`` (the held object at inter)."""
    ex = run.execution
    return {name: INTER if name == held else scene.locate(ex.objects[k, j])
            for j, name in enumerate(ex.object_names)}


def check_recovered(run, scene, moves, bench=None):
    """What every recovered run must show; returns its report. ``bench``: the index of this
    event in the replanning benchmark, whose state (rebuilt from the plan) must be this run's."""
    report = run.report
    if bench is not None:
        task, trace, held, ee, _ = replan_states(scene)[bench]
        assert replan_start(scene, trace[-1], held, ee)[1] == run.replans[0].start
        assert replan(scene, task, trace, held, ee).dfa_state == run.replans[0].dfa_state
    assert report["success"], report["failure_reasons"]
    assert report["trace_accepted"] and report["completed"]
    assert [e["by"] for e in report["events"]] == [f"--move {m}" for m in moves]
    assert run.replans and len(run.replans) == len(moves)
    for record in run.replans:
        assert record.found and record.length == len(record.plan)
        start = record.start
        observed = dict(zip(scene.object_names, start.arrangement))
        assert observed == _observed_at(run, scene, record.step - 1, start.held)   # read back from the simulator
        view, _ = replan_start(scene, observed, start.held, start.ee)
        assert replay(view, record.plan.nodes) == []                            # physically valid, replayed
        assert record.plan.dfa_run[1] == record.dfa_state                       # from the observed DFA state
    word = [set(letter) for letter in report["observed_word"]]
    assert holds(run.plan.task.formula, word)                                   # the semantics, not the DFA
    assert report["observed_dfa_run"][-1] in run.plan.task.dfa.accepting
    assert report["max_penetration_m"] <= 1e-3 and report["min_clearance_m"] >= 0.0
    top = scene.table.top
    for step in report["steps"]:                                                # never let go mid-air
        if "place" in step:
            x, y, z = step["place"]["release_position_m"]
            bottom = z - scene.object(step["place"]["object"]).size[2] / 2
            assert bottom - top < 2e-3
    return report


def check_impossible(run, why: str):
    report = run.report
    assert not report["success"] and not report["completed"]
    assert "no plan from the observed state" in report["error"] and why in report["error"]
    assert run.replans and not run.replans[-1].found and run.replans[-1].plan is None
    assert report["failure_reasons"][0].startswith("not every step completed: replanning at")
    assert report["sim_seconds"] < 3.0              # ended at the event, not after a timeout


def _run(task, *moves, displace=None):
    return run_task(None, task, moves=moves, displace=displace, progress=False)


# ---------------------------------------------------------------------- task 1
def test_task1_meat_taken_back_before_it_was_needed(scene):
    # while the robot goes for the salad, the heated meat is put back on the preparation area
    run = _run("task1", "meat:prep@4200")
    report = check_recovered(run, scene, ["meat:prep@4200"], bench=0)
    assert report["events"][0] | {"time": 0} == {"step": 4200, "time": 0, "object": "meat", "from": "heat",
                                                 "to": "prep", "by": "--move meat:prep@4200"}
    replan = run.replans[0]
    assert replan.dfa_state == 0                                  # meat@heat & salad@pers not seen yet
    assert ("meat", "prep", "heat") in replan.plan.moved()       # so the meat is heated again
    interrupted = [s for s in report["steps"] if s["status"] == "interrupted"]
    assert [(s["action"], s["ee"]) for s in interrupted] == [("GRASP", "wait")]   # empty hand: stopped at once
    assert replan.start.ee == "wait" and replan.plan.nodes[1].action == "GRASP"
    from labkit.sim.viz import plot_replans   # each step named in full: pers-1 and pers-2 told apart

    texts = {t.get_text() for t in plot_replans(run).axes[0].texts}
    assert {"M\npers-1", "H\nsalad", "G\nbook"} <= texts and not any(t.endswith("-") for t in texts)


def test_task1_salad_taken_back_after_it_was_needed(scene):
    run = _run("task1", "salad:wait@7000")
    report = check_recovered(run, scene, ["salad:wait@7000"], bench=1)
    replan = run.replans[0]
    assert replan.dfa_state == 1                                  # kept, not reset: only meat@pers is left
    assert all(step.target != "salad" for step in replan.plan.steps)
    assert report["final_arrangement"]["salad"] == "wait"
    assert len(report["steps"]) < len(run.plan) and report["arrangement_matches"]


def test_task1_book_dropped_where_the_salad_is_going(scene):
    # the robot carries the salad to pers-2; the book is put down there
    run = _run("task1", "book:pers-2@5600")
    report = check_recovered(run, scene, ["book:pers-2@5600"], bench=2)
    stopped = next(s for s in report["steps"] if s["status"] == "interrupted")
    assert (stopped["action"], stopped["ee"], stopped["held"]) == ("HOLD", "pers-2", "salad")
    stop = stopped["start"] + stopped["duration"]
    assert abs(stop - report["events"][0]["time"]) < 0.05 and "place" not in stopped   # at once, salad kept
    replan = run.replans[0]
    assert replan.start.action == "HOLD" and replan.start.held == "salad"
    assert replan.plan.nodes[1].action == "HOLD" and all(s.ee != "pers-2" or s.action != "PLACE"
                                                          for s in replan.plan.steps[:3])


def test_task1_salad_pushed_out_of_every_region_is_impossible(scene, tmp_path):
    run = _run("task1", displace="salad:0.14,0@100")
    check_impossible(run, "salad moved from wait to no region")
    write_run(run, tmp_path)
    data = json.loads((tmp_path / "run.json").read_text())
    assert data["events"][0]["to"] is None and data["replans"][0]["found"] is False
    assert data["replans"][0]["reason"] and data["replans"][0]["plan"] == []


# ---------------------------------------------------------------------- task 2
def test_task2_book_taken_back_while_it_is_needed(scene):
    run = _run("task2", "book:pers-1@6700")
    check_recovered(run, scene, ["book:pers-1@6700"], bench=4)
    replan = run.replans[0]
    assert replan.dfa_state == 2 and ("book", "pers-1", "book") in replan.plan.moved()


def test_task2_salad_taken_back_after_it_was_needed(scene):
    run = _run("task2", "salad:wait@10000")
    check_recovered(run, scene, ["salad:wait@10000"], bench=5)
    replan = run.replans[0]
    assert replan.dfa_state == 6                                  # only meat@heat is left
    assert replan.plan.moved() == [("meat", "pers-2", "heat")]


def test_task2_pen_dropped_on_the_heater_the_meat_is_going_to(scene):
    run = _run("task2", "pen:heat@11700")
    report = check_recovered(run, scene, ["pen:heat@11700"], bench=6)
    replan = run.replans[0]
    assert replan.start.held == "meat" and replan.dfa_state == 6
    moved = replan.plan.moved()
    assert moved[0][0] == "meat" and ("pen", "heat") == moved[1][:2] and moved[-1][::2] == ("meat", "heat")
    assert report["final_arrangement"]["meat"] == "heat"


def test_task2_meat_pushed_out_of_every_region_is_impossible():
    check_impossible(_run("task2", displace="meat:0,-0.17@100"), "meat moved from prep to no region")


def test_task2_tightened_meat_served_before_it_was_heated_is_impossible():
    # (!meat@pers U meat@heat): a person gives the raw meat to the person first
    run = _run("task2_tightened", "meat:pers-2@100")
    check_impossible(run, "what has happened so far rules the task out")


# ---------------------------------------------------------------------- refusals, the paper's static run
def test_a_move_into_another_object_or_of_the_held_one_is_refused():
    with pytest.raises(DisplaceError, match=r"--move salad:prep@50: refused at control step 50: salad would end "
                                            r"\d+ mm inside meat"):
        _run("E meat@heat", "salad:prep@50")
    with pytest.raises(DisplaceError, match="--move meat:cool@1300: refused: meat is in the gripper"):
        _run("E meat@heat", "meat:cool@1300")


def test_a_displacement_into_the_target_region_is_recovered_from():
    # the static plan fails at once (test_run.py); replanning clears heat first
    run = run_task(None, "E salad@heat", displace="meat:0.02,-0.28@100", progress=False)
    report = run.report
    assert report["success"], report["failure_reasons"]
    assert report["events"][0]["from"] == "prep" and report["events"][0]["to"] == "heat"
    assert ("meat", "heat") == run.replans[0].plan.moved()[0][:2]


def test_an_object_taken_from_between_the_closing_fingers():
    # control step 1069: the fingers are closing on the meat at prep when a person takes it to cool
    run = run_task(None, "E meat@heat", moves=["meat:cool@1069"], progress=False)
    report = run.report
    assert report["success"], report["failure_reasons"]
    grasp = report["steps"][1]
    assert (grasp["action"], grasp["status"]) == ("GRASP", "interrupted") and grasp["grasp"]["finger_contacts"] < 2
    assert run.execution.fingers[run.replans[0].step - 1].max() == 0.0     # opened again before replanning
    assert run.replans[0].start.ee == "prep" and ("meat", "cool", "heat") in run.replans[0].plan.moved()
