"""The `gait` command line end to end, in real subprocesses on real files."""

import csv
import json
import subprocess
import sys

from conftest import gait, GAIT_COMMANDS, GAIT_TIMEOUT, python_env, REPO
import numpy as np
import pytest


def test_help_lists_the_commands():
    result = gait('--help')
    assert result.returncode == 0
    for command in GAIT_COMMANDS:
        assert command in result.stdout


#: A child Python that runs `gait table` with a function the library calls replaced by a
#: faulty one.
FAULTY = """
import sys
import saddle_planner.analysis.gait_table as table
from saddle_planner.model import InfeasibleGait


def faulty(*args, **kwargs):
    raise {error}('a fault inside the library')


table.{function} = faulty
from saddle_planner.cli.gait import main
sys.exit(main(['table', '--speeds', '1.0']))
"""


def run_faulty(function, error):
    return subprocess.run([sys.executable, '-c', FAULTY.format(function=function, error=error)],
                          capture_output=True, text=True, env=python_env(), cwd=REPO,
                          timeout=GAIT_TIMEOUT)


@pytest.mark.parametrize('error', ['ValueError', 'RuntimeError', 'KeyError'])
def test_a_fault_inside_the_library_is_exit_1_with_its_traceback_not_an_input_error(error):
    """A plain ValueError from inside used to be reported as bad input (exit 2)."""
    result = run_faulty('gait_parameters', error)
    assert result.returncode == 1, result.stderr
    assert 'Traceback (most recent call last)' in result.stderr and 'in faulty' in result.stderr
    last = result.stderr.strip().splitlines()[-1]
    assert last.startswith('gait table: internal error') and f'{error}: ' in last, last
    assert 'a fault inside the library' in last and 'please report it' in last, last
    assert 'gait table: error:' not in result.stderr


def test_an_input_error_from_inside_the_library_is_still_exit_2_in_one_line():
    result = run_faulty('feasible_speed_range', 'InfeasibleGait')
    assert result.returncode == 2, result.stderr
    assert result.stderr == 'gait table: error: a fault inside the library\n'


def test_table_json():
    result = gait('table', '--speeds', '0.6,1.4,2.2', '--json', '--subject',
                  REPO / 'config/subjects/paper.yaml')
    assert result.returncode == 0, result.stderr
    rows = json.loads(result.stdout)
    keys = {'speed', 't_step', 'cadence', 'step_length', 'step_width', 'a_y', 'a_z', 't_hs0',
            'z_max', 'double_support_pct', 'stance_pct', 'feasible'}
    assert all(keys <= set(row) for row in rows)
    assert [row['speed'] for row in rows] == [0.6, 1.4, 2.2]
    assert [row['feasible'] for row in rows] == [True, True, False]
    assert rows[1]['t_step'] == pytest.approx(0.41998, abs=1e-5)
    assert rows[0]['a_y'] > rows[1]['a_y'] > rows[2]['a_y']
    assert rows[0]['stance_pct'] > rows[1]['stance_pct'] > rows[2]['stance_pct']


def test_table_text_with_a_subject_file_and_the_dimensional_law():
    result = gait('table', '--subject', REPO / 'config/subjects/tall_subject.yaml',
                  '--a-y-law', 'dimensional')
    assert result.returncode == 0, result.stderr
    assert 'tall_subject_example' in result.stdout and 'dimensional' in result.stdout
    rows = [line for line in result.stdout.splitlines() if line.startswith('     ')]
    assert len(rows) == 5


def test_bad_subject_file_is_one_clear_line(tmp_path, write_subject, subject):
    path = write_subject(dict(subject.as_dict(), body_height=2))
    result = gait('table', '--subject', path)
    assert result.returncode == 2
    assert 'Traceback' not in result.stderr
    assert 'subject.body_height: expected a float (write 2.0, not 2)' in result.stderr


def test_bad_speeds_name_the_item():
    result = gait('table', '--speeds', '1.0,fast')
    assert result.returncode == 2 and "--speeds: 'fast' is not a number" in result.stderr


def read_csv(path):
    with open(path) as stream:
        rows = list(csv.DictReader(stream))
    return rows


