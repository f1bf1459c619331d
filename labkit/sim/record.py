"""The log of a run: per control step, what was commanded and what the simulator showed.

:class:`Recorder` collects one row per control step (and overview frames, when asked);
:meth:`Recorder.execution` hands the finished log over as an :class:`Execution` of
numpy arrays, with a :class:`StepRecord` per plan step.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np


@dataclass
class StepRecord:
    """What happened in one plan step: timing, status, the arrangement observed at its end."""

    index: int
    action: str
    ee: str
    held: str | None
    start: float
    duration: float = 0.0
    status: str = "pending"
    observed: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        """Plain data for run.json."""
        return {"index": self.index, "action": self.action, "ee": self.ee, "held": self.held,
                "start": round(self.start, 4), "duration": round(self.duration, 4),
                "status": self.status, "observed_arrangement": dict(self.observed)}


@dataclass
class Execution:
    """The log of a run, per control step: ``t`` (s, the end of the step), ``q`` at that
    time, ``qd`` (the joint velocity commanded during the step), ``ee`` (EE position, m),
    ``step_of`` (plan step index), ``clearance`` (steps, obstacles; +inf where an obstacle
    was being manipulated), ``objects`` (steps, objects, 3: positions read from PyBullet),
    ``fingers`` (steps, 3: proximal finger angles, rad); the :class:`StepRecord` of each
    plan step; rendered ``frames`` and the wall time spent rendering them
    (``render_seconds``); ``error`` if a step failed."""

    steps: list
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    ee: np.ndarray
    step_of: np.ndarray
    clearance: np.ndarray
    clearance_names: tuple
    objects: np.ndarray
    object_names: tuple
    fingers: np.ndarray
    frames: list
    render_seconds: float = 0.0
    error: str | None = None

    @property
    def sim_seconds(self) -> float:
        """Simulated time (s)."""
        return float(self.t[-1]) if len(self.t) else 0.0

    @property
    def min_clearance(self) -> float:
        """Smallest clearance of the whole run (m); +inf if nothing was measured."""
        finite = self.clearance[np.isfinite(self.clearance)]
        return float(finite.min()) if finite.size else float("inf")


class Recorder:
    """Rows of one run, appended every control step; frames rendered by ``render()``."""

    KEYS = ("t", "q", "qd", "ee", "fingers", "step", "clearance", "objects")

    def __init__(self, clearance_names: tuple, object_names: tuple, render=None):
        self.clearance_names, self.object_names = tuple(clearance_names), tuple(object_names)
        self.rows = {key: [] for key in self.KEYS}
        self._render, self.frames, self.render_seconds = render, [], 0.0

    def add(self, t: float, q, qd, ee, fingers, step: int, clearance, objects) -> None:
        """One control step's row (arrays are copied)."""
        for key, value in zip(self.KEYS, (t, q, qd, ee, fingers, step, clearance, objects)):
            self.rows[key].append(np.array(value, dtype=float) if key not in ("t", "step") else value)

    def frame(self) -> None:
        """Render one frame now (its wall time is kept apart in ``render_seconds``)."""
        t0 = time.perf_counter()
        self.frames.append(self._render())
        self.render_seconds += time.perf_counter() - t0

    def execution(self, steps: list, error: str | None) -> Execution:
        """The finished log."""
        r, n_obs, n_obj = self.rows, len(self.clearance_names), len(self.object_names)
        return Execution(steps, np.array(r["t"], dtype=float), np.array(r["q"]).reshape(-1, 6),
                         np.array(r["qd"]).reshape(-1, 6), np.array(r["ee"]).reshape(-1, 3),
                         np.array(r["step"], dtype=int), np.array(r["clearance"]).reshape(-1, n_obs),
                         self.clearance_names, np.array(r["objects"]).reshape(-1, n_obj, 3), self.object_names,
                         np.array(r["fingers"]).reshape(-1, 3), self.frames, self.render_seconds, error)
