"""
Read rosbag2 MCAP bags, trusting nothing that MCAP's own checksums do not confirm.

A bag is a directory (with or without metadata.yaml), a bare `.mcap`, a split bag, or a torn file
(no footer after a crash). Every file is read by one record walker: it checks the chunk CRCs, the
data-section CRC and the summary CRC, skips any chunk that fails (bytes flipped inside a chunk can
still decompress into garbage), steps over damaged framing to the next chunk whose CRC holds, and
reports each thing it skipped in `Bag.damage`. Nothing here needs the message types installed.
"""

import dataclasses
import heapq
import io
import itertools
import mmap
import os
import re
import struct
import zlib

from mcap.data_stream import ReadDataStream
from mcap.records import Channel, Chunk, DataEnd, Footer, Message, Metadata, Schema
from mcap.stream_reader import breakup_chunk
import yaml

MAGIC = b'\x89MCAP0\r\n'
#: MCAP opcodes (https://mcap.dev/spec): the records this reader parses, and the known rest.
SCHEMA, CHANNEL, MESSAGE, CHUNK, DATA_END, METADATA, FOOTER = 3, 4, 5, 6, 15, 12, 2
KNOWN_OPCODES = frozenset(range(1, 16))
_PARSERS = {SCHEMA: Schema, CHANNEL: Channel, CHUNK: Chunk, DATA_END: DataEnd,
            METADATA: Metadata, FOOTER: Footer}
_FOOTER_SIZE = 1 + 8 + 8 + 8 + 4          # opcode, length, summary_start, offsets, crc
_U64 = struct.Struct('<Q')


class BagReadError(ValueError):
    """A path is not a bag this reader can read; the message says why."""


def refuse_damaged(bag, use):
    """Raise BagReadError if the bag failed any check: `use` (replay, replan...) needs it whole."""
    if bag.damage:
        more = f' (and {len(bag.damage) - 1} more)' if len(bag.damage) > 1 else ''
        raise BagReadError(f'{bag.path} is damaged: {bag.damage[0]}{more}; {use} will not '
                           f'use it: `gait bag recover` copies every intact part into a new bag')


@dataclasses.dataclass
class TopicInfo:
    """A topic in a bag."""

    name: str
    type: str  # noqa: A003 (the field rosbag2 calls type)
    count: int = 0
    qos: str = ''
    schema: bytes = b''
    type_hash: str = ''


@dataclasses.dataclass
class BagFile:
    """One MCAP file of a bag: whether it ends with its index, and what in it is damaged."""

    path: str
    intact: bool = False
    damage: list = dataclasses.field(default_factory=list)


def _file_index(name):
    match = re.search(r'_(\d+)\.mcap$', name)
    return int(match.group(1)) if match else 0


def _listed_files(directory):
    """Return the files metadata.yaml names, or [] if it is missing or unreadable in any way."""
    metadata = os.path.join(directory, 'metadata.yaml')
    try:
        with open(metadata, encoding='utf-8') as stream:
            info = yaml.safe_load(stream)['rosbag2_bagfile_information']
        names = [os.path.join(directory, str(name)) for name in info['relative_file_paths']]
    except (OSError, KeyError, TypeError, ValueError, yaml.YAMLError):
        return []
    return [name for name in names if os.path.isfile(name)]


def bag_files(path):
    """Return the MCAP files of a bag, in order; raise BagReadError with the reason."""
    if not os.path.exists(path):
        raise BagReadError(f'{path}: no such file or directory')
    if os.path.isfile(path):
        files = [path]
    else:
        try:
            files = _listed_files(path) or sorted(
                (os.path.join(path, name) for name in os.listdir(path)
                 if name.endswith('.mcap')), key=lambda name: (_file_index(name), name))
        except OSError as error:
            raise BagReadError(f'{path}: cannot list the bag: {error.strerror}') from None
        if not files:
            raise BagReadError(f'{path}: an empty bag (no .mcap file in the directory)')
    for name in files:
        try:
            with open(name, 'rb') as stream:
                head = stream.read(8)
        except OSError as error:
            raise BagReadError(f'{name}: cannot read: {error.strerror}') from None
        if head != MAGIC:
            raise BagReadError(f'{name}: not an MCAP file (it starts with {head[:8]!r})')
    return files


def _parse(opcode, body):
    """Parse one record body (a bytes-like) with mcap's record classes."""
    stream = ReadDataStream(io.BytesIO(body))
    if opcode == MESSAGE:
        return Message.read(stream, len(body))
    return _PARSERS[opcode].read(stream)


