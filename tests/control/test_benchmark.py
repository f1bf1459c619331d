"""The control_step benchmark runs and reports its split and the cvxpy ratio (no timing asserted)."""
from labkit.benchmarks.control import BENCHMARKS


def test_control_step_benchmark_rows():
    rows = BENCHMARKS["control_step"](quick=True)
    names = [r["name"] for r in rows]
    assert len(rows) == 6 and names[0].startswith("control step, OSQP")
    assert all(r["median"] > 0 for r in rows)
    assert rows[0]["target"] == "<= 150 us" and isinstance(rows[0]["ok"], bool)
    assert rows[-1]["unit"] == "x" and rows[-1]["median"] > 1.0  # cvxpy is the slower form
