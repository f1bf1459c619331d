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
    """What happened in one plan step: timing, status ("done", "failed", or "interrupted"
    by an event), the arrangement observed at its end; for a GRASP the ``grasp`` (finger
    angles at closure, contacts, deepest penetration), for a PLACE the ``place`` (release
    and settled positions); ``plan``: 0 for the first plan, k for the k-th replan's."""

    index: int
    action: str
    ee: str
    held: str | None
    start: float
    duration: float = 0.0
    status: str = "pending"
    observed: dict = field(default_factory=dict)
    grasp: dict | None = None
    place: dict | None = None
    plan: int = 0

    def to_json(self) -> dict:
        """Plain data for run.json."""
        out = {"index": self.index, "action": self.action, "ee": self.ee, "held": self.held,
               "start": round(self.start, 4), "duration": round(self.duration, 4),
               "status": self.status, "plan": self.plan, "observed_arrangement": dict(self.observed)}
        if self.grasp is not None:
            out["grasp"] = self.grasp
        if self.place is not None:
            out["place"] = self.place
        return out


@dataclass
class Execution:
    """The log of a run, per control step: ``t`` (s, the end of the step), ``q`` at that
    time, ``qd`` (the joint velocity commanded during the step), ``ee`` (EE position, m),
    ``step_of`` (plan step index), ``fingers`` (steps, 3: proximal finger angles, rad);
    ``objects`` (steps, objects, 3) and ``object_quats`` (steps, objects, 4: x, y, z, w)
    the object poses read from PyBullet; from the clearance monitor
    (:class:`~labkit.sim.clearance.ClearanceMonitor`): ``clearance`` (steps, bodies) the
    smallest clearance of the robot (and the held object) to each body, ``link_clearance``
    (steps, link groups) that of each link group to any body (both exact below the
    monitor's ``CUTOFF``, lower bounds above it; +inf where nothing was measured),
    ``penetration`` (steps,) the deepest any robot link went into any body and ``grip``
    (steps,) the distance of the hand to the object it grips (+inf when none); the exact
    run minima ``min_by_link`` and ``min_by_body`` (name -> m); the :class:`StepRecord`
    of each plan step; rendered ``frames`` and their wall time (``render_seconds``);
    ``error`` if a step failed; ``closeups``, ``(plan step, object, image)`` of each grasp
    when the run rendered them."""

    steps: list
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    ee: np.ndarray
    step_of: np.ndarray
    clearance: np.ndarray
    clearance_names: tuple
    link_clearance: np.ndarray
    link_names: tuple
    penetration: np.ndarray
    grip: np.ndarray
    objects: np.ndarray
    object_quats: np.ndarray
    object_names: tuple
    fingers: np.ndarray
    min_by_link: dict
    min_by_body: dict
    frames: list
    render_seconds: float = 0.0
    error: str | None = None
    closeups: list = field(default_factory=list)

    @property
    def sim_seconds(self) -> float:
        """Simulated time (s)."""
        return float(self.t[-1]) if len(self.t) else 0.0

    @property
    def min_clearance(self) -> float:
        """Smallest clearance of the whole run (m), grip pairs left out; +inf if nothing was measured."""
        return float(min(self.min_by_link.values(), default=np.inf))

    @property
    def max_penetration(self) -> float:
        """Deepest any robot link went into any body over the run (m), grip pairs included."""
        return float(self.penetration.max()) if len(self.penetration) else 0.0


