"""
Foot orientation as the setpoints carry it (REP 103: x forward, y left, z up).

A foot's pitch is a rotation about +y (positive: toes down). As a quaternion that is
(x, y, z, w) = (0, sin(pitch / 2), 0, cos(pitch / 2)); these two functions are the only place
that conversion is written. The pelvis turns R_z(rotation) R_y(tilt) R_x(list) (legs.py):
pelvis_quaternion and quaternion_pelvis convert that one. A setpoint's pose turns with the
walking path's heading too (yaw, about +z): R_z(yaw) R_y(pitch), pose_quaternion and
quaternion_pose.
"""

import math


def pitch_quaternion(pitch):
    """Return (y, w) of the quaternion of a rotation by `pitch` (rad) about +y."""
    half = 0.5 * pitch
    return math.sin(half), math.cos(half)


def quaternion_pitch(y, w):
    """Return the pitch (rad) of a quaternion that rotates about y only."""
    return 2.0 * math.atan2(y, w)


def pelvis_quaternion(tilt, list_, rotation):
    """Return (x, y, z, w) of R_z(rotation) R_y(tilt) R_x(list_) (rad; the pelvis, legs.py)."""
    cz, sz = math.cos(0.5 * rotation), math.sin(0.5 * rotation)
    cy, sy = math.cos(0.5 * tilt), math.sin(0.5 * tilt)
    cx, sx = math.cos(0.5 * list_), math.sin(0.5 * list_)
    return (cz * cy * sx - sz * sy * cx, cz * sy * cx + sz * cy * sx,
            sz * cy * cx - cz * sy * sx, cz * cy * cx + sz * sy * sx)


def pose_quaternion(pitch, yaw):
    """Return (x, y, z, w) of R_z(yaw) R_y(pitch) (rad): a foot's or the CoM's orientation."""
    return pelvis_quaternion(pitch, 0.0, yaw)


def quaternion_pose(x, y, z, w):
    """Return (pitch, yaw) (rad) of a unit quaternion of R_z(yaw) R_y(pitch)."""
    pitch, _, yaw = quaternion_pelvis(x, y, z, w)
    return pitch, yaw


def quaternion_pelvis(x, y, z, w):
    """Return (tilt, list, rotation) (rad) of a unit quaternion: pelvis_quaternion's inverse."""
    tilt = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    return (tilt, math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)),
            math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))
