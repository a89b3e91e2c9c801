"""Offline bag tools behind `gait bag info` and `gait bag recover`, and typed reading."""

import time

import yaml

from .reader import Bag, BagReadError
from .topics import Topic
from .writer_process import BagFiles
from ..session import message_class
from ..units import NS_PER_S

#: Messages `recover` copies per write_batch.
RECOVER_BATCH = 1000


def format_info(info):
    """Return `ros2 bag info`-like text for Bag.info()."""
    start = info['start_ns']
    started = (time.strftime('%b %d %Y %H:%M:%S', time.localtime(start / NS_PER_S))
               + f'.{start % NS_PER_S:09d}' if start is not None else '-')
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
    lines += [f'Lost:              {lost_text(span["after_ns"], span["before_ns"], start)}'
              for span in info.get('lost', [])]
    return '\n'.join(lines)


def recover(path, out):
    """
    Write a valid, indexed bag at `out` from what can be read of `path` (torn or damaged).

    Records are copied as stored (schema text, type hash, QoS): the message types need not be
    installed. Returns (written, readable, damage, lost, start_ns): the damage lines name what
    was skipped, `lost` the log-time spans it lost (Bag.lost), from the first message kept.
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
    writer = BagFiles(out, topics, custom_data=custom, mcap_metadata=extra)
    batch = []
    for topic, _, data, log_time, publish_time in bag.messages():
        batch.append((topic, data, log_time, publish_time))
        if len(batch) >= RECOVER_BATCH:
            writer.write_batch(batch)
            batch = []
    writer.write_batch(batch)
    writer.close()
    if writer.error:
        raise OSError(f'{out}: {writer.error}')
    return writer.written, bag.message_count, bag.damage, bag.lost, bag.start_ns


def lost_text(after, before, start_ns):
    """Describe one lost span of Bag.lost (log times, ns) in a line, in s from `start_ns`."""
    def when(ns):
        return f'{(ns - start_ns) / NS_PER_S:.3f} s (log time {ns} ns)'
    first = 'the start of its file' if after is None else when(after)
    last = 'the end of its file' if before is None else when(before)
    return f'messages logged after {first} and before {last}'


def typed_topics(bag, specs):
    """
    Map each bag topic named as one of `specs` (session TopicSpecs, by last name) to (spec, class).

    A topic of that name recorded with another type is refused here, before any bytes are
    deserialised as the wrong type (which rmw answers with an exception, not a clear error).
    """
    by_name = {spec.last_name: spec for spec in specs}
    found = {}
    for topic, info in bag.topics.items():
        spec = by_name.get(topic.rsplit('/', 1)[-1])
        if spec is None:
            continue
        if info.type != spec.type_name:
            raise BagReadError(f'{bag.path}: topic {topic} has type {info.type or "(none)"!r}; '
                               f'expected {spec.type_name}')
        found[topic] = (spec, message_class(spec.type_name))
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
