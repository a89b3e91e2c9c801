"""The patched-template PoseStamped serialiser gives what rclpy decodes to the same message."""

import random

from geometry_msgs.msg import PoseStamped
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from saddle_planner.node.fast_cdr import PoseStampedCdr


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
        data = cdr.of(message)
        assert deserialize_message(data, PoseStamped) == message
        assert len(data) == len(serialize_message(message))
