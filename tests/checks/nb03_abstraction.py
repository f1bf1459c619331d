"""Hidden checks of notebook 03 (the manipulation abstraction R, paper §3.2): node
validity, the successor rules R1-R6 and the labeling L(v), Π(L), against
:mod:`labkit.planning` — exhaustively on small scenes, and on nodes of the paper's scene;
and a formula for a new task in the breakfast scene, judged by its language over the
scene's physically possible letters (DFA equivalence)."""
import itertools
from collections import deque

from labkit.errors import LabkitError
from labkit.grading.checks import case, each, exercise, unordered, value
from labkit.ltl import all_letters
from labkit.planning import capacity_groups, load_scene, task_of
from labkit.planning.abstraction import Node, initial_node, is_valid, star, successors
from labkit.planning.labeling import labeling, letter
from labkit.resources import scene_file

NOTEBOOK = "03_abstraction.ipynb"
ACTIONS = ("GRASP", "PLACE", "HOLD", "MOVE")
SMALL = (("a", "b"), ("l1", "l2", "l3"))


def every_node(objects, locations, bogus=False):
    """Every (action, ee, held, arrangement) over the names (with unknown names if bogus)."""
    places = tuple(locations) + ("inter",) + (("nowhere",) if bogus else ())
    for action in ACTIONS + (("JUMP",) if bogus else ()):
        for ee, held in itertools.product(places, (None,) + tuple(objects)):
            for arr in itertools.product(places, repeat=len(objects)):
                yield (action, ee, held, arr)


def walk(scene, rng, steps):
    """The nodes of a random walk in R from v0 (all valid)."""
    v, out = initial_node(scene), []
    adjacency = star(scene.location_names)
    for _ in range(steps):
        out.append(tuple(v))
        nxt = successors(v, scene.object_names, adjacency)
        v = nxt[int(rng.integers(len(nxt)))]
    return out


def perturbed(scene, rng, nodes):
    """Nodes with one field changed at random (mostly invalid ones), now and then to a name
    the scene does not have."""
    places = scene.location_names + ("inter", "nowhere")
    out = []
    for action, ee, held, arr in nodes:
        k = int(rng.integers(4))
        if k == 0:
            action = ACTIONS[int(rng.integers(4))]
        elif k == 1:
            ee = places[int(rng.integers(len(places)))]
        elif k == 2:
            held = (None,) + scene.object_names
            held = held[int(rng.integers(len(held)))]
        else:
            i = int(rng.integers(len(arr)))
            arr = arr[:i] + (places[int(rng.integers(len(places)))],) + arr[i + 1:]
        out.append((action, ee, held, arr))
    return out


@exercise("03-validity", points=1, reference={"is_valid_node": "labkit.planning.abstraction:is_valid"})
def validity(rng):
    O, L = ("meat", "salad"), ("prep", "wait", "heat")
    named = [("MOVE", "inter", None, ("prep", "wait")),      # gripper empty above the table
             ("HOLD", "inter", "meat", ("inter", "wait")),   # holding meat in the air
             ("HOLD", "prep", "meat", ("prep", "wait")),     # held but still on the table
             ("PLACE", "inter", None, ("prep", "wait")),     # placing at inter
             ("MOVE", "prep", None, ("wait", "wait")),       # two objects in one place
             ("MOVE", "prep", None, ("wait",)),              # an arrangement too short
             ("PUSH", "prep", None, ("prep", "wait"))]       # an unknown action
    yield each("the notebook's nodes: valid ones and each kind of invalid one", "is_valid_node",
               [(v, O, L) for v in named])
    scene = load_scene()
    nodes = walk(scene, rng, 60)
    yield each("nodes of the paper's scene, and perturbed ones", "is_valid_node",
               [(v, scene.object_names, scene.location_names) for v in nodes + perturbed(scene, rng, nodes)])
    yield each("every node over 2 objects and 3 locations (and unknown names)", "is_valid_node",
               [(v, *SMALL) for v in every_node(*SMALL, bogus=True)], weight=4)


def reference_successors(node, objects, locations):
    return [tuple(n) for n in successors(Node(*node), tuple(objects), star(locations))]


def successor_inputs(objects, locations, nodes):
    return [(v, objects, locations) for v in nodes]


@exercise("03-successors", points=3, reference={"node_successors": "labkit.planning.abstraction:successors"},
          forbid=["labkit.planning.abstraction:abstraction"])
