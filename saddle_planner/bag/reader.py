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
from typing import NamedTuple
import zlib

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, DataEnd, Footer, Message, Metadata, Schema
from mcap.stream_reader import breakup_chunk
from mcap.writer import MCAP0_MAGIC as MAGIC
import yaml

from ..model.errors import InputError
from ..units import NS_PER_S

#: The record types of MCAP (https://mcap.dev/spec); the ones this reader parses, by class.
KNOWN_OPCODES = frozenset(Opcode)
_PARSERS = {Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel, Opcode.CHUNK: Chunk,
            Opcode.DATA_END: DataEnd, Opcode.METADATA: Metadata, Opcode.FOOTER: Footer}
_U16, _U32, _U64 = struct.Struct('<H'), struct.Struct('<I'), struct.Struct('<Q')
#: Every record starts with its opcode (1 byte) and the length of the rest (8 bytes).
_RECORD_HEAD = 1 + _U64.size
#: A footer record: its head, then summary start, summary offset start and summary CRC.
_FOOTER_SIZE = _RECORD_HEAD + 2 * _U64.size + _U32.size
#: The shortest message record body: channel id, sequence, log time and publish time.
_MESSAGE_MIN = _U16.size + _U32.size + 2 * _U64.size
#: A message index body: channel id and the byte length of its entries, then the entries
#: (log time and offset each).
_INDEX_HEAD, _INDEX_ENTRY = _U16.size + _U32.size, 2 * _U64.size
#: The shortest header or attachment body this reader believes (bytes).
_SHORTEST_BODY = 8


class BagReadError(InputError):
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
    #: (after, before) log times (ns; None: the file's start / end) of each span lost.
    lost: list = dataclasses.field(default_factory=list)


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
                head = stream.read(len(MAGIC))
        except OSError as error:
            raise BagReadError(f'{name}: cannot read: {error.strerror}') from None
        if head != MAGIC:
            raise BagReadError(f'{name}: not an MCAP file (it starts with {head!r})')
    return files


def _record_at(data, pos):
    """Return the opcode, body length and end offset of the record framed at `pos`."""
    length = _U64.unpack_from(data, pos + 1)[0]
    return data[pos], length, pos + _RECORD_HEAD + length


def _parse(opcode, body):
    """Parse one record body (a bytes-like) with mcap's record classes."""
    stream = ReadDataStream(io.BytesIO(body))
    if opcode == Opcode.MESSAGE:
        return Message.read(stream, len(body))
    return _PARSERS[opcode].read(stream)


def _parse_exact(opcode, body):
    """Parse a record that must fill its body exactly (framing is trusted only then)."""
    stream = ReadDataStream(io.BytesIO(body))
    if opcode == Opcode.MESSAGE:
        if len(body) < _MESSAGE_MIN:
            raise ValueError('message record too short')
        return Message.read(stream, len(body))
    record = _PARSERS[opcode].read(stream)
    if stream.count != len(body):
        raise ValueError(f'{len(body) - stream.count} bytes left over')
    return record


#: A chunk record's fixed head after opcode and length: start, end, size, crc, compression.
_CHUNK_HEAD = struct.Struct('<QQQII')
#: The compressions a chunk may name, by the length of the name (all lengths differ).
_COMPRESSIONS = {len(name): name for name in (b'', b'zstd', b'lz4')}
#: Records of the data section that carry no CRC: trusted when they parse exactly.
_DATA_RECORDS = frozenset((Opcode.HEADER, Opcode.SCHEMA, Opcode.CHANNEL, Opcode.MESSAGE,
                           Opcode.MESSAGE_INDEX, Opcode.ATTACHMENT, Opcode.METADATA))
#: Records the walk steps through in the data section: those, and its end or the footer.
_DATA_SECTION = _DATA_RECORDS | {Opcode.DATA_END, Opcode.FOOTER}
#: Records of the summary section (after DataEnd), up to the footer.
_SUMMARY_RECORDS = frozenset((Opcode.SCHEMA, Opcode.CHANNEL, Opcode.CHUNK_INDEX,
                              Opcode.ATTACHMENT_INDEX, Opcode.METADATA_INDEX, Opcode.STATISTICS,
                              Opcode.SUMMARY_OFFSET))