class _FileWalker:
    """Walk the records of one file; see the module docstring. Damage goes to `bag_file`."""

    def __init__(self, bag_file):
        self.bag_file = bag_file

    def note(self, text):
        if text not in self.bag_file.damage:
            self.bag_file.damage.append(text)

    def summary(self, data):
        """Schemas and channels of the summary section, if its CRC holds ({} otherwise)."""
        size = len(data)
        found = {}
        at = size - 8 - _FOOTER_SIZE
        if size < len(MAGIC) * 2 + _FOOTER_SIZE:
            return found
        if data[size - 8:] != MAGIC:
            if data[at] == FOOTER:
                self.note('the closing magic after the footer is damaged')
            return found
        if data[at] != FOOTER:
            return found
        try:
            footer = _parse(FOOTER, data[at + 9:at + _FOOTER_SIZE])
        except Exception:
            return found
        self.bag_file.intact = True
        if not footer.summary_start:
            return found
        if not footer.summary_start < at:
            self.note(f'footer points outside the file (summary at {footer.summary_start})')
            return found
        if footer.summary_crc and zlib.crc32(
                data[footer.summary_start:size - 8 - 4]) != footer.summary_crc:
            self.note('summary section CRC mismatch: its index is not trusted')
            return found
        pos = footer.summary_start
        while pos + 9 <= at:
            opcode, length = data[pos], _U64.unpack_from(data, pos + 1)[0]
            end = pos + 9 + length
            if end > at:
                break
            if opcode in (SCHEMA, CHANNEL):
                try:
                    record = _parse(opcode, data[pos + 9:end])
                    found[(opcode, record.id)] = record
                except Exception:
                    pass
            pos = end
        return found

    def records(self):
        """
        Yield ('chunk', start_time, [records]) and ('record', record) in file order.

        A chunk's records are yielded only when its CRC holds; damaged framing is stepped over.
        """
        path = self.bag_file.path
        try:
            with open(path, 'rb') as stream:
                if os.fstat(stream.fileno()).st_size == 0:
                    self.note('empty file')
                    return
                data = mmap.mmap(stream.fileno(), 0, access=mmap.ACCESS_READ)
        except (OSError, ValueError) as error:
            self.note(f'cannot read: {error}')
            return
        try:
            yield from self._walk(data)
        finally:
            data.close()

    def _walk(self, data):
        size = len(data)
        fallback = self.summary(data)
        for (opcode, _), record in sorted(fallback.items(), key=lambda item: item[0]):
            yield 'record', record
        pos = len(MAGIC)
        while pos < size:
            if size - pos < 9:
                return                      # torn inside a record header: not damage
            opcode, length = data[pos], _U64.unpack_from(data, pos + 1)[0]
            end = pos + 9 + length
            if opcode not in KNOWN_OPCODES or end > size:
                what = (f'unknown record type {opcode}' if opcode not in KNOWN_OPCODES
                        else f'a record of {length} bytes runs past the end of the file')
                pos = self._resync(data, pos, what)
                continue
            if opcode == CHUNK:
                try:
                    chunk = _parse(CHUNK, data[pos + 9:end])
                except Exception as error:
                    pos = self._resync(data, pos, f'unreadable chunk header ({error})')
                    continue
                records = self._chunk_records(chunk, pos)
                if records is not None:
                    yield 'chunk', chunk.message_start_time, records
            elif opcode in (SCHEMA, CHANNEL, MESSAGE, METADATA, DATA_END, FOOTER):
                try:
                    record = _parse(opcode, data[pos + 9:end])
                except Exception as error:
                    pos = self._resync(data, pos, f'unreadable record ({error})')
                    continue
                if opcode == DATA_END:
                    if record.data_section_crc and zlib.crc32(data[:pos]) != \
                            record.data_section_crc:
                        self.note('data section CRC mismatch (some bytes outside chunks, or '
                                  'in chunks skipped above, are damaged)')
                    return          # the summary was read above
                if opcode == FOOTER:
                    self.bag_file.intact = True
                    if data[end:end + len(MAGIC)] != MAGIC:
                        self.note('the closing magic after the footer is damaged')
                    return
                yield 'record', record
            pos = end

    def _chunk_records(self, chunk, pos):
        """Return the records of a chunk whose CRC holds, else None (and note the damage)."""
        span = f'chunk at byte {pos} (log times {chunk.message_start_time}-' \
               f'{chunk.message_end_time} ns)'
        if chunk.uncompressed_size > 1 << 32:
            self.note(f'{span}: implausible size {chunk.uncompressed_size}; skipped')
            return None
        try:
            return breakup_chunk(chunk, validate_crc=True)
        except Exception as error:
            self.note(f'{span}: {type(error).__name__}: {error}; skipped')
            return None

    def _resync(self, data, pos, what):
        """Note damage at `pos`; return the offset of the next chunk whose CRC holds."""
        size = len(data)
        candidate = pos + 1
        while True:
            candidate = data.find(bytes((CHUNK,)), candidate)
            if candidate < 0 or size - candidate < 9:
                if not what.endswith('runs past the end of the file'):
                    self.note(f'byte {pos}: {what}; nothing readable after it')
                return size                 # else: where a crash tore the file, not damage
            length = _U64.unpack_from(data, candidate + 1)[0]
            end = candidate + 9 + length
            if 40 <= length and end <= size:
                try:
                    chunk = _parse(CHUNK, data[candidate + 9:end])
                    if chunk.uncompressed_crc and chunk.uncompressed_size <= 1 << 32:
                        breakup_chunk(chunk, validate_crc=True)
                        self.note(f'byte {pos}: {what}; skipped {candidate - pos} bytes to the '
                                  f'next intact chunk')
                        return candidate
                except Exception:
                    pass
            candidate += 1


