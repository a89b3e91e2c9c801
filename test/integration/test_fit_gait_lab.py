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


@pytest.fixture
def heights(shared):
    """Return the fixtures folder and each person's height (m) from anthropometrics.csv."""
    lab = shared / 'fixtures' / 'gait_lab'
    with open(lab / 'anthropometrics.csv', newline='') as stream:
        return lab, {row['subjectID']: float(row['height']) for row in csv.DictReader(stream)}


@pytest.mark.parametrize('person', PEOPLE)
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
        assert problem is None, (path.name, speed, problem)
    feasible = feasible_speed_range(subject)
    assert feasible.low <= min(speeds) and max(speeds) <= feasible.high, (
        speeds, feasible)
