"""
The pelvis as published: pelvis_setpoint with joint_setpoints gives back the feet (FK).

A real node walks a 60 s session with speed changes, logged; from the bag (the package's
reader) every tick's pelvis pose (centre, and the quaternion turned back into tilt, list and
rotation) and leg joints go through legs.leg_points, which must land on that tick's published
foot poses within 1 mm.
"""

import json
import math

from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from ros_harness import record_session
from saddle_planner import session as contract
from saddle_planner.bag.reader import Bag
from saddle_planner.model.frames import quaternion_pelvis, quaternion_pitch
from saddle_planner.model.legs import leg_points
from saddle_planner.settings import settings_from
from sensor_msgs.msg import JointState


#: (speed m/s, seconds): starts, speeds up and down across the range, stops; 60 s in all.
COMMANDS = [(0.8, 8.0), (1.4, 8.0), (0.6, 8.0), (1.7, 10.0), (1.0, 8.0), (0.3, 8.0),
            (0.0, 10.0)]


def stamp_of(message):
    return message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec


@pytest.fixture(scope='module')
def logged(tmp_path_factory):
    """Every tick of a logged 60 s session: {stamp: {topic last name: message}}, subject."""
    recorded = record_session(tmp_path_factory.mktemp('pelvis'), COMMANDS, '-p',
                              'rate_hz:=200.0', '-p', 'command_timeout:=0.0')
    bag = Bag(recorded['bag'])
    kinds = {spec.last_name: kind for spec, kind in (
        (contract.LEFT_FOOT_SETPOINT, PoseStamped), (contract.RIGHT_FOOT_SETPOINT, PoseStamped),
        (contract.PELVIS_SETPOINT, PoseStamped), (contract.JOINT_SETPOINTS, JointState))}
    topics = {name for name in bag.topics if name.rsplit('/', 1)[-1] in kinds}
    assert len(topics) == 4, bag.topics
    ticks = {}
    for topic, _, data, _, _ in bag.messages(topics):
        name = topic.rsplit('/', 1)[-1]
        message = deserialize_message(data, kinds[name])
        ticks.setdefault(stamp_of(message), {})[name] = message
    settings = settings_from(json.loads(bag.metadata['saddle_planner']['parameters']))
    return ticks, settings


@pytest.mark.ros
def test_fk_of_the_published_pelvis_and_joints_gives_the_published_feet(logged):
    ticks, settings = logged
    complete = [tick for tick in ticks.values() if len(tick) == 4]
    assert len(complete) == len(ticks) > 60.0 * 200.0 * 0.9     # each tick logged all four
    pelvis = [tick['pelvis_setpoint'].pose for tick in complete]
    centre = np.array([[p.position.x, p.position.y, p.position.z] for p in pelvis])
    turned = np.array([quaternion_pelvis(p.orientation.x, p.orientation.y, p.orientation.z,
                                         p.orientation.w) for p in pelvis])
    joints = np.array([tick['joint_setpoints'].position for tick in complete])
    assert joints.shape[1] == 11
    # The pelvis angles in joint_setpoints are those of the pose's quaternion.
    assert np.abs(joints[:, 8:] - turned).max() < 1e-9
    angles = np.hstack([joints[:, :8], turned])
    points = leg_points(settings.subject, centre, angles)
    for side in ('left', 'right'):
        feet = [tick[f'{side}_foot_setpoint'].pose for tick in complete]
        foot = np.array([[f.position.x, f.position.y, f.position.z] for f in feet])
        pitch = np.array([quaternion_pitch(f.orientation.y, f.orientation.w) for f in feet])
        assert np.linalg.norm(points[f'{side}_foot'] - foot, axis=1).max() < 1e-3, side
        assert np.abs(points[f'{side}_pitch'] - pitch).max() < 1e-3, side
    # A session that walks: the pelvis turned and listed, and came back to standing level.
    assert np.ptp(turned[:, 2]) > math.radians(6.0) and np.ptp(turned[:, 1]) > math.radians(2.0)
    assert np.abs(turned[-20:]).max() < 1e-9


@pytest.mark.ros
def test_the_pelvis_setpoint_shares_the_ticks_of_the_other_setpoints(logged):
    ticks, _ = logged
    stamps = sorted(ticks)
    periods = np.diff(stamps) * 1e-9
    assert np.median(periods) == pytest.approx(1.0 / 200.0, rel=0.05)
