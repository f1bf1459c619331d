"""An independent replay validator: does a node sequence obey the physics of pick and place?

It replays the sequence in a tiny world model — where each object is, what the gripper
holds, where the end effector is — and checks every step against physics, not against
the abstraction's edge rules (this module shares no code with ``abstraction.py``):

* only the gripper moves objects: an object's location changes only on a GRASP (it
  goes into the gripper) or a PLACE (it leaves the gripper), one object per step;
* grasp only where the object is, with an empty gripper and the end effector there;
* place only into a free location (not ``inter``), the end effector there;
* one object per location; MOVE travels with an empty gripper, HOLD with an object;
* every node's declared gripper content and arrangement equal the replayed world
  (an object in the gripper is declared at ``inter``); the first node is the scene's
  initial arrangement with an empty gripper (MOVE) — or, for a plan that starts mid-run
  with an object in the hand (a replan), the object the initial arrangement puts at
  ``inter`` in the gripper (HOLD); an object it puts at ``None`` (in no region) never moves.

Examples
--------
>>> from labkit.planning.scene import load_scene
>>> scene = load_scene()
>>> a0 = scene.arrangement0
>>> replay(scene, [("MOVE", "inter", None, a0), ("MOVE", "prep", None, a0)])
[]
>>> replay(scene, [("MOVE", "inter", None, a0), ("GRASP", "inter", "meat", a0)])[0]
'step 1: GRASP at inter: meat is at prep, not at the end effector'
"""
from __future__ import annotations

INTER = "inter"


def _arrangement(scene, arr) -> dict:
    if isinstance(arr, dict):
        return dict(arr)
    return dict(zip(scene.object_names, arr))


def replay(scene, nodes) -> list:
    """The list of physics violations of ``nodes`` (empty when the sequence is valid).

    ``nodes`` are ``(action, ee, held, arrangement)`` tuples (or objects with those
    attributes); ``arrangement`` is a tuple in the scene's object order or a dict.
    """
    errors: list = []
    places = set(scene.location_names) | {INTER}
    objects = set(scene.object_names)
    world = dict(scene.initial)          # object -> location, or INTER while in the gripper
    in_hand = [o for o, loc in world.items() if loc == INTER]
    gripper = in_hand[0] if len(in_hand) == 1 else None
    ee = None
    for k, node in enumerate(nodes):
        action, at, held, arr = (node.action, node.ee, node.held, node.arrangement) \
            if hasattr(node, "action") else tuple(node)
        declared = _arrangement(scene, arr)
        where = f"step {k}: {action} at {at}"
        if at not in places:
            errors.append(f"{where}: unknown location {at!r}")
            break
        if k == 0:
            if len(in_hand) > 1:
                errors.append(f"{where}: the start has {', '.join(in_hand)} all in the gripper")
            elif gripper is None and (action != "MOVE" or held is not None):
                errors.append(f"{where}: a plan starts with an empty gripper (MOVE)")
            elif gripper is not None and action != "HOLD":
                errors.append(f"{where}: a plan that starts with {gripper} in the gripper starts with a HOLD")
        elif action == "GRASP":
            if gripper is not None:
                errors.append(f"{where}: gripper already holds {gripper}")
            elif at != ee:
                errors.append(f"{where}: end effector is at {ee}, not {at}")
            elif held not in objects:
                errors.append(f"{where}: grasps unknown object {held!r}")
            elif world[held] != at:
                errors.append(f"{where}: {held} is at {world[held]}, not at the end effector")
            else:
                world[held], gripper = INTER, held
        elif action == "PLACE":
            occupant = [o for o, loc in world.items() if loc == at]
            if gripper is None:
                errors.append(f"{where}: gripper is empty")
            elif at != ee:
                errors.append(f"{where}: end effector is at {ee}, not {at}")
            elif at == INTER:
                errors.append(f"{where}: cannot place at the intermediate location")
            elif occupant:
                errors.append(f"{where}: {at} is occupied by {occupant[0]}")
            elif held is not None:
                errors.append(f"{where}: gripper still declared holding {held}")
            else:
                world[gripper], gripper = at, None
        elif action == "MOVE":
            if gripper is not None:
                errors.append(f"{where}: MOVE while holding {gripper} (that is a HOLD)")
        elif action == "HOLD":
            if gripper is None:
                errors.append(f"{where}: HOLD with an empty gripper (that is a MOVE)")
        else:
            errors.append(f"{where}: unknown action {action!r}")
        ee = at
        if held != gripper:
            errors.append(f"{where}: declares gripper {held!r}, the replay has {gripper!r}")
        if declared != world:
            diff = sorted(o for o in objects if declared.get(o) != world.get(o))
            errors.append(f"{where}: declared arrangement differs from the replay for {', '.join(diff)}"
                          " (only the gripper moves objects)")
        used = [loc for loc in world.values() if loc not in (INTER, None)]
        if len(set(used)) != len(used):
            errors.append(f"{where}: two objects in one location")
        if errors:
            break
    return errors


def is_physical(scene, nodes) -> bool:
    """True iff :func:`replay` finds no violation."""
    return not replay(scene, nodes)
