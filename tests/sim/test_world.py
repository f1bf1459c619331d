"""The PyBullet scene, the cameras and the fcl clearance monitor."""
import numpy as np
import pytest

from labkit.planning import load_scene
from labkit.robot.jaco import jaco
from labkit.sim import camera
from labkit.sim.clearance import GRIPPER_LINKS, ClearanceMonitor
from labkit.robot.shapes import link_shapes
from labkit.sim.world import build_world, home_configuration


@pytest.fixture(scope="module")
def scene():
    return load_scene()


@pytest.fixture(scope="module")
def world(scene):
    w = build_world(scene)
    for _ in range(50):
        w.step()
    yield w
    w.close()


def test_objects_rest_on_the_table_in_their_regions(scene, world):
    for obj in scene.objects:
        x, y, z = world.object_pose(obj.name)[:3, 3]
        loc = scene.location(scene.initial[obj.name])
        assert (x, y) == pytest.approx(loc.centre[:2], abs=1e-3)
        assert z == pytest.approx(scene.table.top + obj.size[2] / 2, abs=2e-3)


def test_home_configuration_puts_the_gripper_down_at_inter(scene, world):
    q = home_configuration(scene)
    T = jaco(base=scene.robot.pose()).ee_pose(q)
    assert T[:3, 3] == pytest.approx(scene.inter, abs=1e-9)
    assert T[:3, 2] == pytest.approx([0, 0, -1], abs=1e-9)
    # the simulator agrees with labkit's kinematics on the robot's base pose
    world.set_arm(q)
    assert np.abs(world.link_pose("jaco_link_6") - T).max() < 1e-6


def _gripper_lowest_point(world):
    """Lowest z of every gripper shape, from box corners / cylinder end faces (no fcl)."""
    low = np.inf
    for s in link_shapes():
        if not s.collide or s.link not in GRIPPER_LINKS:
            continue
        T = world.link_pose(s.link) @ s.pose
        if s.kind == "box":
            corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
            pts = (T[:3, :3] @ (corners * np.asarray(s.size) / 2).T).T + T[:3, 3]
            low = min(low, pts[:, 2].min())
        else:  # a cylinder: lowest point of its end-face rims
            r, length = s.size
            axis = T[:3, 2]
            rim = r * np.sqrt(max(0.0, 1 - axis[2] ** 2))
            low = min(low, T[2, 3] - abs(axis[2]) * length / 2 - rim)
    return low


def test_clearance_to_the_table_equals_the_gripper_height_above_it(scene, world):
    monitor = ClearanceMonitor({"table": scene.table.size})
    poses = {link: world.link_pose(link) for link in GRIPPER_LINKS}
    table = np.eye(4)
    table[:3, 3] = scene.table.centre
    d = monitor.distances(poses, {"table": table}, ["table"])["table"]
    assert d == pytest.approx(_gripper_lowest_point(world) - scene.table.top, abs=1e-6)
    # lift the table into the fingers: the signed distance goes negative by the overlap
    table[2, 3] += d + 0.01
    assert monitor.distances(poses, {"table": table}, ["table"])["table"] == pytest.approx(-0.01, abs=1e-6)


def test_held_box_counts_as_gripper(scene, world):
    monitor = ClearanceMonitor({"table": scene.table.size, "meat": scene.object("meat").size})
    poses = {link: world.link_pose(link) for link in GRIPPER_LINKS}
    table = np.eye(4)
    table[:3, 3] = scene.table.centre
    held = world.link_pose("jaco_link_6").copy()
    held[2, 3] = scene.table.top + 0.2  # a box hanging 0.2 m above the table
    d = monitor.distances(poses, {"table": table, "meat": held}, ["table"], held="meat")["table"]
    assert d == pytest.approx(0.2 - scene.object("meat").size[2] / 2, abs=1e-6)


def test_top_view_labels_every_region(scene, world):
    cam = camera.top_camera(scene)
    uv = cam.project([loc.centre for loc in scene.locations], 320, 240)
    assert np.all((uv > 0) & (uv < [320, 240]))
    # the back of the table (+y) is at the top of the image, the person's side at the bottom
    front, back = cam.project([(0, -0.4, scene.table.top), (0, 0.4, scene.table.top)], 320, 240)
    assert back[1] < front[1]
    image = camera.snapshot(world, "top", 320, 240)
    assert image.shape == (240, 320, 3) and image.dtype == np.uint8
    # the heat patch is red where the projection says it is
    u, v = cam.project([scene.location("heat").centre], 320, 240)[0].astype(int)
    r, g, b = image[v, u].astype(int)
    assert r > 150 and g < 90 and b < 90


def _exact_distance(T1, kind, size, T2, half2):
    """Distance between a box/cylinder and a box as a convex QP (cvxpy), independent of fcl."""
    import cvxpy as cp

    a, b = cp.Variable(3), cp.Variable(3)
    if kind == "box":
        inside = [cp.abs(a) <= np.asarray(size) / 2]
    else:
        inside = [cp.norm(a[:2]) <= size[0], cp.abs(a[2]) <= size[1] / 2]
    gap = (T1[:3, :3] @ a + T1[:3, 3]) - (T2[:3, :3] @ b + T2[:3, 3])
    problem = cp.Problem(cp.Minimize(cp.sum_squares(gap)), inside + [cp.abs(b) <= half2])
    problem.solve()
    return float(np.sqrt(max(problem.value, 0.0)))


def test_clearance_matches_an_independent_convex_distance(scene, world):
    rng = np.random.default_rng(11)
    q0 = home_configuration(scene)
    monitor = ClearanceMonitor({o.name: o.size for o in scene.objects})
    shapes = [s for s in link_shapes() if s.collide and s.link in GRIPPER_LINKS]
    for _ in range(4):
        world.set_arm(q0 + rng.normal(0.0, 0.3, 6))
        world.set_fingers(rng.uniform(0.0, 1.2, 3))
        links = {link: world.link_pose(link) for link in GRIPPER_LINKS}
        poses = {name: world.object_pose(name) for name in world.bodies}
        got = monitor.distances(links, poses, list(world.bodies))
        for obj in scene.objects:
            half = np.asarray(obj.size) / 2
            exact = min(_exact_distance(links[s.link] @ s.pose, s.kind, s.size, poses[obj.name], half)
                        for s in shapes)
            assert got[obj.name] == pytest.approx(exact, abs=1e-4)
    world.set_arm(q0)
    world.set_fingers(0.0)


def test_scene_snapshots_are_registered_figures():
    from labkit.figures import registry
    from labkit.sim import viz

    figures = registry()
    for name in ("sim_scene_overview", "sim_scene_top", "sim_task1_last_frame", "sim_task2_last_frame",
                 "sim_task2_ee_path", "sim_task2_clearance", "sim_reactivity"):
        assert figures[name] is viz.FIGURES[name]
    image = np.asarray(viz.sim_scene_overview())
    assert image.shape == (240, 320, 3)          # LABKIT_FAST shrinks it
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 50   # a real picture, not a blank frame
