"""Best-first search: Dijkstra and A* end at the first goal, at exhaustion, or at a budget."""
import itertools
import math

import pytest

from labkit.planning.search import best_first


def grid(n):
    """A 4-connected n x n grid, unit costs, start (0, 0), goal (n-1, n-1)."""
    def succ(p):
        x, y = p
        return [((x + dx, y + dy), 1) for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1))
                if 0 <= x + dx < n and 0 <= y + dy < n]
    return succ, (lambda p: p == (n - 1, n - 1))


def test_optimal_with_and_without_an_admissible_heuristic():
    succ, goal = grid(12)
    manhattan = lambda p: (11 - p[0]) + (11 - p[1])  # noqa: E731
    plain, astar = best_first((0, 0), succ, goal), best_first((0, 0), succ, goal, manhattan)
    assert plain.cost == astar.cost == 22 and astar.expanded < plain.expanded
    assert plain.stopped is None and astar.bound is None


def test_the_node_budget_stops_with_a_lower_bound():
    succ, goal = grid(30)
    r = best_first((0, 0), succ, goal, max_nodes=200)
    assert not r.found and r.stopped == "nodes" and r.generated > 200
    assert 0 < r.bound <= 58                       # the optimum is 58: the bound never exceeds it
    assert r.bound >= max(r.reached[p] for p in r.reached) - 1     # Dijkstra: the frontier's radius
    exact = best_first((0, 0), succ, goal, lambda p: (29 - p[0]) + (29 - p[1]), max_nodes=20)
    assert exact.stopped == "nodes" and exact.bound == 58          # an exact heuristic: the optimum


def test_the_deadline_stops_the_search():
    succ, goal = grid(200)
    r = best_first((0, 0), succ, goal, deadline=0.0)          # long past
    assert r.stopped == "time" and r.expanded == 256 and not r.found


def test_a_memory_error_ends_the_search_with_its_statistics():
    succ, goal = grid(50)
    calls = itertools.count()

    def greedy(p):
        if next(calls) == 300:
            raise MemoryError
        return succ(p)

    r = best_first((0, 0), greedy, goal)
    assert r.stopped == "memory" and r.expanded == 301 and r.generated > 300 and r.reached == {}
    assert math.isfinite(r.bound)


def test_budgets_do_not_change_a_result_found_within_them():
    succ, goal = grid(8)
    assert best_first((0, 0), succ, goal, max_nodes=10**6, deadline=math.inf).cost == 14


@pytest.mark.parametrize("h", [None, lambda p: 0])
def test_an_exhausted_graph_is_not_a_budget(h):
    r = best_first("a", lambda n: [("b", 1)] if n == "a" else [], lambda n: False, h)
    assert not r.found and r.stopped is None and r.generated == 2
