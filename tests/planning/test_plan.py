"""Plans: steps, narration, JSON for the CLI, and the paper's two tasks."""
import json
import subprocess
import sys

import pytest

from labkit.cli import main
from labkit.errors import LabkitError
from labkit.planning import GRASP, HOLD, MOVE, PLACE, load_scene, make_scene, plan_task, task_of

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


# ------------------------------------------------------------------ what was used, in words
@pytest.mark.parametrize("task, words", [
    ("true", "the task asks for nothing"),
    ("F true", "the task asks for nothing"),
    ("E pen@pen", "the task already holds at the start"),
    ("book@pers", "the task already holds at the start"),
])
def test_trivial_tasks_say_so_in_words(task, words):
    r = plan_task(load_scene(), task)
    assert r.found and len(r.plan) == 0 and r.summary.startswith(words)
    text = r.describe()
    assert text.startswith(f"task: {r.formula}\n") and f"plan: {words}" in text
    assert r.to_json()["summary"] == r.summary


def test_named_tasks_keep_their_name_in_the_header(task1):
    assert task1.describe().startswith("task task1: F(meat@heat") and task1.task.named
    tiny = make_scene(2, 3)
    assert plan_task(tiny, "E o0@l2", heuristic="none").search == "on the fly, Dijkstra"
    assert plan_task(tiny, "E o0@l2", "explicit").search == "explicit product, networkx Dijkstra"


# ------------------------------------------------------------------ budgets
def test_the_explicit_method_refuses_before_building_with_its_size():
    r = plan_task(load_scene(), "task2", method="explicit", max_nodes=100_000)
    assert not r.found and r.budget == "nodes" and r.expanded == 0
    assert r.reason.startswith("refused before building: the explicit product may have up to 325248 nodes")
    assert "|V_R| ≤ 40656" in r.reason and "node budget of 100000" in r.reason


def test_memory_is_a_budget_too(monkeypatch):
    import labkit.planning.plan as plan

    monkeypatch.setattr(plan, "memory_room", lambda: 400 * 300.0)   # room for about 300 nodes
    r = plan_task(load_scene(), "task2", heuristic="none")
    assert not r.found and r.budget == "memory" and 300 <= r.product_nodes <= 320
    assert "the memory: 0.00 GiB free holds about 300 product nodes" in r.reason
    r = plan_task(load_scene(), "task1", method="explicit")
    assert r.budget == "memory" and r.reason.startswith("refused before building")


def test_the_memory_room_is_read_from_the_system():
    from labkit.planning.plan import memory_room

    room = memory_room()
    assert room > 2**20 and (room == float("inf") or room < 2**50)


def test_a_memory_error_in_the_search_is_a_budget(monkeypatch):
    from labkit.planning.product import Product

    calls = iter(range(10**9))
    real = Product.successors

    def failing(self, p):
        if next(calls) == 500:
            raise MemoryError
        return real(self, p)

    monkeypatch.setattr(Product, "successors", failing)
    r = plan_task(load_scene(), "task2", heuristic="none")
    assert r.budget == "memory" and r.expanded == 501 and "MemoryError" in r.reason


def test_the_time_budget():
    r = plan_task(load_scene(), "task2", heuristic="none", timeout=1e-6)
    assert not r.found and r.budget == "time" and r.expanded == 256
    assert r.reason.startswith("search stopped at the time budget of 1e-06 s: ")
    assert "every plan costs at least" in r.reason
    with pytest.raises(LabkitError, match="timeout must be positive"):
        plan_task(load_scene(), "task1", timeout=0)


def cli(*args):
    return subprocess.run([sys.executable, "-m", "labkit.cli", *args], capture_output=True, text=True)


@pytest.mark.parametrize("args, start", [
    (["plan", "--task", "task2", "--heuristic", "none", "--max-nodes", "500"],
     "labkit: error: search stopped at the node budget of 500 product nodes: "),
    (["plan", "--task", "task2", "--heuristic", "none", "--timeout", "0.000001"],
     "labkit: error: search stopped at the time budget of 1e-06 s: "),
    (["plan", "--task", "task2", "--method", "explicit", "--max-nodes", "1000"],
     "labkit: error: refused before building: the explicit product may have up to 325248 nodes"),
    (["run", "--task", "task2", "--out", "{tmp}", "--max-nodes", "50"],
     "labkit: error: task 'task2' has no plan in scene 'assistive': search stopped at the node budget of 50"),
])
def test_a_budget_ends_the_cli_with_one_error_line(tmp_path, args, start):
    r = cli(*[a.replace("{tmp}", str(tmp_path)) for a in args])
    assert r.returncode == 2 and r.stdout == "", r.stdout
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(start), r.stderr
    assert "expanded" in lines[0] or "closed form" in lines[0]


def test_a_memory_error_anywhere_is_one_line(monkeypatch, capsys):
    import labkit.planning

    def exhausted(*args, **kwargs):
        raise MemoryError

    monkeypatch.setattr(labkit.planning, "plan_task", exhausted)
    assert main(["plan", "--task", "task1"]) == 2
    assert capsys.readouterr().err == "labkit: error: out of memory\n"
