"""
Every logged topic reads in every reader (issue 19, item 2).

A real session with joints on (the default) is logged by the node; every message of every topic
is decoded by rclpy, by rosbags' AnyReader and by mcap's reader with its CRCs checked, and the
three must agree value for value. rosbags refused every JointState while `effort` was empty
(Fast CDR pads after an empty float64 sequence, rosbags does not): effort now holds NaN per
joint, as ros2_control's joint_state_broadcaster publishes a joint without effort.
"""

import collections
import dataclasses
import math
import os

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import pytest
from rclpy.serialization import deserialize_message
from ros_harness import record_session
from rosbags.highlevel import AnyReader
from saddle_planner.session import message_class

pytestmark = pytest.mark.ros
#: Seconds of walking: SADDLE_READERS_SECONDS=60 runs the hour-long check's 60 s session.
SECONDS = float(os.environ.get('SADDLE_READERS_SECONDS', '6'))


def plain(value):
    """Return a reader's decoded value as plain Python: dicts, lists, numbers ('NaN')."""
    if hasattr(value, 'get_fields_and_field_types'):                  # rclpy
        return {name: plain(getattr(value, name)) for name in value.get_fields_and_field_types()}
    if dataclasses.is_dataclass(value):                                # rosbags
        return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)
                if not f.name.startswith('__') and not f.name.isupper()}     # constants
    if hasattr(value, '__slots__') and not isinstance(value, (str, bytes)):   # mcap_ros2
        return {name: plain(getattr(value, name)) for name in value.__slots__
                if not name.isupper()}          # its slots hold the constants too
    if isinstance(value, bytes):
        return value[0] if len(value) == 1 else list(value)
    if isinstance(value, str):
        return value
    if hasattr(value, 'tolist'):                                       # numpy
        return plain(value.tolist())
    if hasattr(value, '__iter__'):
        return [plain(item) for item in value]
    if isinstance(value, float):
        return 'NaN' if math.isnan(value) else value
    return int(value) if isinstance(value, bool) else value


@pytest.fixture(scope='module')
def session(tmp_path_factory):
    """Log a real session with joints on: walk, change speed, stop."""
    third = SECONDS / 3
    return record_session(tmp_path_factory.mktemp('readers'),
                          [(1.3, third), (0.8, third), (0.0, third)],
                          '-p', 'joints.enabled:=true', '-p', 'command_timeout:=0.0')


def test_three_readers_agree_on_every_message_of_every_topic(session):
    bag = session['bag']
    from_rclpy, from_mcap, from_rosbags = [], [], []
    for path in sorted(bag.glob('*.mcap')):
        with open(path, 'rb') as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()],
                                 validate_crcs=True)
            for schema, channel, message, decoded in reader.iter_decoded_messages(
                    log_time_order=True):
                key = (channel.topic, message.log_time)
                from_mcap.append((key, plain(decoded)))
                native = deserialize_message(message.data, message_class(schema.name))
                from_rclpy.append((key, plain(native)))
    with AnyReader([bag]) as reader:
        for connection, log_time, raw in reader.messages():
            from_rosbags.append(((connection.topic, log_time),
                                 plain(reader.deserialize(raw, connection.msgtype))))
    counts = collections.Counter(topic for (topic, _), _ in from_rclpy)
    assert counts[f'{session["namespace"]}/joint_setpoints'] > 100, counts
    assert counts[f'{session["namespace"]}/joint_trajectory'] > 2, counts
    assert counts[f'{session["namespace"]}/pelvis_setpoint'] == \
        counts[f'{session["namespace"]}/joint_setpoints'], counts
    for name in ('com_setpoint', 'gait_markers', 'planned_path', 'gait_phase', 'target_speed'):
        assert counts[f'{session["namespace"]}/{name}'] > 0, (name, counts)
    assert counts['/diagnostics'] > 0, counts

    def by_key(items):
        found = collections.defaultdict(list)
        for key, value in items:
            found[key].append(value)
        return found
    rclpy_values, mcap_values, rosbags_values = map(by_key, (from_rclpy, from_mcap,
                                                             from_rosbags))
    assert len(from_rclpy) == len(from_mcap) == len(from_rosbags)
    assert set(rclpy_values) == set(mcap_values) == set(rosbags_values)
    for key, values in rclpy_values.items():
        assert sorted(map(repr, values)) == sorted(map(repr, mcap_values[key])) == \
            sorted(map(repr, rosbags_values[key])), key
    joint = next(v for (topic, _), v in from_rclpy if topic.endswith('/joint_setpoints'))
    assert len(joint['effort']) == 11 and set(joint['effort']) == {'NaN'}
