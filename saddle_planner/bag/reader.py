"""
Read rosbag2 MCAP bags.

A bag is a directory (with or without metadata.yaml), a bare `.mcap`, a split bag, or a torn
file (no footer after a crash: read record by record up to the tear).
"""

import dataclasses
import os
import re

from mcap.reader import make_reader
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
import yaml

MAGIC = b'\x89MCAP0\r\n'


class BagReadError(ValueError):
    """A path is not a bag this reader can read; the message says why."""


@dataclasses.dataclass
class TopicInfo:
    """A topic in a bag."""

    name: str
    type: str  # noqa: A003 (the field rosbag2 calls type)
    count: int = 0
    qos: str = ''
    schema: bytes = b''


@dataclasses.dataclass
class BagFile:
    """One MCAP file of a bag and whether its index could be read."""

    path: str
    intact: bool


def _file_index(name):
    match = re.search(r'_(\d+)\.mcap$', name)
    return int(match.group(1)) if match else 0


def bag_files(path):
    """Return the MCAP files of a bag, in order; raise BagReadError with the reason."""
    if not os.path.exists(path):
        raise BagReadError(f'{path}: no such file or directory')
    if os.path.isfile(path):
        files = [path]
    else:
        metadata = os.path.join(path, 'metadata.yaml')
        files = []
        if os.path.isfile(metadata):
            try:
                with open(metadata, encoding='utf-8') as stream:
                    info = yaml.safe_load(stream)['rosbag2_bagfile_information']
                files = [os.path.join(path, name) for name in info['relative_file_paths']]
                files = [name for name in files if os.path.isfile(name)]
            except (OSError, KeyError, TypeError, yaml.YAMLError):
                files = []
        if not files:
            files = sorted((os.path.join(path, name) for name in os.listdir(path)
                            if name.endswith('.mcap')),
                           key=lambda name: (_file_index(name), name))
        if not files:
            raise BagReadError(f'{path}: an empty bag (no .mcap file in the directory)')
    for name in files:
        with open(name, 'rb') as stream:
            head = stream.read(8)
        if head != MAGIC:
            raise BagReadError(f'{name}: not an MCAP file (it starts with {head[:8]!r})')
    return files


def _intact(path):
    try:
        with open(path, 'rb') as stream:
            return make_reader(stream).get_summary() is not None
    except Exception:
        return False


def _records(path):
    """Every complete record of a file in order, stopping quietly at a tear."""
    with open(path, 'rb') as stream:
        reader = StreamReader(stream, skip_magic=False)
        try:
            for record in reader.records:
                yield record
        except Exception:
            return


class Bag:
    """A bag opened for reading: its files, topics and messages."""

    def __init__(self, path):
        self.path = path
        self.files = [BagFile(name, _intact(name)) for name in bag_files(path)]
        self.topics = {}
        self.metadata = {}
        self.start_ns = self.end_ns = None
        self.message_count = 0
        self._scan()
        self._qos_from_metadata_yaml()

    def _qos_from_metadata_yaml(self):
        """Older rosbag2 keeps the offered QoS only in metadata.yaml: take it from there."""
        path = os.path.join(self.path, 'metadata.yaml')
        if not os.path.isfile(path) or all(t.qos for t in self.topics.values()):
            return
        try:
            with open(path, encoding='utf-8') as stream:
                info = yaml.safe_load(stream)['rosbag2_bagfile_information']
            for entry in info.get('topics_with_message_count', []):
                topic = entry['topic_metadata']
                known = self.topics.get(topic['name'])
                if known is not None and not known.qos:
                    qos = topic.get('offered_qos_profiles', '')
                    known.qos = qos if isinstance(qos, str) else yaml.safe_dump(qos)
        except (OSError, KeyError, TypeError, yaml.YAMLError):
            return

    @property
    def torn(self):
        """Whether any file lacks its index (written by a process that died)."""
        return not all(f.intact for f in self.files)

    @property
    def duration_s(self):
        """Log time from the first to the last message (s)."""
        return 0.0 if self.start_ns is None else (self.end_ns - self.start_ns) * 1e-9

    def _scan(self):
        for bag_file in self.files:
            if bag_file.intact:
                with open(bag_file.path, 'rb') as stream:
                    reader = make_reader(stream)
                    summary = reader.get_summary()
                    schemas = summary.schemas
                    for channel in summary.channels.values():
                        self._topic(channel, schemas.get(channel.schema_id))
                    counts = summary.statistics.channel_message_counts if summary.statistics \
                        else {}
                    for channel_id, count in counts.items():
                        self.topics[summary.channels[channel_id].topic].count += count
                        self.message_count += count
                    statistics = summary.statistics
                    if statistics and statistics.message_count:
                        self._time(statistics.message_start_time)
                        self._time(statistics.message_end_time)
                    for metadata in reader.iter_metadata():
                        self.metadata[metadata.name] = dict(metadata.metadata)
                continue
            schemas, channels = {}, {}
            for record in _records(bag_file.path):
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                    self._topic(record, schemas.get(record.schema_id))
                elif isinstance(record, Message):
                    channel = channels.get(record.channel_id)
                    if channel is not None:
                        self.topics[channel.topic].count += 1
                        self.message_count += 1
                        self._time(record.log_time)
                elif isinstance(record, Metadata):
                    self.metadata[record.name] = dict(record.metadata)

    def _topic(self, channel, schema):
        if channel.topic not in self.topics:
            self.topics[channel.topic] = TopicInfo(
                channel.topic, schema.name if schema else '', 0,
                channel.metadata.get('offered_qos_profiles', ''),
                schema.data if schema else b'')

    def _time(self, log_time):
        self.start_ns = log_time if self.start_ns is None else min(self.start_ns, log_time)
        self.end_ns = log_time if self.end_ns is None else max(self.end_ns, log_time)

    def messages(self, topics=None):
        """Yield (topic, type, data, log_time_ns, publish_time_ns) in log-time order per file."""
        for bag_file in self.files:
            if bag_file.intact:
                with open(bag_file.path, 'rb') as stream:
                    reader = make_reader(stream)
                    for schema, channel, message in reader.iter_messages(
                            topics=list(topics) if topics is not None else None,
                            log_time_order=True):
                        yield (channel.topic, schema.name if schema else '', message.data,
                               message.log_time, message.publish_time)
                continue
            schemas, channels, pending = {}, {}, []
            for record in _records(bag_file.path):
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    channel = channels.get(record.channel_id)
                    if channel is None or (topics is not None and channel.topic not in topics):
                        continue
                    schema = schemas.get(channel.schema_id)
                    pending.append((record.log_time, channel.topic,
                                    schema.name if schema else '', record.data,
                                    record.publish_time))
            pending.sort(key=lambda item: item[0])
            for log_time, topic, type_name, data, publish_time in pending:
                yield topic, type_name, data, log_time, publish_time

    def info(self):
        """Return a summary like `ros2 bag info`, as a mapping."""
        return {
            'path': self.path,
            'files': [f.path for f in self.files],
            'storage': 'mcap',
            'torn': self.torn,
            'duration_s': self.duration_s,
            'start_ns': self.start_ns,
            'message_count': self.message_count,
            'topics': [{'name': t.name, 'type': t.type, 'count': t.count}
                       for t in sorted(self.topics.values(), key=lambda t: t.name)],
        }
