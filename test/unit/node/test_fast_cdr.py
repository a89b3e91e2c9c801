"""The patched-template serialisers give what rclpy decodes to the same message."""

import math
import random

from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import get_typestore, Stores
from saddle_planner.model.frames import quaternion_pelvis
from saddle_planner.model.legs import (DEFAULT_JOINT_NAMES, JOINT_ANGLES, PELVIS_ANGLES,
                                       PELVIS_CENTRE, ROW_WITH_JOINTS)
from saddle_planner.model.step import (COM_X, COM_YAW, LEFT_PITCH, LEFT_X, LEFT_YAW, RIGHT_PITCH,
                                       RIGHT_X, RIGHT_YAW)
from saddle_planner.node.fast_cdr import (JointStateCdr, JointTrajectoryCdr, PoseStampedCdr,
                                          SetpointsCdr)
from saddle_planner.node.messages import pose_stamped
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

ROSBAGS = get_typestore(Stores.ROS2_JAZZY)


@pytest.mark.parametrize('frame', ['odom', 'a', 'treadmill_frame_with_a_long_name', ''])
def test_round_trip(frame):
    cdr = PoseStampedCdr(frame)
    rng = random.Random(frame)
    for _ in range(200):
        message = PoseStamped()
        message.header.frame_id = frame
        message.header.stamp.sec = rng.randrange(0, 2 ** 31)
        message.header.stamp.nanosec = rng.randrange(0, 10 ** 9)
        p, q = message.pose.position, message.pose.orientation
        p.x, p.y, p.z = (rng.uniform(-1e3, 1e3) for _ in range(3))
        q.x, q.y, q.z, q.w = (rng.uniform(-1, 1) for _ in range(4))
        data = cdr.serialize(message.header.stamp.sec, message.header.stamp.nanosec, p.x, p.y,
                             p.z, q.x, q.y, q.z, q.w)
        assert deserialize_message(data, PoseStamped) == message
        assert len(data) == len(serialize_message(message))


@pytest.mark.parametrize('names', [DEFAULT_JOINT_NAMES, ('a', 'bb', 'ccc', 'd', 'e', 'f', 'g',
                                                         'a_much_longer_joint_name')])
def test_joint_state_round_trip(names):
    cdr = JointStateCdr(names)
    rng = random.Random(len(names[-1]))
    for _ in range(200):
        message = JointState()
        message.name = list(names)
        message.header.stamp.sec = rng.randrange(0, 2 ** 31)
        message.header.stamp.nanosec = rng.randrange(0, 10 ** 9)
        message.position = [rng.uniform(-3.0, 3.0) for _ in names]
        message.velocity = [rng.uniform(-20.0, 20.0) for _ in names]
        message.effort = [math.nan] * len(names)
        data = cdr.serialize(message.header.stamp.sec, message.header.stamp.nanosec,
                             list(message.position), list(message.velocity))
        assert data == serialize_message(message)
        for decoded in (deserialize_message(data, JointState),
                        ROSBAGS.deserialize_cdr(data, 'sensor_msgs/msg/JointState')):
            assert list(decoded.name) == list(names)
            assert list(decoded.position) == list(message.position)
            assert list(decoded.velocity) == list(message.velocity)
            assert len(decoded.effort) == len(names) and all(map(math.isnan, decoded.effort))


def test_an_empty_effort_is_what_rosbags_cannot_read():
    """Why effort is full (of NaN): rclpy's own JointState with an empty effort fails there."""
    count = len(DEFAULT_JOINT_NAMES)
    message = JointState(name=list(DEFAULT_JOINT_NAMES), position=[0.1] * count,
                         velocity=[0.2] * count)
    with pytest.raises(Exception, match='size mismatch'):
        ROSBAGS.deserialize_cdr(serialize_message(message), 'sensor_msgs/msg/JointState')


