"""Hidden checks of notebook 03 (the manipulation abstraction R, paper §3.2): node
validity, the successor rules R1-R6 and the labeling L(v), Π(L), against
:mod:`labkit.planning` — exhaustively on small scenes, and on nodes of the paper's scene."""
import itertools

from labkit.grading.checks import case, each, exercise, unordered
from labkit.planning import load_scene
from labkit.planning.abstraction import Node, initial_node, is_valid, star, successors
from labkit.planning.labeling import labeling, letter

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
    """Nodes with one field changed at random (mostly invalid ones)."""
    places = scene.location_names + ("inter",)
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


@exercise("03-validity", points=2, reference={"is_valid_node": "labkit.planning.abstraction:is_valid"})
def validity(rng):
    O, L = ("meat", "salad"), ("prep", "wait", "heat")
    yield case("gripper empty above the table", "is_valid_node", ("MOVE", "inter", None, ("prep", "wait")), O, L)
    yield case("holding meat in the air", "is_valid_node", ("HOLD", "inter", "meat", ("inter", "wait")), O, L)
    yield case("held but still on the table", "is_valid_node", ("HOLD", "prep", "meat", ("prep", "wait")), O, L)
    yield case("placing at inter", "is_valid_node", ("PLACE", "inter", None, ("prep", "wait")), O, L)
    yield case("two objects in one place", "is_valid_node", ("MOVE", "prep", None, ("wait", "wait")), O, L)
    yield case("an arrangement too short", "is_valid_node", ("MOVE", "prep", None, ("wait",)), O, L)
    yield case("an unknown action", "is_valid_node", ("PUSH", "prep", None, ("prep", "wait")), O, L)
    yield each("every node over 2 objects and 3 locations (and unknown names)", "is_valid_node",
               [(v, *SMALL) for v in every_node(*SMALL, bogus=True)], weight=4)
    scene = load_scene()
    nodes = walk(scene, rng, 60)
    yield each("nodes of the paper's scene, and perturbed ones", "is_valid_node",
               [(v, scene.object_names, scene.location_names) for v in nodes + perturbed(scene, rng, nodes)],
               weight=2)


def reference_successors(node, objects, locations):
    return [tuple(n) for n in successors(Node(*node), tuple(objects), star(locations))]


def successor_inputs(objects, locations, nodes):
    return [(v, objects, locations) for v in nodes]


@exercise("03-successors", points=3, reference={"node_successors": "labkit.planning.abstraction:successors"},
          forbid=["labkit.planning.abstraction:abstraction"])
def node_successors(rng):
    O, L = ("meat", "salad"), ("prep", "wait", "heat")
    for name, v in [("MOVE at an occupied location (R1, R2)", ("MOVE", "prep", None, ("prep", "wait"))),
                    ("MOVE at inter (R1)", ("MOVE", "inter", None, ("prep", "wait"))),
                    ("HOLD at a free location (R3, R5)", ("HOLD", "heat", "meat", ("inter", "wait"))),
                    ("HOLD at an occupied location (R3)", ("HOLD", "wait", "meat", ("inter", "wait"))),
                    ("after a GRASP (R4)", ("GRASP", "prep", "meat", ("inter", "wait"))),
                    ("after a PLACE (R6)", ("PLACE", "heat", None, ("heat", "wait")))]:
        yield case(name, "node_successors", v, O, L, expect=reference_successors(v, O, L), compare=unordered)
    small = [v for v in every_node(*SMALL) if is_valid(v, *SMALL)]
    yield each("every valid node over 2 objects and 3 locations", "node_successors",
               successor_inputs(*SMALL, small), expect=[reference_successors(*a) for a in
                                                       successor_inputs(*SMALL, small)],
               compare=unordered, weight=4)
    scene = load_scene()
    inputs = successor_inputs(scene.object_names, scene.location_names, walk(scene, rng, 80))
    yield each("a random walk in R of the paper's scene", "node_successors", inputs,
               expect=[reference_successors(*a) for a in inputs], compare=unordered, weight=2)


def reference_labeling(node, aps, objects, labels):
    return labeling(Node(*node), aps, tuple(objects), labels)


@exercise("03-labeling", points=2,
          reference={"labeling_of": "labkit.planning.labeling:labeling", "letter_of": "labkit.planning.labeling:letter"},
          forbid=["labkit.planning.labeling:truth", "labkit.planning.labeling:letter_function"])
def labeling_exercise(rng):
    labels = {"loc1": "l1", "loc2": "l1", "loc3": "l2"}
    aps, objects = ["o1@l1", "o2@l1", "o2@l2"], ("o1", "o2")
    v = ("MOVE", "inter", None, ("loc1", "loc2"))
    yield case("the paper's L(v)", "labeling_of", v, aps, objects, labels,
               expect=reference_labeling(v, aps, objects, labels))
    v = ("HOLD", "inter", "o2", ("loc3", "inter"))
    yield case("an object in the gripper has no label", "labeling_of", v, aps, objects, labels,
               expect=reference_labeling(v, aps, objects, labels))
    yield case("the paper's Π(L(v))", "letter_of", {("o1@l1", True), ("o2@l1", True), ("o2@l2", False)})
    yield case("an empty labeling", "letter_of", set())
    scene = load_scene()
    aps = sorted(scene.resolve_task("task2").aps | scene.resolve_task("task1").aps)
    nodes = walk(scene, rng, 60)
    inputs = [(v, aps, scene.object_names, scene.label_map) for v in nodes]
    yield each("nodes of the paper's scene, both tasks' propositions", "labeling_of", inputs,
               expect=[reference_labeling(*a) for a in inputs], weight=3)
    Ls = [reference_labeling(*a) for a in inputs]
    yield each("letters of those labelings", "letter_of", [(set(L),) for L in Ls], weight=2)
