"""L(v) and Π(L(v)) exactly as §3.2, with the paper's worked example."""
import random

from labkit.planning.abstraction import Node, abstraction
from labkit.planning.labeling import labeling, letter, letter_function, truth
from labkit.planning.scene import load_scene


def test_paper_worked_example():
    labels = {"loc1": "l1", "loc2": "l1", "loc3": "l2"}
    p1, p2, p3 = "o1@l1", "o2@l1", "o2@l2"
    v = Node("MOVE", "inter", None, ("loc1", "loc2"))
    L = labeling(v, [p1, p2, p3], ("o1", "o2"), labels)
    assert L == {(p1, True), (p2, True), (p3, False)}
    assert letter(L) == {p1, p2}
    moved = v._replace(arrangement=("loc1", "loc3"))
    assert letter(labeling(moved, [p1, p2, p3], ("o1", "o2"), labels)) == {p1, p3}


def test_held_object_has_no_label():
    v = Node("HOLD", "loc1", "o2", ("loc1", "inter"))
    labels = {"loc1": "l1", "loc2": "l1"}
    assert truth(v, "o1@l1", ("o1", "o2"), labels) and not truth(v, "o2@l1", ("o1", "o2"), labels)


def test_letter_function_agrees_with_definition():
    scene = load_scene()
    aps = scene.propositions()
    fast = letter_function(aps, scene.object_names, scene.label_map)
    nodes = list(abstraction(scene).graph)
    for v in random.Random(1).sample(nodes, 500):
        want = letter(labeling(v, aps, scene.object_names, scene.label_map))
        assert fast(v.arrangement) == want
        # physical letters respect the exclusive groups (one place per object)
        assert all(len(want & g) <= 1 for g in scene.exclusive_groups())
