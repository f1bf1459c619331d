"""Kinematic models: serial arms from a classic DH table (the JACO, a planar arm).

``jaco(base=None, tool=None)`` is the Kinova JACO2 6-DOF; ``planar()`` a 3-link arm in
the x-z plane for the 2-D figures. Both are :class:`SerialArm` values with ``frames(q)``,
``ee_pose(q)``, ``jacobian(q, point=None)``, ``kinematics(q)`` (pose and Jacobian in one
fast pass), ``n``, ``q_min``, ``q_max``, ``qd_max``, ``base`` and ``tool``.
Imports neither pybullet nor the planning layer.
"""
from labkit.robot.dh import DHJoint, SerialArm, dh_transform
from labkit.robot.jaco import jaco
from labkit.robot.planar import planar

__all__ = ["DHJoint", "SerialArm", "dh_transform", "jaco", "planar"]
