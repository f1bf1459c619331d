"""Shortest accepting paths: Dijkstra and A* over an implicit graph (paper §3.2, "Dijkstra").

:func:`best_first` only needs a start node, a successor function yielding
``(node, edge_cost)`` pairs and a goal test; with a heuristic it is A*. It stops at
the first goal node it takes off the queue and otherwise runs until the reachable graph
is exhausted, so it always ends on a finite graph — or at a budget: a number of
generated nodes, a wall-clock deadline, or a ``MemoryError``; the result then says which
(``stopped``) and how far it got (``expanded``, ``generated`` and ``bound``, the lowest
f = g + h left on the queue: with an admissible heuristic, no path to a goal costs less).
The heuristic need only be admissible (never above the true remaining cost): a node
whose cost improves is queued again, so an inconsistent heuristic still gives an
optimal path.

Examples
--------
>>> graph = {"a": [("b", 1), ("c", 4)], "b": [("c", 1), ("d", 5)], "c": [("d", 1)], "d": []}
>>> r = best_first("a", lambda n: graph[n], lambda n: n == "d")
>>> r.path, r.cost, r.found
(('a', 'b', 'c', 'd'), 3, True)
>>> best_first("d", lambda n: graph[n], lambda n: n == "a").found
False
>>> r = best_first("a", lambda n: graph[n], lambda n: n == "d", max_nodes=2)
>>> r.found, r.stopped, r.generated, r.bound
(False, 'nodes', 3, 1)
"""
from __future__ import annotations

import heapq
import itertools
import time
from dataclasses import dataclass, field

INF = float("inf")


@dataclass(frozen=True)
class SearchResult:
    """``path`` (tuple of nodes, ``None`` if no goal is reachable), its ``cost``, the number
    of nodes ``expanded`` (taken off the queue) and ``generated`` (distinct nodes seen);
    ``reached`` maps every generated node to its best known cost (empty after a
    ``MemoryError``). ``stopped`` names the budget that ended the search (``"nodes"``,
    ``"time"``, ``"memory"``; ``None`` when it ran to its end) and ``bound`` is then the
    lowest f = g + h on the queue."""

    path: tuple | None
    cost: float | None
    expanded: int
    generated: int
    reached: dict = field(repr=False, compare=False)
    stopped: str | None = None
    bound: float | None = None

    @property
    def found(self) -> bool:
        """True iff a goal node was reached."""
        return self.path is not None


def best_first(start, successors, is_goal, heuristic=None, max_nodes: int | None = None,
               deadline: float | None = None) -> SearchResult:
    """Dijkstra (``heuristic=None``) or A* from ``start`` to the first goal node.

    Parameters
    ----------
    start : hashable
    successors : callable
        ``node -> iterable of (node, cost >= 0)``.
    is_goal : callable
        ``node -> bool``.
    heuristic : callable, optional
        ``node -> float``, an admissible lower bound on the remaining cost.
    max_nodes : int, optional
        give up (``path=None``, ``stopped="nodes"``) after generating more nodes than this.
    deadline : float, optional
        give up (``stopped="time"``) once :func:`time.perf_counter` passes it.

    Returns
    -------
    SearchResult
    """
    h = heuristic or (lambda node: 0)
    g = {start: 0}
    parent = {start: None}
    tie = itertools.count()
    queue = [(h(start), 0, next(tie), start)]          # (f, -g, tie, node): deeper first on ties
    expanded = 0
    push, pop, clock = heapq.heappush, heapq.heappop, time.perf_counter
    stopped = None
    try:
        while queue:
            _, neg, _, node = pop(queue)
            cost = -neg
            if cost > g[node]:
                continue                                   # a stale queue entry
            expanded += 1
            if is_goal(node):
                path = [node]
                while parent[path[-1]] is not None:
                    path.append(parent[path[-1]])
                return SearchResult(tuple(reversed(path)), cost, expanded, len(g), g)
            for succ, step in successors(node):
                new = cost + step
                old = g.get(succ)
                if old is None or new < old:
                    g[succ] = new
                    parent[succ] = node
                    f = new + h(succ)
                    if f != INF:                           # h = inf: no goal beyond succ
                        push(queue, (f, -new, next(tie), succ))
            if max_nodes is not None and len(g) > max_nodes:
                stopped = "nodes"
            elif deadline is not None and not expanded & 255 and clock() > deadline:
                stopped = "time"
            if stopped:
                break
    except MemoryError:
        stopped = "memory"
        parent = None
    generated = len(g)
    bound = queue[0][0] if stopped and queue else None
    return SearchResult(None, None, expanded, generated, {} if stopped == "memory" else g, stopped, bound)
