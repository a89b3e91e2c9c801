"""
Damaged bags lose only what is damaged, and say so (issue 19, finding 2).

A session bag written by the package's writer (a chunk per 0.3 s of log time, as the node's
flushes make them) is damaged in every way a disk or a copy can: bytes inserted into or deleted
from chunks, a chunk's length broken, bytes inserted between chunks (in a message index), a
chunk duplicated, junk appended. Recovery must keep every message of every intact chunk, drop
exact duplicates, and name the log-time span of each loss; each case is checked message by
message against the chunks of the undamaged file.
"""

import collections
import os
import random

from conftest import gait
import pytest
from saddle_planner.bag.reader import Bag, chunk_header, chunk_records
from saddle_planner.bag.tools import recover

RATE, SECONDS, CHUNK_S = 500, 10.0, 0.3
T0 = 1_700_000_000_000_000_000


def write_session(directory):
    """Write poses and joint states at RATE Hz, a chunk (a writer flush) per CHUNK_S."""
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import serialize_message
    from saddle_planner.bag.topics import Topic
    from saddle_planner.bag.writer_process import BagFiles
    from sensor_msgs.msg import JointState
    writer = BagFiles(directory, [Topic('/com_setpoint', 'geometry_msgs/msg/PoseStamped'),
                                  Topic('/joint_setpoints', 'sensor_msgs/msg/JointState')])
    pose, joints = PoseStamped(), JointState()
    joints.name = [f'joint_{k}' for k in range(8)]
    for i in range(int(SECONDS * RATE)):
        if i and i % int(CHUNK_S * RATE) == 0:
            writer.flush()              # as the writer process every flush_period
        stamp = T0 + i * 1_000_000_000 // RATE
        pose.header.stamp.sec, pose.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        pose.pose.position.x = i * 1e-3
        joints.header.stamp = pose.header.stamp
        joints.position = [i * 1e-3 + k for k in range(8)]
        writer.write_batch([('/com_setpoint', serialize_message(pose), stamp, stamp),
                            ('/joint_setpoints', serialize_message(joints), stamp, stamp)])
    writer.close()
    assert writer.written == 2 * SECONDS * RATE and not writer.error
    return directory / f'{directory.name}_0.mcap'


@pytest.fixture(scope='module')
def original(tmp_path_factory):
    """Return (file, its bytes, [(offset, end, {(topic, log_time)})] of every chunk)."""
    path = write_session(tmp_path_factory.mktemp('damage') / 'walk')
    data = path.read_bytes()
    chunks, pos = [], data.find(b'\x06', 8)
    while pos >= 0:
        header = chunk_header(data, pos)
        if header is not None:
            messages = {(m.channel_id, m.log_time) for m in chunk_records(data, pos, header)
                        if hasattr(m, 'log_time')}
            chunks.append((pos, header.end, messages))
            pos = header.end
        pos = data.find(b'\x06', pos + 1)
    assert len(chunks) >= SECONDS / CHUNK_S - 1, len(chunks)
    return path, data, chunks


def messages_of(path):
    """Return a Counter of (topic, log_time) of every message a reader yields."""
    return collections.Counter((m[0], m[3]) for m in Bag(str(path)).messages())


def expected_without(original, touched):
    """Return the undamaged bag's messages less those of the chunks at indexes `touched`."""
    path, _, chunks = original
    lost = set().union(*(chunks[i][2] for i in touched)) if touched else set()
    times = {t for _, t in lost}
    return collections.Counter({key: n for key, n in messages_of(path).items()
                                if key[1] not in times}), times


def inside(chunks, index, fraction):
    """Return a byte offset `fraction` of the way into chunk `index`'s data."""
    offset, end, _ = chunks[index]
    return offset + 40 + int((end - offset - 40) * fraction)


def insert(data, offsets, what=b'\x00'):
    for offset in sorted(offsets, reverse=True):
        data[offset:offset] = what
    return data