class Recorder:
    """Rows of one run, written every control step into preallocated arrays (grown by doubling);
    frames rendered by ``render()``."""

    #: The per-step columns and their widths (``objects``, ``object_quats``: per object).
    KEYS = ("t", "q", "qd", "ee", "fingers", "step", "clearance", "link_clearance", "penetration", "grip",
            "objects", "object_quats")

    def __init__(self, clearance_names: tuple, link_names: tuple, object_names: tuple, render=None,
                 capacity: int = 4096):
        self.clearance_names, self.link_names = tuple(clearance_names), tuple(link_names)
        self.object_names = tuple(object_names)
        k = len(self.object_names)
        widths = (1, 6, 6, 3, 3, 1, len(self.clearance_names), len(self.link_names), 1, 1, 3 * k, 4 * k)
        edges = np.cumsum((0,) + widths).tolist()
        self._columns = {key: (a, b) for key, a, b in zip(self.KEYS, edges, edges[1:])}
        self._slices = [slice(*self._columns[key]) for key in ("q", "qd", "fingers")]
        self._at = [self._columns[key][0] for key in ("step", "objects")]
        self._data, self.n = np.empty((capacity, edges[-1])), 0
        self._pose_columns = np.r_[[c + 7 * i for i in range(k) for c in range(3)],
                                   [c + 7 * i for i in range(k) for c in range(3, 7)]].astype(int)
        self._render, self.frames, self.render_seconds = render, [], 0.0
        self.closeups = []

    def add(self, t: float, q, qd, fingers, step: int, poses) -> None:
        """One control step's row, its end effector and clearances to come (:meth:`measured`):
        ``poses`` (objects, 7) positions and quaternions (values are copied)."""
        if self.n == len(self._data):
            self._data = np.concatenate([self._data, np.empty_like(self._data)])
        row, (step_at, objects_at) = self._data[self.n], self._at
        row[0], row[step_at] = t, step
        for columns, value in zip(self._slices, (q, qd, fingers)):
            row[columns] = value
        row[objects_at:] = np.asarray(poses, dtype=float).reshape(-1)[self._pose_columns]
        self.n += 1

    def measured(self, start: int, measures, ee) -> None:
        """The clearances and end-effector positions ``ee`` (rows, 3) of the ``len(measures)`` rows
        from row ``start``, from the :class:`~labkit.sim.clearance.Measures` of those steps."""
        rows = self._data[start:start + len(measures)]
        for key, values in (("clearance", measures.by_body), ("link_clearance", measures.by_group),
                            ("penetration", measures.penetration), ("grip", measures.grip), ("ee", ee)):
            a, b = self._columns[key]
            rows[:, a:b] = np.reshape(values, (len(rows), b - a))

    def column(self, key: str) -> np.ndarray:
        """The rows so far of one of :data:`KEYS` (steps, width), a view."""
        a, b = self._columns[key]
        return self._data[:self.n, a:b]

    def deepest(self, step: int) -> float:
        """The deepest penetration (m) logged during plan step ``step``."""
        pen, of = self.column("penetration")[:, 0], self.column("step")[:, 0]
        return float(pen[of == step].max(initial=0.0))

    def frame(self, banner: str | None = None) -> None:
        """Render one frame now, with ``banner`` written across its top if given (its wall time
        is kept apart in ``render_seconds``)."""
        t0 = time.perf_counter()
        image = self._render()
        if banner:
            from labkit.sim.camera import label

            image = label(image, [(banner, (image.shape[1] / 2, 9))])
        self.frames.append(image)
        self.render_seconds += time.perf_counter() - t0

    def execution(self, steps: list, error: str | None, minima=None) -> Execution:
        """The finished log; ``minima`` is the monitor's ``(by_group, by_body)``."""
        k = len(self.object_names)

        def rows(key, *shape):
            return self.column(key).reshape(-1, *shape).copy()

        by_group, by_body = minima if minima is not None else ((np.inf,) * len(self.link_names),
                                                                (np.inf,) * len(self.clearance_names))
        return Execution(steps, rows("t"), rows("q", 6), rows("qd", 6), rows("ee", 3),
                         rows("step").astype(int), rows("clearance", len(self.clearance_names)),
                         self.clearance_names, rows("link_clearance", len(self.link_names)), self.link_names,
                         rows("penetration"), rows("grip"),
                         rows("objects", k, 3), rows("object_quats", k, 4), self.object_names, rows("fingers", 3),
                         dict(zip(self.link_names, map(float, by_group))),
                         dict(zip(self.clearance_names, map(float, by_body))),
                         self.frames, self.render_seconds, error, self.closeups)
