"""
One MCAP file written a batch of messages at a time (https://mcap.dev/spec).

Why not the `mcap` package's Writer: its add_message is a chain of Python calls per message
(about 12 us each on the project's VM), and a 1 kHz session logs 4,000 and more messages a
second, so that alone took 5 % of a core (docs/performance.md). Here a batch costs one struct call
and a few list appends per message, and the message indexes are flat lists until the chunk ends:
the writer child's writing (BagFiles) costs 1.8 us a message with this file, 6.3-7.0 us with
the Writer in its place (`bench/bench_bag.py --writer`, docs/performance.md).

The file has what rosbag2's MCAP storage and the `mcap` Writer give readers: header, schemas and
channels (in the data section, before any chunk, so that a torn file still names its channels),
zstd chunks with their uncompressed CRC, a message index per channel after each chunk, metadata
records, the data-section CRC, and a summary (schemas, channels, statistics, chunk and metadata
indexes, summary offsets) under the summary CRC.
"""

import struct
import zlib

from mcap.opcode import Opcode
from mcap.writer import MCAP0_MAGIC as MAGIC
import zstandard

#: Opcode, record length, channel id, sequence, log time, publish time: a message's first bytes.
_MESSAGE = struct.Struct('<BQHIQQ')
_RECORD = struct.Struct('<BQ')
_MESSAGE_FIELDS = _MESSAGE.size - _RECORD.size     # what the record length counts besides data
#: A message record's opcode, looked up once (`Opcode.MESSAGE` costs ~0.2 us a time).
_MESSAGE_OPCODE = Opcode.MESSAGE
#: Default uncompressed chunk size (bytes), as the mcap package's Writer has it.
CHUNK_SIZE = 1 << 20
_CHUNK_HEAD = struct.Struct('<QQQI')         # start, end, uncompressed size and CRC
_U16, _U32, _U64 = struct.Struct('<H'), struct.Struct('<I'), struct.Struct('<Q')
#: The footer's length: summary start, summary offset start, summary CRC.
_FOOTER_LENGTH = 2 * _U64.size + _U32.size
#: A message index entry: log time and offset, kept flat ([time, offset, time, offset...]).
_INDEX_ENTRY = 2
_NO_ATTACHMENTS = 0
_COMPRESSION = 'zstd'


def _string(text):
    data = text.encode()
    return _U32.pack(len(data)) + data


def _map(mapping):
    body = b''.join(_string(key) + _string(value) for key, value in mapping.items())
    return _U32.pack(len(body)) + body


def _record(opcode, body):
    return _RECORD.pack(opcode, len(body)) + body


