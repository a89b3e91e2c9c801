"""`gait fit` per side: each side's gait and its symmetry ratios from synthetic trials."""

from dataclasses import replace

from gait_lab_synthetic import TALL, walked_markers, write_trc
import pytest

from saddle_planner.gaitlab.events import analyse
from saddle_planner.gaitlab.fit import fit_subject, symmetry_indices
from saddle_planner.gaitlab.markers import read_markers
from saddle_planner.model import gait_parameters
from saddle_planner.model.subject import SIDE_KEYS

#: Known left-minus-right differences of the synthetic person (a hemiparetic-like gait: the
#: left step 22 % longer than the right, the left stance 5 points longer).
TRUTH = {'step_length_asymmetry': 0.2, 'stance_asymmetry': 0.05,
         'swing_clearance_asymmetry': 0.006, 'heel_strike_angle_asymmetry': 0.08}
SPEEDS = (0.9, 1.3, 1.7)


@pytest.fixture(scope='module')
def asymmetric_trials(tmp_path_factory):
    """TRC trials (1 mm marker noise) of the planner's own per-side walk of TALL with TRUTH."""
    folder = tmp_path_factory.mktemp('asymmetric')
    person = replace(TALL, **TRUTH)
    trials = []
    for i, speed in enumerate(SPEEDS):
        time, markers = walked_markers(person, speed, seed=i)
        path = folder / f'walk_{speed}.trc'
        write_trc(path, time, markers, direction=1.0 if i % 2 == 0 else -1.0)
        trials.append(analyse(read_markers(path)))
    return trials


def sides(subject, speed, differences):
    """Return {side sign: (step length, stance share)} that `differences` give `subject`."""
    gait = gait_parameters(subject, speed)
    a, s = differences['step_length_asymmetry'], differences['stance_asymmetry']
    return {sign: (gait.step_length * (1.0 + sign * a / 2.0),
                   gait.stance_fraction + sign * s / 2.0) for sign in (1, -1)}


def test_each_side_is_fitted_within_a_centimetre_and_two_points(asymmetric_trials):
    subject, _, notes = fit_subject(asymmetric_trials, TALL.body_height, 'asymmetric')
    fitted = {name: getattr(subject, name) for name in SIDE_KEYS}
    for speed in SPEEDS:
        truth, got = sides(TALL, speed, TRUTH), sides(subject, speed, fitted)
        for sign in (1, -1):
            assert got[sign][0] == pytest.approx(truth[sign][0], abs=0.01), (speed, sign)
            assert got[sign][1] == pytest.approx(truth[sign][1], abs=0.02), (speed, sign)
    assert fitted['swing_clearance_asymmetry'] == pytest.approx(0.006, abs=0.001)
    assert fitted['heel_strike_angle_asymmetry'] == pytest.approx(0.08, abs=0.01)
    assert any("corrected for the event detector's bias" in note for note in notes)


def test_symmetry_ratios_are_within_two_hundredths_of_the_truth(asymmetric_trials):
    subject, _, _ = fit_subject(asymmetric_trials, TALL.body_height, 'asymmetric')
    indices = symmetry_indices(asymmetric_trials, subject)
    step_ratio = 1.1 / 0.9             # (1 + a/2) / (1 - a/2), a = 0.2
    stance_ratio = sum(sides(TALL, v, TRUTH)[1][1] / sides(TALL, v, TRUTH)[-1][1]
                       for v in SPEEDS) / len(SPEEDS)
    assert indices['planned']['step_length_ratio'] == pytest.approx(step_ratio, abs=0.02)
    assert indices['planned']['stance_time_ratio'] == pytest.approx(stance_ratio, abs=0.02)
    # As measured: the step lengths are the markers'; the stance times the detector's.
    assert indices['measured']['step_length_ratio'] == pytest.approx(step_ratio, abs=0.02)
    assert indices['measured']['left']['step_length'] > indices['measured']['right'][
        'step_length']


def test_a_symmetric_person_is_fitted_symmetric(tmp_path):
    trials = []
    for i, speed in enumerate(SPEEDS[:2]):
        time, markers = walked_markers(TALL, speed, seed=20 + i)
        path = tmp_path / f'walk_{speed}.trc'
        write_trc(path, time, markers)
        trials.append(analyse(read_markers(path)))
    subject, _, _ = fit_subject(trials, TALL.body_height, 'symmetric')
    assert abs(subject.step_length_asymmetry) < 0.01
    assert abs(subject.stance_asymmetry) < 0.005
    assert abs(subject.swing_clearance_asymmetry) < 0.001
    assert abs(subject.heel_strike_angle_asymmetry) < 0.01
    ratios = symmetry_indices(trials, subject)['planned']
    assert ratios['step_length_ratio'] == pytest.approx(1.0, abs=0.01)
    assert ratios['stance_time_ratio'] == pytest.approx(1.0, abs=0.01)
