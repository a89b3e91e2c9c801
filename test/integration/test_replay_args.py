"""
`replay` arguments that tracebacked, hung or did nothing (issue 19, finding 3).

Every bad selection is one line and exit 2 before any node exists; a loop with nothing to play
is refused rather than spun; a looping replay ends on SIGTERM as on Ctrl-C.
"""

import shutil
import signal
import subprocess
import sys
import time

from conftest import python_env, REPO
from mcap.writer import Writer
import pytest
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64

pytestmark = pytest.mark.ros


@pytest.fixture
def talker(shared, tmp_path):
    """Return a copy of the rosbag2-recorded talker bag (/topic, about 4.5 s)."""
    copy = tmp_path / 'talker'
    shutil.copytree(shared / 'fixtures' / 'rosbag2' / 'talker', copy)
    return copy


def replay(*args, timeout=60):
    return subprocess.run([sys.executable, '-m', 'saddle_planner.node.replay', *map(str, args)],
                          capture_output=True, text=True, env=python_env(), timeout=timeout,
                          cwd=REPO)


def refused(result):
    """Assert exit 2 with one line on stderr, no traceback; return the line."""
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert result.returncode == 2, result.stderr
    assert 'Traceback' not in result.stderr and len(lines) == 1, result.stderr
    return lines[0]


@pytest.mark.parametrize('args, message', [
    (['--topics', '/nope'], '--topics /nope: no such topic in'),
    (['--topics', '/topic', '/nope2'], '--topics /nope2: no such topic'),
    (['--exclude-topics', '/nope'], '--exclude-topics /nope: no such topic'),
    (['--topics', '/topic', '--exclude-topics', '/topic'], 'leave no topic to play'),
    (['--remap', '/topic:=/bad name!'], 'not a valid topic name: topic name must not contain'),
    (['--remap', '/topic:=/x//y'], "must not contain repeated '/'"),
    (['--remap', '/topic:=/x/'], 'must not end with a forward slash'),
    (['--remap', '/topic:=1x'], 'must not start with a number'),
    (['--remap', ':=/x'], 'expected OLD:=NEW, both topic names'),
    (['--remap', '/topic:='], 'expected OLD:=NEW, both topic names'),
    (['--remap', '/nope:=/x'], '--remap /nope: no such topic'),
    (['--remap', '/topic:=/a', '/topic:=/b'], 'remapped twice'),
    (['--topics', 'bad//name'], "must not contain repeated '/'"),
    (['--start-offset', '50'], '--start-offset 50.0: past the end of the bag; allowed: 0 to'),
    (['--loop', '--start-offset', '50'], 'past the end of the bag'),
])
def test_bad_selections_are_one_line(talker, args, message):
    assert message in refused(replay(talker, *args))


@pytest.mark.parametrize('text, message', [
    ('/topic:\n  history: keep_sometimes\n', "/topic: history 'keep_sometimes'; allowed: "
     'keep_last, keep_all'),
    ('/topic:\n  depth: 0\n', '/topic: depth 0; allowed: an integer from 1 to 10000'),
    ('/topic:\n  deadline: {sec: 1, nsec: 0}\n', "/topic: policy 'deadline' cannot be "
     'overridden; allowed: history, depth, reliability, durability'),
    ('- /topic\n', 'expected a mapping of topic names to policies'),
    ('/topic: [\n', 'while parsing'),
    ('/nope:\n  history: keep_all\n', '--qos-profile-overrides-path /nope: no such topic'),
])
def test_bad_qos_overrides_are_one_line(talker, tmp_path, text, message):
    overrides = tmp_path / 'qos.yaml'
    overrides.write_text(text)
    assert message in refused(replay(talker, '--qos-profile-overrides-path', overrides))


def test_a_loop_over_an_empty_window_is_refused_not_spun(talker):
    start = time.monotonic()
    result = replay(talker, '--topics', '/topic', '--loop', '--start-offset', '0.25',
                    '--playback-duration', '0.0001', timeout=30)
    assert 'no message to play in the --playback-duration' in refused(result)
    assert time.monotonic() - start < 20


def test_a_looping_replay_ends_on_sigterm(talker):
    process = subprocess.Popen(
        [sys.executable, '-m', 'saddle_planner.node.replay', str(talker), '--loop',
         '--start-offset', '4.4', '--rate', '1000'],
        env=python_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(3.0)
        assert process.poll() is None, process.communicate()
        process.send_signal(signal.SIGTERM)
        _, stderr = process.communicate(timeout=10)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 0 and 'Traceback' not in stderr, stderr


def test_a_bag_of_only_schema_less_channels_is_one_line(tmp_path):
    path = tmp_path / 'none.mcap'
    with open(path, 'wb') as stream:
        writer = Writer(stream)
        writer.start(profile='ros2', library='test')
        channel = writer.register_channel('/none', 'cdr', 0)
        for i in range(10):
            writer.add_message(channel, i * 10_000_000, serialize_message(Float64(data=i)),
                               i * 10_000_000)
        writer.finish()
    line = refused(replay(path))
    assert 'nothing to play' in line and '/none' in line and 'no schema' in line
