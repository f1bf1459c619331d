"""The replay validator rejects every kind of broken sequence."""
import pytest

from labkit.planning.scene import INTER, load_scene
from labkit.planning.validate import is_physical, replay

S = load_scene()
A0 = S.arrangement0                                  # meat prep, salad wait, book pers-1, pen pen
HELD = ("prep", INTER, "pers-1", "pen")
GOOD = [("MOVE", INTER, None, A0), ("MOVE", "wait", None, A0), ("GRASP", "wait", "salad", HELD),
        ("HOLD", INTER, "salad", HELD), ("HOLD", "pers-2", "salad", HELD),
        ("PLACE", "pers-2", None, ("prep", "pers-2", "pers-1", "pen")),
        ("MOVE", INTER, None, ("prep", "pers-2", "pers-1", "pen"))]


def test_good_sequence_passes_and_dict_arrangements_work():
    assert replay(S, GOOD) == []
    as_dicts = [(a, e, h, dict(zip(S.object_names, arr))) for a, e, h, arr in GOOD]
    assert is_physical(S, as_dicts)


def broken(k, node):
    seq = list(GOOD)
    seq[k] = node
    return seq


@pytest.mark.parametrize("seq, message", [
    (broken(2, ("GRASP", "wait", "meat", (INTER, "wait", "pers-1", "pen"))), "meat is at prep"),
    (broken(1, ("MOVE", "prep", None, A0)), "end effector is at prep"),
    (GOOD[:4] + [("HOLD", "pers-1", "salad", HELD)], None),
    (GOOD[:4] + [("HOLD", "pers-1", "salad", HELD), ("PLACE", "pers-1", None, ("prep", "pers-1", "pers-1", "pen"))],
     "occupied by book"),
    (broken(3, ("MOVE", INTER, None, HELD)), "MOVE while holding salad"),
    (broken(1, ("MOVE", "wait", None, ("heat", "wait", "pers-1", "pen"))), "only the gripper moves"),
    ([("MOVE", INTER, None, ("heat", "wait", "pers-1", "pen"))], "only the gripper moves"),
    ([("HOLD", INTER, "meat", A0)], "starts with an empty gripper"),
    (GOOD[:4] + [("PLACE", INTER, None, A0)], "intermediate location"),
    (GOOD[:2] + [("GRASP", "cool", "salad", HELD)], "end effector is at wait"),
    (GOOD[:2] + [("TELEPORT", "cool", None, A0)], "unknown action"),
    (GOOD[:2] + [("MOVE", "kitchen", None, A0)], "unknown location"),
    (GOOD[:3] + [("GRASP", "wait", "salad", HELD)], "already holds salad"),
])
def test_broken_sequences_are_rejected(seq, message):
    errors = replay(S, seq)
    if message is None:        # HOLD over an occupied location is physical: only placing is not
        assert errors == []
    else:
        assert errors and message in errors[0], errors
