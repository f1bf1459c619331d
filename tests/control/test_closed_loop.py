"""Closed loop with the kinematic JACO (q <- q + dt q_dot at 100 Hz, no simulator), paper's scene.

50 random start poses (around a gripper-down pose, +-0.5 rad per joint) to random target
regions at random heights (3 cm below to 20 cm above the table top). Stated time: within
T = 10 s the end effector is inside the region's lateral faces, within 1 cm of the
target height (or of the table's margin, for targets drawn below it) and within 0.05 rad
of pointing down. Every run must succeed: without the controller's joint-limit
repulsion the arm folds into the J3 limit next to the base (pen region) from some starts
and stalls there, feasibly but short of the height (test_joint_limit_repulsion_...).
A second test starts low behind an object, so the hand must slide around its cylinder.
"""
import numpy as np
import pytest

from labkit.control import Controller, simulate

T, DT, ETA = 10.0, 0.01, 2.0


def reached(goal, floor):
    """Inside the region, within 1 cm of the height (or of the table margin ``floor`` if the
    height lies below it: the table row must win), gripper within 0.05 rad of down."""
    target = max(goal.height, floor)
    return lambda r: (goal.region.contains(r.position) and abs(r.position[2] - target) < 0.01
                      and r.down_error < 0.05)


def start_pose(paper, goal, rng, ctl):
    while True:
        q0 = paper.q_ready + rng.uniform(-0.5, 0.5, 6)
        if not paper.arm.within_limits(q0):
            continue
        r = ctl.step(q0, goal)
        n_planes, n_cyl = 4 + len(goal.keep_out), len(goal.cylinders)
        planes_ok = np.all(r.clearance[4:n_planes] > 0.03)
        cylinders_ok = np.all(np.maximum(r.clearance[n_planes:n_planes + n_cyl],
                                         r.clearance[n_planes + n_cyl:]) > 0.02)
        if planes_ok and cylinders_ok and r.position[2] > paper.top + 0.08:
            return q0


@pytest.mark.parametrize("with_points", [False, True])
def test_fifty_random_start_poses_reach_random_regions_safely(paper, with_points):
    rng = np.random.default_rng(2024)
    arm, names = paper.arm, paper.scene.location_names
    probe = Controller(arm, eta=ETA, lam=0.01, d_safe=0.02)
    ctl = Controller(arm, eta=ETA, lam=0.01, d_safe=0.02, points=arm.points if with_points else ())
    times, worst_keep_out, worst_envelope, worst_points = [], 0.0, 0.0, 0.0
    closest, active_runs = np.inf, 0
    for trial in range(50):
        # Some heights lie below the table's margin (d_safe): then the table row must stop the hand.
        goal = paper.goal(names[rng.integers(len(names))], paper.top + rng.uniform(-0.03, 0.20))
        done = reached(goal, paper.top + 0.02)
        q0 = start_pose(paper, goal, rng, probe)
        log = simulate(ctl, q0, goal, T, dt=DT, until=done)
        q, qdot, c = log["q"], log["qdot"], log["clearance"]
        nk, nc = len(goal.keep_out), len(goal.cylinders)
        for p in range(len(ctl.points)):  # each control point's block: planes, sides, tops
            block = c[:, 4 + (nk + 2 * nc) * (p + 1):][:, :nk + 2 * nc]
            zones = np.maximum(block[:, nk:nk + nc], block[:, nk + nc:])
            worst_points = max(worst_points, -block[:, :nk].min(), -zones.min() if nc else 0.0)
        # Joint position and velocity limits hold at every step.
        assert np.all(q >= arm.q_min - 1e-9) and np.all(q <= arm.q_max + 1e-9)
        assert np.all(np.abs(qdot) <= arm.qd_max + 1e-9)
        assert all(s in ("optimal", "relaxed") for s in log["status"]), set(log["status"])
        # Keep-out rows: planes, and each cylinder's forbidden zone (side and top both violated).
        n_planes, k = 4 + len(goal.keep_out), len(goal.cylinders)
        planes = c[:, 4:n_planes]
        zones = np.maximum(c[:, n_planes:n_planes + k], c[:, n_planes + k:n_planes + 2 * k])
        worst_keep_out = max(worst_keep_out, -planes.min(), -zones.min() if k else 0.0)
        closest = min(closest, planes.min(), zones.min() if k else np.inf)
        active_runs += bool(log["active"][:, 4:].any())
        # VFI promise: no faster than exponential approach, d(t) >= d(0) (1 - eta dt)^k.
        steps = np.arange(len(planes))[:, None]
        envelope = np.maximum(planes[0], 0.0) * (1 - ETA * DT) ** steps
        worst_envelope = max(worst_envelope, (envelope - planes).max())
        assert done(ctl.step(q[-1] + DT * qdot[-1], goal)) or len(q) < T / DT, \
            f"trial {trial}: {goal.region.name} not reached in {T} s (stopped at q = {q[-1].round(3)})"
        times.append(log["t"][-1] + DT)
    assert worst_keep_out <= 1e-3, worst_keep_out
    assert worst_points <= 1e-3, worst_points
    assert worst_envelope <= 1e-4, worst_envelope
    assert len(times) == 50 and max(times) <= T
    print(f"\n{len(ctl.points)} control points: reached {len(times)}/50, median {np.median(times):.2f} s, "
          f"max {max(times):.2f} s; worst control-point violation {worst_points * 1e3:.3f} mm; "
          f"worst keep-out violation {worst_keep_out * 1e3:.3f} mm "
          f"(closest {closest * 1e3:.2f} mm, keep-out rows active in {active_runs} runs); "
          f"worst envelope excess {worst_envelope:.2e} m")
    assert active_runs >= 10  # the safety rows were really exercised


