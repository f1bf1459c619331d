"""The executor's objects located only when they leave their cell: the same locations as Scene.locate."""
from types import SimpleNamespace

import numpy as np

from labkit.planning import load_scene
from labkit.sim.executor import Executor, Locator


def test_objects_located_from_their_cells_are_located_as_the_scene_locates_them():
    """Four objects walking in small steps over the table, through region faces and onto them."""
    scene = load_scene()
    locate = Locator(scene)
    rng = np.random.default_rng(3)
    faces = [np.array(f) for f in locate._faces]
    (tx, ty, _), (hx, hy, _) = scene.table.centre, scene.table.half_size
    P = rng.uniform((tx - hx, ty - hy, scene.table.top - 0.02), (tx + hx, ty + hy, scene.table.top + 0.2), (4, 3))
    executor = SimpleNamespace(_locate=locate, _cells=[((0.0,) * 3, (0.0,) * 3, None)] * 4)
    found = set()
    for k in range(3000):
        P = P + rng.normal(0.0, 0.004, P.shape)
        if k % 7 == 0:  # now and then an object exactly on a face
            axis = rng.integers(3)
            P[k % 4, axis] = faces[axis][np.abs(faces[axis] - P[k % 4, axis]).argmin()]
        executor.states = np.hstack([P, np.zeros((4, 4))])
        at = Executor._located(executor)
        assert at == [scene.locate(pt) for pt in P]
        found.update(at)
    assert None in found and len(found) > 3


def test_a_cell_is_empty_on_a_face_and_open_between_faces():
    scene = load_scene()
    locate = Locator(scene)
    x = locate._faces[0][1]
    lo, hi = locate.cell((x, 0.0, scene.table.top + 0.05))
    assert lo[0] == hi[0] == x and lo[1] < 0.0 < hi[1]
