"""A time budget for the grader's own work on one answer (decoding and comparing it).

:func:`within` runs a function in the calling thread and, once its budget is spent,
raises :class:`OverBudget` in that thread at its next Python instruction (CPython's
``PyThreadState_SetAsyncExc``), so a comparer that would enumerate 2^18 letters of a
padded formula stops at its budget. A long call into C (one numpy operation) is not
interrupted; the wire decoder bounds the sizes such calls see.

>>> within(1.0, sum, [1, 2, 3])
6
>>> import time
>>> try:
...     within(0.05, lambda: [time.sleep(0.01) for _ in range(1000)])
... except OverBudget:
...     print("stopped")
stopped
"""
from __future__ import annotations

import ctypes
import threading
import time


class OverBudget(BaseException):
    """Raised in a thread whose work took longer than its budget (a BaseException, so
    that a comparer's ``except Exception`` does not swallow it)."""


class _Watch:
    __slots__ = ("tid", "deadline", "done", "firing")

    def __init__(self, tid: int, deadline: float):
        self.tid, self.deadline, self.done, self.firing = tid, deadline, False, False


_cond = threading.Condition()
_watches: set = set()
_watchdog: threading.Thread | None = None
REPEAT_S = 0.2  # raise again this often if the code swallowed the first OverBudget


def _raise_in(tid: int, exc) -> None:
    ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(tid), ctypes.py_object(exc) if exc else None)


def _watch() -> None:
    with _cond:
        while True:
            now = time.monotonic()
            for w in [w for w in _watches if w.done]:
                _watches.discard(w)
            for w in _watches:
                if w.deadline <= now:
                    w.firing = True
                    if not w.done:
                        _raise_in(w.tid, OverBudget)
                        w.deadline = now + REPEAT_S
                    w.firing = False
            _cond.wait(max(0.0, min(w.deadline for w in _watches) - now) if _watches else None)


def within(seconds: float, fn, *args):
    """``fn(*args)``, interrupted by :class:`OverBudget` once ``seconds`` have passed."""
    global _watchdog
    w = _Watch(threading.get_ident(), time.monotonic() + seconds)
    with _cond:
        if _watchdog is None:
            _watchdog = threading.Thread(target=_watch, name="labkit-grading-budget", daemon=True)
            _watchdog.start()
        _watches.add(w)
        _cond.notify()
    try:
        return fn(*args)
    finally:
        w.done = True  # from here the watchdog no longer raises in this thread ...
        while w.firing:  # ... once it has finished raising, if it was
            time.sleep(0)
        _raise_in(w.tid, None)  # and one raised too late is withdrawn