# Start low (6 cm above the table) on the far side of an object from the target region: the
# straight way in crosses the object's cylinder, so the hand must slide around it.
BESIDE = [((-0.62, 0.30), "heat"), ((-0.40, 0.30), "heat"), ((0.62, 0.30), "cool"), ((0.40, 0.30), "cool"),
          ((-0.30, -0.28), "pers-2"), ((-0.30, -0.42), "pers-2"), ((-0.62, 0.0), "book"), ((0.62, 0.0), "pen")]


def test_the_hand_slides_around_objects_in_its_way(paper, capfd):
    from labkit.control import Goal, Region

    ctl, top = Controller(paper.arm, eta=ETA), paper.top
    for start, target in BESIDE:
        pre = Goal(Region([*start, top + 0.1], [0.05, 0.05, 0.2]), top + 0.06, paper.keep_out,
                   paper.cylinders())
        q0 = simulate(ctl, paper.q_ready, pre, T, until=reached(pre, 0.0))["q"][-1]
        goal = paper.goal(target, top + 0.06)
        log = simulate(ctl, q0, goal, T, dt=DT, until=reached(goal, 0.0))
        n_planes, k = 4 + len(goal.keep_out), len(goal.cylinders)
        zones = np.maximum(log["clearance"][:, n_planes:n_planes + k], log["clearance"][:, n_planes + k:])
        assert len(log["t"]) < T / DT, f"{start} -> {target}: not reached in {T} s"
        assert log["active"][:, n_planes:].any(), f"{start} -> {target}: no cylinder row was ever active"
        assert zones.min() >= -1e-3 and log["clearance"][:, 4:n_planes].min() >= -1e-3
        assert set(log["status"]) <= {"optimal", "relaxed"}
    assert "Polishing" not in capfd.readouterr().out  # OSQP 1.x's unguarded message (osqp #785)


