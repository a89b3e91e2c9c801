"""
Foot orientation as the setpoints carry it (REP 103: x forward, y left, z up).

A foot's pitch is a rotation about +y (positive: toes down). As a quaternion that is
(x, y, z, w) = (0, sin(pitch / 2), 0, cos(pitch / 2)); these two functions are the only place
that conversion is written.
"""

import math


def pitch_quaternion(pitch):
    """Return (y, w) of the quaternion of a rotation by `pitch` (rad) about +y."""
    half = 0.5 * pitch
    return math.sin(half), math.cos(half)


def quaternion_pitch(y, w):
    """Return the pitch (rad) of a quaternion that rotates about y only."""
    return 2.0 * math.atan2(y, w)
