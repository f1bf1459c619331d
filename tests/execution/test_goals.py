"""Goals of the execution layer, without a simulator: regions used as regions, the person's plane,
the grasp's closing direction and the controller's yaw term, the verdict after a displacement."""
import numpy as np
import pytest

from labkit.control import Controller, simulate
from labkit.control.controller import yaw_row
from labkit.execution import (Params, Phase, RegionBlocked, arrangement_positions, free_region, grip_axis, judge,
                              keep_out_planes, reach_goal)
from labkit.execution.bodies import PERSON, person_front, static_parts
from labkit.planning import load_scene, plan_task
from labkit.robot.jaco import jaco
from labkit.resources import scene_file
from labkit.sim.world import home_configuration


@pytest.fixture(scope="module")
def scene():
    return load_scene()


def _ee_points(region, d_safe, n=21):
    """Where the controller keeps the end effector in ``region``: d_safe inside its lateral faces."""
    (x, y, _), (sx, sy, _) = region.centre, region.size
    xs = np.linspace(x - sx / 2 + d_safe, x + sx / 2 - d_safe, n)
    ys = np.linspace(y - sy / 2 + d_safe, y + sy / 2 - d_safe, n)
    return np.array([(a, b) for a in xs for b in ys])


def test_a_free_region_is_the_location_shrunk_by_what_the_hand_carries(scene):
    params = Params()
    region = free_region(scene, "heat", arrangement_positions(scene), held="salad", params=params)
    loc = scene.location("heat")
    half_diagonal = 0.5 * np.hypot(0.07, 0.07)
    assert region.centre[:2] == pytest.approx(loc.centre[:2])
    assert region.size[:2] == pytest.approx(np.array(loc.size[:2]) - 2 * half_diagonal)


def test_a_region_with_an_object_in_it_is_cut_to_its_free_part():
    scene = load_scene(scene_file("breakfast"))
    params = Params()
    positions = arrangement_positions(scene)
    positions["apple"] = np.array([0.03, -0.12, scene.table.top + 0.03])   # in the tray, right of centre
    region = free_region(scene, "tray", positions, held="toast", params=params)
    goal = reach_goal(scene, Phase("reach", "place"), "tray", positions, target="toast", held="toast",
                      offset=0.02, params=params)
    apple = next(c for c in goal.cylinders if c.name == "apple")
    points = _ee_points(region, params.d_safe)
    distance = np.linalg.norm(points - apple.axis.point[:2], axis=1)
    assert distance.min() >= apple.radius - 1e-9          # nowhere in the free part is in the apple's cylinder
    tray = scene.location("tray")
    assert region.centre[0] < tray.centre[0]               # it kept the larger, left side
    lo, hi = np.array(tray.box()[0][:2]), np.array(tray.box()[1][:2])
    assert np.all(points >= lo) and np.all(points <= hi)   # and it is part of the tray


def test_a_region_with_no_free_spot_is_refused_naming_the_object_in_the_way(scene):
    positions = arrangement_positions(scene)
    positions["meat"] = np.array([*scene.location("heat").centre[:2], scene.table.top + 0.025])
    with pytest.raises(RegionBlocked, match="region 'heat' has no free spot for salad: meat is in the way") as info:
        free_region(scene, "heat", positions, held="salad")
    assert info.value.blockers == ("meat",)


def test_the_person_is_a_keep_out_plane_at_the_front_of_its_upper_body(scene):
    params = Params()
    planes = {p.name: p for p in keep_out_planes(scene, params)}
    assert set(planes) == {"table", "back", "left", PERSON}
    person = planes[PERSON]
    assert person.normal == pytest.approx([0.0, 1.0, 0.0])    # facing the table
    front = scene.person[1] + person_front(scene)
    # the end effector keeps person_margin from the front (the plane's row adds d_safe itself)
    assert person.offset == pytest.approx(front + params.person_margin - params.d_safe)
    # every part of the person above the table top lies behind the plane, by the margin
    for part in static_parts(scene):
        if part.body == PERSON and part.pose[2, 3] + part.size[-1] / 2 > scene.table.top:
            half = np.asarray(part.size) / 2 if part.kind == "box" else np.full(3, part.size[0])
            assert part.pose[1, 3] + half[1] <= person.offset - params.person_margin + params.d_safe + 1e-12
    # and the person's regions are on the robot's side of it, with the end effector's margin
    for name in ("pers-1", "pers-2"):
        assert person.distance(scene.location(name).centre) > params.d_safe


