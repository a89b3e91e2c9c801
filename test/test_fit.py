"""`gait fit`: subject files from gait-lab trials (synthetic, real) and from height alone."""

import json
import math
import shutil

from conftest import gait, REPO
from gait_lab_synthetic import planned_markers, write_c3d, write_trc
import numpy as np
import pytest

from saddle_planner.gaitlab.events import analyse
from saddle_planner.gaitlab.fit import fit_subject, scale_to_height
from saddle_planner.gaitlab.markers import GaitLabError, MAX_GAP, read_markers
from saddle_planner.model import gait_parameters, SubjectParameters
from saddle_planner.model.subject import PAPER_SUBJECT
from saddle_planner.parameter_file import load_subject_file
from saddle_planner.settings import SPECS

LAB = REPO.parent / 'shared' / 'fixtures' / 'gait_lab'
TALL = load_subject_file(REPO / 'config/subjects/tall_subject.yaml')
SPEEDS = (0.9, 1.3, 1.7)


@pytest.fixture(scope='module')
def synthetic(tmp_path_factory):
    """TRC trials (walking +x and -x) and C3D trials of the tall subject at three speeds."""
    folder = tmp_path_factory.mktemp('synthetic')
    paths = {}
    for i, speed in enumerate(SPEEDS):
        time, markers = planned_markers(TALL, speed, seed=i)
        trc = folder / f'walk_{speed}.trc'
        write_trc(trc, time, markers, direction=1.0 if i % 2 == 0 else -1.0)
        c3d = folder / f'walk_{speed}.c3d'
        time, markers = planned_markers(TALL, speed, seed=10 + i, names='pig')
        write_c3d(c3d, time, markers)
        paths[speed] = (trc, c3d)
    return paths


@pytest.mark.parametrize('kind', [0, 1], ids=['trc', 'c3d'])
def test_synthetic_trials_give_back_the_gait_they_came_from(synthetic, kind):
    for speed, files in synthetic.items():
        measured = analyse(read_markers(files[kind]))
        truth = gait_parameters(TALL, speed)
        assert measured.speed == pytest.approx(speed, abs=0.01)
        assert measured.step_length == pytest.approx(truth.step_length, abs=0.005)
        assert measured.step_width == pytest.approx(truth.step_width, abs=0.004)
        assert measured.cadence == pytest.approx(truth.cadence, rel=0.01)
        assert math.degrees(measured.heel_strike_angle) == pytest.approx(
            math.degrees(truth.heel_strike_angle), abs=1.0)
        # The velocity refinement sees the model's zero-speed lift-off 10-30 ms late.
        assert 0.0 <= measured.stance_fraction - truth.stance_fraction < 0.03
        assert measured.foot_length == pytest.approx(2 * TALL.foot_cor_distance, abs=0.003)
        assert measured.strides >= 4


def test_fit_recovers_the_regressions(synthetic):
    trials = [analyse(read_markers(files[0])) for files in synthetic.values()]
    subject, regressions, _ = fit_subject(trials, 1.86, 'recovered')
    assert subject.step_length_slope == pytest.approx(TALL.step_length_slope, abs=0.01)
    assert subject.step_length_intercept == pytest.approx(TALL.step_length_intercept, abs=0.01)
    assert subject.step_width_intercept == pytest.approx(TALL.step_width_intercept, abs=0.005)
    assert abs(subject.step_width_slope) < 0.005
    assert subject.heel_strike_angle_intercept == pytest.approx(
        TALL.heel_strike_angle_intercept, abs=math.radians(1.0))
    assert subject.foot_cor_distance == pytest.approx(TALL.foot_cor_distance, abs=0.002)
    fit = regressions['step_length']
    assert fit.slope_fitted and fit.points == 3 and fit.r_squared > 0.99


def test_two_speeds_predict_the_third_better_than_the_paper_subject(synthetic):
    # The target: fitted at 0.9 and 1.7 m/s, the file predicts 1.3 m/s within 5 %.
    trials = [analyse(read_markers(synthetic[v][0])) for v in (0.9, 1.7)]
    subject, _, _ = fit_subject(trials, 1.86)
    truth, fitted = gait_parameters(TALL, 1.3), gait_parameters(subject, 1.3)
    paper = gait_parameters(SubjectParameters(), 1.3)
    for name in ('step_length', 'cadence'):
        error = abs(getattr(fitted, name) / getattr(truth, name) - 1.0)
        assert error < 0.05
        assert abs(getattr(paper, name) / getattr(truth, name) - 1.0) > 3 * error


def test_one_speed_keeps_the_slopes_and_says_so(synthetic):
    subject, regressions, notes = fit_subject([analyse(read_markers(synthetic[1.3][0]))], 1.86)
    scaled = scale_to_height(1.86)
    assert not regressions['step_length'].slope_fitted
    # The scaled default's law, scaled whole to the measured step length.
    ratio = subject.step_length_slope / scaled.step_length_slope
    assert subject.step_length_intercept == pytest.approx(scaled.step_length_intercept * ratio)
    assert subject.step_length(1.3) == pytest.approx(gait_parameters(TALL, 1.3).step_length,
                                                     abs=0.005)
    assert subject.step_length(0.1) > subject.foot_cor_distance
    assert subject.stance_fraction_slow_slope == pytest.approx(
        scaled.stance_fraction_slow_slope, abs=1e-9)
    assert any('one speed only' in note for note in notes)