# Each mutation returns the damaged bytes and the indexes of the chunks it damaged.
def insert_one_byte(data, chunks):
    return insert(data, [inside(chunks, len(chunks) // 2, 0.5)]), [len(chunks) // 2]


def insert_five_bytes(data, chunks):
    touched = [3, 9, 15, 21, 27]
    return insert(data, [inside(chunks, i, 0.3) for i in touched]), touched


def insert_twenty_bytes(data, chunks):
    random.seed(19)
    touched = sorted(random.sample(range(len(chunks)), 20))
    return insert(data, [inside(chunks, i, random.random()) for i in touched]), touched


def delete_bytes(data, chunks):
    offset = inside(chunks, 5, 0.6)
    del data[offset:offset + 3]
    return data, [5]


def break_a_length(data, chunks):
    data[chunks[7][0] + 3] ^= 0x41
    return data, [7]


def insert_into_a_message_index(data, chunks):
    return insert(data, [chunks[10][1] + 4]), []       # just after chunk 10: its index


def insert_in_the_first_chunk_header(data, chunks):
    return insert(data, [chunks[0][0] + 20], b'\x06\x06'), [0]


def overwrite_a_run(data, chunks):
    start = inside(chunks, 12, 0.9)
    data[start:inside(chunks, 14, 0.2)] = os.urandom(inside(chunks, 14, 0.2) - start)
    return data, [12, 13, 14]


MUTATIONS = [insert_one_byte, insert_five_bytes, insert_twenty_bytes, delete_bytes,
             break_a_length, insert_into_a_message_index, insert_in_the_first_chunk_header,
             overwrite_a_run]


@pytest.mark.parametrize('mutate', MUTATIONS, ids=lambda m: m.__name__)
def test_recovery_keeps_every_intact_chunk_and_names_the_lost_spans(
        tmp_path, original, mutate):
    path, data, chunks = original
    damaged, touched = mutate(bytearray(data), chunks)
    broken = tmp_path / 'damaged.mcap'
    broken.write_bytes(damaged)
    expected, lost_times = expected_without(original, touched)
    out = tmp_path / 'recovered'
    written, readable, damage, lost, _ = recover(str(broken), str(out))
    assert damage, 'damage not reported'
    assert messages_of(out) == expected
    assert written == readable == sum(expected.values())
    # Every lost message lies in a reported span, and no kept message does.
    spans = [(a or 0, b or 1 << 64) for a, b in lost]
    for t in lost_times:
        assert any(a < t < b for a, b in spans), (t, lost)
    for _, t in expected:
        assert not any(a < t < b for a, b in spans), (t, lost)
    assert len(lost) >= (1 if touched else 0), lost


def test_an_exact_duplicate_chunk_is_dropped_and_reported(tmp_path, original):
    path, data, chunks = original
    offset, end, messages = chunks[8]
    damaged = bytearray(data)
    damaged[end:end] = data[offset:end]
    broken = tmp_path / 'duplicated.mcap'
    broken.write_bytes(damaged)
    bag = Bag(str(broken))
    assert messages_of(broken) == messages_of(path)
    assert any(f'exact copy of the chunk at byte {offset}' in line and
               f'its {len(messages)} duplicate messages dropped' in line
               for line in bag.damage), bag.damage


def test_trailing_junk_is_reported_and_the_bag_read_whole(tmp_path, original):
    path, data, _ = original
    broken = tmp_path / 'junk.mcap'
    broken.write_bytes(data + os.urandom(1 << 20))
    assert messages_of(broken) == messages_of(path)
    result = gait('bag', 'info', broken)
    assert result.returncode == 1
    assert f'{1 << 20} bytes after the end of the MCAP file (from byte {len(data)})' in \
        result.stdout, result.stdout


def test_recover_prints_the_lost_span_in_seconds(tmp_path, original):
    _, data, chunks = original
    damaged, _ = insert_one_byte(bytearray(data), chunks)
    broken = tmp_path / 'one.mcap'
    broken.write_bytes(damaged)
    result = gait('bag', 'recover', broken, tmp_path / 'out')
    assert result.returncode == 0, result.stderr
    times = [t for _, t in chunks[len(chunks) // 2][2]]
    after, before = min(times) - 10 ** 9 // RATE, max(times) + 10 ** 9 // RATE
    assert (f'lost: messages logged after {(after - T0) * 1e-9:.3f} s (log time {after} ns) '
            f'and before {(before - T0) * 1e-9:.3f} s (log time {before} ns)'
            in result.stdout), result.stdout
