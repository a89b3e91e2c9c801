"""
Hostile input: every case a careless integrator or a damaged file can produce (issue 8).

Each test reproduces one reported failure: lifecycle calls that crashed the node, parameter files
that applied silently to nobody, command floods, huge strings, speed limits that did not mean
what they said, writer faults, damaged bags and arguments that ended in tracebacks. Bounded in
time: every subprocess has a timeout, every node test a few seconds of walking.
"""

import os
import pathlib
import shutil
import struct
import subprocess
import sys
import tempfile
import time

from conftest import DEFAULT_SUBJECT, gait, python_env, REPO, TALL_SUBJECT
from geometry_msgs.msg import PoseStamped
from lifecycle_msgs.msg import Transition
from mcap.writer import CompressionType, Writer
import pytest
import rclpy
from rclpy.node import Node
from rclpy.serialization import serialize_message
from ros_harness import (change_state, lifecycle_state, output_once_publishing, PlannerProcess,
                         record_session)
from saddle_planner.bag.reader import Bag
from saddle_planner.bag.topics import Topic
from saddle_planner.bag.writer_process import BagWriterProcess
from saddle_planner.node.parameters import check_parameter_files, node_fully_qualified_name
from saddle_planner.parameter_file import load_subject_file, ParameterFileError, section_applies
from std_msgs.msg import Float64

pytestmark = pytest.mark.ros


def run(module, *args, timeout=120, cwd=None):
    """Run `python -m module args` (the node, replay; the command line is `gait`) to the end."""
    return subprocess.run([sys.executable, '-m', module, *map(str, args)], capture_output=True,
                          text=True, env=python_env(), timeout=timeout, cwd=cwd or REPO)


def one_clear_line(result):
    """Assert a refusal: non-zero exit, one line on stderr, no traceback."""
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert result.returncode != 0, result.stdout + result.stderr
    assert 'Traceback' not in result.stderr, result.stderr
    assert len(lines) == 1, result.stderr
    return lines[0]


def planner(*ros_args, timeout=30):
    """Run the planner executable to its end (it must refuse to start)."""
    return run('saddle_planner.node.main', '--ros-args', *ros_args, timeout=timeout)


# ---- lifecycle ------------------------------------------------------------------------------
def test_invalid_lifecycle_transitions_are_refused_and_setpoints_go_on(tmp_path, probe):
    received = probe.subscribe('com_setpoint', PoseStamped)
    process = PlannerProcess(tmp_path, probe.namespace, '-p', 'log.enabled:=false',
                             '-p', 'rate_hz:=100.0')
    try:
        assert probe.spin_until(lambda: len(received) > 0, 20.0), process.output()
        for invalid in (Transition.TRANSITION_CONFIGURE, Transition.TRANSITION_ACTIVATE,
                        Transition.TRANSITION_CLEANUP, Transition.TRANSITION_INACTIVE_SHUTDOWN,
                        Transition.TRANSITION_UNCONFIGURED_SHUTDOWN, 99):
            assert change_state(probe, invalid) is False, invalid
        count = len(received)
        probe.spin_for(0.5)
        assert len(received) > count, 'setpoints stopped after refused transitions'
        assert process.process.poll() is None, process.output()
        assert 'refused in state' in process.output()
        assert change_state(probe, Transition.TRANSITION_DEACTIVATE) is True
        assert change_state(probe, Transition.TRANSITION_DEACTIVATE) is False
        assert change_state(probe, Transition.TRANSITION_INACTIVE_SHUTDOWN) is True
        assert change_state(probe, Transition.TRANSITION_INACTIVE_SHUTDOWN) is False
        assert lifecycle_state(probe).label == 'finalized'
        assert process.process.poll() is None, 'the node died:\n' + process.output()
    finally:
        assert process.stop() == 0, process.output()
    assert 'Traceback' not in process.output() and 'RCLError' not in process.output()


def test_no_tick_runs_before_activation_has_finished(tmp_path, probe):
    output = output_once_publishing(tmp_path, probe, '-p', 'log.enabled:=false',
                                    '-p', 'rate_hz:=1000.0', setpoints=11)
    assert 'tick failed' not in output, output
    assert output.index('active: publishing setpoints') > output.index('configured:')


