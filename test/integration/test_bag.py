"""
Session logs and bags: real node sessions, rosbag2's own fixture bags, three readers.

Also the session bag's files on a full disk (a tmpfs mounted for the test).
"""

import json
import os
import pathlib
import resource
import shutil
import signal
import subprocess
import sys

from conftest import gait, python_env, REPO
from geometry_msgs.msg import PoseStamped
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import pytest
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from ros_harness import ensure_rclpy, PlannerProcess, Probe, record_session, unique_namespace
from rosbags.highlevel import AnyReader
from saddle_planner.bag.reader import Bag
from saddle_planner.bag.topics import Topic
from saddle_planner.bag.writer_process import BagFiles
from std_msgs.msg import String
import yaml

pytestmark = pytest.mark.ros
REQUIRED = ['version', 'storage_identifier', 'duration', 'starting_time', 'message_count',
            'topics_with_message_count', 'relative_file_paths', 'compression_format',
            'compression_mode', 'files', 'custom_data', 'ros_distro']


@pytest.fixture(scope='module')
def session(tmp_path_factory):
    """Run a real 200 Hz session with speed commands, logged; keep what a subscriber got."""
    commands = [(speed, 0.8) for speed in (1.0, 1.2, float('nan'), 1.2)]
    return record_session(tmp_path_factory.mktemp('session'), commands,
                          '-p', 'rate_hz:=200.0', '-p', 'initial_speed:=0.8')


def stamp_ns(message):
    return message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec


def test_three_readers_agree_with_what_was_published(session):
    topic = f'{session["namespace"]}/com_setpoint'
    published = {stamp_ns(m): m.pose.position for m in session['received']}
    assert len(published) > 400
    files = sorted(session['bag'].glob('*.mcap'))
    from_mcap, from_rclpy = {}, {}
    for path in files:
        with open(path, 'rb') as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()])
            for schema, channel, message, decoded in reader.iter_decoded_messages(
                    topics=[topic]):
                from_mcap[stamp_ns(decoded)] = decoded.pose.position
                native = deserialize_message(message.data, PoseStamped)
                from_rclpy[stamp_ns(native)] = native.pose.position
                assert message.log_time == stamp_ns(native)
    from_rosbags = {}
    with AnyReader([session['bag']]) as reader:
        connections = [c for c in reader.connections if c.topic == topic]
        for connection, _, raw in reader.messages(connections=connections):
            decoded = reader.deserialize(raw, connection.msgtype)
            stamp = decoded.header.stamp.sec * 1_000_000_000 + decoded.header.stamp.nanosec
            from_rosbags[stamp] = decoded.pose.position
    assert set(from_mcap) == set(from_rclpy) == set(from_rosbags)
    assert set(published) <= set(from_rclpy)          # every message received was logged
    for stamp, position in published.items():
        for other in (from_mcap[stamp], from_rclpy[stamp], from_rosbags[stamp]):
            assert (other.x, other.y, other.z) == (position.x, position.y, position.z)


def test_metadata_yaml_has_every_field_rosbag2_requires(session):
    info = yaml.safe_load((session['bag'] / 'metadata.yaml').read_text())
    info = info['rosbag2_bagfile_information']
    assert all(key in info for key in REQUIRED), set(REQUIRED) - set(info)
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert info['ros_distro'] == 'jazzy'
    assert info['relative_file_paths'] == ['walk_0.mcap']
    assert info['message_count'] == sum(t['message_count']
                                        for t in info['topics_with_message_count'])
    for entry in info['topics_with_message_count']:
        metadata = entry['topic_metadata']
        assert set(metadata) == {'name', 'type', 'serialization_format', 'offered_qos_profiles',
                                 'type_description_hash'}
        assert metadata['serialization_format'] == 'cdr'
        assert isinstance(metadata['offered_qos_profiles'], list)
        assert metadata['type_description_hash'].startswith('RIHS01_')
    assert info['files'][0]['message_count'] == info['message_count']
    custom = info['custom_data']
    assert custom['saddle_planner.version'] and 'typical_adult' in custom[
        'saddle_planner.subject']
    assert json.loads(custom['saddle_planner.parameters'])['rate_hz'] == 200.0


