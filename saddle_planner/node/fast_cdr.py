"""
The tick's messages as CDR bytes, without message objects or serialize_message.

With a fixed frame_id the CDR layout of a PoseStamped never changes, so a serialised template
with the stamp and the seven doubles patched in (struct.pack_into) is the message rclpy would
serialise, for about a tenth of the cost. The offsets are found, not assumed: a template is
serialised with marker values and searched for them. rclpy publishes bytes as they are, so the
same bytes are published and logged: three PoseStamped published as bytes cost 17 us a tick here
against 53 us filled into messages and published (docs/performance.md).
"""

import math
import struct

from geometry_msgs.msg import PoseStamped
import numpy as np
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from ..model.frames import pelvis_quaternion, pose_quaternion
from ..model.legs import JOINT_ANGLES, PELVIS_ANGLES, PELVIS_CENTRE
from ..model.step import (COM_X, COM_Y, COM_YAW, COM_Z, LEFT_PITCH, LEFT_X, LEFT_Y, LEFT_YAW,
                          LEFT_Z, RIGHT_PITCH, RIGHT_X, RIGHT_Y, RIGHT_YAW, RIGHT_Z)
from ..units import NS_PER_S

_STAMP = struct.Struct('<iI')
_POSE = struct.Struct('<7d')
_MARK_SEC, _MARK_NSEC = 0x1A2B3C4D, 0x5E6F7081
_MARKS = (1.0123456789e-300, 2.0123456789e-300, 3.0123456789e-300, 4.0123456789e-300,
          5.0123456789e-300, 6.0123456789e-300, 7.0123456789e-300)


class PoseStampedCdr:
    """Serialise PoseStamped values in one frame by patching a template."""

    def __init__(self, frame_id):
        message = PoseStamped()
        message.header.frame_id = frame_id
        message.header.stamp.sec, message.header.stamp.nanosec = _MARK_SEC, _MARK_NSEC
        position, orientation = message.pose.position, message.pose.orientation
        (position.x, position.y, position.z, orientation.x, orientation.y, orientation.z,
         orientation.w) = _MARKS
        template = serialize_message(message)
        self._stamp_at = template.find(_STAMP.pack(_MARK_SEC, _MARK_NSEC))
        self._pose_at = template.find(_POSE.pack(*_MARKS))
        if self._stamp_at < 0 or self._pose_at < 0:
            raise ValueError('unexpected PoseStamped CDR layout')
        self._template = template

    def serialize(self, sec, nanosec, x, y, z, qx, qy, qz, qw):
        """Return the CDR bytes of a PoseStamped with these values."""
        data = bytearray(self._template)
        _STAMP.pack_into(data, self._stamp_at, sec, nanosec)
        _POSE.pack_into(data, self._pose_at, x, y, z, qx, qy, qz, qw)
        return bytes(data)


#: Where a row with joints holds the pelvis centre and its (tilt, list, rotation).
_PELVIS_X, _PELVIS_Y, _PELVIS_Z = range(PELVIS_CENTRE.start, PELVIS_CENTRE.stop)
_TILT, _LIST, _ROTATION = range(JOINT_ANGLES.start + PELVIS_ANGLES.start,
                                JOINT_ANGLES.start + PELVIS_ANGLES.stop)


class SetpointsCdr:
    """The CoM, left and right foot (and pelvis) PoseStamped of a planner row, as CDR bytes."""

    def __init__(self, frame_id):
        self._pose = PoseStampedCdr(frame_id)

    def serialize(self, values, sec, nanosec):
        """Return (com, left, right) bytes of a planner row (a list, see step.CHANNELS)."""
        pose = self._pose.serialize
        com_yaw = values[COM_YAW]
        return (pose(sec, nanosec, values[COM_X], values[COM_Y], values[COM_Z], 0.0, 0.0,
                     math.sin(0.5 * com_yaw), math.cos(0.5 * com_yaw)),
                pose(sec, nanosec, values[LEFT_X], values[LEFT_Y], values[LEFT_Z],
                     *pose_quaternion(values[LEFT_PITCH], values[LEFT_YAW])),
                pose(sec, nanosec, values[RIGHT_X], values[RIGHT_Y], values[RIGHT_Z],
                     *pose_quaternion(values[RIGHT_PITCH], values[RIGHT_YAW])))

    def pelvis(self, values, sec, nanosec):
        """
        Return the pelvis PoseStamped bytes of a row with joints (a list, legs.ROW_WITH_JOINTS).

        Position: the pelvis centre; orientation: R_z(rotation) R_y(tilt) R_x(list), the
        rotation about the walking path's heading at the CoM (its yaw added).
        """
        return self._pose.serialize(sec, nanosec, values[_PELVIS_X], values[_PELVIS_Y],
                                    values[_PELVIS_Z],
                                    *pelvis_quaternion(values[_TILT], values[_LIST],
                                                       values[_ROTATION] + values[COM_YAW]))


