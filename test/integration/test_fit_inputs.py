"""
`gait fit` outputs it could not honour, and trial files that are too large, truncated or odd.

Issue 19, findings 4, 5 and 6 (in part): each case is one line and exit 2, naming the option or
the file, or the file written must parse and read back as what was asked.
"""

from conftest import gait
from gait_lab_synthetic import planned_markers, write_c3d, write_trc
import pytest
from saddle_planner.gaitlab.markers import MAX_VALUES
from saddle_planner.model import SubjectParameters
from saddle_planner.parameter_file import load_subject_file


def refused(result):
    """Assert exit 2 and one line on stderr; return it."""
    assert result.returncode == 2, (result.stdout, result.stderr)
    assert result.stderr.count('\n') == 1 and 'Traceback' not in result.stderr, result.stderr
    return result.stderr


@pytest.fixture(scope='module')
def trial(tmp_path_factory):
    """Write an overground TRC trial of the default subject at 1.2 m/s."""
    path = tmp_path_factory.mktemp('fit') / 'walk.trc'
    time, markers = planned_markers(SubjectParameters(), 1.2)
    write_trc(path, time, markers)
    return path


def test_out_naming_a_trial_is_refused_and_the_trial_kept(trial):
    before = trial.read_bytes()
    line = refused(gait('fit', trial, '--height', '1.71', '--out', trial))
    assert f'--out {trial}: it is the trial' in line
    assert trial.read_bytes() == before


@pytest.mark.parametrize('name, message', [
    ('tab\there', 'allowed: printable characters'), ('new\nline', 'allowed: printable'),
    ('x' * 129, 'too long; allowed: at most 128 characters'), ('   ', 'not blank'),
])
def test_names_the_node_would_refuse_are_refused(tmp_path, name, message):
    out = tmp_path / 's.yaml'
    assert message in refused(gait('fit', '--height', '1.71', '--name', name, '--out', out))
    assert not out.exists()


@pytest.mark.parametrize('name', ['pa"tient', 'back\\slash', "it's", 'é 07: "x"'])
def test_quotes_in_a_name_write_a_file_that_reads_back(tmp_path, name):
    out = tmp_path / 's.yaml'
    result = gait('fit', '--height', '1.71', '--name', name, '--out', out)
    assert result.returncode == 0, result.stderr
    assert load_subject_file(out).name == name


def test_belt_speed_on_an_overground_trial_is_refused(tmp_path, trial):
    line = refused(gait('fit', trial, '--height', '1.71', '--belt-speed', '1.3', '--out',
                        tmp_path / 's.yaml'))
    assert 'an overground trial; allowed: --belt-speed only for treadmill trials' in line
    assert not (tmp_path / 's.yaml').exists()


def test_an_unwritable_plot_folder_is_refused_before_the_file(tmp_path, trial):
    blocker = tmp_path / 'file'
    blocker.write_text('x')
    out = tmp_path / 's.yaml'
    line = refused(gait('fit', trial, '--height', '1.71', '--out', out, '--plot',
                        blocker / 'plots'))
    assert '--plot' in line and 'cannot create the folder' in line
    assert not out.exists()


@pytest.mark.parametrize('size', [0, 10, 600])
def test_a_truncated_or_empty_c3d_is_one_line(tmp_path, size):
    whole = tmp_path / 'whole.c3d'
    time, markers = planned_markers(SubjectParameters(), 1.2)
    write_c3d(whole, time, markers)
    cut = tmp_path / 'cut.c3d'
    cut.write_bytes(whole.read_bytes()[:size])
    line = refused(gait('fit', cut, '--height', '1.71', '--out', tmp_path / 's.yaml'))
    assert str(cut) in line and 'internal error' not in line


def test_a_trial_too_large_to_hold_is_refused_with_the_bound(tmp_path):
    names = '\t\t\t'.join(f'M{i}' for i in range(60))
    frames = MAX_VALUES // (3 * 60) + 10
    path = tmp_path / 'huge.trc'
    with open(path, 'w') as stream:
        stream.write('PathFileType\t4\t(X/Y/Z)\thuge.trc\nDataRate\tUnits\n100\tmm\n'
                     f'Frame#\tTime\t{names}\n\n')
        stream.write('1\t0.0\n' * frames)
    line = refused(gait('fit', path, '--height', '1.71', '--out', tmp_path / 's.yaml'))
    assert f'{frames} frames of 60 markers; allowed: at most {MAX_VALUES} coordinates' in line


def test_repeated_marker_names_are_refused(tmp_path, trial):
    lines = trial.read_text().splitlines()
    names = lines[3].split('\t')
    names[5] = names[2]
    lines[3] = '\t'.join(names)
    path = tmp_path / 'twice.trc'
    path.write_text('\n'.join(lines) + '\n')
    line = refused(gait('fit', path, '--height', '1.71', '--out', tmp_path / 's.yaml'))
    assert f'marker {names[2]!r} is named twice' in line


def test_a_byte_order_mark_is_not_a_header(tmp_path, trial):
    path = tmp_path / 'bom.trc'
    path.write_bytes(b'\xef\xbb\xbf' + trial.read_bytes())
    result = gait('fit', path, '--height', '1.71', '--out', tmp_path / 's.yaml')
    assert result.returncode == 0, result.stderr


@pytest.mark.parametrize('speeds, message', [
    (','.join(['1.0'] * 101), 'more than 100 speeds; allowed: at most 100'),
    ('1e308', "'1e308'; allowed: speeds above 0 and up to 10 m/s"),
])
def test_speeds_are_bounded(speeds, message):
    for command in ('table', 'compare'):
        line = refused(gait(command, '--speeds', speeds))
        assert message in line and len(line) < 200