@pytest.mark.parametrize('frame', ['odom', 'treadmill'])
def test_setpoints_bytes_are_the_poses_of_the_row(frame):
    rng = random.Random(frame)
    cdr = SetpointsCdr(frame)
    for _ in range(100):
        row = [rng.uniform(-2.0, 2.0) for _ in range(ROW_WITH_JOINTS)]
        stamp_ns = rng.randrange(0, 2 ** 31 * 1_000_000_000)   # Time.sec is an int32
        sec, nanosec = divmod(stamp_ns, 1_000_000_000)
        com, left, right = (deserialize_message(data, PoseStamped)
                            for data in cdr.serialize(row, sec, nanosec))
        assert com == pose_stamped(frame, stamp_ns, row, COM_X, 0.0, row[COM_YAW])
        assert left == pose_stamped(frame, stamp_ns, row, LEFT_X, row[LEFT_PITCH], row[LEFT_YAW])
        assert right == pose_stamped(frame, stamp_ns, row, RIGHT_X, row[RIGHT_PITCH],
                                     row[RIGHT_YAW])
        pelvis = deserialize_message(cdr.pelvis(row, sec, nanosec), PoseStamped)
        assert pelvis.header == com.header
        p, q = pelvis.pose.position, pelvis.pose.orientation
        assert [p.x, p.y, p.z] == row[PELVIS_CENTRE]
        assert math.isclose(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2, 1.0, rel_tol=1e-12)
        # tilt within +-2 rad may pass pi / 2: compare rotations, not angles.
        # The pelvis turns with the path's heading at the CoM (its rotation is about it).
        tilt, list_, turn = row[JOINT_ANGLES][PELVIS_ANGLES]
        expected = rotation(tilt, list_, turn + row[COM_YAW])
        assert np.abs(quaternion_matrix(q.x, q.y, q.z, q.w) - expected).max() < 1e-12
        if abs(tilt) < 1.5:
            decoded = np.array(quaternion_pelvis(q.x, q.y, q.z, q.w))
            difference = decoded - (tilt, list_, turn + row[COM_YAW])
            assert np.abs(np.angle(np.exp(1j * difference))).max() < 1e-9


def rotation(tilt, list_, yaw):
    """R_z(yaw) R_y(tilt) R_x(list), the pelvis's rotation as legs.hip_positions applies it."""
    c, s = math.cos, math.sin
    z = np.array([[c(yaw), -s(yaw), 0.0], [s(yaw), c(yaw), 0.0], [0.0, 0.0, 1.0]])
    y = np.array([[c(tilt), 0.0, s(tilt)], [0.0, 1.0, 0.0], [-s(tilt), 0.0, c(tilt)]])
    x = np.array([[1.0, 0.0, 0.0], [0.0, c(list_), -s(list_)], [0.0, s(list_), c(list_)]])
    return z @ y @ x


def quaternion_matrix(x, y, z, w):
    """Return the rotation matrix of a unit quaternion."""
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


@pytest.mark.parametrize('names', [DEFAULT_JOINT_NAMES, ('a', 'bb', 'ccc', 'd', 'e', 'f', 'g',
                                                         'h'), ('x',) * 8, ('hip', 'knee')])
@pytest.mark.parametrize('points', [1, 2, 67, 150])
def test_joint_trajectory_round_trip(names, points):
    cdr = JointTrajectoryCdr(names)
    rng = np.random.default_rng(points + len(names[0]))
    positions = rng.uniform(-3.0, 3.0, (points, len(names)))
    velocities = rng.uniform(-20.0, 20.0, (points, len(names)))
    from_start = np.cumsum(rng.integers(1, 3 * 10 ** 9, points))
    data = cdr.serialize(123, 456, from_start, positions, velocities)
    message = deserialize_message(data, JointTrajectory)
    assert (message.header.stamp.sec, message.header.stamp.nanosec) == (123, 456)
    assert list(message.joint_names) == list(names) and len(message.points) == points
    for point, p, v, t in zip(message.points, positions, velocities, from_start):
        assert list(point.positions) == p.tolist() and list(point.velocities) == v.tolist()
        assert not point.accelerations and not point.effort
        assert point.time_from_start.sec * 10 ** 9 + point.time_from_start.nanosec == t
    # rclpy sizes its buffer as if the two empty sequences of doubles were padded to 8 and
    # leaves those 8 bytes a point unwritten at the end; the content is the same.
    assert len(data) == len(serialize_message(message)) - 8 * points
