"""`gait fit` end to end: subject files from trials (synthetic, real) and from height alone."""

import json
import math
import shutil

from conftest import gait, GAIT_LAB
from gait_lab_synthetic import planned_markers, SYNTHETIC_SPEEDS, TALL, write_trc
import numpy as np
import pytest

from saddle_planner.gaitlab.fit import scale_to_height
from saddle_planner.model import gait_parameters, SubjectParameters
from saddle_planner.model.subject import PAPER_SUBJECT
from saddle_planner.parameter_file import load_subject_file
from saddle_planner.settings import SPECS


@pytest.mark.parametrize('person', ['2014004', '2014019'])
def test_fitted_real_person_plans_their_own_steps(tmp_path, person):
    trials = sorted((GAIT_LAB / person).glob('*.trc'))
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
    for speed in SYNTHETIC_SPEEDS:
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