#: Largest uncompressed chunk believed (bytes).
_MAX_CHUNK = 1 << 32


class ChunkHeader(NamedTuple):
    """A chunk record's header, its lengths checked (`chunk_header`)."""

    start: int                  # first and last log time in the chunk (ns)
    stop: int
    raw_size: int               # uncompressed size of its records (bytes)
    crc: int                    # CRC32 of the uncompressed records (0: none)
    compression: str
    records_at: int             # where its (compressed) records start and end in the file
    end: int                    # where the chunk record ends


def chunk_header(data, pos):
    """
    Return the ChunkHeader of a chunk record at `pos`, or None if there is none.

    Only arithmetic on the header: a chunk is believed only if every length in it adds up to
    the record length, so that a resync can test each candidate byte cheaply (no copy, no
    decompression) and decompress only the real chunks.
    """
    size = len(data)
    if pos + _RECORD_HEAD + _CHUNK_HEAD.size + _U64.size > size or data[pos] != Opcode.CHUNK:
        return None
    _, _, end = _record_at(data, pos)
    if end > size:
        return None
    start, stop, raw_size, crc, name_length = _CHUNK_HEAD.unpack_from(data, pos + _RECORD_HEAD)
    compression = _COMPRESSIONS.get(name_length)
    at = pos + _RECORD_HEAD + _CHUNK_HEAD.size
    if compression is None or data[at:at + name_length] != compression or start > stop or \
            raw_size > _MAX_CHUNK:
        return None
    at += name_length
    records = _U64.unpack_from(data, at)[0] if at + _U64.size <= size else -1
    at += _U64.size
    if at + records != end:
        return None
    return ChunkHeader(start, stop, raw_size, crc, compression.decode(), at, end)


def chunk_records(data, pos, header, require_crc=False):
    """Return the records of the chunk at `pos` if its CRC holds, else raise (ValueError...)."""
    if require_crc and not header.crc:
        raise ValueError('no CRC to check')
    chunk = Chunk(compression=header.compression, data=data[header.records_at:header.end],
                  message_start_time=header.start, message_end_time=header.stop,
                  uncompressed_crc=header.crc, uncompressed_size=header.raw_size)
    return breakup_chunk(chunk, validate_crc=True)