def test_mcap_records_are_as_rosbag2_writes_them(session):
    with open(next(session['bag'].glob('*.mcap')), 'rb') as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        for channel in summary.channels.values():
            assert channel.message_encoding == 'cdr'
            assert set(channel.metadata) == {'offered_qos_profiles', 'topic_type_hash'}
            qos = yaml.safe_load(channel.metadata['offered_qos_profiles'])
            assert qos[0]['reliability'] in ('reliable', 'best_effort')
            assert qos[0]['deadline'] == {'sec': 9223372036, 'nsec': 854775807}
        for schema in summary.schemas.values():
            assert schema.encoding == 'ros2msg'
        pose = next(s for s in summary.schemas.values()
                    if s.name == 'geometry_msgs/msg/PoseStamped').data.decode()
        assert 'MSG: std_msgs/Header' in pose and 'MSG: geometry_msgs/Quaternion' in pose
        records = {m.name: m.metadata for m in reader.iter_metadata()}
    assert 'serialized_metadata' in records['rosbag2']
    assert yaml.safe_load(records['rosbag2']['serialized_metadata'])[
        'rosbag2_bagfile_information']['message_count'] > 0
    assert 'parameters' in records['saddle_planner']


def test_commands_are_logged_as_received(session):
    with AnyReader([session['bag']]) as reader:
        connections = [c for c in reader.connections
                       if c.topic == f'{session["namespace"]}/target_speed']
        values = [reader.deserialize(raw, c.msgtype).data
                  for c, _, raw in reader.messages(connections=connections)]
    assert len(values) == 4 and values[:2] == [1.0, 1.2]
    assert values[2] != values[2]                       # the NaN, logged as it came


def test_replan_of_a_fresh_session_is_zero(session):
    result = gait('replan', session['bag'])
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert len(lines) == 4                  # com, feet and (joints on by default) the pelvis
    for line in lines:
        assert 'largest deviation 0 m' in line, line
    pelvis = next(line for line in lines if line.startswith('pelvis_setpoint: '))
    assert float(pelvis.split('tilt/list/rotation ')[1].split()[0]) < 1e-12, pelvis


def test_bag_info_json_of_a_session(session):
    result = gait('bag', 'info', session['bag'], '--json')
    assert result.returncode == 0, result.stderr
    info = json.loads(result.stdout)
    counts = {t['name'].rsplit('/', 1)[-1]: t['count'] for t in info['topics']}
    assert counts['com_setpoint'] == counts['left_foot_setpoint'] >= len(session['received'])
    assert counts['pelvis_setpoint'] == counts['com_setpoint']      # joints on by default
    assert info['message_count'] == sum(t['count'] for t in info['topics'])
    assert info['duration_s'] > 3.0


def test_plot_of_a_session(session, tmp_path):
    result = gait('plot', '--bag', session['bag'], '--out', tmp_path)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / 'session.png').stat().st_size > 20000


@pytest.mark.parametrize('limit', ['log.max_bag_duration:=1.0', 'log.max_bag_size:=20000'])
def test_split(tmp_path, limit):
    ensure_rclpy()
    namespace = unique_namespace()
    probe = Probe(namespace)
    received = probe.subscribe('com_setpoint', PoseStamped)
    bag = tmp_path / 'split'
    process = PlannerProcess(tmp_path, namespace, '-p', 'rate_hz:=100.0', '-p',
                             f'log.directory:={bag}', '-p', limit)
    assert probe.spin_until(lambda: len(received) > 0, 20.0), process.output()
    probe.spin_for(3.5)
    assert process.stop() == 0
    probe.close()
    files = sorted(p.name for p in bag.glob('*.mcap'))
    assert len(files) >= 3 and files[0] == 'split_0.mcap'
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert len(info['files']) == len(files)
    with AnyReader([bag]) as reader:
        assert reader.message_count == info['message_count']


