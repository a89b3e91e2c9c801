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

import pytest
from saddle_planner.bag.reader import Bag
from saddle_planner.bag.tools import recover
from session_bags import insert, insert_one_byte, inside, messages_of


def expected_without(undamaged_bag, touched):
    """Return the undamaged bag's messages less those of the chunks at indexes `touched`."""
    path, _, chunks = undamaged_bag
    lost = set().union(*(chunks[i][2] for i in touched)) if touched else set()
    times = {t for _, t in lost}
    return collections.Counter({key: n for key, n in messages_of(path).items()
                                if key[1] not in times}), times


# Each mutation returns the damaged bytes and the indexes of the chunks it damaged.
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
        tmp_path, undamaged_bag, mutate):
    path, data, chunks = undamaged_bag
    damaged, touched = mutate(bytearray(data), chunks)
    broken = tmp_path / 'damaged.mcap'
    broken.write_bytes(damaged)
    expected, lost_times = expected_without(undamaged_bag, touched)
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


def test_an_exact_duplicate_chunk_is_dropped_and_reported(tmp_path, undamaged_bag):
    path, data, chunks = undamaged_bag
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