# ---- parameter files ------------------------------------------------------------------------
KEYS = ['saddle_planner', '/saddle_planner', '/**', '/clinic/saddle_planner',
        'clinic/saddle_planner', '/clinic/*', '/*/saddle_planner', '/**/saddle_planner',
        '/clinic/**', '/*', '/**/planner2', 'planner2', '/clinic/planner2',
        '/other/saddle_planner']
REMAPS = [[], ['-r', '__ns:=/clinic'], ['-r', '__node:=planner2'],
          ['-r', '__ns:=/clinic', '-r', '__node:=planner2'],
          ['-r', 'saddle_planner:__ns:=/clinic'], ['-r', 'other_node:__ns:=/clinic'],
          ['--remap', '__ns:=/clinic', '-r', '__name:=p3']]


@pytest.mark.parametrize('remap', REMAPS, ids=lambda r: ' '.join(r) or 'none')
def test_sections_are_matched_exactly_as_rclpy_applies_them(remap):
    """The file check's matching against real rclpy: same node name, same sections applied."""
    directory = pathlib.Path(tempfile.mkdtemp())
    try:
        for key in KEYS:
            path = directory / 'p.yaml'
            path.write_text(f'"{key}":\n  ros__parameters:\n    probe_value: 5\n')
            argv = ['planner', '--ros-args', '--params-file', str(path), *remap]
            context = rclpy.Context()
            rclpy.init(args=argv, context=context)
            try:
                node = Node('saddle_planner', context=context, enable_rosout=False,
                            start_parameter_services=False)
                applied = node.declare_parameter('probe_value', 1).value == 5
                name = node.get_fully_qualified_name()
                node.destroy_node()
            finally:
                rclpy.shutdown(context=context)
            assert node_fully_qualified_name(argv) == name, remap
            assert section_applies(key, name) == applied, (key, name)
    finally:
        shutil.rmtree(directory)


def test_a_file_for_another_node_name_is_refused_not_ignored():
    line = one_clear_line(planner('-r', '__ns:=/clinic', '--params-file', TALL_SUBJECT))
    assert 'no section applies to node /clinic/saddle_planner' in line
    line = one_clear_line(planner('-r', '__node:=planner2', '--params-file', TALL_SUBJECT))
    assert '/planner2' in line


def test_a_file_keyed_for_the_namespaced_node_applies_and_names_its_source(tmp_path, probe):
    text = TALL_SUBJECT.read_text().replace('saddle_planner:', f'{probe.namespace}/'
                                            'saddle_planner:', 1)
    path = tmp_path / 'clinic.yaml'
    path.write_text(text)
    output = output_once_publishing(tmp_path, probe, '--params-file', str(path),
                                    '-p', 'log.enabled:=false')
    subject = load_subject_file(TALL_SUBJECT)
    assert f"subject '{subject.name}' (h = {subject.body_height:g} m) from {path}" in output


def test_every_applying_section_is_checked_for_unknown_keys(tmp_path):
    path = tmp_path / 'two.yaml'
    path.write_text(DEFAULT_SUBJECT.read_text() + '/**:\n  ros__parameters:\n    rate_hzz: 5.0\n')
    line = one_clear_line(planner('--params-file', path))
    assert "section /**: unknown parameter 'rate_hzz'" in line
    with pytest.raises(ParameterFileError, match='rate_hzz'):
        check_parameter_files(['p', '--ros-args', '--params-file', str(path)])


def test_a_misspelt_command_line_parameter_is_refused():
    line = one_clear_line(planner('-p', 'max_sped:=0.8', '-p', 'log.enabled:=false'))
    assert "unknown parameter 'max_sped'" in line


@pytest.mark.parametrize('content, expected', [
    (b'saddle_planner:\n  ros__parameters:\n    frame_id: "\xff\xfeodom"\n', 'not UTF-8 text'),
    (b'base: &b 500.0\nsaddle_planner:\n  ros__parameters:\n    rate_hz: *b\n',
     'anchors and aliases'),
    (b'saddle_planner:\n  ros__parameters:\n    rate_hz: [1.0\n', 'not valid YAML'),
    (b'- just\n- a list\n', 'expected a mapping'),
])
def test_unparseable_parameter_files_are_one_line(tmp_path, content, expected):
    path = tmp_path / 'bad.yaml'
    path.write_bytes(content)
    assert expected in one_clear_line(planner('--params-file', path))


