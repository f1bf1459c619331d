"""What the speed work of the simulation must not change.

- The clearance monitor's fast path (bounds, reuse) gives the figures of its exact
  reference (``ClearanceMonitor(exact=True)``: fcl on every measured pair, every step)
  through a real stretch of a run: a grasp, the lift and the carry.
- Both paper tasks keep every clearance figure (the run minimum per link group and per
  body, the deepest penetration) to 0.1 mm, their success and their limits, as measured
  before the speed work (the numbers below); and Task 2 run twice is the same bit for bit.
"""
import numpy as np
import pytest

from labkit.execution import Params
from labkit.execution.bodies import static_parts
from labkit.planning import GRASP, load_scene
from labkit.planning.plan import plan_task
from labkit.sim import run_task
from labkit.sim.clearance import CUTOFF, REUSE, ClearanceMonitor
from labkit.sim.executor import Executor
from labkit.sim.world import build_world

#: Measured on the code before the speed work (same scene, same parameters), (Task 1, Task 2): the
#: deepest penetration and the run minima per link group and per body (m).
BEFORE = {
    "max_penetration_m": (7.094027133270925e-05, 7.943899702630114e-05),
    "min_clearance_by_link_m": {
        "base": (0.165265220059961, 0.1458482480395927),
        "shoulder": (0.14, 0.14),
        "upper_arm": (0.1725805957853396, 0.10679159346012475),
        "forearm": (0.2133752432093727, 0.13402409907585874),
        "wrist": (0.15946258439161445, 0.13703183295548263),
        "hand": (0.0916365721422047, 0.09166964834428942),
        "fingers": (0.008605567521166257, 0.009249748032443383),
        "held_object": (0.11422089928231026, 0.1197058805936511),
    },
    "min_clearance_by_obstacle_m": {
        "table": (0.008605567521166257, 0.009249748032443383),
        "back": (0.1840000000003592, 0.10362051842960923),
        "left": (0.28563799860162276, 0.29717885237034203),
        "person": (0.12138905470070847, 0.12120808939850673),
        "meat": (0.11536653410057056, 0.10666580198476641),
        "salad": (0.08763099066742261, 0.09225964270381289),
        "book": (0.12570148048742694, 0.12470714098811378),
        "pen": (0.18051747564497805, 0.18962143882814667),
    },
}


def _monitor_inputs(scene, task):
    """Run ``task``: the clearance monitor's inputs, batch by batch as the executor handed them over
    (``(links, object poses, held, grip, support)``, N steps each), the log and the plan."""
    plan = plan_task(scene, task).plan
    world = build_world(scene)
    try:
        executor = Executor(world, Params(), background=False)  # this process measures: its calls recorded
        calls, measure = [], executor.monitor.measure_steps

        def recording(links, objects, held, grip, support):
            calls.append((np.array(links), np.array(objects), list(held), list(grip), list(support)))
            return measure(links, objects, held, grip, support)

        executor.monitor.measure_steps = recording
        ex = executor.execute(plan)
    finally:
        world.close()
    assert ex.error is None
    return calls, ex, plan


#: fcl's own error (m) on a cylinder 0.3 m from a box: on this run it once answered 0.32384 m for a wrist
#: cylinder and the meat, 2.7 mm above the true distance (0.32110 m, by dense sampling), one step before and
#: after it was right; a lower bound from that value is off by as much. Near pairs (below CUTOFF) agree.
FCL_ERROR = 3e-3


def _replay(scene, calls, exact: bool):
    """A fresh monitor (fast or exact) fed the recorded batches: its measures, step by step, and run minima."""
    monitor = ClearanceMonitor(static_parts(scene), {o.name: o.size for o in scene.objects},
                               base=scene.robot.pose(), exact=exact)
    measures = [m for batch in calls for m in monitor.measure_steps(*batch)]
    return measures, monitor.minima(), monitor.max_penetration


@pytest.fixture(scope="module")
def meat_run():
    """Every monitor call of a whole run of ``E meat@heat`` (a grasp, the lift, the carry, the place)."""
    scene = load_scene()
    calls, ex, plan = _monitor_inputs(scene, "E meat@heat")
    held = [h for batch in calls for h in batch[2]]
    assert any(held) and not all(held) and len(held) > 1000 and len(calls) > 3
    return scene, calls, _replay(scene, calls, exact=True)