class Bag:
    """A bag opened for reading: its files, topics, damage and messages."""

    def __init__(self, path):
        self.path = path
        self.files = [BagFile(name) for name in bag_files(path)]
        self.topics = {}
        self.metadata = {}
        self.start_ns = self.end_ns = None
        self.message_count = 0
        self._scan()
        self._qos_from_metadata_yaml()

    @property
    def torn(self):
        """Whether any file lacks its index (written by a process that died)."""
        return not all(f.intact for f in self.files)

    @property
    def damage(self):
        """
        Return what failed MCAP's checks or could not be parsed, one line each, by file.

        A tear (a file that simply stops, as after a crash) is not damage: see `torn`.
        """
        return [f'{os.path.basename(f.path)}: {text}' for f in self.files for text in f.damage]

    @property
    def duration_s(self):
        """Log time from the first to the last message (s)."""
        return 0.0 if self.start_ns is None else (self.end_ns - self.start_ns) * 1e-9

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
        except (OSError, KeyError, TypeError, ValueError, AttributeError, yaml.YAMLError):
            return

    def _batches(self, bag_file, learn):
        """
        Yield (horizon, [(channel, schema, message)]) per chunk or bare message, in file order.

        `horizon` is the earliest log time the batch may hold (None for a batch of no messages).
        With `learn`, topics and metadata are recorded on the bag as they are met.
        """
        schemas, channels = {}, {}
        for item in _FileWalker(bag_file).records():
            if item[0] == 'chunk':
                horizon, records = item[1], item[2]
            else:
                records = (item[1],)
                horizon = item[1].log_time if isinstance(item[1], Message) else None
            batch = []
            for record in records:
                if isinstance(record, Message):
                    channel = channels.get(record.channel_id)
                    if channel is None:
                        text = f'messages on unknown channel {record.channel_id} skipped'
                        if text not in bag_file.damage:
                            bag_file.damage.append(text)
                        continue
                    batch.append((channel, schemas.get(channel.schema_id), record))
                elif isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                    if learn:
                        self._topic(record, schemas.get(record.schema_id))
                elif isinstance(record, Metadata) and learn:
                    self.metadata[record.name] = dict(record.metadata)
            yield horizon, batch

    def _scan(self):
        for bag_file in self.files:
            for _, batch in self._batches(bag_file, learn=True):
                for channel, _, message in batch:
                    self.topics[channel.topic].count += 1
                    self.message_count += 1
                    time = message.log_time
                    self.start_ns = time if self.start_ns is None else min(self.start_ns, time)
                    self.end_ns = time if self.end_ns is None else max(self.end_ns, time)

    def _topic(self, channel, schema):
        known = self.topics.get(channel.topic)
        if known is None or (not known.type and schema is not None):
            self.topics[channel.topic] = TopicInfo(
                channel.topic, schema.name if schema else '', known.count if known else 0,
                channel.metadata.get('offered_qos_profiles', ''),
                schema.data if schema else b'', channel.metadata.get('topic_type_hash', ''))

    def messages(self, topics=None):
        """
        Yield (topic, type, data, log_time_ns, publish_time_ns) in log-time order.

        Order is exact across chunks whose start times do not go back (as rosbag2 and this
        package write them); memory is bounded by a few chunks.
        """
        wanted = set(topics) if topics is not None else None
        sequence = itertools.count()
        for bag_file in self.files:
            heap = []
            # A fresh BagFile: the scan has already noted this file's damage.
            for horizon, batch in self._batches(BagFile(bag_file.path), learn=False):
                if horizon is not None:
                    while heap and heap[0][0] <= horizon:
                        yield heapq.heappop(heap)[2]
                for channel, schema, record in batch:
                    if wanted is None or channel.topic in wanted:
                        heapq.heappush(heap, (record.log_time, next(sequence), (
                            channel.topic, schema.name if schema else '', record.data,
                            record.log_time, record.publish_time)))
            while heap:
                yield heapq.heappop(heap)[2]

    def info(self):
        """Return a summary like `ros2 bag info`, as a mapping."""
        return {
            'path': self.path,
            'files': [f.path for f in self.files],
            'storage': 'mcap',
            'torn': self.torn,
            'damage': self.damage,
            'duration_s': self.duration_s,
            'start_ns': self.start_ns,
            'message_count': self.message_count,
            'topics': [{'name': t.name, 'type': t.type, 'count': t.count}
                       for t in sorted(self.topics.values(), key=lambda t: t.name)],
        }
