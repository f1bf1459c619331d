"""Scene validation up front: every scene the executor could not carry out is refused at load time.

Each refusal names the field and the number at fault in plain units; the gripper-down
reach is checked with the kinematics the controller uses, and its answer is verified
here by forward kinematics.
"""
import math

import numpy as np
import pytest

from labkit.errors import SceneError
from labkit.planning import load_scene, parse_scene
from labkit.planning.scene import DEFAULT_SCENE, INTER_CLEARANCE, WORK_HEIGHTS
from labkit.resources import scene_file
from labkit.robot.jaco import jaco
from labkit.robot.reach import REACHED, reach_down
from labkit.robot.shapes import OPEN_HAND_WIDTH

TEXT = DEFAULT_SCENE.read_text()

REFUSED = [
    # (replace this, by this, the message): the bad scenes of issue 11, then two more
    # within the corner reach (0.88 m of the shoulder) but beyond the gripper-down reach (0.72 m out)
    ("centre = [0.46, -0.16]", "centre = [0.5, -0.22]",
     r"^locations\.cool\.centre: region 'cool' is out of reach with the gripper pointing down: its centre "
     r"0\.04 m above the table, \(0\.500, -0\.220, 0\.790\) m, is 0\.759 m from the shoulder$"),
    # inter within the reach of the shoulder, not with the gripper down
    ("position = [0.0, -0.02, 1.05]", "position = [0.0, -0.55, 0.95]",
     r"^inter\.position: \(0\.000, -0\.550, 0\.950\) m is not reachable with the gripper pointing down "
     r"\(0\.853 m from the shoulder\)$"),
    # a region box lower than an object (its centre would be above the box)
    ("centre = [-0.46, -0.16]\nsize = [0.16, 0.16, 0.30]", "centre = [-0.46, -0.16]\nsize = [0.16, 0.16, 0.02]",
     r"^locations\.heat\.size: region 'heat' is 0\.020 m high, lower than 'meat' \(0\.050 m\)"),
    # inter below the table top
    ("position = [0.0, -0.02, 1.05]", "position = [0.0, -0.02, 0.70]",
     r"^inter\.position: \(0\.000, -0\.020, 0\.700\) m is 0\.050 m below the table top at 0\.750 m; .* at least "
     r"0\.160 m above it"),
    # inter above the table, but too low to carry the tallest object there
    ("position = [0.0, -0.02, 1.05]", "position = [0.0, -0.02, 0.85]",
     r"^inter\.position: \(0\.000, -0\.020, 0\.850\) m is 0\.100 m above the table top"),
    ('model = "j2n6s300"', 'model = "ur5"', r"^robot\.model: unknown model 'ur5'"),
    ("size = [0.07, 0.07, 0.06]", "size = [0.075, 0.075, 0.06]",
     r"^objects\.salad\.size: 'salad' is 0\.075 m across its narrower side, wider than the open hand fits "
     r"around \(0\.072 m\)$"),
]


@pytest.mark.parametrize("old, new, message", REFUSED)
def test_a_scene_the_robot_could_not_carry_out_is_refused_naming_field_and_number(old, new, message):
    assert old in TEXT
    with pytest.raises(SceneError, match=message) as info:
        parse_scene(TEXT.replace(old, new, 1))
    assert "np.float64" not in str(info.value) and "array(" not in str(info.value)


def test_the_shipped_scenes_pass():
    for name in ("assistive", "breakfast"):
        scene = load_scene(scene_file(name))
        top = scene.table.top
        assert scene.inter[2] >= top + max(o.size[2] for o in scene.objects) + INTER_CLEARANCE
        assert all(min(o.size[:2]) <= OPEN_HAND_WIDTH for o in scene.objects)
        assert all(loc.size[2] >= max(o.size[2] for o in scene.objects) for loc in scene.locations)


def test_the_reach_check_returns_configurations_that_really_put_the_gripper_down_there():
    scene = load_scene()
    arm = jaco(base=scene.robot.pose())
    points = [scene.inter] + [(loc.centre[0], loc.centre[1], scene.table.top + h)
                              for loc in scene.locations for h in WORK_HEIGHTS]
    for point in points:
        q, residual = reach_down(arm, point)
        assert residual < REACHED and arm.within_limits(q)
        T = arm.ee_pose(q)                         # forward kinematics, independently
        assert np.allclose(T[:3, 3], point, atol=1e-6) and np.allclose(T[:3, 2], [0, 0, -1], atol=1e-6)


def test_the_gripper_down_reach_is_about_seventy_centimetres():
    scene = load_scene()
    arm = jaco(base=scene.robot.pose())
    x, y, _ = scene.robot.base
    top = scene.table.top
    for distance, reached in ((0.60, True), (0.65, True), (0.75, False), (0.80, False)):
        for height in WORK_HEIGHTS:
            point = (x, y - distance, top + height)
            assert (reach_down(arm, point)[1] < REACHED) is reached, (distance, height)
            # all of them within the old check's reach of the shoulder
            assert math.dist(point, scene.robot.shoulder) < scene.robot.reach
