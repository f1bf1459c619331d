"""Hidden checks of notebook 07 (pick and place on the simulated JACO): the phases that
execute a plan step, against :func:`labkit.execution.phases.motion_phases`, a place spot in
a region with other objects in it, judged by its geometry against an exact test of whether
any spot is free, and the student's own co-safe task, judged by meaning against the task
statement's formula."""
from labkit.grading.checks import each, exercise, free_spot, raises, same_formula, value
from labkit.execution import motion_phases

NOTEBOOK = "07_pick_and_place.ipynb"


def reference_phases(action, ee):
    return [(ph.kind, ph.height) for ph in motion_phases(action, ee)]


@exercise("07-phases", points=2, reference={"step_phases": "labkit.execution.phases:motion_phases"})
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


@exercise("07-own-task", points=1)
def own_task(rng):
    yield value("a co-safe formula over salad@pers and pen@pers", "serve_then_pen", expect=None,
                compare=cosafe_formula)
    yield value("it means the task (every word of up to 5 letters)", "serve_then_pen", expect=TASK,
                compare=same_formula(aps=("salad@pers", "pen@pers"), max_len=5), weight=3)


def spot_free(region, footprint, others, margin, eps: float = 1e-12) -> bool:
    """Whether the footprint fits somewhere: the free centres are the region shrunk by the
    footprint less the open boxes each other object forbids (grown by the footprint and the
    margin). If any centre is free, the one of least x (then least y) is: its x is the left
    end or a right edge of a forbidden box, and at that x the free y form intervals, the
    lowest starting at the bottom or at a top edge. So try those x and sweep y."""
    (cx, cy, hx, hy), (fx, fy) = region, footprint
    lo_x, hi_x, lo_y, hi_y = cx - hx + fx, cx + hx - fx, cy - hy + fy, cy + hy - fy
    if lo_x > hi_x or lo_y > hi_y:
        return False
    boxes = [(x - fx - ox - margin, x + fx + ox + margin, y - fy - oy - margin, y + fy + oy + margin)
             for x, y, ox, oy in others]
    for x in [lo_x] + [b[1] for b in boxes if lo_x <= b[1] <= hi_x]:
        blocked = sorted((b[2], b[3]) for b in boxes if b[0] + eps < x < b[1] - eps)
        y = lo_y
        for a, b in blocked:
            if a >= y - eps:  # y lies on or below this box's open lower side: free
                break
            y = max(y, b)
        if y <= hi_y:
            return True
    return False


def _problem(rng, slot: bool):
    """A region with 1 to 4 objects in it; with ``slot``, two objects leave one gap that is
    just wide enough, or just too narrow, for the footprint (a coarse search misses it)."""
    cx, cy = float(rng.uniform(-0.5, 0.5)), float(rng.uniform(-0.5, 0.5))
    hx, hy = float(rng.uniform(0.08, 0.2)), float(rng.uniform(0.08, 0.2))
    fx, fy = float(rng.uniform(0.015, 0.05)), float(rng.uniform(0.015, 0.05))
    margin = float(rng.choice([0.0, float(rng.uniform(0.002, 0.03))]))
    if slot:
        gap = 2 * (fx + margin) + float(rng.uniform(-0.002, 0.002))
        left_w = float(rng.uniform(0.2, 0.8)) * (2 * hx - gap)
        right_w = 2 * hx - gap - left_w
        others = [(cx - hx + left_w / 2, cy, left_w / 2, hy),
                  (cx + hx - right_w / 2, cy, right_w / 2, hy)]
    else:
        others = [(float(rng.uniform(cx - hx, cx + hx)), float(rng.uniform(cy - hy, cy + hy)),
                   float(rng.uniform(0.02, 0.06)), float(rng.uniform(0.02, 0.06)))
                  for _ in range(int(rng.integers(1, 5)))]
    return (cx, cy, hx, hy), (fx, fy), others, margin


@exercise("07-place-spot", points=2)
def place_spot(rng):
    """A design graded by the geometry of the answer: any free spot is right; None is right
    exactly where no spot is free (decided by :func:`spot_free`)."""
    f = "place_spot"
    region, small = (0.0, 0.0, 0.1, 0.08), (0.02, 0.02)
    named = [(region, small, [], 0.01),                                        # an empty region
             (region, small, [(0.0, 0.0, 0.03, 0.03)], 0.01),                  # one object in the middle
             (region, small, [(-0.03, 0.0, 0.07, 0.08)], 0.01),                # room on the right only
             (region, (0.12, 0.02), [], 0.0),                                  # the object is wider than the region
             (region, small, [(-0.055, 0.0, 0.045, 0.08), (0.055, 0.0, 0.045, 0.08)], 0.0),   # full
             (region, small, [(-0.065, 0.0, 0.035, 0.08), (0.065, 0.0, 0.035, 0.08)], 0.005)]  # one slot
    yield each("an empty region, one in the middle, room on one side, too wide, full, one slot", f, named,
               expect=[(*p, spot_free(*p)) for p in named], compare=free_spot)
    randoms = [_problem(rng, slot=k % 3 == 0) for k in range(60)]
    yield each("random regions with 1 to 4 objects in them, and narrow slots", f, randoms,
               expect=[(*p, spot_free(*p)) for p in randoms], compare=free_spot, weight=2)
