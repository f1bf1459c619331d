"""Kinematic models: serial arms from a classic DH table (the JACO, a planar arm).

``jaco(base=None, tool=None)`` is the Kinova JACO2 6-DOF; ``planar()`` a 3-link arm in
the x-z plane for the 2-D figures. Both are :class:`SerialArm` values with ``frames(q)``,
``ee_pose(q)``, ``jacobian(q, point=None, link=None)``, ``kinematics(q)`` (pose and
Jacobian in one fast pass), ``n``, ``q_min``, ``q_max``, ``qd_max``, ``base``, ``tool`` and
``points``: the arm's :class:`ControlPoint` s, points on its links that the controller
keeps clear besides the end effector. :class:`PointKinematics` gives the positions and
Jacobians of the end effector and of any control points in one pass.
Imports neither pybullet nor the planning layer.
"""
from labkit.robot.dh import ControlPoint, DHJoint, PointKinematics, SerialArm, dh_transform
from labkit.robot.jaco import jaco
from labkit.robot.planar import planar

__all__ = ["ControlPoint", "DHJoint", "PointKinematics", "SerialArm", "dh_transform", "jaco", "planar"]
