"""Stage 5-6: VFI geometry and the constrained kinematic controller (paper §2.2, §3.3).

- :mod:`~labkit.control.geometry` — Point, Line, Plane, Region (relaxed task region),
  Cylinder (semi-infinite, cut by a plane); the sign conventions.
- :mod:`~labkit.control.distances` — distances of a robot point and their Jacobians.
- :mod:`~labkit.control.vfi` — row builders returning ``(W, w)`` blocks (eq. 3-6, joints).
- :mod:`~labkit.control.qp` — eq. (2) as a :class:`QP`; DAQP (the loop), OSQP and cvxpy backends.
- :mod:`~labkit.control.controller` — :class:`Goal`, :class:`Controller`,
  :class:`StepResult`, :func:`simulate` (kinematic closed loop).
- :mod:`~labkit.control.viz` — the course figures of stages 5-6 (``FIGURES``).

The controller knows geometric primitives only: the goals of a scene's plan steps are
built from them by :mod:`labkit.execution.goals`. Imports neither pybullet nor
:mod:`labkit.planning`.
"""
from labkit.control.controller import STATUSES, Controller, Goal, StepResult, simulate
from labkit.control.geometry import Cylinder, Line, Plane, Point, Region
from labkit.control.qp import QP, InfeasibleQP, Solution, solve_eq2

__all__ = ["Controller", "Cylinder", "Goal", "InfeasibleQP", "Line", "Plane", "Point", "QP", "Region", "STATUSES",
           "Solution", "StepResult", "simulate", "solve_eq2"]