def node_successors(rng):
    O, L = ("meat", "salad"), ("prep", "wait", "heat")
    named = [("MOVE", "prep", None, ("prep", "wait")),       # MOVE at an occupied location (R1, R2)
             ("MOVE", "inter", None, ("prep", "wait")),      # MOVE at inter (R1)
             ("HOLD", "heat", "meat", ("inter", "wait")),    # HOLD at a free location (R4, R5)
             ("HOLD", "wait", "meat", ("inter", "wait")),    # HOLD at an occupied location (R4)
             ("GRASP", "prep", "meat", ("inter", "wait")),   # after a GRASP (R3)
             ("PLACE", "heat", None, ("heat", "wait"))]      # after a PLACE (R6)
    yield each("the notebook's nodes, one per rule", "node_successors", successor_inputs(O, L, named),
               expect=[reference_successors(v, O, L) for v in named], compare=unordered)
    scene = load_scene()
    inputs = successor_inputs(scene.object_names, scene.location_names, walk(scene, rng, 80))
    yield each("a random walk in R of the paper's scene", "node_successors", inputs,
               expect=[reference_successors(*a) for a in inputs], compare=unordered)
    small = [v for v in every_node(*SMALL) if is_valid(v, *SMALL)]
    yield each("every valid node over 2 objects and 3 locations", "node_successors",
               successor_inputs(*SMALL, small), expect=[reference_successors(*a) for a in
                                                       successor_inputs(*SMALL, small)],
               compare=unordered, weight=4)


def reference_labeling(node, aps, objects, labels):
    return labeling(Node(*node), aps, tuple(objects), labels)


@exercise("03-labeling", points=1,
          reference={"labeling_of": "labkit.planning.labeling:labeling", "letter_of": "labkit.planning.labeling:letter"},
          forbid=["labkit.planning.labeling:truth", "labkit.planning.labeling:letter_function"])
def labeling_exercise(rng):
    labels = {"loc1": "l1", "loc2": "l1", "loc3": "l2"}
    aps, objects = ["o1@l1", "o2@l1", "o2@l2"], ("o1", "o2")
    named = [("MOVE", "inter", None, ("loc1", "loc2")),      # the paper's v
             ("HOLD", "inter", "o2", ("loc3", "inter")),     # an object in the gripper has no label
             ("MOVE", "loc3", None, ("loc2", "loc3"))]
    inputs = [(v, aps, objects, labels) for v in named]
    yield each("the paper's L(v), an object in the gripper, another arrangement", "labeling_of", inputs,
               expect=[reference_labeling(*a) for a in inputs])
    scene = load_scene()
    aps = sorted(scene.resolve_task("task2").aps | scene.resolve_task("task1").aps)
    inputs = [(v, aps, scene.object_names, scene.label_map) for v in walk(scene, rng, 60)]
    Ls = [reference_labeling(*a) for a in inputs]
    yield each("nodes of the paper's scene, both tasks' propositions", "labeling_of", inputs, expect=Ls, weight=2)
    yield each("the paper's Π(L(v)), an empty labeling, one all false", "letter_of",
               [({("o1@l1", True), ("o2@l1", True), ("o2@l2", False)},), (set(),),
                ({("o1@l1", False), ("o2@l2", False)},)])
    yield each("letters of those labelings", "letter_of", [(set(L),) for L in Ls], weight=2)


# --------------------------------------------------------------------------- a task of your own
BREAKFAST_TASK = ("clear the sink (spoon to the tray first), rinse the mug, then serve it; the bottle stays "
                  "in the fridge until the mug first reaches the person",
                  "(!mug@sink U spoon@tray) & F(mug@sink & F mug@pers) & (bottle@cold U mug@pers)")


def physical_letters(scene, aps) -> list:
    """Every letter over ``aps`` that ``scene`` can show: each object in one place, at most
    k objects at a label of k locations (the letters Π(L(v)) of the nodes of R)."""
    groups, caps = scene.exclusive_groups(), capacity_groups(scene)
    return [a for a in all_letters(sorted(aps))
            if all(len(a & g) <= 1 for g in groups) and all(len(a & g) <= k for g, k in caps)]


def same_task_in(scene):
    """A comparer of task formulas by their language over ``scene``'s physically possible
    letters, at every length: a breadth-first search of the product of the two DFAs for the
    shortest word on which they disagree."""
    def compare(got, expected):
        if not isinstance(got, str):
            return f"returned {got!r}, not a formula string"
        try:
            mine, ref = task_of(scene, got), task_of(scene, expected)
        except LabkitError as exc:
            return f"returned {got!r}: {str(exc).splitlines()[0]}"
        letters = physical_letters(scene, mine.aps | ref.aps)
        start = (mine.dfa.initial, ref.dfa.initial)
        seen, queue = {start: ()}, deque([start])
        while queue:
            z = queue.popleft()
            if (z[0] in mine.dfa.accepting) != (z[1] in ref.dfa.accepting):
                shown = " ".join("{" + ", ".join(sorted(a)) + "}" for a in seen[z]) or "the empty word"
                return (f"returned {got!r}, which {'accepts' if z[0] in mine.dfa.accepting else 'rejects'} the "
                        f"physically possible word {shown}, unlike the task")
            for a in letters:
                nxt = (mine.dfa.step(z[0], a), ref.dfa.step(z[1], a))
                if nxt not in seen:
                    seen[nxt] = seen[z] + (a,)
                    queue.append(nxt)
        return None
    compare.__name__ = f"same_task_in({scene.name})"
    return compare


@exercise("03-task", points=2)
def own_task(rng):
    statement, reference = BREAKFAST_TASK
    yield value(f"the breakfast task: {statement}", "breakfast_task", expect=reference,
                compare=same_task_in(load_scene(scene_file("breakfast"))))
