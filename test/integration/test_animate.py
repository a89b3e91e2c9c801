"""`gait animate` end to end: real subprocesses write real GIF/MP4 files, read back with Pillow."""

import time

from conftest import gait, python_env, REPO, SHARED
import numpy as np
from PIL import Image
import pytest
from session_bags import write_session_bag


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
