"""Scene -> constraint set: the planes face the workspace, cylinders skip held/target objects."""
import numpy as np

from labkit.control.scene import keep_out_planes, object_cylinders, region_of, scene_goal


def test_keep_out_planes_face_the_table_centre(paper):
    planes = {p.name: p for p in keep_out_planes(paper.scene)}
    assert set(planes) == {"table", "back", "left"}
    above_table_centre = np.array([0.0, 0.0, paper.top + 0.3])
    assert all(p.distance(above_table_centre) > 0 for p in planes.values())
    assert abs(planes["back"].distance([0.0, 0.54, 1.0])) < 1e-12
    assert abs(planes["left"].distance([-0.84, 0.0, 1.0])) < 1e-12


def test_goal_skips_the_object_to_grasp_and_the_held_one(paper):
    scene = paper.scene
    goal = scene_goal(scene, "prep", paper.top + 0.1)  # the meat starts in prep
    assert {c.name for c in goal.cylinders} == {"salad", "book", "pen"}
    assert len(goal.keep_out) == 3 and goal.region.contains(region_of(scene, "prep").centre)
    moved = dict(scene.initial, meat="inter")
    goal = scene_goal(scene, "heat", arrangement=moved, held="meat")
    assert {c.name for c in goal.cylinders} == {"salad", "book", "pen"}
    salad = [c for c in object_cylinders(scene) if c.name == "salad"][0]
    assert salad.top.offset > paper.top and salad.radius > 0.035