class JointStateCdr:
    """
    Serialise a JointState of fixed names, 8 positions and 8 velocities, by patching a template.

    `effort` holds one NaN per joint ("no value"), as ros2_control's joint_state_broadcaster
    publishes a joint without an effort interface: with an empty effort, Fast CDR pads the
    message to 8 bytes after the empty float64 sequence and rosbags (which does not) refuses
    every message ("CDR message size mismatch"); a full sequence reads alike everywhere.

    The names never change in a session, so the layout never does: the stamp and the 16 doubles
    are packed into a serialised template (offsets found by searching marker values, as above).
    The bytes are both published (rclpy publishes serialised messages as they are) and logged.
    """

    def __init__(self, names):
        message = JointState()
        message.name = list(names)
        count = len(message.name)
        message.header.stamp.sec, message.header.stamp.nanosec = _MARK_SEC, _MARK_NSEC
        marks = [(i + 1) * 1.0123456789e-300 for i in range(2 * count)]
        message.position, message.velocity = marks[:count], marks[count:]
        message.effort = [math.nan] * count
        template = serialize_message(message)
        self._values = struct.Struct(f'<{count}d')
        self._stamp_at = template.find(_STAMP.pack(_MARK_SEC, _MARK_NSEC))
        self._position_at = template.find(self._values.pack(*marks[:count]))
        self._velocity_at = template.find(self._values.pack(*marks[count:]))
        if min(self._stamp_at, self._position_at, self._velocity_at) < 0:
            raise ValueError('unexpected JointState CDR layout')
        self._template = template

    def serialize(self, sec, nanosec, positions, velocities):
        """Return the CDR bytes with this stamp, these positions and velocities."""
        data = bytearray(self._template)
        _STAMP.pack_into(data, self._stamp_at, sec, nanosec)
        self._values.pack_into(data, self._position_at, *positions)
        self._values.pack_into(data, self._velocity_at, *velocities)
        return bytes(data)


class JointTrajectoryCdr:
    """
    Serialise a JointTrajectory of fixed names: positions, velocities and time_from_start.

    The prefix (header, names) is a serialised template with the stamp patched in. The points
    follow as one numpy record array: in CDR (offsets counted after the 4-byte encapsulation)
    each point is a count, 8-aligned doubles, a count, 8-aligned doubles, two empty sequences and
    a Duration, so once a point starts 8-aligned every point after it does too; only the first
    may start 4 past, without the padding before its positions. Empty accelerations and effort.
    """

    def __init__(self, names):
        message = JointTrajectory()
        message.joint_names = list(names)
        message.header.stamp.sec, message.header.stamp.nanosec = _MARK_SEC, _MARK_NSEC
        template = serialize_message(message)
        self._stamp_at = template.find(_STAMP.pack(_MARK_SEC, _MARK_NSEC))
        if self._stamp_at < 0 or len(template) % 4 or template[-4:] != bytes(4):
            raise ValueError('unexpected JointTrajectory CDR layout')
        self._prefix = template[:-4]              # without the points count (0)
        count = len(message.joint_names)
        doubles = ('<f8', (count,))
        aligned = [('positions_count', '<u4'), ('pad0', '<u4'), ('positions', *doubles)]
        shifted = [('positions_count', '<u4'), ('positions', *doubles)]
        rest = [('velocities_count', '<u4'), ('pad1', '<u4'), ('velocities', *doubles),
                ('accelerations_count', '<u4'), ('effort_count', '<u4'), ('sec', '<i4'),
                ('nanosec', '<u4')]
        self._point = np.dtype(aligned + rest)
        first_aligned = (len(template) - 4) % 8 == 0
        self._first = self._point if first_aligned else np.dtype(shifted + rest)
        self.count = count

    def serialize(self, sec, nanosec, from_start_ns, positions, velocities):
        """
        Return the CDR bytes of a trajectory stamped (sec, nanosec).

        from_start_ns: each point's time_from_start (ns, int array); positions and velocities:
        arrays of one row per point and one column per joint.
        """
        prefix = bytearray(self._prefix)
        _STAMP.pack_into(prefix, self._stamp_at, sec, nanosec)
        points = len(from_start_ns)
        prefix += struct.pack('<I', points)
        seconds, nanoseconds = np.divmod(np.asarray(from_start_ns, dtype=np.int64), NS_PER_S)
        blocks = []
        for dtype, rows in ((self._first, slice(0, 1)), (self._point, slice(1, points))):
            block = np.zeros(len(seconds[rows]), dtype)
            block['positions_count'] = block['velocities_count'] = self.count
            block['positions'], block['velocities'] = positions[rows], velocities[rows]
            block['sec'], block['nanosec'] = seconds[rows], nanoseconds[rows]
            blocks.append(block.tobytes())
        return bytes(prefix) + b''.join(blocks)
