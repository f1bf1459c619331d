"""Execution parameters: every number of a run of a plan, in SI units (§3.3, §4)."""
from __future__ import annotations

from dataclasses import dataclass

CONTROL_PERIOD = 0.01
"""Controller period (s): Kinova's velocity interface runs at 100 Hz."""


@dataclass(frozen=True)
class Params:
    """Execution parameters (SI units).

    ``eta``/``lam``: gain and damping of eq. (2); ``d_safe``: VFI margin (m); ``backend``:
    the QP solver of the control loop (:data:`labkit.control.qp.BACKENDS`); ``travel``:
    end-effector height above the table for travel (m); ``tol``: height tolerance of a
    goal (m), ``place_tol`` that of a place (so that a placed object falls less than
    ``release_gap`` + ``place_tol`` when it is let go); ``angle_tol``: largest tilt of the
    gripper from straight down at a goal (rad); ``timeout``: longest phase (s);
    ``stall_time``: a reach phase that makes no progress of ``stall_progress`` (m)
    towards its goal for this long (s) stops, saying what holds it back; ``release_gap``:
    height of the object's bottom above the table when it is released (m);
    ``wall_margin``: the end effector's safe distance to a wall (m: the open fingers reach
    0.063 m off its axis); ``person_margin``: to the person's front (m); ``table_margin``:
    its safe height above the table (the open fingertips reach 0.037 m past it);
    ``finger_speed``: finger joint speed (rad/s); ``grip_tolerance``: the deepest any
    finger may go into an object (m); ``w_yaw``: weight of the controller's yaw term while
    grasping; ``yaw_tol``: the hand's largest yaw error (rad) before it descends to grasp;
    ``points``: the arm's control points (:data:`labkit.robot.jaco.CONTROL_POINTS`, by name)
    the controller keeps clear of every keep-out plane and cylinder besides the end
    effector. The hand's point is left out: with the gripper pointing down, the hand body
    lies above the end effector within 4.6 cm of its axis, inside the margins the end
    effector keeps already (walls and the person 7.5 and 9 cm, each cylinder grown by the
    open fingers' 6.3 cm), and the hand's sphere on top of those margins would keep the
    hand from setting an object down beside another.

    >>> Params().travel, Params(eta=4.0).eta
    (0.2, 4.0)
    """

    eta: float = 2.0
    lam: float = 0.005
    d_safe: float = 0.01
    backend: str = "daqp"
    travel: float = 0.20
    tol: float = 0.004
    place_tol: float = 0.0003
    angle_tol: float = 0.03
    timeout: float = 25.0
    stall_time: float = 2.0
    stall_progress: float = 0.001
    release_gap: float = 0.0001
    wall_margin: float = 0.075
    person_margin: float = 0.09
    table_margin: float = 0.036
    finger_speed: float = 1.0
    grip_tolerance: float = 0.001
    w_yaw: float = 1.0
    yaw_tol: float = 0.03
    points: tuple = ("elbow", "wrist")