def test_treadmill_trial_needs_and_uses_the_belt_speed(tmp_path):
    time, markers = planned_markers(TALL, 1.2)
    belt = {name: xyz - np.outer(1.2 * time, [1.0, 0.0, 0.0]) for name, xyz in markers.items()}
    path = tmp_path / 'treadmill.trc'
    write_trc(path, time, belt)
    with pytest.raises(GaitLabError, match='treadmill trial.*--belt-speed'):
        analyse(read_markers(path))
    measured = analyse(read_markers(path), belt_speed=1.2)
    assert measured.speed == 1.2
    assert measured.step_length == pytest.approx(TALL.step_length(1.2), abs=0.005)


def test_short_gaps_are_filled_and_counted_long_ones_refused(tmp_path):
    time, markers = planned_markers(TALL, 1.3)
    markers['L_FCC'][50:54] = np.nan                       # 40 ms
    path = tmp_path / 'gaps.trc'
    write_trc(path, time, markers)
    trial = read_markers(path)
    assert trial.filled['L_FCC'] == 4
    assert analyse(trial).filled == {'L_FCC': 4}
    frames = int(MAX_GAP * 100) + 5
    markers['R_FM2'][100:100 + frames] = np.nan
    write_trc(path, time, markers)
    with pytest.raises(GaitLabError, match=r'marker R_FM2 is missing for 0\.1[0-9]* s from'):
        read_markers(path)


# ---- the real trials ----------------------------------------------------------------------

# Hand-checked in the TRC files (heel forward speed below 0.8 m/s at strike, 2nd metatarsal
# above 0.8 m/s at toe-off), and the fixtures README's per-trial values.
REAL_EVENTS = {'2014004/2014004_C4_02.trc': {
    'left_strike': [1.14], 'right_strike': [0.57, 1.67], 'left_off': [0.70],
    'right_off': [0.16, 1.23]}}
REAL_VALUES = {'2014004/2014004_C4_02.trc': (115, 0.64, 0.06, 0.625),
               '2014019/2014019_C4_05.trc': (111, 0.69, 0.08, 0.60)}


def test_real_trial_events_match_the_hand_checked_times():
    for name, expected in REAL_EVENTS.items():
        found = analyse(read_markers(LAB / name)).events
        for key, times in expected.items():
            assert found[key] == pytest.approx(times, abs=0.025), key


@pytest.mark.parametrize('name', sorted(REAL_VALUES))
def test_real_trial_parameters_match_the_fixture_readme(name):
    cadence, length, width, stance = REAL_VALUES[name]
    measured = analyse(read_markers(LAB / name))
    assert measured.cadence == pytest.approx(cadence, rel=0.06)     # one stride: about 5 %
    assert measured.step_length == pytest.approx(length, abs=0.03)
    assert measured.step_width == pytest.approx(width, abs=0.02)
    assert measured.stance_fraction == pytest.approx(stance, abs=0.035)


@pytest.mark.parametrize('person', ['2014004', '2014019'])
def test_fitted_real_person_plans_their_own_steps(tmp_path, person):
    trials = sorted((LAB / person).glob('*.trc'))
    copies = []
    for path in trials:                 # shared/ is read-only: work on copies
        shutil.copy(path, tmp_path / path.name)
        copies.append(tmp_path / path.name)
    out = tmp_path / f'{person}.yaml'
    result = gait('fit', *map(str, copies), '--height', '1.77', '--out', str(out), '--json')
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    subject = load_subject_file(out)
    assert subject.as_dict() == report['subject']
    for trial in report['trials']:
        planned = gait_parameters(subject, trial['speed'])
        assert planned.step_length == pytest.approx(trial['step_length'], rel=0.05)
        assert planned.cadence == pytest.approx(trial['cadence'], rel=0.05)
    # The paper's average subject misses these people by more.
    paper = gait_parameters(PAPER_SUBJECT, report['trials'][0]['speed'])
    assert abs(paper.step_length / report['trials'][0]['step_length'] - 1.0) > 0.08


def test_fit_writes_a_file_every_command_and_the_node_accept(tmp_path, synthetic):
    out = tmp_path / 'person.yaml'
    result = gait('fit', *(str(f[0]) for f in synthetic.values()), '--height', '1.86',
                  '--out', str(out), '--name', 'person_a', '--plot', str(tmp_path / 'plots'))
    assert result.returncode == 0, result.stderr
    assert 'feasible' in result.stdout and 'R^2' in out.read_text()
    assert (tmp_path / 'plots' / 'fit_regressions.png').stat().st_size > 10000
    table = gait('table', '--subject', str(out), '--json')
    assert table.returncode == 0 and json.loads(table.stdout)[0]['feasible']
    # Every subject key is a declared node parameter, with the same names.
    subject = load_subject_file(out)
    declared = {spec.name for spec in SPECS}
    assert {f'subject.{k}' for k in subject.as_dict()} <= declared
    assert subject.name == 'person_a'


