"""Stage 7 without the simulator: what a plan means to the controller (paper §3.2, §3.3).

A plan says *what* (action, location, object); the controller of eq. (2) needs *where*
and *how high*. This layer is that translation, in plain Python (no PyBullet), shared by
notebook 06's kinematic loop and the simulator of :mod:`labkit.sim`:

- :mod:`~labkit.execution.params` — :class:`Params`, every number of an execution.
- :mod:`~labkit.execution.phases` — the phases of each plan step (:func:`motion_phases`).
- :mod:`~labkit.execution.goals` — controller goals from a scene and the current object
  positions: keep-out planes, the target region (its free part), a cylinder per obstacle
  (eq. 3-6), the direction a grasp closes along.
- :mod:`~labkit.execution.bodies` — the table, the walls and the seated person as primitives.
- :mod:`~labkit.execution.events` — what a person does to the scene mid-run.
- :mod:`~labkit.execution.observe` — the abstract state observed against the plan's:
  events, the DFA state of the observed word, the node a replan starts from.
- :mod:`~labkit.execution.judge` — the verdict of a run from what was observed.

Imports ``labkit.planning``, ``labkit.control`` and ``labkit.robot``; never pybullet.
"""
from labkit.execution.events import DisplaceError, Displacement, Move, parse_displace, parse_move
from labkit.execution.goals import (RegionBlocked, arrangement_positions, free_region, grip_axis, keep_out_planes,
                                    location_goal, phase_height, reach_goal)
from labkit.execution.judge import Verdict, judge, limit_report
from labkit.execution.observe import (Event, Replan, changes, dfa_state, observed_word, replan, replan_start,
                                      start_location)
from labkit.execution.params import CONTROL_PERIOD, Params
from labkit.execution.phases import Phase, PlanStepError, motion_phases

__all__ = ["CONTROL_PERIOD", "DisplaceError", "Displacement", "Event", "Move", "Params", "Phase", "PlanStepError",
           "RegionBlocked", "Replan", "Verdict", "arrangement_positions", "changes", "dfa_state", "free_region",
           "grip_axis", "judge", "keep_out_planes", "limit_report", "location_goal", "motion_phases",
           "observed_word", "parse_displace", "parse_move", "phase_height", "reach_goal", "replan", "replan_start",
           "start_location"]
