"""Where a serial arm can put its end effector with the gripper pointing straight down.

Pick-and-place works with the gripper down (the controller's gripper-down term), so
"reachable" means: some joint configuration within the limits puts the end effector at
the point with the tool's z axis along (0, 0, -1). :func:`reach_down` finds one by damped
least squares on [position; approach axis] -- the kinematics the controller uses
(:meth:`~labkit.robot.dh.SerialArm.kinematics`) -- from a few start configurations,
keeping the joints inside their limits. Scene validation asks it for every region and
``inter``; the simulator starts the arm at the configuration it finds for ``inter``.

>>> from labkit.robot.jaco import jaco
>>> arm = jaco()
>>> q, residual = reach_down(arm, [0.0, -0.5, 0.3])
>>> residual < 1e-9, arm.within_limits(q)
(True, True)
>>> reach_down(arm, [0.0, -0.85, 0.1])[1] > 0.01     # beyond the gripper-down reach
True
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

#: A residual (m, and the axis error's norm) below this counts as reached.
REACHED = 1e-6

_DOWN = np.array([0.0, 0.0, -1.0])


def _solve(arm, target, q, iterations: int) -> tuple:
    lo, hi = arm.q_min + 1e-6, arm.q_max - 1e-6
    err, best, since = None, np.inf, 0
    for k in range(iterations):
        T, J = arm.kinematics(q)
        z = T[:3, 2]
        err = np.r_[T[:3, 3] - target, z - _DOWN]
        e2 = float(err @ err)
        if e2 < 1e-26:
            break
        if e2 < 0.98 * best:
            best, since = e2, k
        elif k - since > 30:  # stuck (against a limit, or at a local minimum): give up this start
            break
        Jz = np.cross(J[3:].T, z).T  # d z / dq_i = w_i x z
        A = np.vstack([J[:3], Jz])
        dq = A.T @ np.linalg.solve(A @ A.T + 1e-4 * np.eye(6), err)
        q = np.clip(q - dq * min(1.0, 0.2 / max(float(np.linalg.norm(dq)), 1e-300)), lo, hi)  # <= 0.2 rad a step
    return q, float(np.linalg.norm(err))


def reach_down(arm, target, seeds=None, iterations: int = 200) -> tuple:
    """A configuration putting ``arm``'s end effector at ``target`` (3,) with the gripper down.

    Damped least squares (steps of at most 0.2 rad, joints clipped to their limits) from
    each start configuration of ``seeds`` until one reaches the target (default: Kinova's
    home pose for the JACO, or the middle of the joint ranges, with the first joint turned
    by 0, 90, 180 and 270 degrees).

    Returns
    -------
    (q, residual)
        the best configuration found and its residual (m; below :data:`REACHED` when
        reached). A start that has not improved for 30 steps is given up.
    """
    target = np.asarray(target, dtype=float)
    best = (None, np.inf)
    for q0 in (_seeds(arm, target) if seeds is None else seeds):
        q, residual = _solve(arm, target, np.array(q0, dtype=float), iterations)
        if residual < best[1]:
            best = (q, residual)
        if residual < REACHED:
            break
    return best


def _seeds(arm, target) -> list:
    from labkit.robot.jaco import Q_HOME

    start = Q_HOME if arm.n == len(Q_HOME) else np.where(np.isfinite(arm.q_min), (arm.q_min + arm.q_max) / 2, 0.0)
    seeds = []
    for turn in (0.0, 0.5 * np.pi, np.pi, 1.5 * np.pi):
        q = np.array(start, dtype=float)
        q[0] += turn
        seeds.append(q)
    return seeds


@lru_cache(maxsize=4096)
def _cached(base, target) -> float:
    from labkit.robot.jaco import jaco

    return reach_down(jaco(base=np.array(base).reshape(4, 4)), np.array(target))[1]


def jaco_reaches_down(base, target) -> bool:
    """True when the JACO on ``base`` (4x4 world pose) reaches ``target`` (3,) with the gripper
    down (:func:`reach_down`; results are cached, scene files are loaded often)."""
    key = tuple(np.round(np.asarray(base, float).ravel(), 12)), tuple(np.round(np.asarray(target, float), 12))
    return _cached(*key) < REACHED
