"""The PyBullet scene, the cameras and the fcl clearance monitor."""
import fcl
import numpy as np
import pybullet as p
import pytest

from labkit.execution.bodies import PERSON, Part, static_parts
from labkit.planning import load_scene
from labkit.robot.jaco import jaco
from labkit.robot.shapes import link_shapes
from labkit.sim import camera
from labkit.sim.clearance import BASE_LINK, CUTOFF, HELD, LINK_GROUPS, ClearanceMonitor, covering_spheres
from labkit.sim.urdf import link_poses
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


def test_link_poses_are_pybullets_link_frames(scene):
    """labkit.sim.urdf.link_poses (the monitor's links from joint and finger angles, no PyBullet)
    against PyBullet's link frames of the same angles: 40 random arm and finger configurations."""
    w = build_world(scene)
    try:
        arm, rng = jaco(base=scene.robot.pose()), np.random.default_rng(7)
        names = [n for n in w.links if n.startswith(("jaco_body", "jaco_link", "jaco_finger"))]
        Q = np.array([arm.random_q(rng) for _ in range(40)])
        F = rng.uniform(0.0, 1.2, (40, 3))
        mine = link_poses(arm, Q, F, names)
        for q, f, T in zip(Q, F, mine):
            w.set_arm(q)
            for j, a in zip(w.finger_joints, f):
                p.resetJointState(w.robot, j, float(a), physicsClientId=w.client)
            assert np.abs(np.array([w.link_pose(n) for n in names]) - T).max() < 2e-6
    finally:
        w.close()
    with pytest.raises(ValueError, match="no link 'jaco_wrist_1'"):
        link_poses(arm, Q[:1], F[:1], ["jaco_wrist_1"])


def _monitor(scene, parts=None, objects=None):
    parts = static_parts(scene) if parts is None else parts
    objects = {o.name: o.size for o in scene.objects} if objects is None else objects
    return ClearanceMonitor(parts, objects, base=scene.robot.pose())


def _link_poses(world, monitor):
    return np.array([world.link_pose(link) for link in monitor.links])


def _shape_pose(world, s):
    return (world.scene.robot.pose() if s.link == BASE_LINK else world.link_pose(s.link)) @ s.pose


def _lowest_point(world, links):
    """Lowest z of the collision shapes on ``links``, from box corners / cylinder end faces (no fcl)."""
    low = np.inf
    for s in link_shapes():
        if not s.collide or s.link not in links:
            continue
        T = _shape_pose(world, s)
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


def test_every_link_group_is_as_far_from_the_table_as_its_lowest_point(scene, world):
    table = [part for part in static_parts(scene) if part.body == "table"]
    q_home = home_configuration(scene)
    fingers = [g for g, _ in LINK_GROUPS].index("fingers")
    for q in (q_home, q_home + [0.3, -0.2, 0.4, 0.5, -0.6, 0.7]):
        world.set_arm(q)
        monitor = _monitor(scene, parts=table, objects={})
        m = monitor.measure(_link_poses(world, monitor), {})
        for g, (group, links) in enumerate(LINK_GROUPS):
            if group == "base":  # it stands on the table: left out
                assert m.by_group[g] == np.inf
                continue
            assert m.by_group[g] == pytest.approx(_lowest_point(world, links) - scene.table.top, abs=1e-6), group
        assert m.penetration == 0.0
    # lift the table into the fingers: the signed distance goes negative by the overlap
    raised = table[0].pose.copy()
    raised[2, 3] += m.by_group[fingers] + 0.01
    monitor = _monitor(scene, parts=[Part("table", "box", table[0].size, raised, table[0].rgba)], objects={})
    m = monitor.measure(_link_poses(world, monitor), {})
    assert m.by_group[fingers] == pytest.approx(-0.01, abs=1e-6)
    assert m.penetration == pytest.approx(-np.min(m.by_group), abs=1e-12) and m.penetration >= 0.01 - 1e-6
    world.set_arm(q_home)


def test_held_box_is_part_of_the_robot_and_grip_pairs_count_as_contact(scene, world):
    monitor = _monitor(scene)
    links = _link_poses(world, monitor)
    hand = links[monitor.links.index("jaco_link_6")]
    poses = {name: world.object_pose(name) for name in world.bodies}
    held = hand.copy()
    held[:3, 3] -= hand[:3, 2] * 0.03      # the meat up in the hand, 1 cm into the palm
    poses["meat"] = held
    g_fingers, g_held = monitor.groups.index("fingers"), monitor.groups.index(HELD)
    b_meat, b_table = monitor.bodies.index("meat"), monitor.bodies.index("table")
    free = monitor.measure(links, poses)       # not gripped: a collision
    assert free.by_body[b_meat] < 0 and free.penetration == pytest.approx(-free.by_body[b_meat])
    assert free.by_group[g_held] == np.inf and free.grip == np.inf
    gripped = monitor.measure(links, poses, held="meat", grip="meat")
    assert gripped.grip == pytest.approx(free.by_body[b_meat], abs=1e-9)   # the same contact, now a grip
    assert gripped.penetration == pytest.approx(-gripped.grip, abs=1e-9)
    assert gripped.by_group[g_fingers] > 0 and gripped.by_body[b_meat] > 0
    # the held box counts as robot: its clearance to the table is its height above it
    half = np.abs(held[:3, :3]) @ (np.asarray(scene.object("meat").size) / 2)
    above = held[2, 3] - half[2] - scene.table.top
    table = _monitor(scene, parts=[part for part in static_parts(scene) if part.body == "table"],
                     objects={"meat": scene.object("meat").size})
    assert table.measure(links, {"meat": held}, held="meat", grip="meat").by_group[g_held] == pytest.approx(above)
    supported = table.measure(links, {"meat": held}, held="meat", grip="meat", support=True)  # set on the table
    assert supported.by_group[g_held] == np.inf


