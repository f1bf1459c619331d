"""Noticing and replanning without the simulator: events, the DFA state of an observed word,
the replanning start node, plan_task from a start (checked against the replay validator and
against an independent search)."""
import itertools

import pytest

from labkit.errors import LabkitError, SceneError
from labkit.execution import (Event, changes, dfa_state, observed_word, parse_move, replan_start,
                              start_location)
from labkit.ltl.semantics import holds
from labkit.planning import INTER, Node, load_scene, plan_task, replay, task_of


@pytest.fixture(scope="module")
def scene():
    return load_scene()


def test_a_difference_the_plan_did_not_make_is_an_event(scene):
    expected = dict(scene.initial)
    assert changes(expected, dict(expected), 5, 0.06) == []
    observed = {**expected, "salad": "pers-2", "pen": None}
    events = changes(expected, observed, 120, 1.21, by=["--move salad:pers-2@120"])
    assert [(e.object, e.source, e.target, e.step) for e in events] == [("salad", "wait", "pers-2", 120),
                                                                          ("pen", "pen", None, 120)]
    assert events[1].text() == "pen moved from pen to no region"
    assert events[0].to_json() == {"step": 120, "time": 1.21, "object": "salad", "from": "wait", "to": "pers-2",
                                   "by": "--move salad:pers-2@120"}


def test_the_dfa_state_of_an_observed_word_agrees_with_the_finite_trace_semantics(scene):
    # every word of up to three letters over task1's propositions: the state is accepting iff the
    # word satisfies the formula (brute force, labkit.ltl.semantics), and a satisfied task stays satisfied
    task = task_of(scene, "task1")
    aps = sorted(task.aps)
    letters = [frozenset(c) for r in range(len(aps) + 1) for c in itertools.combinations(aps, r)
               if len({ap.partition("@")[0] for ap in c}) == len(c)]      # an object is in one place
    for n in (1, 2, 3):
        for word in itertools.product(letters, repeat=n):
            before, after = dfa_state(task, word)
            assert (after in task.dfa.accepting) == holds(task.formula, list(word))
            assert before == task.dfa.run(word)[-2]
            if after in task.dfa.accepting:
                assert all(task.dfa.step(after, s) in task.dfa.accepting for s in letters)
    with pytest.raises(LabkitError, match="at least the start's letter"):
        dfa_state(task, ())


def test_observed_word_reads_each_arrangement(scene):
    task = task_of(scene, "task1")
    served = {"meat": "heat", "salad": "pers-2", "book": "pers-1", "pen": "pen"}
    word = observed_word(task, scene, [dict(scene.initial), served, {**served, "salad": None}])
    assert word == (frozenset(), frozenset({"meat@heat", "salad@pers"}), frozenset({"meat@heat"}))


def test_the_replanning_start_node(scene):
    observed = {"meat": INTER, "salad": "pers-1", "book": None, "pen": "pen"}
    view, v = replan_start(scene, observed, "meat", INTER)
    assert v == Node("HOLD", INTER, "meat", (INTER, "pers-1", None, "pen"))
    assert dict(view.initial) == observed and view.locations == scene.locations
    _, empty = replan_start(scene, dict(scene.initial), None, "wait")
    assert empty == Node("MOVE", "wait", None, scene.arrangement0)
    with pytest.raises(LabkitError, match="meat and salad both stand in heat"):
        replan_start(scene, {**scene.initial, "meat": "heat", "salad": "heat"}, None, INTER)
    # where the end effector is, for the abstraction, after a step that finished or stopped
    assert start_location("HOLD", "heat", finished=True, holding=True) == "heat"
    assert start_location("HOLD", "heat", finished=False, holding=True) == INTER
    assert start_location("PLACE", "heat", finished=False, holding=True) == INTER     # region taken, kept in hand
    assert start_location("PLACE", "heat", finished=False, holding=False) == "heat"   # lifting off it
    assert start_location("GRASP", "wait", finished=False, holding=False) == "wait"


