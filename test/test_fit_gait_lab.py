"""
The fourteen adults of shared/fixtures/gait_lab, each fitted from their own two trials.

Issue 18, item 3: a subject fitted from trials up to v_max is feasible up to v_max. Each person
is fitted as `gait fit` fits them (the same library calls: read_markers, analyse with their
height, fit_subject) from their C4 (comfortable) and C5 (fast) trial, and the fitted subject
must reproduce each trial's step length and be feasible at both trial speeds, as analyse
measures them. The trials are only read, so
they are used in place (shared/ is read-only).
"""

import csv

import pytest

from saddle_planner.gaitlab.events import analyse, parse_marker_option
from saddle_planner.gaitlab.fit import fit_subject
from saddle_planner.gaitlab.markers import read_markers
from saddle_planner.model import feasible_speed_range, gait_feasibility

PEOPLE = ('2014004', '2014007', '2014014', '2014015', '2014019', '2014022', '2014025',
          '2014030', '2014031', '2014048', '2015007', '2015026', '2015032', '2015035')

#: The fitted law must give each trial's own step length within this (m): with two trial speeds
#: the law goes through both (docs/fitting.md, the slow anchor only chooses the exponent).
STEP_LENGTH_TOLERANCE = 0.01

#: People the fitted subject cannot walk at a trial speed, with the model's limit named: the
#: fit reproduces their steps, but the model's stance ankle would dorsiflex beyond the AAOS
#: 20 deg (a limit of saddle_planner/model, not of the fit).
MODEL_LIMITED = {
    '2014015': 'speed 1.000 m/s: left ankle dorsiflexion 20.7 deg is above '
               'subject.ankle_dorsiflexion_max (20.0 deg)',
}


def person_param(person):
    if person not in MODEL_LIMITED:
        return person
    reason = f'the model cannot walk the fitted person at a trial speed: {MODEL_LIMITED[person]}'
    return pytest.param(person, marks=pytest.mark.xfail(raises=AssertionError, strict=True,
                                                        reason=reason))


@pytest.fixture
def heights(shared):
    """Return the fixtures folder and each person's height (m) from anthropometrics.csv."""
    lab = shared / 'fixtures' / 'gait_lab'
    with open(lab / 'anthropometrics.csv', newline='') as stream:
        return lab, {row['subjectID']: float(row['height']) for row in csv.DictReader(stream)}


@pytest.mark.parametrize('person', [person_param(p) for p in PEOPLE])
def test_fitted_person_is_feasible_at_both_trial_speeds(heights, person):
    lab, height_of = heights
    height = height_of[person]
    paths = sorted((lab / person).glob(f'{person}_C*.trc'))
    assert [p.name.split('_')[1] for p in paths] == ['C4', 'C5'], paths
    # As command_fit measures them: no marker choices, no belt speed, the person's height.
    trials = [analyse(read_markers(path), parse_marker_option(None), None, height)
              for path in paths]
    subject, _, _ = fit_subject(trials, height, person)
    for path, trial in zip(paths, trials):
        assert abs(subject.step_length(trial.speed) - trial.step_length) \
            <= STEP_LENGTH_TOLERANCE, (path.name, trial.speed, trial.step_length)
    speeds = [trial.speed for trial in trials]
    for path, speed in zip(paths, speeds):
        problem = gait_feasibility(subject, speed)
        assert problem is None or person in MODEL_LIMITED and MODEL_LIMITED[person] in problem, (
            path.name, speed, problem)
        assert problem is None, (path.name, speed, problem)
    feasible = feasible_speed_range(subject)
    assert feasible.low <= min(speeds) and max(speeds) <= feasible.high, (
        speeds, feasible)
