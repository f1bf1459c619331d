"""The paper's scene (Figure 5) as controller primitives, for the closed-loop tests."""
import numpy as np
import pytest

from labkit.control import Cylinder, Goal, Plane, Region
from labkit.planning import load_scene
from labkit.robot import jaco

#: A gripper-down configuration above the table centre, found by running the controller from
#: Kinova's home pose in this scene; random start poses are drawn around it.
Q_READY = np.array([3.413, 3.458, 1.142, 3.397, -0.963, 1.309])


class PaperScene:
    """JACO placed as in assets/scenes/assistive.toml; keep-out planes; goals per region."""

    def __init__(self, margin=0.03):
        self.scene = scene = load_scene()
        c, s = np.cos(scene.robot.yaw), np.sin(scene.robot.yaw)
        base = np.eye(4)
        base[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
        base[:3, 3] = scene.robot.base
        self.arm = jaco(base=base)
        self.top = scene.table.top
        planes = [Plane.horizontal(self.top, "table")]
        for wall in scene.walls:  # the face of each wall box that looks at the table centre
            centre, size = np.array(wall.centre), np.array(wall.size)
            axis = int(np.argmin(size))
            normal = np.zeros(3)
            normal[axis] = -np.sign(centre[axis])
            face = centre + normal * size[axis] / 2
            planes.append(Plane.through(face, normal, wall.name))
        self.keep_out = tuple(planes)
        self.margin = margin
        self.q_ready = Q_READY.copy()

    def goal(self, location, height):
        """Goal for reaching ``location`` at ``height``; every object elsewhere is a cylinder."""
        loc = self.scene.location(location)
        region = Region([loc.centre[0], loc.centre[1], self.top + loc.size[2] / 2], loc.size, name=loc.name)
        cylinders = []
        for name, at in self.scene.initial.items():
            if at == location:
                continue
            obj, where = self.scene.object(name), self.scene.location(at)
            cylinders.append(Cylinder.vertical(where.centre[:2], np.hypot(*obj.size[:2]) / 2 + self.margin,
                                               self.top + obj.size[2] + self.margin, name))
        return Goal(region, height, self.keep_out, tuple(cylinders))


@pytest.fixture(scope="session")
def paper():
    return PaperScene()