class McapFile:
    """Write an MCAP file to an open binary stream; see module docstring. Not thread-safe."""

    def __init__(self, stream, profile, library, chunk_size=CHUNK_SIZE):
        self._stream, self.chunk_size = stream, chunk_size
        self.size = 0                          # bytes written to the stream so far
        self._data_crc = 0
        self._schemas, self._channels = [], []            # their records, for the summary
        self._channel_counts = {}                         # channel id: messages
        self._chunk_indexes, self._metadata_indexes = [], []
        self._message_start = self._message_end = None
        self._compressor = zstandard.ZstdCompressor()
        self._start_chunk()
        self._write(MAGIC)
        self._write(_record(Opcode.HEADER, _string(profile) + _string(library)))

    # ---- the data section --------------------------------------------------------------
    def register_schema(self, name, encoding, data):
        """Write a schema record; return its id (1, 2, ...)."""
        schema_id = len(self._schemas) + 1
        record = _record(Opcode.SCHEMA, _U16.pack(schema_id) + _string(name) + _string(encoding)
                         + _U32.pack(len(data)) + bytes(data))
        self._schemas.append(record)
        self._write(record)
        return schema_id

    def register_channel(self, topic, message_encoding, schema_id, metadata):
        """Write a channel record (schema_id 0: none); return its id (1, 2, ...)."""
        channel_id = len(self._channels) + 1
        record = _record(Opcode.CHANNEL, _U16.pack(channel_id) + _U16.pack(schema_id)
                         + _string(topic) + _string(message_encoding) + _map(metadata))
        self._channels.append(record)
        self._channel_counts[channel_id] = 0
        self._write(record)
        return channel_id

    def add_metadata(self, name, mapping):
        """Write a metadata record (between chunks), indexed in the summary."""
        record = _record(Opcode.METADATA, _string(name) + _map(mapping))
        self._metadata_indexes.append(_record(Opcode.METADATA_INDEX, _U64.pack(self.size)
                                              + _U64.pack(len(record)) + _string(name)))
        self._write(record)

    def add_messages(self, messages, channel_ids):
        """
        Add (topic, data, log_time_ns, publish_time_ns) messages to the open chunk.

        `channel_ids` maps each topic to its channel id. Nothing is written to the stream until
        `flush` (the caller's, when `chunk_full` or periodically).
        """
        pack, parts, indexes = _MESSAGE.pack, self._parts, self._indexes
        offset = self._chunk_bytes
        for topic, data, log_time, publish_time in messages:
            channel = channel_ids[topic]
            size = len(data)
            parts.append(pack(_MESSAGE_OPCODE, _MESSAGE_FIELDS + size, channel, 0, log_time,
                              publish_time))
            parts.append(data)
            index = indexes.get(channel)
            if index is None:
                index = indexes[channel] = []
            index.append(log_time)
            index.append(offset)
            offset += _MESSAGE.size + size
        self._chunk_bytes = offset
        self.open_messages += len(messages)

    @property
    def chunk_full(self):
        """Whether the open chunk holds `chunk_size` bytes: time to `flush`."""
        return self._chunk_bytes >= self.chunk_size

    def flush(self):
        """Write the open chunk, if it holds messages, and its message indexes to the stream."""
        if not self._indexes:
            return
        records = b''.join(self._parts)
        compressed = self._compressor.compress(records)
        start = min(min(index[0::_INDEX_ENTRY]) for index in self._indexes.values())
        end = max(max(index[0::_INDEX_ENTRY]) for index in self._indexes.values())
        head = _CHUNK_HEAD.pack(start, end, len(records), zlib.crc32(records))
        chunk = _record(Opcode.CHUNK, head + _string(_COMPRESSION) + _U64.pack(len(compressed))
                        + compressed)
        chunk_start = self.size
        self._write(chunk)
        index_start, offsets = self.size, []
        for channel, index in self._indexes.items():
            offsets.append(_U16.pack(channel) + _U64.pack(self.size))
            self._write(_record(Opcode.MESSAGE_INDEX, _U16.pack(channel)
                                + _U32.pack(_U64.size * len(index))
                                + struct.pack(f'<{len(index)}Q', *index)))
            self._channel_counts[channel] += len(index) // _INDEX_ENTRY
        offsets = b''.join(offsets)
        self._chunk_indexes.append(_record(Opcode.CHUNK_INDEX, _U64.pack(start) + _U64.pack(end)
                                           + _U64.pack(chunk_start) + _U64.pack(len(chunk))
                                           + _U32.pack(len(offsets)) + offsets
                                           + _U64.pack(self.size - index_start)
                                           + _string(_COMPRESSION)
                                           + _U64.pack(len(compressed))
                                           + _U64.pack(len(records))))
        self._message_start = start if self._message_start is None else min(
            start, self._message_start)
        self._message_end = end if self._message_end is None else max(end, self._message_end)
        self._start_chunk()

    # ---- the end -----------------------------------------------------------------------
    def finish(self):
        """Write the last chunk, data end, summary and footer (the stream stays open)."""
        self.flush()
        self._write(_record(Opcode.DATA_END, _U32.pack(self._data_crc)))
        summary_start = self.size
        groups, summary = [], []
        counts = b''.join(_U16.pack(channel) + _U64.pack(count)
                          for channel, count in self._channel_counts.items() if count)
        statistics = _record(Opcode.STATISTICS, _U64.pack(sum(self._channel_counts.values()))
                             + _U16.pack(len(self._schemas)) + _U32.pack(len(self._channels))
                             + _U32.pack(_NO_ATTACHMENTS)
                             + _U32.pack(len(self._metadata_indexes))
                             + _U32.pack(len(self._chunk_indexes))
                             + _U64.pack(self._message_start or 0)
                             + _U64.pack(self._message_end or 0)
                             + _U32.pack(len(counts)) + counts)
        position = summary_start
        for opcode, records in ((Opcode.SCHEMA, self._schemas), (Opcode.CHANNEL, self._channels),
                                (Opcode.STATISTICS, [statistics]),
                                (Opcode.CHUNK_INDEX, self._chunk_indexes),
                                (Opcode.METADATA_INDEX, self._metadata_indexes)):
            if not records:
                continue
            length = sum(len(record) for record in records)
            groups.append(_record(Opcode.SUMMARY_OFFSET, bytes([opcode]) + _U64.pack(position)
                                  + _U64.pack(length)))
            summary.extend(records)
            position += length
        summary_offset_start = position
        summary = b''.join(summary + groups)
        footer_head = _RECORD.pack(Opcode.FOOTER, _FOOTER_LENGTH) + _U64.pack(summary_start) \
            + _U64.pack(summary_offset_start)
        crc = _U32.pack(zlib.crc32(footer_head, zlib.crc32(summary)))
        self._stream.write(summary + footer_head + crc + MAGIC)
        self.size += len(summary) + len(footer_head) + len(crc) + len(MAGIC)

    # ---- helpers -----------------------------------------------------------------------
    def _start_chunk(self):
        self._parts, self._indexes, self._chunk_bytes = [], {}, 0
        #: Messages added since the last chunk was written: what a fault now would lose.
        self.open_messages = 0

    def _write(self, data):
        self._data_crc = zlib.crc32(data, self._data_crc)
        self._stream.write(data)
        self.size += len(data)
