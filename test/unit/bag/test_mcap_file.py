"""The batch MCAP writer (bag/mcap_file.py) and the session bag's files (bag/writer_process.py)."""

import io
import random

from mcap.data_stream import ReadDataStream
from mcap.reader import make_reader, NonSeekingReader
from mcap.records import Chunk, Message, MessageIndex
from mcap.stream_reader import breakup_chunk, CRCValidationError
from mcap.writer import CompressionType, Writer
import pytest
from rclpy.serialization import serialize_message
from saddle_planner.bag.mcap_file import McapFile
from saddle_planner.bag.reader import Bag
from saddle_planner.bag.topics import Topic
from saddle_planner.bag.writer_process import BagFiles
from std_msgs.msg import Float64
import yaml


TOPICS = ('/com', '/joints', '/raw')


def sample_messages(count=3000, seed=7):
    """(topic, data, log_time, publish_time), log times rising overall but not per topic."""
    rng = random.Random(seed)
    result, now = [], 1_700_000_000_000_000_000
    for i in range(count):
        now += rng.randrange(0, 2_000_000)
        topic = TOPICS[i % 3]
        data = bytes(rng.randrange(256) for _ in range(rng.choice((0, 8, 84, 380))))
        log_time = now - (rng.randrange(1_000_000) if topic == '/raw' else 0)
        result.append((topic, data, log_time, log_time - 5))
    return result


def write_batched(path, messages, chunk_size=20_000, batch=37, finish=True, flush_after=None):
    """Write `messages` in batches; return the channel ids."""
    stream = open(path, 'wb')
    mcap = McapFile(stream, 'ros2', 'test', chunk_size=chunk_size)
    schema = mcap.register_schema('std_msgs/msg/String', 'ros2msg', b'string data\n')
    ids = {'/com': mcap.register_channel('/com', 'cdr', schema, {'offered_qos_profiles': 'x'}),
           '/joints': mcap.register_channel('/joints', 'cdr', schema, {}),
           '/raw': mcap.register_channel('/raw', 'cdr', 0, {'a': 'b', 'c': ''})}
    mcap.add_metadata('rosbag2', {'serialized_metadata': 'first'})
    for start in range(0, len(messages), batch):
        mcap.add_messages(messages[start:start + batch], ids)
        if mcap.chunk_full:
            mcap.flush()
        if flush_after is not None and start + batch >= flush_after:
            break
    if finish:
        mcap.add_metadata('rosbag2', {'serialized_metadata': 'last'})
        mcap.finish()
    else:
        mcap.flush()
    stream.close()
    return ids


def as_tuples(records):
    return [(channel.topic, bytes(message.data), message.log_time, message.publish_time)
            for _, channel, message in records]


@pytest.fixture
def written(tmp_path):
    messages = sample_messages()
    path = tmp_path / 'batched.mcap'
    write_batched(path, messages)
    return path, messages


def test_the_seeking_reader_reads_every_message_and_the_summary(written):
    path, messages = written
    with open(path, 'rb') as stream:
        reader = make_reader(stream, validate_crcs=True)
        assert as_tuples(reader.iter_messages(log_time_order=False)) == messages
        in_order = as_tuples(reader.iter_messages())
        assert [m[2] for m in in_order] == sorted(m[2] for m in messages)
        low, high = messages[1000][2], messages[2000][2]
        window = as_tuples(reader.iter_messages(starting_at=low, ending_before=high))
        assert sorted(window) == sorted(m for m in messages if low <= m[2] < high)
        summary = reader.get_summary()
        statistics = summary.statistics
        assert statistics.message_count == len(messages)
        assert statistics.chunk_count == len(summary.chunk_indexes) >= 10
        assert statistics.message_start_time == min(m[2] for m in messages)
        assert statistics.message_end_time == max(m[2] for m in messages)
        assert statistics.channel_message_counts == {1: 1000, 2: 1000, 3: 1000}
        assert statistics.schema_count == 1 and statistics.channel_count == 3
        assert statistics.metadata_count == 2
        assert {c.topic: (c.schema_id, c.metadata) for c in summary.channels.values()} == {
            '/com': (1, {'offered_qos_profiles': 'x'}), '/joints': (1, {}),
            '/raw': (0, {'a': 'b', 'c': ''})}
        assert summary.schemas[1].data == b'string data\n'
        metadata = [(m.name, m.metadata) for m in reader.iter_metadata()]
        assert metadata == [('rosbag2', {'serialized_metadata': 'first'}),
                            ('rosbag2', {'serialized_metadata': 'last'})]
        assert reader.get_header().profile == 'ros2'


