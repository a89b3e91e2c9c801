"""
The fourteen adults of shared/fixtures/gait_lab, each fitted from their own two trials.

Issue 18, item 3: a subject fitted from trials up to v_max is feasible up to v_max. Each person
is fitted as `gait fit` fits them (the same library calls: read_markers, analyse with their
height, fit_subject) from their C4 (comfortable) and C5 (fast) trial, and the fitted subject
must be feasible at both trial speeds, as analyse measures them. The trials are only read, so
they are used in place (shared/ is read-only).
"""

import csv

import pytest

from saddle_planner.gaitlab.events import analyse, parse_marker_option
from saddle_planner.gaitlab.fit import fit_subject
from saddle_planner.gaitlab.markers import GaitLabError, read_markers
from saddle_planner.model import feasible_speed_range, gait_feasibility

PEOPLE = ('2014004', '2014007', '2014014', '2014015', '2014019', '2014022', '2014025',
          '2014030', '2014031', '2014048', '2015007', '2015026', '2015032', '2015035')

#: People whose two-trial fit is refused (GaitLabError), with a fragment of the refusal. The
#: two trials (about 0.3-0.5 m/s apart) fit a step-length law slope v^0.3 + intercept steep
#: enough that it falls below half a foot at 0.1 m/s, where SubjectParameters checks it
#: (2015026: first its step width, fitted over 0.52 m/s, goes negative there).
FIT_REFUSED = {
    '2014007': 'step_length_slope: the step length at 0.1 m/s is 0.0529 m',
    '2014015': 'step_length_slope: the step length at 0.1 m/s is 0.0773 m',
    '2014031': 'step_length_slope: the step length at 0.1 m/s is 0.0357 m',
    '2015026': 'step_width_slope: the step width at 0.1 m/s is -0.0271 m',
    '2015032': 'step_length_slope: the step length at 0.1 m/s is 0.0244 m',
    '2015035': 'step_length_slope: the step length at 0.1 m/s is -0.0393 m',
}


def person_param(person):
    if person not in FIT_REFUSED:
        return person
    reason = (f'gait fit refuses the two-trial fit: "the fit makes a subject that cannot '
              f'walk: {FIT_REFUSED[person]} ..." (the slow end of the fitted law)')
    return pytest.param(person, marks=pytest.mark.xfail(raises=GaitLabError, strict=True,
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
    try:
        subject, _, _ = fit_subject(trials, height, person)
    except GaitLabError as error:
        # A known refusal must stay the one recorded; any other one is a plain failure.
        assert person in FIT_REFUSED and FIT_REFUSED[person] in str(error), str(error)
        raise
    speeds = [trial.speed for trial in trials]
    for path, speed in zip(paths, speeds):
        assert gait_feasibility(subject, speed) is None, (path.name, speed)
    feasible = feasible_speed_range(subject)
    assert feasible.low <= min(speeds) and max(speeds) <= feasible.high, (
        speeds, feasible)