def test_a_batch_of_the_wrong_shape_is_refused_by_name(scene, world):
    monitor = _monitor(scene)
    links = _link_poses(world, monitor)[None].repeat(2, axis=0)
    objects = np.array([world.object_pose(o) for o in monitor.objects])[None].repeat(2, axis=0)
    steps = ((None, None), (None, None), (False, False))
    good = monitor.measure_steps(links, objects, *steps)
    assert np.isfinite(good.by_body).all()
    with pytest.raises(ValueError, match=r"object_poses \(2, 1, 4, 4\) \(needs \(2, 4, 4, 4\)\)"):
        monitor.measure_steps(links, objects[:, :1], *steps)   # one object's pose would broadcast to all four
    with pytest.raises(ValueError, match=r"link_poses \(2, 3, 4, 4\)"):
        monitor.measure_steps(links[:, :3], objects, *steps)
    with pytest.raises(ValueError, match=r"held \(1,\) \(needs \(2,\)\)"):
        monitor.measure_steps(links, objects, (None,), *steps[1:])
    with pytest.raises(ValueError, match="unknown object 'cup' held or gripped"):
        monitor.measure_steps(links, objects, ("cup", "cup"), *steps[1:])


def test_covering_spheres_hold_their_shapes(scene):
    rng = np.random.default_rng(3)
    for s in [s for s in link_shapes() if s.collide] + [Part("x", "box", (0.06, 0.12, 0.04), None, None)]:
        centres, radii = covering_spheres(s.kind, s.size)
        for _ in range(300):
            if s.kind == "box":
                point = rng.uniform(-0.5, 0.5, 3) * np.asarray(s.size)
            else:  # a cylinder (radius, length) along z
                r = s.size[0] * np.sqrt(rng.uniform())
                a = rng.uniform(0, 2 * np.pi)
                point = np.array([r * np.cos(a), r * np.sin(a), rng.uniform(-0.5, 0.5) * s.size[1]])
            assert np.min(np.linalg.norm(centres - point, axis=1) - radii) <= 1e-12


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
    """Per body, the smallest distance of any robot shape, against cvxpy: exact below CUTOFF and
    in the run minima, a lower bound above CUTOFF, through a sequence of configurations."""
    rng = np.random.default_rng(11)
    q0 = home_configuration(scene)
    objects = {o.name: o.size for o in scene.objects}
    running = _monitor(scene, parts=[], objects=objects)
    shapes = [s for s in link_shapes() if s.collide]
    exact_min = {o: np.inf for o in objects}
    for k in range(4):
        world.set_arm(q0 + rng.normal(0.0, 0.3, 6))
        world.set_fingers(rng.uniform(0.0, 1.2, 3))
        links = _link_poses(world, running)
        poses = {name: world.object_pose(name) for name in world.bodies}
        if k == 2:  # bring one object close, so that an exact value below CUTOFF is checked too
            T = _shape_pose(world, shapes[-1])
            poses["pen"] = poses["pen"].copy()
            poses["pen"][:3, 3] = T[:3, 3] + [0.0, 0.0, 0.06 + scene.object("pen").size[2] / 2]
        step = running.measure(links, poses)
        fresh = _monitor(scene, parts=[], objects=objects).measure(links, poses)
        for j, obj in enumerate(running.bodies):
            exact = min(_exact_distance(_shape_pose(world, s), s.kind, s.size, poses[obj],
                                        np.asarray(objects[obj]) / 2) for s in shapes)
            exact_min[obj] = min(exact_min[obj], exact)
            if exact < 1e-6:  # the shapes overlap (cvxpy's distance is not signed): a penetration
                assert fresh.by_body[j] < 0 and step.by_body[j] == pytest.approx(fresh.by_body[j])
                continue
            assert fresh.by_body[j] == pytest.approx(exact, abs=1e-4)  # a first measure is exact
            if step.by_body[j] < CUTOFF:
                assert step.by_body[j] == pytest.approx(exact, abs=1e-4)
            else:
                assert CUTOFF <= step.by_body[j] <= exact + 1e-4
    _, by_body = running.minima()
    for j, obj in enumerate(running.bodies):
        assert by_body[j] == pytest.approx(exact_min[obj], abs=1e-4) if exact_min[obj] > 1e-6 else by_body[j] < 0
    assert min(exact_min.values()) < CUTOFF
    world.set_arm(q0)
    world.set_fingers(0.0)