def test_height_alone_scales_the_paper_subject(tmp_path):
    out = tmp_path / 'scaled.yaml'
    result = gait('fit', '--height', '1.90', '--out', str(out))
    assert result.returncode == 0, result.stderr
    scaled, paper = load_subject_file(out), SubjectParameters()
    k = 1.90 / 1.71
    # Dynamic similarity: at the speed scaled by sqrt(k), lengths scale by k, angles stay.
    v = 1.2
    assert scaled.step_length(v * math.sqrt(k)) == pytest.approx(k * paper.step_length(v))
    assert scaled.heel_strike_angle(v * math.sqrt(k)) == pytest.approx(
        paper.heel_strike_angle(v))
    assert gait_parameters(scaled, v * math.sqrt(k)).step_time == pytest.approx(
        math.sqrt(k) * gait_parameters(paper, v).step_time)
    assert scale_to_height(1.71) == paper


@pytest.mark.parametrize('make, args, message', [
    (None, ['--height', '3.5'], '--height: 3.5; allowed'),
    ('trc', ['--markers', 'left_heel=NOPE'], 'no left heel marker; looked for NOPE'),
    ('short', [], 'too few strides'),
    ('backwards', [], 'time is not increasing at frame'),
    ('units', [], "marker units 'furlong' are unknown"),
    ('gap', [], 'marker L_FM2 is missing for'),
    ('csv_bad', [], 'step_width 0.9; allowed: 0.0 to 0.5 m'),
    ('csv_missing', [], 'missing column heel_strike_angle'),
    ('csv_wide', [], 'the fit makes a subject that cannot walk'),
    ('text', [], 'not an OpenSim TRC file'),
    ('other', [], "unknown trial type '.txt'"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, make, args, message):
    time, markers = planned_markers(TALL, 1.3)
    files = []
    if make in ('trc', 'backwards', 'units', 'gap', 'short'):
        if make == 'short':
            keep = time < 0.5
            time, markers = time[keep], {k: v[keep] for k, v in markers.items()}
        if make == 'gap':
            markers['L_FM2'][30:60] = np.nan
        path = tmp_path / 'trial.trc'
        write_trc(path, time, markers)
        if make == 'backwards':
            lines = path.read_text().splitlines()
            lines[10], lines[11] = lines[11], lines[10]
            path.write_text('\n'.join(lines) + '\n')
        if make == 'units':
            path.write_text(path.read_text().replace('\tmm\t', '\tfurlong\t', 1))
        files.append(path)
    csv_rows = {'csv_bad': 'speed,step_length,step_width,heel_strike_angle\n1.2,0.6,0.9,8\n',
                'csv_missing': 'speed,step_length,step_width\n1.2,0.6,0.1\n',
                'csv_wide': 'speed,step_length,step_width,heel_strike_angle\n'
                            '1.0,0.5,0.10,8\n1.2,0.25,0.10,8\n'}
    if make in csv_rows:
        path = tmp_path / 'params.csv'
        path.write_text(csv_rows[make])
        files.append(path)
    if make in ('text', 'other'):
        path = tmp_path / ('trial.trc' if make == 'text' else 'trial.txt')
        path.write_text('hello\n' * 10)
        files.append(path)
    if '--height' not in args:
        args = args + ['--height', '1.86']
    result = gait('fit', *map(str, files), *args, '--out', str(tmp_path / 'out.yaml'))
    assert result.returncode == 2, (result.stdout, result.stderr)
    assert result.stderr.count('\n') == 1 and 'Traceback' not in result.stderr
    assert message in result.stderr, result.stderr
    assert not (tmp_path / 'out.yaml').exists()


def test_parameter_csv_fits_like_marker_trials(tmp_path):
    rows = ['speed,step_length,step_width,heel_strike_angle,stance_pct,trial']
    for speed in SPEEDS:
        g = gait_parameters(TALL, speed)
        rows.append(f'{speed},{g.step_length},{g.step_width},'
                    f'{math.degrees(g.heel_strike_angle)},{100 * g.stance_fraction},t{speed}')
    path = tmp_path / 'params.csv'
    path.write_text('\n'.join(rows) + '\n')
    out = tmp_path / 'csv.yaml'
    result = gait('fit', str(path), '--height', '1.86', '--out', str(out), '--json')
    assert result.returncode == 0, result.stderr
    subject = load_subject_file(out)
    for name in ('step_length', 'step_width', 'heel_strike_angle', 'stance_fraction'):
        for part in ('slope', 'intercept'):
            assert getattr(subject, f'{name}_{part}') == pytest.approx(
                getattr(TALL, f'{name}_{part}'), abs=1e-6)
