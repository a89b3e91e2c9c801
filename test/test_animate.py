"""`gait animate` end to end: real subprocesses write real GIF/MP4 files, read back with Pillow."""

import time

from conftest import gait, python_env, REPO, SHARED
import numpy as np
from PIL import Image
import pytest

WIDTH, HEIGHT = 960, 336


def gif_frames(path):
    """Return (frame count, size, frame duration in ms) of a GIF as Pillow reads it."""
    with Image.open(path) as image:
        return image.n_frames, image.size, image.info.get('duration')


def one_line_error(result):
    assert result.returncode == 2, (result.returncode, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('gait animate: error:'), result.stderr
    return lines[0]


def test_a_planned_walk_makes_a_gif_of_duration_times_fps_frames(tmp_path):
    out, png = tmp_path / 'walk.gif', tmp_path / 'frame.png'
    started = time.monotonic()
    result = gait('animate', '--speed', '1.2', '--duration', '3', '--fps', '10', '--out', out,
                  '--frame-png', png)
    elapsed = time.monotonic() - started
    assert result.returncode == 0, result.stderr
    assert 'wrote 30 frames' in result.stdout
    assert gif_frames(out) == (30, (WIDTH, HEIGHT), 100)
    with Image.open(png) as frame:
        assert frame.size == (WIDTH, HEIGHT)
        pixels = np.asarray(frame.convert('RGB'))
    # The figure is drawn: the legs' colours are there, not a blank frame.
    assert (np.abs(pixels.astype(int) - (31, 119, 180)).sum(axis=2) < 30).sum() > 200
    assert (np.abs(pixels.astype(int) - (214, 39, 40)).sum(axis=2) < 30).sum() > 200
    assert elapsed < 60.0, elapsed


def test_a_speed_profile_runs_to_its_last_time(tmp_path):
    profile = tmp_path / 'ramp.csv'
    profile.write_text('t,speed\n0,0.8\n1.0,1.4\n2.5,1.4\n')
    subject = REPO / 'config/subjects/tall_subject.yaml'
    out = tmp_path / 'ramp.gif'
    result = gait('animate', '--profile', profile, '--subject', subject, '--fps', '8',
                  '--out', out)
    assert result.returncode == 0, result.stderr
    assert gif_frames(out)[:2] == (20, (WIDTH, HEIGHT))


def write_session_bag(directory, seconds=3.0, rate=100.0, topics=None):
    """Log a planned walk as the node logs it: setpoints, joints, cycle and phase (real MCAP)."""
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import serialize_message
    from saddle_planner import session
    from saddle_planner.bag.topics import Topic
    from saddle_planner.bag.writer_process import BagFiles
    from saddle_planner.model import SubjectParameters
    from saddle_planner.model.legs import DEFAULT_JOINT_NAMES, JOINT_ANGLES
    from saddle_planner.model.profiles import run_profile
    from saddle_planner.model.step import CYCLE
    from saddle_planner.node.fast_cdr import SetpointsCdr
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64, UInt8
    specs = topics or (session.COM_SETPOINT, session.LEFT_FOOT_SETPOINT,
                       session.RIGHT_FOOT_SETPOINT, session.JOINT_SETPOINTS,
                       session.PELVIS_SETPOINT, session.GAIT_CYCLE, session.GAIT_PHASE)
    pelvis = SetpointsCdr('')
    writer = BagFiles(directory, [Topic(f'/{spec.name}', spec.type_name) for spec in specs])
    times, values, phase, _, _ = run_profile(SubjectParameters(), [(0.0, 1.2)], rate, seconds)
    t0 = 1_700_000_000_000_000_000
    last_phase = None
    for t, row, code in zip(times, values, phase):
        stamp = t0 + int(round(t * 1e9))
        pose = PoseStamped()
        pose.header.stamp.sec, pose.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        messages = {}
        for spec, first in ((session.COM_SETPOINT, 0), (session.LEFT_FOOT_SETPOINT, 6),
                            (session.RIGHT_FOOT_SETPOINT, 10)):
            pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = \
                (float(v) for v in row[first:first + 3])
            messages[spec] = serialize_message(pose)
        joints = JointState(name=list(DEFAULT_JOINT_NAMES),
                            position=[float(v) for v in row[JOINT_ANGLES]])
        joints.header.stamp = pose.header.stamp
        messages[session.JOINT_SETPOINTS] = serialize_message(joints)
        messages[session.PELVIS_SETPOINT] = pelvis.pelvis(row.tolist(), *divmod(stamp, 10 ** 9))
        messages[session.GAIT_CYCLE] = serialize_message(Float64(data=float(row[CYCLE])))
        if code != last_phase:
            messages[session.GAIT_PHASE] = serialize_message(UInt8(data=int(code)))
            last_phase = code
        writer.write_batch([(f'/{spec.name}', data, stamp, stamp)
                            for spec, data in messages.items() if spec in specs])
    writer.close()
    assert not writer.error
    return directory


def test_a_logged_session_is_animated_from_its_setpoints(tmp_path):
    bag = write_session_bag(tmp_path / 'walk')
    out = tmp_path / 'session.gif'
    result = gait('animate', '--bag', bag, '--fps', '10', '--out', out)
    assert result.returncode == 0, result.stderr
    assert gif_frames(out) == (30, (WIDTH, HEIGHT), 100)
    clipped = tmp_path / 'first_second.gif'
    result = gait('animate', '--bag', bag, '--duration', '1', '--fps', '10', '--out', clipped)
    assert result.returncode == 0, result.stderr
    assert gif_frames(clipped)[0] == 10


def test_the_session_walk_poses_the_legs_as_the_planned_one():
    """The bag path rebuilds the planner's rows: legs from logged joints land on the feet."""
    import tempfile
    from saddle_planner.analysis.animation import session_walk
    from saddle_planner.model.legs import JOINT_ANGLES, leg_points, PELVIS_CENTRE
    from saddle_planner.model.profiles import run_profile
    with tempfile.TemporaryDirectory() as folder:
        import pathlib
        walk = session_walk(write_session_bag(pathlib.Path(folder) / 'walk', seconds=3.0))
    _, values, _, _, _ = run_profile(walk.subject, [(0.0, 1.2)], 100.0, 3.0)
    assert walk.angles.shape == (len(values), 11)
    assert np.abs(walk.centre - values[:, PELVIS_CENTRE]).max() < 1e-12
    assert np.abs(walk.angles - values[:, JOINT_ANGLES]).max() < 1e-9
    points = leg_points(walk.subject, walk.centre, walk.angles)
    for side, column in (('left', 6), ('right', 10)):
        error = np.abs(points[f'{side}_foot'] - values[:, column:column + 3])
        assert error.max() < 1e-3, (side, error.max())


def test_a_session_logged_before_the_pelvis_pose_is_drawn_with_the_old_pelvis(tmp_path):
    """No pelvis_setpoint: level, hip_drop below the CoM, turned by the rotation law."""
    from saddle_planner import session
    from saddle_planner.analysis.animation import session_walk
    from saddle_planner.model.legs import LegGeometry
    walk = session_walk(write_session_bag(tmp_path / 'old', seconds=2.0, topics=(
        session.COM_SETPOINT, session.JOINT_SETPOINTS, session.GAIT_CYCLE, session.GAIT_PHASE)))
    drop = LegGeometry.of(walk.subject).hip_drop
    assert np.abs(walk.centre[:, 2] - (walk.values[:, 2] - drop)).max() < 1e-12
    assert not walk.angles[:, 8:10].any() and np.abs(walk.angles[:, 10]).max() > 0.02


@pytest.mark.parametrize('args, message', [
    (['--speed', '1.2', '--duration', '2', '--out', 'walk.avi'], 'ending in .gif or .mp4'),
    (['--speed', '1.2', '--duration', '100', '--fps', '20', '--out', 'walk.gif'],
     '2000 frames; allowed: at most 1500'),
    (['--speed', '1.2', '--duration', '2', '--fps', '0', '--out', 'walk.gif'], '--fps'),
    (['--speed', '1.2', '--out', 'walk.gif'], 'needs --speed V --duration S'),
    (['--bag', 'absent_bag', '--out', 'walk.gif'], 'absent_bag'),
    (['--bag', 'x', '--speed', '1', '--out', 'walk.gif'], 'instead of --speed'),
])
def test_bad_arguments_are_one_line_and_exit_2(tmp_path, args, message):
    args = [str(tmp_path / a) if a.endswith(('.gif', '.avi', 'absent_bag')) else a
            for a in args]
    line = one_line_error(gait('animate', *args))
    assert message in line, line
    assert not list(tmp_path.glob('walk.*'))


def test_a_bag_without_the_session_topics_is_one_line(tmp_path):
    if not SHARED.is_dir():
        pytest.skip('shared/ fixtures not found')
    line = one_line_error(gait('animate', '--bag', SHARED / 'fixtures/rosbag2/talker',
                               '--out', tmp_path / 'walk.gif'))
    assert 'no com_setpoint, joint_setpoints, gait_cycle, gait_phase topics' in line, line


def test_a_session_logged_without_joints_is_one_line(tmp_path):
    from saddle_planner import session
    bag = write_session_bag(tmp_path / 'no_joints', seconds=1.0, topics=(
        session.COM_SETPOINT, session.GAIT_CYCLE, session.GAIT_PHASE))
    line = one_line_error(gait('animate', '--bag', bag, '--out', tmp_path / 'walk.gif'))
    assert 'no joint_setpoints topic' in line and 'joints.enabled' in line, line


def test_mp4_is_written_with_imageio_ffmpeg(tmp_path):
    pytest.importorskip('imageio_ffmpeg')
    out = tmp_path / 'walk.mp4'
    result = gait('animate', '--speed', '1.0', '--duration', '1', '--fps', '10', '--out', out)
    assert result.returncode == 0, result.stderr
    data = out.read_bytes()
    assert data[4:8] == b'ftyp' and b'avc1' in data[:4096] and len(data) > 5000


def test_mp4_without_an_ffmpeg_names_the_missing_package(tmp_path):
    blocker = tmp_path / 'blocked'
    blocker.mkdir()
    (blocker / 'imageio_ffmpeg.py').write_text("raise ImportError('blocked by the test')\n")
    env = python_env()
    env['PYTHONPATH'] = f'{blocker}:{env["PYTHONPATH"]}'
    env['PATH'] = str(tmp_path / 'no_bin')           # no ffmpeg on PATH either
    line = one_line_error(gait('animate', '--speed', '1.0', '--duration', '1', '--out',
                               tmp_path / 'walk.mp4', env=env))
    assert 'imageio-ffmpeg' in line and 'pip install imageio_ffmpeg' in line, line
    assert not (tmp_path / 'walk.mp4').exists()