class _FileWalker:
    """
    Walk the records of one file; see the module docstring. Damage goes to `bag_file`.

    Framing is trusted only while it holds up: a chunk only if its CRC holds, any other record
    only if it parses to exactly its length. Anything else (a damaged chunk, a misframed record,
    a record running past the end) starts a resync: the next chunk, at any byte, whose header
    adds up and whose CRC holds. What lies between is reported with the log times it lost.
    """

    def __init__(self, bag_file):
        self.bag_file = bag_file
        self.last_time = None           # end log time of the last intact chunk or message
        self.gap = None                 # (first damaged byte, what) not yet closed by a chunk
        self.seen = {}                  # chunk identity -> offset, to find exact copies

    def note(self, text):
        if text not in self.bag_file.damage:
            self.bag_file.damage.append(text)

    def summary(self, data):
        """Schemas and channels of the summary section, if its CRC holds ({} otherwise)."""
        size = len(data)
        found = {}
        at = size - len(MAGIC) - _FOOTER_SIZE
        if size < len(MAGIC) * 2 + _FOOTER_SIZE or data[size - len(MAGIC):] != MAGIC or \
                data[at] != Opcode.FOOTER:
            return found
        try:
            footer = _parse(Opcode.FOOTER, data[at + _RECORD_HEAD:at + _FOOTER_SIZE])
        except Exception:
            return found
        self.bag_file.intact = True
        if not footer.summary_start or not footer.summary_start < at:
            return found
        if footer.summary_crc and zlib.crc32(
                data[footer.summary_start:size - len(MAGIC) - _U32.size]) != \
                footer.summary_crc:
            return found            # the walk reports it
        pos = footer.summary_start
        while pos + _RECORD_HEAD <= at:
            opcode, _, end = _record_at(data, pos)
            if end > at:
                break
            if opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
                try:
                    record = _parse(opcode, data[pos + _RECORD_HEAD:end])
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
            if size - pos < _RECORD_HEAD:
                return self._torn(pos, size)
            opcode, length, end = _record_at(data, pos)
            if opcode == Opcode.CHUNK:
                header = chunk_header(data, pos)
                if header is None:
                    pos = self._resync(data, pos, 'damaged chunk framing' if end <= size
                                       else 'a chunk running past the end of the file')
                    continue
                try:
                    records = chunk_records(data, pos, header)
                except Exception as error:
                    self.note(f'chunk at byte {pos} (log times {header.start}-{header.stop} ns): '
                              f'{type(error).__name__}: {error}; skipped')
                    # Its length may be what was damaged: look from the next byte on.
                    pos = self._resync(data, pos, 'a damaged chunk', noted=True)
                    continue
                if self._accept(data, pos, header, records):
                    yield 'chunk', header.start, records
                pos = end
                continue
            if end > size or opcode not in _DATA_SECTION:
                what = (f'unknown record type {opcode}' if opcode not in KNOWN_OPCODES else
                        f'a record of type {opcode} in the data section' if end <= size else
                        f'a record of {length} bytes running past the end of the file'
                        if opcode in _DATA_RECORDS else
                        f'a record of type {opcode} and {length} bytes past the end')
                pos = self._resync(data, pos, what)
                continue
            try:
                record = (_parse_exact(opcode, data[pos + _RECORD_HEAD:end])
                          if opcode in _PARSERS else None)
                if opcode == Opcode.MESSAGE_INDEX:
                    _check_message_index(data, pos, length)
                elif opcode in (Opcode.HEADER, Opcode.ATTACHMENT) and length < _SHORTEST_BODY:
                    raise ValueError('too short')
            except Exception as error:
                pos = self._resync(data, pos, f'unreadable record of type {opcode} ({error})')
                continue
            if opcode == Opcode.DATA_END:
                self._close_gap(None)
                if record.data_section_crc and zlib.crc32(data[:pos]) != \
                        record.data_section_crc:
                    self.note('data section CRC mismatch (some bytes outside chunks, or '
                              'in chunks skipped above, are damaged)')
                return self._summary_walk(data, end)
            if opcode == Opcode.FOOTER:
                return self._after_footer(data, pos, end)
            if isinstance(record, Message):
                self._close_gap(record.log_time)
                self.last_time = record.log_time
            if record is not None:
                yield 'record', record
            pos = end
        self._close_gap(None)

    def _accept(self, data, pos, header, records):
        """Close a gap before this intact chunk; False if it is an exact copy of an earlier one."""
        self._close_gap(header.start)
        identity = (header.start, header.stop, header.raw_size, header.crc,
                    header.end - header.records_at)
        first = self.seen.setdefault(identity, pos)
        if first != pos and data[first:first + header.end - pos] == data[pos:header.end]:
            count = sum(isinstance(r, Message) for r in records)
            self.note(f'chunk at byte {pos} is an exact copy of the chunk at byte {first} (log '
                      f'times {header.start}-{header.stop} ns): its {count} duplicate messages '
                      f'dropped')
            return False
        self.last_time = header.stop if self.last_time is None else \
            max(self.last_time, header.stop)
        return True

    def _close_gap(self, next_time):
        """Report the log times a damaged span lost: between the intact data either side."""
        if self.gap is None:
            return
        start, stop = self.gap
        self.gap = None
        self.bag_file.lost.append((self.last_time, next_time))
        self.note(f'bytes {start}-{stop} unreadable: messages logged after '
                  f'{_time_text(self.last_time, "the start")} and before '
                  f'{_time_text(next_time, "the end")} are lost')

    def _resync(self, data, pos, what, noted=False):
        """Note damage at `pos`; return the offset of the next chunk whose CRC holds."""
        size = len(data)
        candidate = pos + 1
        while True:
            candidate = data.find(_CHUNK_BYTE, candidate)
            if candidate < 0:
                break
            header = chunk_header(data, candidate)
            if header is not None:
                try:
                    chunk_records(data, candidate, header, require_crc=True)
                except Exception:
                    pass
                else:
                    if not noted:
                        self.note(f'byte {pos}: {what}; skipped {candidate - pos} bytes to the '
                                  f'next intact chunk')
                    self._open_gap(pos, candidate)
                    return candidate
            candidate += 1
        # Nothing intact after `pos`. Where a crash tore the file this is the tear, not damage.
        if (not noted and what.endswith('running past the end of the file')) or \
                size - pos < _RECORD_HEAD:
            return self._torn(pos, size)
        if not noted:
            self.note(f'byte {pos}: {what}; nothing readable in the {size - pos} bytes after it')
        self._open_gap(pos, size)
        self._close_gap(None)
        return size

    def _open_gap(self, start, stop):
        self.gap = (start if self.gap is None else self.gap[0], stop)

    def _torn(self, pos, size):
        """End the walk where the file stops inside a record: a tear, not damage (a gap closes)."""
        self._close_gap(None)
        return size

    def _summary_walk(self, data, pos):
        """After DataEnd: the summary records, the footer and the closing magic."""
        size = len(data)
        while pos + _RECORD_HEAD <= size:
            opcode, _, end = _record_at(data, pos)
            if opcode == Opcode.FOOTER and end <= size:
                return self._after_footer(data, pos, end)
            if opcode not in _SUMMARY_RECORDS or end > size:
                break
            pos = end
        if pos < size:
            self.note(f'byte {pos}: the summary section is damaged ({size - pos} bytes not '
                      f'readable as summary or footer); its index is not trusted')
        return size

    def _after_footer(self, data, pos, end):
        """Check the footer's summary CRC and the closing magic, and report bytes after it."""
        size = len(data)
        try:
            footer = _parse_exact(Opcode.FOOTER, data[pos + _RECORD_HEAD:end])
        except Exception as error:
            self.note(f'byte {pos}: unreadable footer ({error})')
            return size
        if footer.summary_start and footer.summary_crc and (
                footer.summary_start >= pos or zlib.crc32(
                    data[footer.summary_start:end - _U32.size]) != footer.summary_crc):
            self.note('summary section CRC mismatch: its index is not trusted')
        if data[end:end + len(MAGIC)] != MAGIC:
            self.note('the closing magic after the footer is damaged')
            return size
        self.bag_file.intact = True
        after = end + len(MAGIC)
        if after < size:
            self.note(f'{size - after} bytes after the end of the MCAP file (from byte {after}) '
                      f'are not part of it: trailing junk, ignored')
        return size


