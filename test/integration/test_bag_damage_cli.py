"""
Damaged bags through the `gait bag` commands (issue 19, finding 2).

Junk appended is reported by `gait bag info` (exit 1) while the bag is read whole, and `gait
bag recover` prints each span lost in seconds. Recovery itself: unit/bag/test_bag_damage.py.
"""

import os

from conftest import gait
from session_bags import insert_one_byte, messages_of, RATE, T0


def test_trailing_junk_is_reported_and_the_bag_read_whole(tmp_path, undamaged_bag):
    path, data, _ = undamaged_bag
    broken = tmp_path / 'junk.mcap'
    broken.write_bytes(data + os.urandom(1 << 20))
    assert messages_of(broken) == messages_of(path)
    result = gait('bag', 'info', broken)
    assert result.returncode == 1
    assert f'{1 << 20} bytes after the end of the MCAP file (from byte {len(data)})' in \
        result.stdout, result.stdout


def test_recover_prints_the_lost_span_in_seconds(tmp_path, undamaged_bag):
    _, data, chunks = undamaged_bag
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