def test_joint_limit_repulsion_keeps_the_elbow_out_of_its_limit_near_the_base(paper):
    # From this honest random start (seed 2024, trial 24 of the test above) the hand passes over the
    # robot's base on its way to the pen region; the paper's controller (w_limit = 0) folds J3
    # into its 19 deg limit and stalls there, short of the height; the repulsion gets it in.
    q0 = np.radians([214.7, 179.7, 40.8, 204.6, -54.3, 56.7])
    goal = paper.goal("pen", paper.top - 0.002)
    done = reached(goal, paper.top + 0.02)
    for w_limit, reaches in ((0.0, False), (10.0, True)):
        log = simulate(Controller(paper.arm, eta=ETA, w_limit=w_limit), q0, goal, T, dt=DT, until=done)
        assert (len(log["t"]) < T / DT) == reaches, w_limit
        if not reaches:
            assert np.isclose(log["q"][-1, 2], paper.arm.q_min[2], atol=0.02)  # stalled at the J3 limit


def link_zone_clearance(arm, q, cylinder, samples=201):
    """How far every link (a line, sampled) is outside the cylinder's forbidden zone (m; < 0 inside).

    Brute force on the link geometry, independent of the controller's rows: the zone is
    "within the radius and below the top", so a point is out by max(radial - R, z - top)."""
    s = np.linspace(0.0, 1.0, samples)[:, None]
    origins = arm.frames(q)[:, :3, 3]
    worst = np.inf
    for i in range(arm.n):
        line = origins[i] + s * (origins[i + 1] - origins[i])
        radial = np.hypot(*(line[:, :2] - cylinder.axis.point[:2]).T)
        worst = min(worst, np.maximum(radial - cylinder.radius, line[:, 2] - cylinder.top.offset).min())
    return worst


def test_planar_links_stay_out_of_the_cylinder_with_their_points():
    """Notebook 06's planar run: the end effector alone is kept out of the object's zone, but a link
    sweeps through it; with the arm's control points no link enters it, and the region is reached."""
    from labkit.control import viz
    from labkit.robot import planar

    arm, goal, cylinder = planar(), viz.planar_goal(), viz.PLANAR_CYLINDER
    assert link_zone_clearance(arm, viz.PLANAR_Q0, cylinder) > 0.1  # a safe start, links included
    worst = {}
    for links in (False, True):
        log = viz.planar_run(links=links)
        worst[links] = min(link_zone_clearance(arm, q, cylinder) for q in log["q"])
        end = log["position"][-1]
        assert goal.region.contains(end) and abs(log["task_error"][-1]) < 0.005, links
        n_planes, k = 4 + len(goal.keep_out), len(goal.cylinders)
        ee_zone = np.maximum(log["clearance"][:, n_planes:n_planes + k], log["clearance"][:, n_planes + k:n_planes + 2 * k])
        assert ee_zone.min() >= -1e-3  # the end effector's own rows hold either way
    print(f"\nplanar arm, closest link to the cylinder's zone: end effector only {worst[False] * 1e3:+.1f} mm, "
          f"with {len(arm.points)} link points {worst[True] * 1e3:+.1f} mm")
    assert worst[False] < -0.01 and worst[True] >= -1e-3


def test_the_elbow_stays_off_the_back_wall(paper):
    """From the trial-24 start above (hand over the base towards the pen region) the end-effector-only
    controller swings the elbow into the back wall; with the JACO's control points every sphere stays
    clear (brute force: sphere centres against the planes) and the region is still reached."""
    arm = paper.arm
    q0 = np.radians([214.7, 179.7, 40.8, 204.6, -54.3, 56.7])
    goal = paper.goal("pen", paper.top - 0.002)
    done = reached(goal, paper.top + 0.02)
    radii = np.array([c.radius for c in arm.points])
    worst = {}
    for points in ((), arm.points):
        log = simulate(Controller(arm, eta=ETA, points=points), q0, goal, T, dt=DT, until=done)
        assert len(log["t"]) < T / DT, f"{len(points)} points: not reached"
        centres = np.array([arm.point_positions(q) for q in log["q"]])  # (steps, points, 3)
        worst[len(points)] = {plane.name: float((centres @ plane.normal - plane.offset - 0.02 - radii).min())
                              for plane in goal.keep_out}
    print(f"\nclosest sphere to each keep-out plane (m, less d_safe): end effector only {worst[0]}, "
          f"with the points {worst[len(arm.points)]}")
    assert worst[0]["back"] < -0.05 and min(worst[len(arm.points)].values()) >= -1e-3