_CHUNK_BYTE = bytes((Opcode.CHUNK,))


def _check_message_index(data, pos, length):
    """Check a message index (a channel id and (time, offset) pairs): its lengths add up."""
    if length < _INDEX_HEAD or \
            _U32.unpack_from(data, pos + _RECORD_HEAD + _U16.size)[0] + _INDEX_HEAD != length or \
            (length - _INDEX_HEAD) % _INDEX_ENTRY:
        raise ValueError('its lengths do not add up')


def _time_text(ns, none):
    return none if ns is None else f'log time {ns} ns'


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
    def lost(self):
        """
        Return the log-time spans damage lost, as (after, before) log times (ns).

        Each span lies between the last intact message before the damage and the first after
        it (None: the damage reaches the start or the end of the file): every message logged
        strictly inside it is lost, every one outside it is kept.
        """
        return [span for f in self.files for span in f.lost]

    @property
    def duration_s(self):
        """Log time from the first to the last message (s)."""
        return 0.0 if self.start_ns is None else (self.end_ns - self.start_ns) / NS_PER_S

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
            'lost': [{'after_ns': after, 'before_ns': before} for after, before in self.lost],
            'duration_s': self.duration_s,
            'start_ns': self.start_ns,
            'message_count': self.message_count,
            'topics': [{'name': t.name, 'type': t.type, 'count': t.count}
                       for t in sorted(self.topics.values(), key=lambda t: t.name)],
        }