def test_the_grasp_closes_across_the_narrower_side_of_a_turned_object():
    yaw = np.radians(30.0)
    T = np.eye(4)
    T[:3, :3] = [[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]]
    book = grip_axis(T, (0.12, 0.06, 0.04), hand_axis=[1.0, 0.0, 0.0])   # long side along its x
    assert abs(book @ T[:3, 1]) == pytest.approx(1.0)                   # close along its 6 cm side
    square = grip_axis(T, (0.07, 0.07, 0.06), hand_axis=[np.cos(1.4), np.sin(1.4), 0.0])
    assert abs(square @ T[:3, 1]) == pytest.approx(1.0)                 # the side nearer the hand's turn


def test_the_yaw_term_turns_the_hand_exponentially_and_its_jacobian_is_right(scene):
    arm = jaco(base=scene.robot.pose())
    q = home_configuration(scene)
    # finite differences of e_y against the row's Jacobian
    u = np.array([np.cos(0.7), np.sin(0.7), 0.0])
    _, _, e0 = yaw_row(*arm.kinematics(q), u)
    row = yaw_row(*arm.kinematics(q), u)[0]
    h = 1e-7
    numeric = [(yaw_row(*arm.kinematics(q + h * np.eye(6)[i]), u)[2] - e0) / h for i in range(6)]
    assert row == pytest.approx(numeric, abs=1e-6)
    # closed loop on a grasp goal over the meat: the hand turns to the meat's side, about the vertical
    positions = arrangement_positions(scene)
    T_meat = np.eye(4)
    T_meat[:3, 3] = positions["meat"]
    axis = grip_axis(T_meat, scene.object("meat").size, arm.ee_pose(q)[:3, 0])
    goal = reach_goal(scene, Phase("reach", "grasp"), "prep", positions, target="meat", axis=axis, aligned=False)
    params = Params()
    log = simulate(Controller(arm, eta=params.eta, lam=params.lam, d_safe=params.d_safe), q, goal, duration=4.0)
    errors = np.array([yaw_row(*arm.kinematics(qi), axis)[2] for qi in log["q"]])
    assert abs(errors[0]) > 0.2 and abs(errors[-1]) < 0.01
    assert np.all(log["down_error"] < 0.05)                    # it stays pointing down while it turns
    first = np.flatnonzero(np.abs(errors) < 0.5 * abs(errors[0]))[0] * 0.01
    assert first < 2.0                                          # halved within 2 s


def test_success_after_a_displacement_is_judged_on_what_the_task_asked(scene):
    plan = plan_task(scene, "E meat@heat").plan
    start = dict(plan.initial_arrangement)
    observed = [start] + [dict(step.arrangement) for step in plan.steps[1:]]
    observed[-1] = {**observed[-1], "pen": None}     # the pen was pushed out of its region
    kwargs = dict(completed=True, min_clearance=0.01, limits_ok=True)
    by_hand = judge(plan, scene, observed, moved_by_hand=["pen"], **kwargs)
    assert by_hand.success and by_hand.moved == ("meat",) and not by_hand.arrangement_matches
    pushed = judge(plan, scene, observed, **kwargs)   # nobody moved it by hand: the robot must have
    assert not pushed.success and pushed.reasons() == ["pen ended in None, the plan put it in pen"]
    deep = judge(plan, scene, observed[:-1] + [dict(plan.final_arrangement)], max_penetration=0.0023, **kwargs)
    assert deep.reasons() == ["a robot link went 2.3 mm into a body (tolerance 1 mm)"]
