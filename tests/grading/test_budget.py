"""The grader's time budget per answer: it stops Python work at its limit, in the thread
that does it only, and leaves nothing pending once the work is done."""
import threading
import time

import pytest

from labkit.grading.budget import OverBudget, within
from labkit.grading.checks import same_formula
from labkit.ltl import parse

SLACK_S = 5.0  # how late a busy machine may let the watchdog thread run

def test_work_within_its_budget_returns_its_value():
    assert within(5.0, lambda a, b: a + b, 2, 3) == 5


def test_a_loop_that_swallows_exceptions_is_still_stopped_at_its_budget():
    def stubborn():
        while True:
            try:
                sum(range(1000))
            except Exception:  # what a comparer may do; OverBudget is no Exception
                pass

    t0 = time.monotonic()
    with pytest.raises(OverBudget):
        within(0.2, stubborn)
    assert time.monotonic() - t0 < 0.2 + SLACK_S  # without the budget it never ends


def test_a_padded_formula_costs_the_grader_its_budget_not_a_minute():
    phi = parse("F(a & X F b)")
    padded = "F(a & X F b) & " + " & ".join(f"(q{i} | !q{i})" for i in range(16))
    compare = same_formula(max_len=3)
    assert within(5.0, compare, "F(a & X F b)", phi) is None
    t0 = time.monotonic()
    with pytest.raises(OverBudget):
        within(0.5, compare, padded, phi)
    assert time.monotonic() - t0 < 0.5 + SLACK_S  # without it ≈ 40 s


def test_only_the_thread_over_budget_is_stopped_and_nothing_arrives_later():
    outcome = {}

    def slow():
        try:
            within(0.2, lambda: [time.sleep(0.01) for _ in range(500)])
            outcome["slow"] = "finished"
        except OverBudget:
            outcome["slow"] = "stopped"

    def fast():
        for _ in range(300):  # many short budgets that end just before their limit
            within(0.002, lambda: sum(range(200)))
        time.sleep(0.5)  # an OverBudget that fired late would arrive here
        outcome["fast"] = "finished"

    threads = [threading.Thread(target=slow), threading.Thread(target=fast)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert outcome == {"slow": "stopped", "fast": "finished"}