def test_every_message_index_points_at_its_message(written):
    path, messages = written
    data = path.read_bytes()
    with open(path, 'rb') as stream:
        summary = make_reader(stream).get_summary()
    seen = 0
    for index in summary.chunk_indexes:
        record = ReadDataStream(io.BytesIO(data[index.chunk_start_offset + 9:]))
        chunk = Chunk.read(record)
        assert 9 + record.count == index.chunk_length
        assert index.compressed_size == len(chunk.data)
        assert index.uncompressed_size == chunk.uncompressed_size
        records = breakup_chunk(chunk, validate_crc=True)
        by_offset, position = {}, 0
        for message in records:
            by_offset[position] = message
            position += 9 + 22 + len(message.data)
        end = index.chunk_start_offset + index.chunk_length + index.message_index_length
        index_bytes = 0
        for channel, offset in index.message_index_offsets.items():
            assert index.chunk_start_offset + index.chunk_length <= offset < end
            entries = MessageIndex.read(ReadDataStream(io.BytesIO(data[offset + 9:]))).records
            index_bytes += 9 + 2 + 4 + 16 * len(entries)
            for log_time, at in entries:
                message = by_offset[at]
                assert isinstance(message, Message)
                assert (message.channel_id, message.log_time) == (channel, log_time)
            seen += len(entries)
        assert index_bytes == index.message_index_length      # the indexes fill it exactly
        times = [m.log_time for m in records]
        assert (index.message_start_time, index.message_end_time) == (min(times), max(times))
    assert seen == len(messages)


def test_the_crcs_hold_and_catch_a_flipped_byte(written, tmp_path):
    path, messages = written
    with open(path, 'rb') as stream:          # data-section and chunk CRCs
        assert len(list(NonSeekingReader(stream, validate_crcs=True).iter_messages())) == len(
            messages)
    bag = Bag(str(path))                      # ours: data-section, chunk and summary CRCs
    assert not bag.damage and not bag.torn and bag.message_count == len(messages)
    data = bytearray(path.read_bytes())
    with open(path, 'rb') as stream:
        index = make_reader(stream).get_summary().chunk_indexes[3]
    data[next(iter(index.message_index_offsets.values())) + 20] ^= 0xFF   # a message index
    flipped = tmp_path / 'flipped.mcap'
    flipped.write_bytes(bytes(data))
    with open(flipped, 'rb') as stream, pytest.raises(CRCValidationError, match='DataEnd'):
        list(NonSeekingReader(stream, validate_crcs=True).iter_messages())
    assert any('CRC' in text for text in Bag(str(flipped)).damage)
    data = bytearray(path.read_bytes())
    data[-60] ^= 0xFF                         # inside the summary
    flipped.write_bytes(bytes(data))
    assert any('summary' in text for text in Bag(str(flipped)).damage)


