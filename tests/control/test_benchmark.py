"""The control_step benchmark reports every backend's split side by side and the ratios (no timing asserted)."""
from labkit.benchmarks.control import BENCHMARKS


def test_control_step_benchmark_rows():
    rows = BENCHMARKS["control_step"](quick=True)
    names = [r["name"] for r in rows]
    for label in ("DAQP", "OSQP", "cvxpy", "DAQP + 3 link points"):
        for part in ("control step", "  kinematics", "  rows", "  solve"):
            assert sum(n.startswith(f"{part}, {label} (") for n in names) == 1, (part, label)
    assert all(r["median"] > 0 for r in rows)
    step = rows[0]
    assert step["name"].startswith("control step, DAQP (") and step["target"] == "<= 40 us"
    assert isinstance(step["ok"], bool)
    ratios = {r["name"]: r for r in rows if r["unit"] == "x"}
    assert set(ratios) == {"OSQP step / DAQP step", "OSQP solve / DAQP solve", "cvxpy step / DAQP step",
                           "cvxpy solve / DAQP solve", "DAQP step with / without link points"}
    assert ratios["cvxpy step / DAQP step"]["median"] > 1.0  # cvxpy is the teaching form
