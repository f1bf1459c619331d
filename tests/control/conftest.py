"""The paper's scene (Figure 5) as controller primitives, for the closed-loop tests."""
import numpy as np
import pytest

from labkit.control.scene import base_pose, keep_out_planes, scene_goal
from labkit.planning import load_scene
from labkit.robot import jaco

#: A gripper-down configuration above the table centre, found by running the controller from
#: Kinova's home pose in this scene; random start poses are drawn around it.
Q_READY = np.array([3.413, 3.458, 1.142, 3.397, -0.963, 1.309])


class PaperScene:
    """The JACO placed as in assets/scenes/assistive.toml, its keep-out planes, goals per region."""

    def __init__(self):
        self.scene = load_scene()
        self.arm = jaco(base=base_pose(self.scene))
        self.top = self.scene.table.top
        self.keep_out = keep_out_planes(self.scene)
        self.q_ready = Q_READY.copy()

    def goal(self, location, height):
        return scene_goal(self.scene, location, height)


@pytest.fixture(scope="session")
def paper():
    return PaperScene()
