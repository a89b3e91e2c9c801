"""Offline bag tools behind `gait bag info`, `gait bag recover` and `gait replan`."""

import json
import math
import time

import yaml

from .reader import Bag, BagReadError, refuse_damaged
from .writer import BagWriter, Topic

SETPOINTS = ('com_setpoint', 'left_foot_setpoint', 'right_foot_setpoint')


def format_info(info):
    """Return `ros2 bag info`-like text for Bag.info()."""
    start = info['start_ns']
    started = (time.strftime('%b %d %Y %H:%M:%S', time.localtime(start * 1e-9))
               + f'.{start % 1_000_000_000:09d}' if start is not None else '-')
    lines = [f'Files:             {info["files"][0]}']
    lines += [f'                   {name}' for name in info['files'][1:]]
    lines += [f'Storage id:        {info["storage"]}' + ('  (torn: no index, read by scanning)'
                                                         if info['torn'] else ''),
              f'Duration:          {info["duration_s"]:.9f}s',
              f'Start:             {started}',
              f'Messages:          {info["message_count"]}',
              'Topic information: ']
    width = max((len(t['name']) for t in info['topics']), default=0)
    for topic in info['topics']:
        lines.append(f'    Topic: {topic["name"]:<{width}} | Type: {topic["type"]} | '
                     f'Count: {topic["count"]} | Serialization Format: cdr')
    lines += [f'Damaged:           {text}' for text in info.get('damage', [])]
    return '\n'.join(lines)


def recover(path, out):
    """
    Write a valid, indexed bag at `out` from what can be read of `path` (torn or damaged).

    Records are copied as stored (schema text, type hash, QoS): the message types need not be
    installed. Returns (written, readable, damage): the damage lines name what was skipped.
    """
    bag = Bag(path)
    if not bag.message_count:
        raise BagReadError(f'{path}: no complete message to recover'
                           + (f' ({"; ".join(bag.damage)})' if bag.damage else ''))
    topics = []
    for info in bag.topics.values():
        try:
            qos = yaml.safe_load(info.qos) if info.qos else None
        except yaml.YAMLError:
            qos = None
        topics.append(Topic(info.name, info.type, qos if isinstance(qos, list) else None,
                            schema=info.schema, type_hash_text=info.type_hash))
    custom = {}
    rosbag2 = bag.metadata.get('rosbag2', {}).get('serialized_metadata')
    if rosbag2:
        try:
            custom = yaml.safe_load(rosbag2)['rosbag2_bagfile_information'].get(
                'custom_data') or {}
        except (yaml.YAMLError, KeyError, TypeError, AttributeError):
            custom = {}
    extra = {name: values for name, values in bag.metadata.items() if name != 'rosbag2'}
    writer = BagWriter(out, topics, custom_data=custom, mcap_metadata=extra)
    for topic, _, data, log_time, publish_time in bag.messages():
        while writer.pending > 10_000:
            time.sleep(0.005)
        writer.write(topic, data, log_time, publish_time)
    writer.close()
    if writer.error:
        raise OSError(f'{out}: {writer.error}')
    return writer.written, bag.message_count, bag.damage


def typed_topics(bag, wanted):
    """
    Map each bag topic whose last name part is in `wanted` ({name: (key, class)}) to (key, class).

    A topic of that name recorded with another type is refused here, before any bytes are
    deserialised as the wrong type (which rmw answers with an exception, not a clear error).
    """
    found = {}
    for topic, info in bag.topics.items():
        name = topic.rsplit('/', 1)[-1]
        if name not in wanted:
            continue
        key, kind = wanted[name]
        expected = type_name_of(kind)
        if info.type != expected:
            raise BagReadError(f'{bag.path}: topic {topic} has type {info.type or "(none)"!r}; '
                               f'expected {expected}')
        found[topic] = (key, kind)
    return found


def type_name_of(kind):
    """Return `pkg/msg/Type` of an rclpy message class."""
    return f'{kind.__module__.split(".")[0]}/msg/{kind.__name__}'


def decode(data, kind, topic, log_time):
    """Deserialise one recorded message; BagReadError naming it if the bytes do not fit."""
    from rclpy.serialization import deserialize_message
    try:
        return deserialize_message(data, kind)
    except Exception as error:
        raise BagReadError(f'{topic} at log time {log_time} ns: cannot be read as '
                           f'{type_name_of(kind)}: {error}') from None


def pitch_of(orientation):
    """Return the pitch of a quaternion that rotates about y only."""
    return 2.0 * math.atan2(orientation.y, orientation.w)


def replan(path):
    """Re-run the planner on a session's recorded commands; largest deviation per setpoint."""
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import PoseStamped
    from std_msgs.msg import Float64

    from ..model import StepPlanner
    from ..model.step import COM_X, LEFT_PITCH, LEFT_X, RIGHT_PITCH, RIGHT_X
    from ..node.parameters import settings_from

    bag = Bag(path)
    refuse_damaged(bag, 'replan')
    if not bag.message_count:
        raise BagReadError(f'{path}: the bag holds no messages')
    record = bag.metadata.get('saddle_planner')
    if not record or 'parameters' not in record:
        raise BagReadError(f'{path}: not a saddle_planner session (no `saddle_planner` '
                           f'metadata with the parameters)')
    try:
        settings = settings_from(json.loads(record['parameters']))
    except (ValueError, KeyError, TypeError) as error:
        raise BagReadError(f'{path}: the recorded parameters cannot be used: {error}') from None
    planner = StepPlanner(settings.subject, settings.planner)
    topics = typed_topics(bag, {
        'activation': ('activation', Time), 'applied_command': ('applied', Float64),
        'com_setpoint': ('com_setpoint', PoseStamped),
        'left_foot_setpoint': ('left_foot_setpoint', PoseStamped),
        'right_foot_setpoint': ('right_foot_setpoint', PoseStamped)})
    if not any(key == 'activation' for key, _ in topics.values()):
        raise BagReadError(f'{path}: no activation topic: not a saddle_planner session')
    columns = {'com_setpoint': (COM_X, None), 'left_foot_setpoint': (LEFT_X, LEFT_PITCH),
               'right_foot_setpoint': (RIGHT_X, RIGHT_PITCH)}
    worst = {key: {'count': 0, 'position_m': 0.0, 'pitch_rad': 0.0}
             for key, _ in topics.values() if key in columns}
    origin = None
    for topic, _, data, log_time, _ in bag.messages(set(topics)):
        key, kind = topics[topic]
        message = decode(data, kind, topic, log_time)
        if key == 'activation':
            origin = message.sec * 1_000_000_000 + message.nanosec
        elif key == 'applied':
            planner.command(message.data,
                            None if origin is None else (log_time - origin) * 1e-9)
        elif origin is not None:
            stamp = message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec
            row, _ = planner.sample((stamp - origin) * 1e-9)
            first, pitch_column = columns[key]
            position = message.pose.position
            error = max(abs(position.x - row[first]), abs(position.y - row[first + 1]),
                        abs(position.z - row[first + 2]))
            entry = worst[key]
            entry['count'] += 1
            entry['position_m'] = max(entry['position_m'], error)
            if pitch_column is not None:
                entry['pitch_rad'] = max(entry['pitch_rad'], abs(
                    pitch_of(message.pose.orientation) - row[pitch_column]))
    if not any(entry['count'] for entry in worst.values()):
        raise BagReadError(f'{path}: no setpoints to compare')
    return worst
