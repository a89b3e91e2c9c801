"""A per-side gait (issue 21, item 4): each side's step length, stance, clearance and pitch."""

from continuity import velocity_jump_ratio
import numpy as np
import pytest

from saddle_planner.model import (PlannedStep, PlannerOptions, StepPlanner, SubjectError,
                                  SubjectParameters)
from saddle_planner.model.step import (foot_contacts, LEFT, LEFT_PITCH, LEFT_X, LEFT_Z,
                                       RIGHT_PITCH, RIGHT_X, RIGHT_Z, STRAIGHT)
from saddle_planner.model.subject import SIDE_KEYS, SUBJECT_KEY_BY_NAME

ASYMMETRIC = {'step_length_asymmetry': 0.3, 'stance_asymmetry': 0.06,
              'swing_clearance_asymmetry': 0.008, 'heel_strike_angle_asymmetry': 0.1}
#: Columns of each side: x, z, pitch.
SIDE_COLUMNS = {LEFT: (LEFT_X, LEFT_Z, LEFT_PITCH), -LEFT: (RIGHT_X, RIGHT_Z, RIGHT_PITCH)}


def walk(subject, speed=1.0, duration=16.0, rate=2000.0, symmetry=0.0):
    """Return (times, rows, phases, steps) of a walk at `speed` from standing."""
    planner = StepPlanner(subject, PlannerOptions(symmetry=symmetry))
    planner.command(speed, 0.0)
    times = np.arange(0.0, duration, 1.0 / rate)
    rows, phases, steps = [], [], []
    for t in times:
        row, phase = planner.sample(t)
        rows.append(row)
        phases.append(phase)
        step = getattr(planner.current, 'step', None)
        if step is not None and (not steps or steps[-1] is not step):
            steps.append(step)
    return times, np.array(rows), np.array(phases), steps


def stance_shares(times, phases):
    """Return each side's mean stance share of its strides over the second half of a walk."""
    shares = {}
    for side, contact in zip((LEFT, -LEFT), foot_contacts(phases)):
        strikes = np.flatnonzero(~contact[:-1] & contact[1:]) + 1
        offs = np.flatnonzero(contact[:-1] & ~contact[1:]) + 1
        strikes = strikes[times[strikes] > times[-1] / 2.0]
        shares[side] = np.mean([(times[offs[(offs > a) & (offs < b)][0]] - times[a])
                                / (times[b] - times[a]) for a, b in zip(strikes, strikes[1:])])
    return shares


def test_per_side_keys_default_to_symmetric_and_may_be_left_out_of_a_file():
    values = SubjectParameters().as_dict()
    for name in SIDE_KEYS:
        assert values[name] == 0.0
        del values[name]
    assert SubjectParameters.from_mapping(values) == SubjectParameters()
    planner = StepPlanner(SubjectParameters())
    planner.command(1.2, 0.0)
    for t in np.arange(0.0, 4.0, 0.01):
        planner.sample(t)
        assert getattr(planner.current, 'step', None) is None or \
            planner.current.step.shape is STRAIGHT


@pytest.mark.parametrize('name, value', [('step_length_asymmetry', 0.41),
                                         ('stance_asymmetry', -0.2),
                                         ('heel_strike_angle_asymmetry', 1.0)])
def test_a_per_side_key_out_of_range_is_refused_naming_it(name, value):
    with pytest.raises(SubjectError, match=f'^{name}: {value!r} is out of range; allowed'):
        SubjectParameters(**{name: value})


def test_a_clearance_difference_that_leaves_one_side_none_is_refused():
    key = SUBJECT_KEY_BY_NAME['swing_clearance_asymmetry']
    assert key.low <= 0.02 <= key.high
    with pytest.raises(SubjectError, match='^swing_clearance_asymmetry: 0.02 m leaves one side'):
        SubjectParameters(swing_clearance=0.009, swing_clearance_asymmetry=0.02)


def test_symmetry_one_is_the_symmetric_subject_exactly():
    # Both walks plan every grid afresh: a grid cached from another walk holds its values
    # relative to another support foot, equal to rounding only.
    PlannedStep._grids.clear()
    symmetric = walk(SubjectParameters(), duration=6.0)[1]
    PlannedStep._grids.clear()
    blended = walk(SubjectParameters(**ASYMMETRIC), duration=6.0, symmetry=1.0)[1]
    assert np.array_equal(symmetric, blended)