FIXTURES = {
    'talker': {'/topic': 10, '/rosout': 10},
    'wbag': {'AAA': 804, 'BBB': 742, 'CCC': 742, 'DDD': 753, 'EEE': 804, 'FFF': 772,
             'GGG': 731, 'HHH': 726},
    'cdr_test': {'/test_topic': 3, '/array_topic': 4},
    'only_topics.mcap': {'/parameter_events': 7},
}


@pytest.fixture
def fixtures(shared, tmp_path):
    copy = tmp_path / 'fixtures'
    shutil.copytree(shared / 'fixtures' / 'rosbag2', copy)
    return copy


@pytest.mark.parametrize('name', sorted(FIXTURES))
def test_fixture_info(fixtures, name):
    result = gait('bag', 'info', fixtures / name, '--json')
    assert result.returncode == 0, result.stderr
    info = json.loads(result.stdout)
    counts = {t['name']: t['count'] for t in info['topics'] if t['count']}
    assert counts == FIXTURES[name]
    assert info['message_count'] == sum(FIXTURES[name].values())
    text = gait('bag', 'info', fixtures / name)
    assert 'Messages:          ' + str(info['message_count']) in text.stdout


def message_type(name):
    from rcl_interfaces.msg import Log, ParameterEvent
    from test_msgs.msg import Arrays, BasicTypes
    return {'/topic': String, '/rosout': Log, '/parameter_events': ParameterEvent,
            '/test_topic': BasicTypes, '/array_topic': Arrays}.get(name, String)