def test_huge_string_parameters_are_refused_shortly(tmp_path):
    path = tmp_path / 'huge.yaml'
    huge = 'x' * 1_000_000
    path.write_text(DEFAULT_SUBJECT.read_text().replace('typical_adult', huge))
    line = one_clear_line(planner('--params-file', path))
    assert 'too long; allowed: at most 128 characters' in line and len(line) < 400
    line = one_clear_line(planner('-p', f'frame_id:={"f" * 5000}', '-p', 'log.enabled:=false'))
    assert 'frame_id' in line and 'too long' in line and len(line) < 400


# ---- speed limits ---------------------------------------------------------------------------
def test_max_speed_below_the_feasible_range_is_refused_at_start():
    line = one_clear_line(planner('-p', 'max_speed:=0.05', '-p', 'log.enabled:=false'))
    assert 'max_speed: 0.05 m/s is below the feasible minimum' in line


def test_default_parameters_start_without_a_warning(tmp_path, probe):
    output = output_once_publishing(tmp_path, probe, '-p', 'log.enabled:=false')
    assert '[WARN]' not in output, output


# ---- command floods and shutdown ------------------------------------------------------------
def test_a_command_flood_never_stops_setpoints(tmp_path, probe):
    received = probe.subscribe('com_setpoint', PoseStamped)
    bag = tmp_path / 'flood'
    process = PlannerProcess(tmp_path, probe.namespace, '-p', 'rate_hz:=500.0',
                             '-p', f'log.directory:={bag}')
    flooder = subprocess.Popen(
        [sys.executable, str(REPO / 'bench' / 'flood.py'), f'{probe.namespace}/target_speed',
         '5000', '2.0'], env=python_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        assert probe.spin_until(lambda: len(received) > 0, 20.0), process.output()
        start = len(received)
        probe.spin_until(lambda: flooder.poll() is not None, 30.0)
        assert flooder.returncode == 0, flooder.stdout.read()
        probe.spin_for(0.5)
        assert len(received) - start > 200, 'setpoints stopped during the flood'
        assert process.process.poll() is None, process.output()
    finally:
        flooder.kill()
        assert process.stop() == 0, process.output()
    topics = Bag(str(bag)).topics
    assert topics[f'{probe.namespace}/target_speed'].count > 1000   # logged as received
    assert 'commands/s; dropping' in process.output()


def test_shutdown_while_walking_walks_to_standing_without_a_gap(tmp_path, probe):
    received = probe.subscribe('com_setpoint', PoseStamped)
    bag = tmp_path / 'shutdown'
    process = PlannerProcess(tmp_path, probe.namespace, '-p', 'rate_hz:=200.0',
                             '-p', f'log.directory:={bag}', '-p', 'command_timeout:=0.0')
    try:
        assert probe.spin_until(lambda: len(received) > 0, 20.0), process.output()
        probe.spin_for(1.5)
        assert change_state(probe, Transition.TRANSITION_ACTIVE_SHUTDOWN) is True
    finally:
        assert process.stop() == 0, process.output()
    com = f'{probe.namespace}/com_setpoint'
    times = [log for topic, _, _, log, _ in Bag(str(bag)).messages({com})]
    gaps = [b - a for a, b in zip(times, times[1:])]
    assert len(times) > 300
    # The walk to standing takes several steps; the largest gap in the logged stream must be a
    # VM stall (docs/performance.md: up to ~150 ms here), never the 330 ms seen before.
    assert max(gaps) < 0.2e9, max(gaps)
    phases = [m for topic, _, m, _, _ in Bag(str(bag)).messages({f'{probe.namespace}/gait_phase'})]
    assert phases[-1][-1] == 0, 'did not end standing'


# ---- the session writer ---------------------------------------------------------------------
def test_writer_refuses_an_unregistered_topic_and_any_fault_is_reported(tmp_path):
    writer = BagWriterProcess(tmp_path / 'bag', [Topic('/x', 'std_msgs/msg/Float64')],
                              flush_period=0.05)
    with pytest.raises(ValueError, match="topic '/nope' was not registered"):
        writer.write('/nope', b'', 1)
    writer.write('/x', serialize_message(Float64(data=1.0)), 1_000)
    writer.write('/x', None, 2_000)          # a fault inside the writer process (not an OSError)
    writer.write('/x', serialize_message(Float64(data=2.0)), 3_000)
    deadline = time.monotonic() + 5.0
    while writer.error is None and time.monotonic() < deadline:
        time.sleep(0.01)
    assert writer.error and writer.error.startswith('writer fault: TypeError'), writer.error
    writer.write('/x', serialize_message(Float64(data=3.0)), 4_000)
    assert writer.dropped >= 2
    writer.close()
    assert not writer.alive


# ---- damaged bags ---------------------------------------------------------------------------
@pytest.fixture(scope='module')
def session_bag(tmp_path_factory):
    """Run a real 200 Hz session of a few seconds with a speed change, logged by the node."""
    session = record_session(tmp_path_factory.mktemp('hostile_session'),
                             [(None, 1.0), (1.3, 2.0)], '-p', 'rate_hz:=200.0',
                             '-p', 'initial_speed:=1.0', '-p', 'command_timeout:=0.0')
    return session['bag'] / 'walk_0.mcap'


def chunks_of(data):
    """Return (offset, length) of every chunk record in an MCAP file's bytes."""
    found, pos = [], 8
    while pos < len(data) - 8:
        opcode, length = data[pos], struct.unpack_from('<Q', data, pos + 1)[0]
        if opcode == 6:
            found.append((pos, length))
        if opcode in (2, 15):
            break
        pos += 9 + length
    return found


def damaged_copy(source, directory, mutate):
    data = bytearray(source.read_bytes())
    mutate(data, chunks_of(data))
    target = directory / 'damaged.mcap'
    target.write_bytes(data)
    return target


def flip_inside_chunk(data, chunks, count=64):
    offset, length = chunks[len(chunks) // 2]
    middle = offset + 9 + length // 2
    for k in range(count):
        data[middle + k] ^= 0x5A


def break_chunk_length(data, chunks):
    offset, _ = chunks[len(chunks) // 2]
    data[offset + 5] ^= 0x3C


@pytest.mark.parametrize('mutate', [flip_inside_chunk, break_chunk_length])
@pytest.mark.parametrize('command', ['replay', 'replan', 'plot', 'info', 'recover'])
def test_a_damaged_bag_gets_one_line_from_every_tool(tmp_path, session_bag, mutate, command):
    bag = damaged_copy(session_bag, tmp_path, mutate)
    if command == 'replay':
        result = run('saddle_planner.node.replay', bag, '--rate', '100')
    elif command == 'replan':
        result = gait('replan', bag)
    elif command == 'plot':
        result = gait('plot', '--bag', bag, '--out', tmp_path / 'plots')
    elif command == 'info':
        result = gait('bag', 'info', bag)
        assert 'Damaged:' in result.stdout
    else:
        out = tmp_path / 'recovered'
        result = gait('bag', 'recover', bag, out)
        assert result.returncode == 0, result.stderr
        assert 'skipped: damaged.mcap: ' in result.stdout
        original, recovered = Bag(str(session_bag)), Bag(str(out))
        assert recovered.damage == [] and not recovered.torn
        assert 0.5 * original.message_count < recovered.message_count < original.message_count
        again = gait('replan', out)       # the salvaged copy is usable
        assert again.returncode == 0, again.stderr
        return
    line = one_clear_line(result)
    assert 'damaged' in line, line


def test_crc_catches_garbage_that_still_decompresses(tmp_path):
    """Bytes flipped in an uncompressed chunk parse fine; only the chunk CRC shows the damage."""
    path = tmp_path / 'plain.mcap'
    with open(path, 'wb') as stream:
        writer = Writer(stream, chunk_size=4096, compression=CompressionType.NONE)
        writer.start(profile='ros2', library='test')
        schema = writer.register_schema('std_msgs/msg/Float64', 'ros2msg', b'float64 data\n')
        channel = writer.register_channel('/x', 'cdr', schema)
        for i in range(2000):
            writer.add_message(channel, i * 1000, serialize_message(Float64(data=float(i))),
                               i * 1000)
        writer.finish()
    data = bytearray(path.read_bytes())
    offset, length = chunks_of(data)[3]
    for k in range(8):
        data[offset + 9 + length - 40 + k] ^= 0xFF
    path.write_bytes(data)
    bag = Bag(str(path))
    assert any('Chunk' in line or 'crc' in line.lower() for line in bag.damage), bag.damage
    values = [struct.unpack_from('<d', m[2], 4)[0] for m in bag.messages()]
    assert values and all(v == int(v) and 0 <= v < 2000 for v in values)
    assert len(values) < 2000
    line = one_clear_line(gait('replan', path))
    assert 'is damaged' in line


def test_binary_metadata_yaml_and_missing_schemas_are_handled(tmp_path, session_bag):
    bag = tmp_path / 'bag'
    bag.mkdir()
    shutil.copy(session_bag, bag / 'bag_0.mcap')
    (bag / 'metadata.yaml').write_bytes(os.urandom(512) + b'\xff\xfe')
    info = gait('bag', 'info', bag)
    assert info.returncode == 0, info.stderr
    # A channel without a schema and one of a type that is not installed.
    odd = tmp_path / 'odd.mcap'
    with open(odd, 'wb') as stream:
        writer = Writer(stream)
        writer.start(profile='ros2', library='test')
        alien = writer.register_schema('alien_msgs/msg/Probe', 'ros2msg', b'int32 x\n')
        known = writer.register_schema('std_msgs/msg/Float64', 'ros2msg', b'float64 data\n')
        channels = [writer.register_channel('/none', 'cdr', 0),
                    writer.register_channel('/alien', 'cdr', alien),
                    writer.register_channel('/known', 'cdr', known)]
        for i in range(30):
            for channel in channels:
                writer.add_message(channel, 10_000_000 * i, serialize_message(Float64(data=i)),
                                   10_000_000 * i)
        writer.finish()
    recovered = tmp_path / 'recovered'
    result = gait('bag', 'recover', odd, recovered)
    assert result.returncode == 0, result.stderr
    assert {t.name: t.count for t in Bag(str(recovered)).topics.values()} == {
        '/none': 30, '/alien': 30, '/known': 30}
    replay = run('saddle_planner.node.replay', odd, '--rate', '50')
    assert replay.returncode == 1 and 'Traceback' not in replay.stderr, replay.stderr
    assert 'alien_msgs/msg/Probe is not installed' in replay.stderr
    assert '(no schema recorded)' in replay.stderr
    assert 'published 30 messages' in replay.stderr


def test_plot_of_a_topic_with_the_wrong_type_is_one_line(tmp_path):
    path = tmp_path / 'wrong.mcap'
    with open(path, 'wb') as stream:
        writer = Writer(stream)
        writer.start(profile='ros2', library='test')
        schema = writer.register_schema('std_msgs/msg/Float64', 'ros2msg', b'float64 data\n')
        channel = writer.register_channel('/s/com_setpoint', 'cdr', schema)
        for i in range(10):
            writer.add_message(channel, i, serialize_message(Float64(data=i)), i)
        writer.finish()
    line = one_clear_line(gait('plot', '--bag', path, '--out', tmp_path))
    assert "type 'std_msgs/msg/Float64'; expected geometry_msgs/msg/PoseStamped" in line


@pytest.mark.parametrize('arguments, expected', [
    (['--start-offset', '1e308'], '--start-offset'),
    (['--start-offset', 'nan'], '--start-offset'),
    (['--playback-duration', 'inf'], '--playback-duration'),
    (['--rate', '0'], '--rate'),
    (['--clock', '-1'], '--clock'),
    (['--rate', 'fast'], 'invalid float value'),
])
def test_replay_arguments_out_of_range_are_one_line(session_bag, arguments, expected):
    line = one_clear_line(run('saddle_planner.node.replay', session_bag, *arguments))
    assert expected in line


@pytest.mark.parametrize('arguments', [
    ['--speed', '1.0', '--duration', '1e9'],
    ['--speed', '1.0', '--duration', '2000', '--rate', '1000'],
    ['--speeds'],
])
def test_generate_refuses_runs_it_cannot_hold(tmp_path, arguments):
    line = one_clear_line(gait('generate', *arguments, '--out', tmp_path / 'x.csv'))
    assert 'error' in line


def test_generate_refuses_a_profile_ending_far_away(tmp_path):
    profile = tmp_path / 'far.csv'
    profile.write_text('t,speed\n0,1.0\n1e9,0\n')
    line = one_clear_line(gait('generate', '--profile', profile, '--out', tmp_path / 'x.csv'))
    assert 'at most 1,000,000' in line
