"""The verdict of a run, from what was observed (paper §3.2: the plan's word must be accepted).

A run is judged on what the simulator (or any executor) *observed*, never on what the
plan promised: the arrangement of the objects at the start and at the end of every plan
step, read from where the objects are. Their letters (one letter function:
:func:`labkit.planning.letter_function`) form the observed word, which the task's DFA —
the one the plan was searched with — must accept. ``success`` also needs every step
completed, every object the plan moves ending where the plan put it (and every other
object where it was, unless a person moved it by hand: then what the task asked is
judged by the trace alone), no negative clearance of any robot link, no link deeper
than the grip tolerance in any body, and no joint limit exceeded; :meth:`Verdict.reasons`
says in words what failed.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from labkit.execution.observe import observed_word


@dataclass(frozen=True)
class Verdict:
    """``completed`` (every step done), the observed ``word`` (v0's letter first) and the
    DFA ``dfa_run`` over it, ``trace_accepted``, the ``final`` and ``planned_final``
    arrangements, ``min_clearance`` (m, ``None`` if nothing was measured) and where it was
    reached (``clearance_at``, e.g. ``"wrist to table"``), ``limits_ok``, ``error`` (the
    failed step's message, if any), ``max_penetration`` (m) and its ``penetration_tol``,
    the objects ``moved`` by the plan and those ``moved_by_hand`` (displaced)."""

    completed: bool
    word: tuple
    dfa_run: tuple
    trace_accepted: bool
    final: dict
    planned_final: dict
    min_clearance: float | None
    limits_ok: bool
    error: str | None = None
    max_penetration: float = 0.0
    penetration_tol: float = 1e-3
    moved: tuple = ()
    moved_by_hand: tuple = ()
    clearance_at: str | None = None

    @property
    def arrangement_matches(self) -> bool:
        """True iff every object ended where the plan put it."""
        return self.final == self.planned_final

    @property
    def success(self) -> bool:
        """All of: completed, trace accepted, the objects where they should be, clear, within limits."""
        return not self.reasons()

    def reasons(self) -> list:
        """Why the run is not a success, one sentence each (empty for a success)."""
        out = []
        if not self.completed:
            out.append(f"not every step completed: {self.error}" if self.error else "not every step completed")
        elif not self.trace_accepted:
            out.append(f"the observed word is not accepted by the task's DFA (run {list(self.dfa_run)})")
        for name in self.planned_final:
            if name in self.moved_by_hand and name not in self.moved:
                continue  # moved by a person, never touched by the plan
            if self.final.get(name) != self.planned_final[name]:
                out.append(f"{name} ended in {self.final.get(name)}, the plan put it in {self.planned_final[name]}")
        if self.min_clearance is not None and self.min_clearance < 0.0:
            at = f", {self.clearance_at}" if self.clearance_at else ""
            out.append(f"the robot touched an obstacle (min clearance {self.min_clearance * 1000:.1f} mm{at})")
        if self.max_penetration > self.penetration_tol:
            out.append(f"a robot link went {self.max_penetration * 1000:.1f} mm into a body "
                       f"(tolerance {self.penetration_tol * 1000:g} mm)")
        if not self.limits_ok:
            out.append("a joint position or velocity limit was exceeded")
        return out


def judge(plan, scene, observed, *, completed: bool, min_clearance=None, limits_ok: bool = True,
          error: str | None = None, max_penetration: float = 0.0, penetration_tol: float = 1e-3,
          moved_by_hand=(), clearance_at: str | None = None, replans=()) -> Verdict:
    """Judge a run of ``plan`` in ``scene`` from the ``observed`` arrangements.

    Parameters
    ----------
    observed : list of dict
        object -> location (``inter`` when held, ``None`` when in no region) at the start
        of the run, then at the end of every executed step (and, around every event, the
        state just before and just after it: :mod:`labkit.execution.observe`).
    completed : bool
        every step of the plan (of the last replan, if any) finished.
    replans : sequence of Plan
        the plans searched mid-run after events, in order: the objects where they should be
        are judged against the last one, and the objects moved by the plan are those any
        of them moves.
    min_clearance : float or None
        smallest clearance of the run (m), reached at ``clearance_at`` (text).
    max_penetration, penetration_tol : float
        the deepest a robot link went into a body (m), and how deep a grip may go.
    moved_by_hand : iterable of str
        objects a person displaced during the run.
    """
    word = observed_word(plan.task, scene, observed)
    dfa = plan.task.dfa
    final = dict(observed[-1]) if observed else plan.initial_arrangement
    plans = (plan, *replans)
    moved = tuple(dict.fromkeys(step.target for p in plans for step in p.steps if step.target))
    return Verdict(bool(completed), word, tuple(dfa.run(word)), bool(completed and dfa.accepts(word)), final,
                   plans[-1].final_arrangement, min_clearance, bool(limits_ok), error, float(max_penetration),
                   float(penetration_tol), moved, tuple(dict.fromkeys(moved_by_hand)), clearance_at)


def limit_report(arm, q, qd) -> dict:
    """Joint position and velocity limits over the commanded motion (``q``, ``qd``: steps × n).

    ``limits_ok``, ``max_speed_ratio`` (largest |q̇_i| / q̇_max,i) and
    ``joint_limit_margin_rad`` (closest approach to a finite position limit; ``None``
    for an empty run).
    """
    q, qd = np.asarray(q, float), np.asarray(qd, float)
    if not len(q):
        return {"limits_ok": True, "max_speed_ratio": 0.0, "joint_limit_margin_rad": None}
    ratio = float(np.max(np.abs(qd) / arm.qd_max))
    finite = np.isfinite(arm.q_min)
    margin = float(np.min(np.r_[(q[:, finite] - arm.q_min[finite]).ravel(),
                                (arm.q_max[finite] - q[:, finite]).ravel()]))
    return {"limits_ok": bool(ratio <= 1.0 + 1e-6 and margin >= -1e-9),
            "max_speed_ratio": ratio, "joint_limit_margin_rad": margin}