def _agree(fast, exact) -> int:
    """Assert the fast monitor's figures are the exact one's (module docstring); the exact values compared."""
    near = 0
    for f, e in zip(fast[0], exact[0]):
        for a, b in ((f.by_body, e.by_body), (f.by_group, e.by_group), (np.array([f.grip]), np.array([e.grip]))):
            below = b < CUTOFF
            near += int(below.sum())
            # exact below CUTOFF, a lower bound above it (both up to a value kept while its pair
            # moved by less than REUSE; above CUTOFF, up to FCL_ERROR too)
            assert np.all(np.abs(a[below] - b[below]) <= 2 * REUSE)
            assert np.all(a[~below] <= b[~below] + 2 * REUSE + FCL_ERROR) and np.all(a[~below] >= CUTOFF - 2 * REUSE)
        assert f.penetration == pytest.approx(e.penetration, abs=2 * REUSE)
    (g_fast, b_fast), (g_exact, b_exact) = fast[1], exact[1]
    assert np.allclose(g_fast, g_exact, atol=2 * REUSE, rtol=0) and np.allclose(b_fast, b_exact, atol=2 * REUSE, rtol=0)
    assert fast[2] == pytest.approx(exact[2], abs=2 * REUSE)
    return near


def test_the_fast_monitor_gives_the_figures_of_the_exact_one_over_a_whole_run(meat_run):
    scene, calls, exact = meat_run
    near = _agree(_replay(scene, calls, exact=False), exact)
    assert near > 500   # the fingers near the table and the meat: exact values compared


def test_the_comparison_with_the_exact_monitor_can_fail(meat_run, monkeypatch):
    """A monitor that keeps a pair's distance while the pair moves by up to 5 cm (REUSE) is caught."""
    import labkit.sim.clearance as clearance

    scene, calls, exact = meat_run
    monkeypatch.setattr(clearance, "REUSE", 0.05)
    with pytest.raises(AssertionError):
        _agree(_replay(scene, calls, exact=False), exact)


def test_objects_are_located_as_the_scene_locates_them():
    """The executor's locator (all objects at once) against Scene.locate, point by point: random
    points over the table and every region box's corners, just inside and just outside."""
    from labkit.sim.executor import Locator

    scene = load_scene()
    rng = np.random.default_rng(7)
    (tx, ty, _), (hx, hy, _) = scene.table.centre, scene.table.half_size
    points = [rng.uniform((tx - hx, ty - hy, scene.table.top - 0.03), (tx + hx, ty + hy, scene.table.top + 0.3),
                          size=(4000, 3))]
    for loc in scene.locations:
        lo, hi = np.array(loc.box()[0]) - (0, 0, 0.01), np.array(loc.box()[1])
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        points += [corners, np.nextafter(corners, (lo + hi) / 2), np.nextafter(corners, 2 * corners - (lo + hi) / 2)]
    points = np.vstack(points)
    found = Locator(scene)(points)
    assert found == [scene.locate(pt) for pt in points]
    assert {None} < set(found) and len(set(found)) == len(scene.locations) + 1

@pytest.mark.parametrize("k, task, runs", [(0, "task1", 1), (1, "task2", 2)])
def test_the_paper_tasks_keep_their_figures_bit_for_bit_repeatable(k, task, runs):
    done = [run_task(load_scene(), task, progress=False) for _ in range(runs)]
    report = done[0].report
    assert report["success"] and report["limits_ok"] and report["failure_reasons"] == []
    assert report["max_penetration_m"] == pytest.approx(BEFORE["max_penetration_m"][k], abs=1e-4)
    for key in ("min_clearance_by_link_m", "min_clearance_by_obstacle_m"):
        assert set(report[key]) == set(BEFORE[key])
        for name, values in BEFORE[key].items():
            assert report[key][name] == pytest.approx(values[k], abs=1e-4), (key, name)
    for again in done[1:]:  # the same joint trajectory, objects and clearances, bit for bit
        a, b = done[0].execution, again.execution
        assert len(a.t) == len(b.t) > 10000 and again.report["min_clearance_by_link_m"] == report["min_clearance_by_link_m"]
        for name in ("q", "qd", "fingers", "objects", "object_quats", "clearance", "link_clearance", "penetration"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), name