def test_each_side_walks_its_own_step_length_stance_clearance_and_pitch():
    plain, subject = SubjectParameters(), SubjectParameters(**ASYMMETRIC)
    times, rows, phases, steps = walk(subject)
    speed = 1.0
    length = plain.step_length(speed)
    steady = [s for s in steps[4:] if s.kind == 'walk']
    for step in steady:
        landing = -step.start.support_side
        # The step landing side s is (1 + s a/2) times the symmetric step.
        assert step.travel == pytest.approx(length * (1.0 + landing * 0.15), abs=1e-9)
        values, _ = step.evaluate([0.0, step.heel_strike_time])
        x, z, pitch = SIDE_COLUMNS[landing]
        # Mid-swing (the step's start): the swinging foot's toe is at its side's clearance.
        toe = values[0, z] - plain.foot_cor_distance * np.sin(values[0, pitch])
        assert toe == pytest.approx(plain.swing_clearance + landing * 0.004, abs=1e-9)
        # Heel strike: its side's pitch, toe up.
        expected = plain.heel_strike_angle(speed) + landing * 0.05
        assert -values[1, pitch] == pytest.approx(expected, abs=1e-9)
    shares = stance_shares(times, phases)
    plain_times, _, plain_phases, _ = walk(plain)
    plain_shares = stance_shares(plain_times, plain_phases)
    mean = (plain_shares[LEFT] + plain_shares[-LEFT]) / 2.0
    assert shares[LEFT] == pytest.approx(mean + 0.03, abs=2e-3)
    assert shares[-LEFT] == pytest.approx(mean - 0.03, abs=2e-3)


def test_symmetry_blends_the_differences_and_takes_effect_at_the_next_step():
    subject = SubjectParameters(**ASYMMETRIC)
    planner = StepPlanner(subject)
    planner.command(1.0, 0.0)
    t = 0.0
    while planner.step_count < 6:
        t += 0.005
        planner.sample(t)
    playing, upcoming = planner.current.step, planner.upcoming.step
    planner.set_symmetry(0.5, t)
    assert planner.current.step is playing               # the step under way is kept
    changed = planner.upcoming.step
    assert changed is not upcoming
    landing = -changed.start.support_side
    assert changed.shape.duration_scale == pytest.approx(1.0 + landing * 0.075)
    assert changed.shape.heel_strike_offset == pytest.approx(landing * 0.025)
    with pytest.raises(ValueError, match=r'^symmetry: 1.5; allowed: a float in \[0, 1\]'):
        planner.set_symmetry(1.5)
    with pytest.raises(ValueError, match='^symmetry: 1; allowed'):
        PlannerOptions(symmetry=1)


def test_random_per_side_gaits_and_symmetry_changes_stay_continuous():
    """The 4 / 16 kHz ratio over random admissible subjects, speeds and symmetry changes."""
    rng = np.random.default_rng(21)
    for trial in range(2):
        keys = {name: float(rng.uniform(SUBJECT_KEY_BY_NAME[name].low,
                                        SUBJECT_KEY_BY_NAME[name].high) * 0.9)
                for name in SIDE_KEYS}
        keys['swing_clearance_asymmetry'] = float(rng.uniform(-0.02, 0.02))
        subject = SubjectParameters(**keys)
        planner = StepPlanner(subject, PlannerOptions(joints=False))   # the steps' own rows
        steps, t, rate = [], 0.0, 1000.0
        planner.command(float(rng.uniform(0.3, 1.6)), 0.0)
        while t < 24.0:
            if rng.random() < 0.005:
                planner.set_symmetry(float(rng.choice([0.0, 1.0, rng.uniform(0.0, 1.0)])), t)
            if rng.random() < 0.002:
                planner.command(float(rng.choice([0.0, rng.uniform(0.2, 1.8)])), t)
            planner.sample(t)
            step = getattr(planner.current, 'step', None)
            if step is not None and (not steps or steps[-1] is not step):
                steps.append(step)
            t += 1.0 / rate
        assert len({s.shape for s in steps}) > 3, keys
        assert {'start', 'walk', 'stop'} <= {s.kind for s in steps}
        runs = [[steps[0]]]             # walks between stands, each checked as one
        for step in steps[1:]:
            previous = runs[-1][-1]
            if abs(step.start.time - previous.start.time - previous.duration) < 1e-9:
                runs[-1].append(step)
            else:
                runs.append([step])
        for run in runs:
            ratio = velocity_jump_ratio(subject, run)
            assert max(ratio.values()) < 0.4, (keys, ratio)


def test_the_remembered_leg_checks_answer_as_a_fresh_check_does():
    """A steady per-side walk checks its two kinds of step once each: the same answers."""
    from saddle_planner.model.legs import step_limits
    from saddle_planner.model.planner import _LIMITS, _legs_limited
    _LIMITS.clear()
    subject = SubjectParameters(**ASYMMETRIC)
    _, _, _, steps = walk(subject, speed=1.3, duration=10.0, rate=500.0)
    assert len(steps) > 12
    remembered = len(_LIMITS)
    assert remembered <= 8, remembered      # start, speed-up and two steady kinds
    for step in steps:
        if step.kind == 'walk' and not step.steady:
            assert _legs_limited(step) == bool(step_limits(step))
    assert len(_LIMITS) <= remembered + 2  # the walk's own steps were remembered