def test_generate_constant_speed(tmp_path):
    out = tmp_path / 'walk.csv'
    result = gait('generate', '--speed', '1.2', '--duration', '8', '--rate', '200', '--out', out)
    assert result.returncode == 0, result.stderr
    rows = read_csv(out)
    assert list(rows[0]) == ['t', 'com_x', 'com_y', 'com_z', 'com_vx', 'com_vy', 'com_vz',
                             'left_x', 'left_y', 'left_z', 'left_pitch', 'right_x', 'right_y',
                             'right_z', 'right_pitch', 'phase', 'speed', 'pelvis_x', 'pelvis_y',
                             'pelvis_z', 'left_hip_flexion', 'left_hip_abduction',
                             'left_knee_flexion', 'left_ankle_dorsiflexion', 'right_hip_flexion',
                             'right_hip_abduction', 'right_knee_flexion',
                             'right_ankle_dorsiflexion', 'pelvis_tilt', 'pelvis_list',
                             'pelvis_rotation', 'com_yaw', 'left_yaw', 'right_yaw']
    assert len(rows) == 1601
    # Joint angles in rad: the knee flexes in swing, as the legs' IK of the same row says.
    knee = np.array([float(r['left_knee_flexion']) for r in rows])
    assert 0.9 < knee.max() < 1.3 and knee.min() > -0.1
    # The pelvis: walks with the CoM (its lead over it small), below it, turning and listing.
    pelvis_x = np.array([float(r['pelvis_x']) for r in rows])
    com_x = np.array([float(r['com_x']) for r in rows])
    assert np.abs(pelvis_x - com_x).max() < 0.05
    assert all(float(r['pelvis_z']) < float(r['com_z']) for r in rows)
    rotation = np.array([float(r['pelvis_rotation']) for r in rows[800:]])
    assert 0.05 < rotation.max() < 0.15 and -0.15 < rotation.min() < -0.05
    assert np.ptp([float(r['pelvis_list']) for r in rows[800:]]) > 0.02
    x = np.array([float(r['com_x']) for r in rows])
    vx = np.array([float(r['com_vx']) for r in rows])
    assert np.diff(x).min() >= -1e-9 and np.abs(np.diff(x)).max() < 1.3 / 200
    assert vx[-1] == pytest.approx(1.2, abs=1e-6)      # reached the commanded speed
    assert {r['phase'] for r in rows} >= {'double_support', 'left_support', 'right_support'}


def test_generate_profile_with_stop(tmp_path):
    profile = tmp_path / 'profile.csv'
    profile.write_text('t,speed\n0.0,0.6\n3.0,1.6\n9.0,0.6\n13.0,0.0\n20.0,0.0\n')
    out = tmp_path / 'profile_out.csv'
    result = gait('generate', '--profile', profile, '--out', out)
    assert result.returncode == 0, result.stderr
    rows = read_csv(out)
    assert rows[-1]['phase'] == 'standing'
    assert float(rows[-1]['com_vx']) == 0.0
    assert max(float(r['speed']) for r in rows) == pytest.approx(1.6)
    columns = {k: np.array([float(r[k]) for r in rows])
               for k in ('t', 'com_z', 'com_vz', 'left_z', 'right_x')}
    # No jumps at 100 Hz: no step bigger than the CoM's own vertical speed allows.
    step = np.abs(np.diff(columns['com_z']))
    allowed = np.abs(columns['com_vz']).max() * np.diff(columns['t']) * 1.05 + 1e-6
    assert np.all(step <= allowed)
    assert np.abs(np.diff(columns['left_z'])).max() < 0.02


def test_generate_a_turning_profile_old_rows_walking_straight(tmp_path):
    profile = tmp_path / 'turn.csv'
    # A t,speed row among t,speed,yaw_rate ones walks straight (yaw rate 0); 3 rad/s is beyond
    # the default subject's turn limits and reported clamped.
    profile.write_text('t,speed,yaw_rate\n0.0,1.0,0.25\n8.0,1.0\n12.0,1.0,3.0\n14.0,0.0,0.0\n'
                       '20.0,0.0,0.0\n')
    out = tmp_path / 'turn_out.csv'
    result = gait('generate', '--profile', profile, '--rate', '200', '--out', out)
    assert result.returncode == 0, result.stderr
    assert 'at t = 12.0 s: yaw_rate: 3.0 rad/s is beyond the turn limit' in result.stderr
    rows = read_csv(out)
    t = np.array([float(r['t']) for r in rows])
    yaw = {k: np.array([float(r[k]) for r in rows])
           for k in ('com_yaw', 'left_yaw', 'right_yaw')}
    turning = (t > 4.0) & (t < 8.0)          # 1.0 m/s at 0.25 rad/s, steady
    assert np.polyfit(t[turning], yaw['com_yaw'][turning], 1)[0] == pytest.approx(0.25,
                                                                                  rel=0.02)
    straight = (t > 10.0) & (t < 12.0)       # the t,speed row: straight again
    assert np.ptp(yaw['com_yaw'][straight]) < 1e-6
    assert rows[-1]['phase'] == 'standing'
    assert yaw['left_yaw'][-1] == yaw['right_yaw'][-1] == yaw['com_yaw'][-1] > 1.0


