"""Hidden checks of notebook 08 (replanning after a person changes the task's state): the DFA
state of an observed word, against the DFA's own run, and the abstraction node a replan
starts from, against :func:`labkit.execution.replan_start` and
:func:`labkit.execution.start_location`."""
from labkit.execution import observed_word, replan_start, start_location
from labkit.grading.checks import each, exercise, raises
from labkit.planning import INTER, load_scene, plan_task, task_of

NOTEBOOK = "08_replanning.ipynb"
TASKS = ("task1", "task2", "task2_tightened")


def reference_state(dfa, word):
    run = dfa.run(word)
    return run[-2], run[-1]


def observed_words(scene, task, rng, k):
    """``k`` words a run could observe: the plan's letters up to a random step, with a random
    object moved to a random location (or out of every region) now and then, of 1 to 12 letters."""
    plan = plan_task(scene, task).plan
    objects, places = scene.object_names, scene.location_names + (None,)
    out = []
    while len(out) < k:
        steps = list(plan.steps[:int(rng.integers(1, len(plan.steps) + 1))])
        trace = [dict(s.arrangement) for s in steps]
        for _ in range(int(rng.integers(0, 3))):
            a = dict(trace[-1])
            o = objects[int(rng.integers(len(objects)))]
            if a[o] != INTER:
                free = [p for p in places if p is None or p not in a.values()]
                a[o] = free[int(rng.integers(len(free)))]
                trace.insert(int(rng.integers(1, len(trace) + 1)), a)
        word = list(observed_word(task, scene, trace[-12:]))
        out.append(word)
    return out


@exercise("08-replan", points=4,
          reference={"observed_state": "labkit.execution.observe:dfa_state",
                     "replan_node": "labkit.execution.observe:replan_start"},
          forbid=["labkit.execution.observe:start_location", "labkit.execution.observe:replan",
                  "labkit.execution.observe:observed_word"])
def replanning(rng):
    scene = load_scene()
    f = "observed_state"
    for name in TASKS:
        dfa = task_of(scene, name).dfa
        words = observed_words(scene, task_of(scene, name), rng, 40)
        yield each(f"{name}: words a run observes (the plan's letters, objects moved by a person)", f,
                   [(dfa, w) for w in words], expect=[reference_state(dfa, w) for w in words])
    yield raises("an empty word (a run always has its start's letter)", f, task_of(scene, "task1").dfa, [],
                 error=ValueError)

    f = "replan_node"
    objects = scene.object_names
    for name in ("task1", "task2"):
        inputs = []
        steps = plan_task(scene, name).plan.steps
        for before, step in zip(steps, steps[1:]):
            for finished in (True, False):
                # a stopped step holds what the hand held before it, or after it (a GRASP before
                # the fingers closed, a PLACE before they opened, or after)
                now = step if finished or rng.random() < 0.5 else before
                held, a = now.held, dict(now.arrangement)
                if rng.random() < 0.4:                             # a person moved an object
                    o = objects[int(rng.integers(len(objects)))]
                    if a[o] != INTER:
                        a[o] = None if rng.random() < 0.5 else next(
                            (p for p in scene.location_names if p not in a.values()), a[o])
                inputs.append((a, held, step.action, step.ee, finished, objects))
        if not any(None in args[0].values() for args in inputs):
            a = {**inputs[0][0], "pen": None}
            inputs.append((a,) + inputs[0][1:])
        want = [tuple(replan_start(scene, a, held, start_location(action, ee, finished, held is not None))[1])
                for a, held, action, ee, finished, _ in inputs]
        yield each(f"{name}: after every step of its plan, finished or stopped, sometimes with an object moved",
                   f, inputs, expect=want)
