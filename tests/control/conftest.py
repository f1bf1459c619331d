"""The paper's scene (Figure 5) as controller primitives, for the closed-loop tests.

The controller is tested here on plain primitives with fixed margins (the table and wall
faces themselves, cylinders 3 cm wider than each object's footprint), not on the
execution layer's goals, so these tests see the controller alone.
"""
import numpy as np
import pytest

from labkit.control import Cylinder, Goal, Region
from labkit.execution import Params, keep_out_planes
from labkit.planning import load_scene
from labkit.robot import jaco

#: Margin (m) of the test cylinders around each object.
MARGIN = 0.03

#: A gripper-down configuration above the table centre, found by running the controller from
#: Kinova's home pose in this scene; random start poses are drawn around it.
Q_READY = np.array([3.413, 3.458, 1.142, 3.397, -0.963, 1.309])


class PaperScene:
    """The JACO placed as in assets/scenes/assistive.toml, its keep-out planes, goals per region."""

    def __init__(self):
        self.scene = load_scene()
        self.arm = jaco(base=self.scene.robot.pose())
        self.top = self.scene.table.top
        self.keep_out = keep_out_planes(self.scene, Params(d_safe=0.0, table_margin=0.0, wall_margin=0.0, person_margin=0.0))
        self.q_ready = Q_READY.copy()

    def cylinders(self, skip=()):
        """A cylinder around every object at its initial location, except ``skip``."""
        out = []
        for name, at in self.scene.initial.items():
            if name in skip:
                continue
            size, (x, y, _) = self.scene.object(name).size, self.scene.location(at).centre
            out.append(Cylinder.vertical((x, y), float(np.hypot(*size[:2])) / 2 + MARGIN,
                                         self.top + size[2] + MARGIN, name))
        return tuple(out)

    def goal(self, location, height):
        """Reach ``location``'s region box at ``height``; the object standing there is no obstacle."""
        loc = self.scene.location(location)
        x, y, z = loc.centre
        region = Region([x, y, z + loc.size[2] / 2], loc.size, name=loc.name)
        here = {o for o, at in self.scene.initial.items() if at == location}
        return Goal(region, height, self.keep_out, self.cylinders(skip=here))


@pytest.fixture(scope="session")
def paper():
    return PaperScene()