def test_plot_a_turning_profile_from_above(tmp_path):
    profile = tmp_path / 'turn.csv'
    profile.write_text('t,speed,yaw_rate\n0.0,0.8,0.3\n12.0,0.0,0.0\n16.0,0.0,0.0\n')
    result = gait('plot', '--profile', profile, '--out', tmp_path / 'figures')
    assert result.returncode == 0, result.stderr
    png = tmp_path / 'figures' / 'walk_transverse.png'
    assert result.stdout.strip() == str(png) and png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    both = gait('plot', '--profile', profile, '--bag', tmp_path, '--out', tmp_path)
    assert both.returncode == 2 and 'give one' in both.stderr


def test_generate_clamped_command_is_reported(tmp_path):
    out = tmp_path / 'fast.csv'
    result = gait('generate', '--speed', '2.2', '--duration', '2', '--out', out)
    assert result.returncode == 0
    assert 'clamped' in result.stderr and '2.2' in result.stderr


@pytest.mark.parametrize('content, message', [
    ('t,speed\n0.0,1.0\nx,1.0\n', 'profile.csv:3: `t,speed[,yaw_rate]` must be numbers'),
    ('t,speed\n1.0,1.0\n0.5,1.0\n', 'profile.csv:3: t = 0.5 goes back in time'),
    ('0.0,-1.0\n', "profile.csv:1: speed = '-1.0'"),
    ('0.0,1.0,0.3,4\n', 'profile.csv:1: expected two fields `t,speed` or three '
                        '`t,speed,yaw_rate`, got 4'),
    ('t,speed,yaw_rate\n0.0,1.0,0.1\n2.0,1.0,nan\n', "profile.csv:3: yaw_rate = 'nan'"),
    ('t,speed\n', 'no `t,speed` rows'),
])
def test_generate_bad_profile(tmp_path, content, message):
    profile = tmp_path / 'profile.csv'
    profile.write_text(content)
    result = gait('generate', '--profile', profile, '--out', tmp_path / 'o.csv')
    assert result.returncode == 2 and 'Traceback' not in result.stderr
    assert message in result.stderr


def test_a_profile_not_utf8_is_one_line_exit_2(tmp_path):
    profile = tmp_path / 'profile.csv'
    profile.write_bytes(b't,speed\n0,1.0\n2,1.5\xb5\n')
    result = gait('generate', '--profile', profile, '--out', tmp_path / 'o.csv')
    assert result.returncode == 2, result.stderr
    assert result.stderr == (f'gait generate: error: {profile}: not UTF-8 text (byte 19); '
                             f'allowed: a `t,speed` CSV saved as UTF-8\n')


def test_generate_needs_speed_or_profile(tmp_path):
    result = gait('generate', '--out', tmp_path / 'o.csv')
    assert result.returncode == 2 and '--speed V --duration S, or --profile FILE' in result.stderr


def test_generate_unwritable_output(tmp_path):
    result = gait('generate', '--speed', '1.0', '--duration', '1',
                  '--out', tmp_path / 'missing' / 'o.csv')
    assert result.returncode == 2 and '--out: cannot write' in result.stderr


def test_plot_writes_pngs(tmp_path):
    result = gait('plot', '--speeds', '0.6,1.4,2.2', '--out', tmp_path / 'figures')
    assert result.returncode == 0, result.stderr
    paths = result.stdout.split()
    names = [p.rsplit('/', 1)[-1] for p in paths]
    assert names == ['com_planes.png', 'foot_trajectories.png', 'gait_phases.png',
                     'joint_angles.png', 'pelvis.png']
    for path in paths:
        data = open(path, 'rb').read()
        assert data[:8] == b'\x89PNG\r\n\x1a\n' and len(data) > 20000


@pytest.mark.parametrize('script', ['gait', 'planner', 'replay', 'speed_profile'])
def test_the_venv_has_the_console_scripts(script):
    """scripts/setup_venv.sh installs the tree editable, so the README's commands exist."""
    path = REPO / '.venv' / 'bin' / script
    if not path.parent.is_dir() or sys.prefix != str(REPO / '.venv'):
        pytest.skip('not running in the repository venv')
    assert path.is_file(), f'{path} missing: scripts/setup_venv.sh did not install the tree'
    if script in ('gait', 'speed_profile', 'replay'):
        result = subprocess.run([str(path), '--help'], capture_output=True, text=True,
                                env=python_env(), timeout=60)
        assert result.returncode == 0 and 'usage:' in result.stdout, result.stderr


def test_generate_help_shows_defaults_and_the_alternatives():
    result = gait('generate', '--help')
    assert result.returncode == 0
    text = result.stdout
    assert '(--speed M/S --duration S | --profile FILE)' in text
    assert '(default: 100.0)' in text and 'SI units' in text
    assert 'instead of --profile' in text
    both = gait('generate', '--speed', '1.0', '--duration', '2', '--profile', 'p.csv', '--out',
                'x.csv')
    assert both.returncode == 2
    assert both.stderr.strip() == ('gait generate: error: --profile is instead of '
                                   '--speed/--duration; give one or the other')