def _starts(scene):
    """Mid-run states: (observed arrangement, held, ee, DFA state before the node's letter)."""
    a = dict(scene.initial)
    return [
        ({**a, "meat": "heat", "salad": "wait"}, None, INTER, 0),            # the meat heated, nothing served
        ({**a, "meat": INTER, "salad": "pers-2"}, "meat", INTER, 1),          # carrying the meat, q1
        ({**a, "salad": "pers-2", "book": "heat"}, None, "pers-2", 0),        # heat taken by the book
        ({**a, "meat": "heat", "pen": None}, None, INTER, 0),                  # the pen in no region
    ]


@pytest.mark.parametrize("k", range(4))
def test_a_plan_from_a_start_is_valid_optimal_and_accepted(scene, k):
    task = task_of(scene, "task1")
    observed, held, ee, z = _starts(scene)[k]
    view, v = replan_start(scene, observed, held, ee)
    result = plan_task(view, task, start=(v, z))
    assert result.found, result.reason
    plan = result.plan
    assert plan.nodes[0] == v and plan.dfa_run[0] == z
    assert replay(view, plan.nodes) == []                               # physics, replayed independently
    run = [z]
    for letter in plan.letters:
        run.append(task.dfa.step(run[-1], letter))
    assert plan.dfa_run == tuple(run) and run[-1] in task.dfa.accepting
    # the relaxed heuristic stays admissible from a start: A* as short as Dijkstra
    assert len(plan) == len(plan_task(view, task, heuristic="none", start=(v, z)).plan)
    if observed.get("pen") is None:
        assert all(s.target != "pen" for s in plan.steps)               # no plan grasps an object in no region


def test_a_start_at_v0_plans_as_a_scene_in_that_arrangement(scene):
    task = task_of(scene, "task2")
    arrangement = {**scene.initial, "salad": "cool", "meat": "heat"}
    view, v = replan_start(scene, arrangement, None, INTER)
    fresh = plan_task(scene.with_arrangement(arrangement), task)
    assert len(plan_task(view, task, start=(v, task.dfa.initial)).plan) == len(fresh.plan)


def test_what_has_happened_can_rule_the_task_out(scene):
    # (!meat@pers U meat@heat): the meat reached the person before it was heated
    task = task_of(scene, "task2_tightened")
    word = observed_word(task, scene, [dict(scene.initial), {**scene.initial, "meat": "pers-2"}])
    before, after = dfa_state(task, word)
    view, v = replan_start(scene, {**scene.initial, "meat": "pers-2"}, None, INTER)
    result = plan_task(view, task, start=(v, before))
    assert not result.found and "what has happened so far rules the task out" in result.reason
    # the salad pushed out of every region: salad@pers can never hold again
    view, v = replan_start(scene, {**scene.initial, "salad": None}, None, INTER)
    assert not plan_task(view, task_of(scene, "task1"), start=(v, 0)).found


def test_a_bad_start_is_refused(scene):
    v = Node("HOLD", INTER, None, scene.arrangement0)               # HOLD with an empty hand
    with pytest.raises(LabkitError, match="not a valid abstraction node"):
        plan_task(scene, "task1", start=(v, 0))
    with pytest.raises(LabkitError, match="DFA has states 0 to 2"):
        plan_task(scene, "task1", start=(Node("MOVE", INTER, None, scene.arrangement0), 7))
    with pytest.raises(LabkitError, match="on the fly"):
        plan_task(scene, "task1", method="explicit", start=(Node("MOVE", INTER, None, scene.arrangement0), 0))


def test_bad_move_text_is_a_clear_error(scene):
    assert parse_move(" book : pers-2 @ 300 ", scene).text() == "book:pers-2@300"
    with pytest.raises(LabkitError, match="expected OBJECT:LOCATION@STEP"):
        parse_move("book:0.1,0@3", scene)
    with pytest.raises(SceneError, match="unknown location 'pers3'.*pers-1|unknown location 'pers3'"):
        parse_move("book:pers3@3", scene)
    with pytest.raises(SceneError, match="unknown object 'bok'"):
        parse_move("bok:wait@3", scene)
    assert isinstance(Event(1, 0.02, "pen", "pen", None), Event)
