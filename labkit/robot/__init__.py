"""Kinematic models: serial arms from a classic DH table (the JACO, a planar arm).

Imports neither pybullet nor the planning layer.
"""
from labkit.robot.dh import DHJoint, SerialArm
from labkit.robot.jaco import jaco

__all__ = ["DHJoint", "SerialArm", "jaco"]
