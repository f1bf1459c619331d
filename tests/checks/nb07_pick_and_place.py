"""Hidden checks of notebook 07 (pick and place on the simulated JACO): the phases that
execute a plan step, against :func:`labkit.execution.phases.motion_phases`, and the
student's own co-safe task, judged by meaning against the task statement's formula."""
from labkit.grading.checks import each, exercise, raises, same_formula, value
from labkit.execution import motion_phases

NOTEBOOK = "07_pick_and_place.ipynb"


def reference_phases(action, ee):
    return [(ph.kind, ph.height) for ph in motion_phases(action, ee)]


@exercise("07-phases", points=3, reference={"step_phases": "labkit.execution.phases:motion_phases"})
def phases(rng):
    f = "step_phases"
    named = [("MOVE", "inter"), ("HOLD", "pers-2"), ("GRASP", "prep"), ("PLACE", "heat")]
    yield each("MOVE to inter, HOLD to pers-2, GRASP at prep, PLACE at heat", f, named,
               expect=[reference_phases(*s) for s in named])
    steps = [(a, ee) for a in ("MOVE", "HOLD", "GRASP", "PLACE")
             for ee in ("inter", "prep", "heat", "cool", "wait", "book", "pers-1", "pers-2", "pen")
             if not (a in ("GRASP", "PLACE") and ee == "inter")]
    yield each("every action at every location of the paper's scene", f, steps,
               expect=[reference_phases(*s) for s in steps], weight=2)
    yield raises("an unknown action", f, "JUMP", "prep", error=ValueError)
    yield raises("GRASP at inter", f, "GRASP", "inter", error=ValueError)
    yield raises("PLACE at inter", f, "PLACE", "inter", error=ValueError)


TASK = "E(salad@pers & X E(salad@pers & pen@pers))"  # "serve the salad; after that, the pen too"


def cosafe_formula(got, _):
    from labkit.errors import LabkitError
    from labkit.ltl import is_cosafe, parse

    if not isinstance(got, str):
        return f"{got!r} is not a formula string"
    try:
        f = parse(got)
    except LabkitError as exc:
        return f"{got!r} does not parse: {exc}"
    if set(f.aps) != {"salad@pers", "pen@pers"}:
        return f"{got!r} should speak of salad@pers and pen@pers only"
    return None if is_cosafe(f) else f"{got!r} is not in the co-safe fragment"


@exercise("07-own-task", points=2)
def own_task(rng):
    yield value("a co-safe formula over salad@pers and pen@pers", "serve_then_pen", expect=None,
                compare=cosafe_formula)
    yield value("it means the task (every word of up to 5 letters)", "serve_then_pen", expect=TASK,
                compare=same_formula(aps=("salad@pers", "pen@pers"), max_len=5), weight=3)