def test_it_holds_what_the_mcap_writer_holds(written, tmp_path):
    path, messages = written
    reference = tmp_path / 'reference.mcap'
    with open(reference, 'wb') as stream:
        writer = Writer(stream, chunk_size=20_000, compression=CompressionType.ZSTD,
                        enable_data_crcs=True)
        writer.start(profile='ros2', library='test')
        schema = writer.register_schema('std_msgs/msg/String', 'ros2msg', b'string data\n')
        ids = {'/com': writer.register_channel('/com', 'cdr', schema,
                                               {'offered_qos_profiles': 'x'}),
               '/joints': writer.register_channel('/joints', 'cdr', schema, {}),
               '/raw': writer.register_channel('/raw', 'cdr', 0, {'a': 'b', 'c': ''})}
        for topic, data, log_time, publish_time in messages:
            writer.add_message(ids[topic], log_time, data, publish_time)
        writer.finish()
    with open(path, 'rb') as ours, open(reference, 'rb') as theirs:
        ours, theirs = make_reader(ours), make_reader(theirs)
        assert as_tuples(ours.iter_messages()) == as_tuples(theirs.iter_messages())
        a, b = ours.get_summary(), theirs.get_summary()
        assert a.channels == b.channels and a.schemas == b.schemas
        for field in ('message_count', 'channel_message_counts', 'message_start_time',
                      'message_end_time', 'schema_count', 'channel_count'):
            assert getattr(a.statistics, field) == getattr(b.statistics, field), field
    assert abs(path.stat().st_size - reference.stat().st_size) < 0.1 * reference.stat().st_size


def test_a_torn_file_keeps_every_chunk_flushed_before_the_tear(tmp_path):
    messages = sample_messages()
    path = tmp_path / 'torn.mcap'
    write_batched(path, messages, flush_after=1500, finish=False)
    data = path.read_bytes()
    bag = Bag(str(path))
    assert bag.torn and not bag.damage
    kept = sorted((topic, data, log, publish) for topic, _, data, log, publish in bag.messages())
    assert kept == sorted(messages[:1517])        # 41 batches of 37: all flushed
    (tmp_path / 'torn_more.mcap').write_bytes(data[:len(data) // 2])   # inside a chunk
    bag = Bag(str(tmp_path / 'torn_more.mcap'))
    assert bag.torn and 0 < bag.message_count < 1517


# ---- the session bag's files, batch by batch (bag/writer_process.py) -------------------------
def float_topic(name):
    return Topic(name, 'std_msgs/msg/Float64')


def test_a_batch_splits_where_max_bag_duration_falls(tmp_path):
    writer = BagFiles(tmp_path / 'split', [float_topic('/x'), float_topic('/y')],
                      max_bag_duration=1.0)
    data = serialize_message(Float64(data=1.0))
    batch = [('/x' if i % 2 else '/y', data, 10 ** 18 + i * 10_000_000, 10 ** 18)
             for i in range(350)]                     # 3.5 s in one batch
    writer.write_batch(batch)
    writer.close()
    assert writer.error is None and writer.written == 350
    info = yaml.safe_load((tmp_path / 'split' / 'metadata.yaml').read_text())
    files = info['rosbag2_bagfile_information']['files']
    assert [f['message_count'] for f in files] == [100, 100, 100, 50]
    assert all(f['duration']['nanoseconds'] < 1e9 for f in files)
    bag = Bag(str(tmp_path / 'split'))
    assert not bag.damage and bag.message_count == 350
    assert {t.name: t.count for t in bag.topics.values()} == {'/x': 175, '/y': 175}


def test_a_fault_in_a_batch_counts_every_message_not_on_disk(tmp_path):
    writer = BagFiles(tmp_path / 'bag', [float_topic('/x')])
    with pytest.raises(ValueError, match="topic '/nope' was not registered"):
        writer.write_batch([('/x', b'', 1, 1), ('/nope', b'', 2, 2)])
    data = serialize_message(Float64(data=1.0))
    writer.write_batch([('/x', data, 1_000, 1_000), ('/x', None, 2_000, 2_000),
                        ('/x', data, 3_000, 3_000)])
    assert writer.error and writer.error.startswith('writer fault: TypeError'), writer.error
    assert (writer.written, writer.dropped) == (0, 3)     # none of the three reached the file
    writer.write_batch([('/x', data, 4_000, 4_000)])
    assert writer.dropped == 4
    writer.close()