def replay(bag, namespace, *extra, expect=0):
    topics = list(FIXTURES.get(pathlib.Path(bag).name, {}))
    remaps = [f'{t}:={namespace}/{t.strip("/")}' for t in topics]
    command = [sys.executable, '-m', 'saddle_planner.node.replay', str(bag),
               '--wait-for-subscribers', '10', *extra]
    if remaps:
        command += ['--remap', *remaps]
    return subprocess.Popen(command, env=python_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


@pytest.mark.parametrize('name', sorted(FIXTURES))
def test_fixture_replays_every_message(fixtures, name):
    ensure_rclpy()
    namespace = unique_namespace()
    probe = Probe(namespace)
    qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
    stores = {topic: probe.subscribe(f'{namespace}/{topic.strip("/")}', message_type(topic),
                                     qos) for topic in FIXTURES[name]}
    process = replay(fixtures / name, namespace, '--rate', '20')
    expected = FIXTURES[name]
    done = probe.spin_until(lambda: all(len(stores[t]) >= n for t, n in expected.items())
                            and process.poll() is not None, 60.0)
    output = process.communicate(timeout=30)[0]
    probe.close()
    assert done, (output, {t: len(s) for t, s in stores.items()})
    assert {t: len(s) for t, s in stores.items()} == expected
    assert process.returncode == (1 if name == 'only_topics.mcap' else 0), output
    if name == 'only_topics.mcap':
        assert 'rosbag2_interfaces/msg/WriteSplitEvent is not installed' in output


def test_replay_options(fixtures):
    ensure_rclpy()
    namespace = unique_namespace()
    probe = Probe(namespace)
    store = probe.subscribe(f'{namespace}/renamed', String)
    from rosgraph_msgs.msg import Clock
    clock = probe.subscribe('/clock', Clock,
                            QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    process = subprocess.Popen(
        [sys.executable, '-m', 'saddle_planner.node.replay', str(fixtures / 'talker'),
         '--topics', '/topic', '--remap', f'/topic:={namespace}/renamed',
         '--start-offset', '1.0', '--playback-duration', '2.0', '--rate', '2.0',
         '--clock', '50', '--wait-for-subscribers', '10'],
        env=python_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    probe.spin_until(lambda: process.poll() is not None, 30.0)
    output = process.communicate(timeout=10)[0]
    probe.spin_for(0.2)
    probe.close()
    assert process.returncode == 0, output
    # /topic has one message every ~0.5 s over 4.5 s: 1.0-3.0 s holds 4 or 5 of them.
    assert 3 <= len(store) <= 5, output
    assert len(clock) > 5


def test_replay_pause_and_resume_services(fixtures):
    from std_srvs.srv import Trigger
    ensure_rclpy()
    namespace = unique_namespace()
    probe = Probe(namespace)
    store = probe.subscribe(f'{namespace}/topic', String)
    process = subprocess.Popen(
        [sys.executable, '-m', 'saddle_planner.node.replay', str(fixtures / 'talker'),
         '--topics', '/topic', '--remap', f'/topic:={namespace}/topic', '--start-paused',
         '--wait-for-subscribers', '10', '--ros-args', '-r', f'__ns:={namespace}'],
        env=python_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        response = probe.call(Trigger, 'saddle_planner_replay/resume', Trigger.Request())
        assert response.success
        probe.spin_until(lambda: len(store) >= 2, 10.0)
        response = probe.call(Trigger, 'saddle_planner_replay/pause', Trigger.Request())
        assert response.message == 'paused'
        count = len(store)
        probe.spin_for(1.5)
        assert len(store) == count                    # nothing while paused
        probe.call(Trigger, 'saddle_planner_replay/toggle_paused', Trigger.Request())
        assert probe.spin_until(lambda: process.poll() is not None, 20.0)
        assert len(store) == 10
    finally:
        process.kill()
        process.communicate()
        probe.close()


@pytest.mark.parametrize('make, message', [
    (lambda d: d / 'absent', 'no such file or directory'),
    (lambda d: _write(d / 'not.mcap', b'hello, not a bag'), 'not an MCAP file'),
    (lambda d: _mkdir(d / 'empty'), 'an empty bag'),
    (lambda d: _truncate(d, 12), 'the bag holds no messages'),
])
def test_bad_bags(fixtures, tmp_path, make, message):
    path = make(tmp_path)
    for command in (['bag', 'info', path], ['replan', path]):
        result = gait(*command)
        assert result.returncode == 2 and 'Traceback' not in result.stderr
        assert message in result.stderr, result.stderr
    result = subprocess.run([sys.executable, '-m', 'saddle_planner.node.replay', str(path)],
                            capture_output=True, text=True, env=python_env(), timeout=60)
    assert result.returncode == 2 and message in result.stderr
    assert 'Traceback' not in result.stderr


def _write(path, data):
    path.write_bytes(data)
    return path


def _mkdir(path):
    path.mkdir()
    return path


def _truncate(directory, size):
    source = REPO.parent / 'shared/fixtures/rosbag2/talker/talker.mcap'
    path = directory / 'torn.mcap'
    path.write_bytes(source.read_bytes()[:size])
    return path


def test_replan_refuses_a_foreign_bag(fixtures):
    result = gait('replan', fixtures / 'talker')
    assert result.returncode == 2 and 'not a saddle_planner session' in result.stderr


def test_sigkill_loses_at_most_half_a_second(tmp_path):
    ensure_rclpy()
    namespace = unique_namespace()
    probe = Probe(namespace)
    received = probe.subscribe('com_setpoint', PoseStamped)
    bag = tmp_path / 'killed'
    process = PlannerProcess(tmp_path, namespace, '-p', 'rate_hz:=500.0', '-p',
                             f'log.directory:={bag}')
    assert probe.spin_until(lambda: len(received) > 0, 20.0), process.output()
    probe.spin_for(3.0)
    os.killpg(process.process.pid, signal.SIGKILL)
    process.process.wait(10)
    fastdds = os.path.join(os.path.dirname(sys.executable), 'fastdds')
    if os.path.exists(fastdds):          # SIGKILL leaves Fast DDS shared-memory files behind
        subprocess.run([fastdds, 'shm', 'clean'], capture_output=True, timeout=30)
    probe.spin_for(0.3)
    last_published = max(stamp_ns(m) for _, m in received)
    probe.close()
    result = gait('bag', 'info', bag, '--json')
    assert result.returncode == 0, result.stderr
    info = json.loads(result.stdout)
    assert info['torn']
    com = f'{namespace}/com_setpoint'
    from saddle_planner.bag.reader import Bag
    logged = [log for topic, _, _, log, _ in Bag(str(bag)).messages({com})]
    assert logged, 'nothing survived the kill'
    assert (last_published - max(logged)) * 1e-9 <= 0.5
    assert len(logged) >= 0.8 * 500 * 2.5
    recovered = tmp_path / 'recovered'
    result = gait('bag', 'recover', bag, recovered)
    assert result.returncode == 0, result.stderr
    with AnyReader([recovered]) as reader:
        assert reader.message_count == info['message_count']
    check = replay_count(bag, namespace + 'r', com)
    assert check == len(logged)


def replay_count(bag, namespace, topic):
    """
    Replay `topic` of `bag` and count what arrives.

    Played keep-all (an override): the recorded keep-last 1 may drop a sample under load before
    this subscriber acknowledges it, and every logged message is to be counted.
    """
    probe = Probe(namespace)
    store = probe.subscribe(f'{namespace}/replayed', PoseStamped, QoSProfile(
        history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE))
    overrides = pathlib.Path(bag).parent / f'{pathlib.Path(bag).name}-qos.yaml'
    overrides.write_text(f'{topic}:\n  history: keep_all\n  reliability: reliable\n')
    process = subprocess.Popen(
        [sys.executable, '-m', 'saddle_planner.node.replay', str(bag), '--topics', topic,
         '--remap', f'{topic}:={namespace}/replayed', '--qos-profile-overrides-path',
         str(overrides), '--wait-for-subscribers', '10'], env=python_env(), stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT, text=True)
    probe.spin_until(lambda: process.poll() is not None, 60.0)
    process.communicate(timeout=10)
    probe.spin_for(0.5)
    probe.close()
    return len(store)


def test_full_disk_leaves_setpoints_flowing(tmp_path, small_disk):
    from diagnostic_msgs.msg import DiagnosticArray
    ensure_rclpy()
    namespace = unique_namespace()
    probe = Probe(namespace)
    received = probe.subscribe('com_setpoint', PoseStamped)
    diagnostics = probe.subscribe('/diagnostics', DiagnosticArray)
    mount, limit = small_disk, None
    if mount is None:              # no mount here: a file-size limit on the node instead
        mount, limit = tmp_path, 300_000

    def preexec():
        if limit is not None:
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    process = PlannerProcess(tmp_path, namespace, '-p', 'rate_hz:=1000.0', '-p',
                             f'log.directory:={mount / "bag"}', preexec=preexec)
    try:
        assert probe.spin_until(lambda: len(received) > 0, 20.0), process.output()

        def failed():
            return any('LOGGING FAILED' in s.message for _, a in diagnostics for s in a.status)
        assert probe.spin_until(failed, 40.0), process.output()
        received.clear()
        probe.spin_for(2.0)
        stamps = sorted(stamp_ns(m) for _, m in received)
        assert len(stamps) > 1000                      # still ~1 kHz after the disk filled
        assert process.process.poll() is None
        assert 'LOGGING FAILED' in process.output()
        assert process.stop() == 0
        assert 'messages not logged' in process.output()
    finally:
        process.stop()
        probe.close()


def test_on_a_full_disk_written_is_what_is_on_disk_and_the_rest_is_dropped(small_disk):
    if small_disk is None:
        pytest.skip('mounting a tmpfs is not allowed here')
    writer = BagFiles(small_disk / 'bag', [Topic('/x', 'std_msgs/msg/Float64')])
    sent = 0
    while writer.error is None and sent < 40_000:    # incompressible: 256 KiB fills fast
        writer.write_batch([('/x', os.urandom(200), sent + i, sent + i) for i in range(50)])
        writer.flush()                              # as the writer process every flush_period
        sent += 50
    writer.write_batch([('/x', b'late', sent, sent)])
    sent += 1
    writer.close()
    assert writer.error and 'No space left on device' in writer.error, writer.error
    assert writer.written + writer.dropped == sent and writer.dropped > 0
    bag = Bag(str(small_disk / 'bag'))                 # torn: the footer never fitted
    assert not bag.damage and bag.message_count == writer.written > 0


def test_unwritable_log_directory_fails_configure(tmp_path):
    blocker = tmp_path / 'file'
    blocker.write_text('not a directory')
    process = PlannerProcess(tmp_path, unique_namespace(), '-p',
                             f'log.directory:={blocker}/bag')
    assert process.wait(20) == 2
    assert 'cannot create log directory' in process.output()


def test_existing_log_directory_fails_configure(tmp_path):
    process = PlannerProcess(tmp_path, unique_namespace(), '-p', f'log.directory:={tmp_path}')
    assert process.wait(20) == 2
    assert 'already exists' in process.output()


def test_optional_logging_runs_loudly_without_a_bag(tmp_path):
    ensure_rclpy()
    namespace = unique_namespace()
    probe = Probe(namespace)
    received = probe.subscribe('com_setpoint', PoseStamped)
    process = PlannerProcess(tmp_path, namespace, '-p', f'log.directory:={tmp_path}',
                             '-p', 'log.required:=false')
    try:
        assert probe.spin_until(lambda: len(received) > 10, 20.0), process.output()
        assert 'NOT LOGGING this session' in process.output()
    finally:
        process.stop()
        probe.close()


def test_logging_can_be_disabled(tmp_path):
    ensure_rclpy()
    namespace = unique_namespace()
    probe = Probe(namespace)
    received = probe.subscribe('com_setpoint', PoseStamped)
    process = PlannerProcess(tmp_path, namespace, '-p', 'log.enabled:=false')
    try:
        assert probe.spin_until(lambda: len(received) > 10, 20.0), process.output()
    finally:
        process.stop()
        probe.close()
    assert not list(tmp_path.glob('saddle_planner_*'))


def test_the_visualisation_is_logged_for_foxglove_and_rviz(session):
    """planned_path and gait_markers are in the bag at their rate, decodable by rosbags."""
    wanted = {f'{session["namespace"]}/planned_path': 'nav_msgs/msg/Path',
              f'{session["namespace"]}/gait_markers': 'visualization_msgs/msg/MarkerArray'}
    with AnyReader([session['bag']]) as reader:
        connections = [c for c in reader.connections if c.topic in wanted]
        assert {c.topic: c.msgtype for c in connections} == wanted
        seen = {topic: [] for topic in wanted}
        for connection, _, raw in reader.messages(connections=connections):
            seen[connection.topic].append(reader.deserialize(raw, connection.msgtype))
    paths = seen[f'{session["namespace"]}/planned_path']
    assert len(paths) >= 5            # 5 Hz over a session of more than 3 s
    assert any(len(path.poses) > 10 for path in paths)
    assert any(len(array.markers) == 3 for array in seen[f'{session["namespace"]}/gait_markers'])


def test_the_bag_holds_exactly_the_session_contracts_logged_topics(session):
    from saddle_planner import session as contract
    namespace = session['namespace']
    expected = {spec.resolved(namespace, contract.NODE_NAME): spec.type_name
                for spec in contract.LOGGED}
    from saddle_planner.bag.reader import Bag
    recorded = {name: info.type for name, info in Bag(str(session['bag'])).topics.items()}
    assert recorded == expected