def test_the_person_is_a_body_with_collision_geometry(scene, world):
    assert len(world.person) == len([part for part in static_parts(scene) if part.body == PERSON]) > 5
    for body in world.person:
        assert p.getCollisionShapeData(body, -1, physicsClientId=world.client)
    monitor = _monitor(scene)
    assert PERSON in monitor.bodies
    # the person's forearms: 2 cm short of the table's front edge, the robot's side of the person
    facing = np.array([np.cos(scene.person_yaw), np.sin(scene.person_yaw), 0.0])
    nearest = max(float(facing @ (part.pose[:3, 3] - np.asarray(scene.person))) + part.size[0] / 2
                  for part in static_parts(scene) if part.body == PERSON and part.pose[2, 3] > scene.table.top - 0.05)
    assert nearest == pytest.approx(0.28)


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


def test_scene_snapshots_are_registered_figures():
    from labkit.figures import registry
    from labkit.sim import viz

    figures = registry()
    for name in ("sim_scene_overview", "sim_scene_top", "sim_task1_last_frame", "sim_task2_last_frame",
                 "sim_task1_grasps", "sim_task2_grasps", "sim_task2_ee_path", "sim_task2_clearance", "sim_reactivity"):
        assert figures[name] is viz.FIGURES[name]
    image = np.asarray(viz.sim_scene_overview())
    assert image.shape == (240, 320, 3)          # LABKIT_FAST shrinks it
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 50   # a real picture, not a blank frame


def test_every_grasp_is_seen_from_beside_the_hand():
    from labkit.sim import run_task, viz

    run = run_task(None, "E meat@heat", closeups=True, frame_size=(160, 120), progress=False)
    (index, obj, image), = run.execution.closeups
    assert (index, obj) == (2, "meat") and image.shape == (120, 160, 3)
    # the meat (red) fills the middle of the picture, the dark fingers stand at its sides
    r, g, b = image[50:80, 65:95].reshape(-1, 3).mean(axis=0)
    assert r > 120 and g < 60 and b < 60
    sheet = np.asarray(viz.grasp_closeups(run, columns=2))
    assert sheet.shape == (120, 320, 3) and np.array_equal(sheet[:100, :160], image[:100])


def test_layered_frames_are_the_frames_of_the_whole_world(scene):
    # a camera's second frame on is drawn in two layers; each must be the picture of the whole world
    w = build_world(scene)
    try:
        overview, q = camera.overview_camera(scene), home_configuration(scene)
        for k in range(4):
            w.set_arm(q + 0.15 * k)
            w.set_fingers(0.2 * k)
            w.move_object("salad", 0.02, 0.01)
            for _ in range(5):
                w.step()
            close = camera.closeup_camera(w.link_pose("jaco_link_6"), w.object_pose("salad")[:3, 3])
            for cam in (overview, close):
                whole = camera.render(w.client, cam, 160, 120, layered=False)
                assert np.array_equal(camera.render(w.client, cam, 160, 120), whole)
                assert np.array_equal(camera.render(w.client, cam, 160, 120), whole)
        layers = w.extras["layers"]
        assert layers.copy is not None and (overview, 160, 120) in layers._still   # layered indeed
        copy = layers.copy.client
        # a body added after the world was built is not in the copy: such a world is rendered whole
        shape = p.createVisualShape(p.GEOM_BOX, halfExtents=[0.1, 0.1, 0.1], rgbaColor=[1, 0, 0, 1],
                                    physicsClientId=w.client)
        p.createMultiBody(0.0, -1, shape, [0.0, 0.0, scene.table.top + 0.3], physicsClientId=w.client)
        whole = camera.render(w.client, overview, 160, 120, layered=False)
        assert np.array_equal(camera.render(w.client, overview, 160, 120), whole)
    finally:
        w.close()
    assert not p.isConnected(copy) and w.extras == {}


def test_fcl_places_a_shape_at_the_rotation_it_is_given():
    """The monitor sets fcl's rotations as quaternions: fcl's matrix back equals the given one, for
    random rotations and for half turns (where the largest component is not w)."""
    from scipy.spatial.transform import Rotation

    from labkit.sim.clearance import fcl_quaternion

    rotations = list(Rotation.random(2000, random_state=3).as_matrix())
    rotations += [Rotation.from_rotvec(np.pi * np.array(v) / np.linalg.norm(v)).as_matrix()
                  for v in [(1, -1, 0), (0, 1, -1), (1, 0, 0), (0, 1, 0), (0, 0, 1), (-1, 2, 0.5)]]
    shape = fcl.CollisionObject(fcl.Box(1.0, 1.0, 1.0))
    for R in rotations:
        shape.setQuatRotation(fcl_quaternion(R))
        assert np.abs(shape.getRotation() - R).max() < 1e-12
