"""Fitting a subject from gait-lab trials, in process: synthetic trials, real ones, gaps."""

import math

from conftest import GAIT_LAB
from gait_lab_synthetic import planned_markers, TALL, write_trc
import numpy as np
import pytest

from saddle_planner.gaitlab.events import analyse
from saddle_planner.gaitlab.fit import fit_subject, scale_to_height
from saddle_planner.gaitlab.markers import GaitLabError, MAX_GAP, read_markers
from saddle_planner.model import gait_parameters, SubjectParameters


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
        found = analyse(read_markers(GAIT_LAB / name)).events
        for key, times in expected.items():
            assert found[key] == pytest.approx(times, abs=0.025), key


@pytest.mark.parametrize('name', sorted(REAL_VALUES))
def test_real_trial_parameters_match_the_fixture_readme(name):
    cadence, length, width, stance = REAL_VALUES[name]
    measured = analyse(read_markers(GAIT_LAB / name))
    assert measured.cadence == pytest.approx(cadence, rel=0.06)     # one stride: about 5 %
    assert measured.step_length == pytest.approx(length, abs=0.03)
    assert measured.step_width == pytest.approx(width, abs=0.02)
    assert measured.stance_fraction == pytest.approx(stance, abs=0.035)
