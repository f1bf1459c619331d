"""Plans: steps, narration, JSON for the CLI, and the paper's two tasks."""
import json

import pytest

from labkit.cli import main
from labkit.planning import GRASP, HOLD, MOVE, PLACE, load_scene, plan_task, task_of

KEYS = {"plan", "cost", "abstraction_nodes", "product_nodes", "expanded", "seconds", "labels", "dfa"}
STEP_KEYS = {"action", "ee", "held", "arrangement", "dfa_state"}


@pytest.fixture(scope="module")
def task1():
    return plan_task(load_scene(), "task1")


def test_plan_structure(task1):
    plan = task1.plan
    steps = plan.steps
    assert len(steps) == len(plan.nodes) == len(plan) + 1 == len(plan.dfa_run) - 1
    assert steps[0].action == MOVE and steps[0].ee == "inter" and steps[0].held is None
    assert plan.actions[:5] == (MOVE, GRASP, HOLD, HOLD, PLACE)
    assert steps[-1].dfa_state in task1_dfa_accepting()
    for s in steps:
        assert set(s.arrangement) == {"meat", "salad", "book", "pen"}
        assert (s.held is None) == (s.action in (MOVE, PLACE))
    with pytest.raises(Exception):
        plan.cost = 0
    with pytest.raises(TypeError):
        steps[1].arrangement["meat"] = "heat"


def task1_dfa_accepting():
    s = load_scene()
    return task_of(s, "task1").dfa.accepting


def test_narration(task1):
    lines = task1.plan.narration()
    assert lines[0] == "START with the gripper empty at inter"
    for line, step in zip(lines[1:], task1.plan.steps[1:]):
        assert line.split()[0] == step.action
    assert any(line.startswith("HOLD salad from wait to inter") for line in lines)
    assert any(line.startswith("HOLD salad from inter to pers-") for line in lines)
    assert "PLACE meat at heat" in lines


def test_task1_semantics(task1):
    """Heat the meat and serve the salad, then serve the meat; something leaves a person area."""
    moved = task1.plan.moved()
    objs = [m[0] for m in moved]
    assert moved[-1][0] == "meat" and moved[-1][2].startswith("pers-")
    assert ("meat", "prep", "heat") in moved and any(o == "salad" and t.startswith("pers-")
                                                      for o, _, t in moved)
    assert len(moved) == 4 and ("book" in objs[2:3] or objs.count("salad") == 2)


def test_json_keys_exactly_as_the_issue(task1):
    j = task1.to_json()
    assert KEYS <= set(j)
    assert set(j["dfa"]) >= {"states", "edges"} and j["dfa"]["states"] == 3
    assert all(STEP_KEYS <= set(s) for s in j["plan"])
    assert j["plan"][0]["held"] is None and j["labels"]["pers-1"] == "pers"
    assert j["cost"] == 23 and j["product_nodes"] >= j["expanded"] > 0
    json.dumps(j)


def test_cli_plan_json_and_text(capsys):
    assert main(["plan", "--task", "task2", "--json"]) == 0
    j = json.loads(capsys.readouterr().out)
    assert KEYS <= set(j) and j["dfa"] == {"states": 8, "edges": 19} and len(j["plan"]) == 24
    assert main(["plan", "--task", "E meat@cool", "--method", "explicit"]) == 0
    out = capsys.readouterr().out
    assert "PLACE meat at cool" in out
    assert main(["plan", "--task", "E(meat@heat & salad@heat)"]) == 1
    assert "no plan" in capsys.readouterr().out
    assert main(["plan", "--task", "E meat@heet"]) == 2
    assert "did you mean" in capsys.readouterr().err
