"""The step planner: continuity at every boundary, start and stop, symmetry, commands."""

import math

import numpy as np
import pytest

from saddle_planner.model import (gait_parameters, GaitOptions, PlannedStep, PlannerOptions,
                                  Standing, Step, StepPlanner)
from saddle_planner.model.legs import step_limits
from saddle_planner.model.step import (CHANNELS, COM_VX, COM_VY, COM_VZ, COM_X, COM_Y, COM_Z,
                                       DOUBLE_SUPPORT, foot_contacts, GaitEnd, LEFT_PITCH,
                                       LEFT_SUPPORT, LEFT_X, LEFT_Y, LEFT_Z, RIGHT_PITCH,
                                       RIGHT_SUPPORT, RIGHT_X, RIGHT_Y, RIGHT_Z, STANDING,
                                       SWING_LEAD)
from saddle_planner.model.stride import sample_steps, steady_steps

POSITIONS = [COM_X, COM_Y, COM_Z, LEFT_X, LEFT_Y, LEFT_Z, LEFT_PITCH,
             RIGHT_X, RIGHT_Y, RIGHT_Z, RIGHT_PITCH]
FEET = [LEFT_X, LEFT_Y, LEFT_Z, LEFT_PITCH, RIGHT_X, RIGHT_Y, RIGHT_Z, RIGHT_PITCH]


def drive(subject, commands, until, options=PlannerOptions(), tick=0.01):
    """Run a planner through (t, speed) commands; return the distinct steps and the planner."""
    planner = StepPlanner(subject, options)
    pending = sorted(commands)
    seen = []
    for t in np.arange(0.0, until, tick):
        while pending and pending[0][0] <= t:
            planner.command(pending.pop(0)[1])
        planner.sample(float(t))
        if not seen or seen[-1] is not planner.current:
            seen.append(planner.current)
    return [item for item in seen if isinstance(item, PlannedStep)], seen, planner


def boundary_jumps(steps):
    """Largest jump of each channel across every boundary between consecutive steps."""
    worst = np.zeros(len(CHANNELS))
    for before, after in zip(steps, steps[1:]):
        end, _ = before.step.evaluate([before.step.duration])
        start, _ = after.step.evaluate([0.0])
        worst = np.maximum(worst, np.abs(end[0] - start[0]))
    return worst


def foot_velocity_jumps(step, h=1e-6):
    """Jump of foot velocity across toe-off, heel strike and a step's ends (one-sided rates)."""
    events = [step.toe_off_time, step.heel_strike_time]
    worst = 0.0
    for t in events:
        values, _ = step.evaluate([t - h, t, t + h])
        left_rate = (values[1] - values[0]) / h
        right_rate = (values[2] - values[1]) / h
        worst = max(worst, np.abs(left_rate[FEET] - right_rate[FEET]).max())
    return worst


def assert_continuous(steps):
    jumps = boundary_jumps(steps)
    assert jumps[POSITIONS].max() < 1e-9, dict(zip(CHANNELS, jumps))
    assert jumps[[COM_VX, COM_VY, COM_VZ]].max() < 1e-9, dict(zip(CHANNELS, jumps))


def foot_rate_across_boundaries(steps, h=1e-6):
    worst = 0.0
    for before, after in zip(steps, steps[1:]):
        a, _ = before.step.evaluate([before.step.duration - h, before.step.duration])
        b, _ = after.step.evaluate([0.0, h])
        worst = max(worst, np.abs((a[1] - a[0]) / h - (b[1] - b[0]) / h)[FEET].max())
    return worst


def test_constant_speed_is_continuous_and_periodic(subject):
    steps = steady_steps(subject, 1.4, 6)
    planned = [PlannedStep(step, 1000.0) for step in steps]
    assert_continuous(planned)
    stride = steps[0].duration * 2
    times = np.linspace(0.0, stride, 101)
    first, phase_a = sample_steps(steps, times)
    second, phase_b = sample_steps(steps, times + stride)
    shift = np.zeros(len(CHANNELS))
    shift[[COM_X, LEFT_X, RIGHT_X]] = 2 * steps[0].travel
    assert np.abs(second - first - shift).max() < 1e-9
    assert (phase_a == phase_b).all()


def test_left_right_symmetry(subject):
    steps = steady_steps(subject, 1.2, 4)
    half = steps[0].duration
    times = np.linspace(0.0, half, 80)
    left_step, phase_l = sample_steps(steps, times)
    right_step, phase_r = sample_steps(steps, times + half)
    # The right-support step is the left-support step mirrored in y and moved one step ahead.
    assert right_step[:, COM_Y] == pytest.approx(-left_step[:, COM_Y], abs=1e-12)
    assert right_step[:, COM_Z] == pytest.approx(left_step[:, COM_Z], abs=1e-12)
    assert right_step[:, RIGHT_X] - half * 1.2 == pytest.approx(left_step[:, LEFT_X], abs=1e-9)
    assert right_step[:, RIGHT_Y] == pytest.approx(-left_step[:, LEFT_Y], abs=1e-12)
    assert right_step[:, RIGHT_PITCH] == pytest.approx(left_step[:, LEFT_PITCH], abs=1e-12)
    assert right_step[:, LEFT_Z] == pytest.approx(left_step[:, RIGHT_Z], abs=1e-12)
    swap = {LEFT_SUPPORT: RIGHT_SUPPORT, RIGHT_SUPPORT: LEFT_SUPPORT,
            DOUBLE_SUPPORT: DOUBLE_SUPPORT}
    assert [swap[p] for p in phase_l] == list(phase_r)


def test_speed_profile_up_and_down_is_continuous(subject):
    commands = [(0.0, 0.6), (3.0, 2.2), (12.0, 0.6)]
    steps, _, planner = drive(subject, commands, 22.0)
    assert_continuous(steps)
    speeds = [p.step.after.speed for p in steps]
    assert max(speeds) == pytest.approx(planner.max_speed)       # 2.2 clamped to feasible
    changes = np.abs(np.diff(speeds))
    assert changes.max() <= planner.options.max_speed_change_per_step + 1e-12
    assert max(foot_velocity_jumps(p.step) for p in steps) < 1e-3
    assert foot_rate_across_boundaries(steps) < 1e-3


def test_start_and_stop_are_continuous_and_end_standing(subject):
    commands = [(0.5, 1.0), (6.0, 0.0)]
    steps, seen, planner = drive(subject, commands, 12.0)
    assert steps[0].step.kind == 'start' and steps[-1].step.kind == 'stop'
    assert isinstance(seen[0], Standing) and isinstance(seen[-1], Standing)
    assert_continuous(steps)
    assert max(foot_velocity_jumps(p.step) for p in steps) < 1e-3
    # Standing before: the start step begins from the standing pose, at rest.
    first, _ = steps[0].step.evaluate([0.0])
    rest = POSITIONS + [COM_VX, COM_VY, COM_VZ]
    assert first[0][rest] == pytest.approx(seen[0].row[rest], abs=1e-12)
    # Standing after: the stop step ends in the standing pose, at rest, feet side by side.
    last, phase = steps[-1].step.evaluate([steps[-1].step.duration])
    row, code = seen[-1].lookup(100.0)
    assert code == STANDING
    assert last[0][POSITIONS] == pytest.approx(row[POSITIONS], abs=1e-9)
    assert row[[COM_VX, COM_VY, COM_VZ]] == pytest.approx([0.0, 0.0, 0.0])
    assert last[0][[COM_VX, COM_VY, COM_VZ]] == pytest.approx([0.0, 0.0, 0.0], abs=1e-12)
    assert row[LEFT_X] == row[RIGHT_X] == pytest.approx(row[COM_X])
    assert row[COM_Y] == pytest.approx((row[LEFT_Y] + row[RIGHT_Y]) / 2)
    assert planner.sample(50.0)[1] == STANDING


def test_restart_after_a_stop(subject):
    steps, seen, _ = drive(subject, [(0.0, 0.8), (4.0, 0.0), (9.0, 1.2), (14.0, 0.0)], 20.0)
    kinds = [p.step.kind for p in steps]
    assert kinds.count('start') == 2 and kinds.count('stop') == 2
    assert_continuous(steps)


def test_command_takes_effect_at_the_next_boundary(subject):
    planner = StepPlanner(subject)
    planner.command(1.0)
    planner.sample(0.0)
    step = planner.current
    planner.command(1.2)
    planner.sample(step.end_time - 1e-6)
    assert planner.current is step                     # unchanged within the step
    planner.sample(step.end_time)
    assert planner.current is not step
    launched = step.step.after.speed    # a start step launches at most at the per-step change
    assert launched == pytest.approx(max(planner.min_speed, 0.4))
    # The next step speeds up by the per-step change, or by half of it where the legs could
    # not follow the whole change (planner._reachable).
    speed = planner.current.step.after.speed
    full = min(launched + 0.4, 1.2)
    assert launched < speed <= full + 1e-9
    if speed != pytest.approx(full):
        following = planner.current.step
        assert step_limits(Step(subject, following.start, following.before,
                                GaitEnd.walking(gait_parameters(subject, full))))


def test_a_speed_change_the_legs_cannot_follow_is_made_smaller(subject):
    planner = StepPlanner(subject)
    planner.command(1.8)
    steps, t = [], 0.0
    while t < 8.0:
        planner.sample(t)
        if not steps or planner.current is not steps[-1]:
            steps.append(planner.current)
        t += 0.002
    changes = [s.step for s in steps if hasattr(s, 'step') and not s.step.steady]
    assert all(not step_limits(step) for step in changes)
    speeds = [step.after.speed for step in changes]
    assert speeds == sorted(speeds) and speeds[-1] == pytest.approx(1.8)


def test_feet_land_at_half_the_step_width_and_swing_clears_the_ground(subject):
    steps = steady_steps(subject, 1.4, 3)
    width = subject.step_width(1.4)
    times = np.linspace(0.0, 3 * steps[0].duration, 3000)
    values, phase = sample_steps(steps, times)
    assert np.abs(values[:, LEFT_Y]) == pytest.approx(width / 2)
    assert np.abs(values[:, RIGHT_Y]) == pytest.approx(width / 2)
    left_swing = phase == RIGHT_SUPPORT
    d = subject.foot_cor_distance
    heel = values[:, LEFT_Z] + d * np.sin(values[:, LEFT_PITCH])
    toe = values[:, LEFT_Z] - d * np.sin(values[:, LEFT_PITCH])
    assert min(heel.min(), toe.min()) >= -1e-9          # neither end of the foot goes below
    swing = np.flatnonzero(left_swing)
    swing = swing[:np.argmax(np.diff(swing) > 1)]       # the first swing only
    middle = swing[len(swing) // 4:3 * len(swing) // 4]
    assert toe[middle].min() == pytest.approx(subject.swing_clearance, abs=2e-4)
    assert heel[left_swing].max() == pytest.approx(subject.swing_heel_height, abs=3e-3)
    # Feet never move backwards.
    assert np.diff(values[:, LEFT_X]).min() > -1e-9
    assert np.diff(values[:, RIGHT_X]).min() > -1e-9


#: The lifting foot's travel (% of its stride's) at 10, 20, 30 and 40 % of swing time: the
#: fourteen adults of the bundled gait-lab fixture (Schreiber & Moissenet 2019, Sci Data 6:111),
#: midpoint of the heel and 2nd metatarsal markers, 27 fast strides (1.71 m/s; 22 comfortable
#: ones, 1.24 m/s: 6.1, 14.6, 24.9, 36.6), SD 0.3-1.0 (docs/model.md, section 3, "Swing x").
PEOPLE_SWING_TRAVEL = np.array([5.6, 14.0, 24.5, 36.4])


def lifting_travel(steps, rate=2000.0):
    """Return the left foot's travel (%) at 10, 20, 30 and 40 % of its first whole swing."""
    times = np.arange(0.0, steps[-1].start.time + steps[-1].duration, 1.0 / rate)
    values, phase = sample_steps(steps, times)
    down = foot_contacts(phase)[0]
    off = np.flatnonzero(down[:-1] & ~down[1:])[0] + 1
    strike = off + np.flatnonzero(down[off:])[0]
    x = values[off:strike + 1, LEFT_X]
    percent = (times[off:strike + 1] - times[off]) / (times[strike] - times[off]) * 100.0
    return np.interp([10.0, 20.0, 30.0, 40.0], percent, (x - x[0]) / (x[-1] - x[0]) * 100.0)


@pytest.mark.parametrize('speed', [1.0, 1.3, 1.6])
def test_the_lifting_foot_moves_off_as_peoples_does(subject, speed):
    # The saddle line alone lags people's by 2-3 points at 20 % of swing (SWING_LEAD = 0).
    travel = lifting_travel(steady_steps(subject, speed, 6))
    assert np.abs(travel - PEOPLE_SWING_TRAVEL).max() < 2.0, travel
    # The paper's readings keep its eq. 5 swing: no lead, the saddle line alone.
    paper = GaitEnd.walking(gait_parameters(subject, speed, GaitOptions(readings='paper')))
    assert paper.swing_lead == 0.0 and GaitEnd.walking(
        gait_parameters(subject, speed)).swing_lead == SWING_LEAD > 0.0


def test_com_advances_at_the_commanded_speed(subject):
    steps = steady_steps(subject, 1.3, 4)
    values, _ = sample_steps(steps, np.linspace(0.0, 4 * steps[0].duration, 500))
    duration = 4 * steps[0].duration
    assert (values[-1, COM_X] - values[0, COM_X]) / duration == pytest.approx(1.3)


def test_commands_are_clamped_or_rejected_with_reasons(subject):
    planner = StepPlanner(subject)
    low, high = planner.min_speed, planner.max_speed
    result = planner.command(2.2)
    assert result.status == 'clamped' and result.applied == pytest.approx(high)
    assert 'above the maximum' in result.reason and '2.2' in result.reason
    result = planner.command(0.05)      # below the minimum, within 0.05 m/s: walks at it
    assert result.status == 'clamped' and result.applied == pytest.approx(low) == 0.1
    for bad in (math.nan, math.inf, -1.0):
        result = planner.command(bad)
        assert result.status == 'rejected'
        assert repr(bad) in result.reason and result.applied == pytest.approx(low)
    assert planner.command(0.0).status == 'accepted'
    assert planner.command('fast').status == 'rejected'


def test_a_command_far_below_the_minimum_stands_instead_of_walking_faster(subject):
    planner = StepPlanner(subject, PlannerOptions(min_speed=0.5))
    result = planner.command(0.46)
    assert result.status == 'clamped' and result.applied == pytest.approx(0.5)
    result = planner.command(0.44)
    assert result.status == 'clamped' and result.applied == 0.0
    assert 'standing' in result.reason and '0.44' in result.reason
    assert planner.target_speed == 0.0 and not planner.walking
    planner.command(0.8)
    planner.set_limits(min_speed=0.9)   # the target, now 0.1 below the minimum, stands too
    assert planner.target_speed == 0.0


def test_limits_may_be_set_anywhere_in_the_feasible_range(subject):
    planner = StepPlanner(subject, PlannerOptions(min_speed=0.2, max_speed=0.5))
    assert (planner.min_speed, planner.max_speed) == (0.2, 0.5) and not planner.limit_notes


def test_speed_limits_outside_the_feasible_range_are_noted(subject):
    planner = StepPlanner(subject, PlannerOptions(min_speed=0.05, max_speed=2.5))
    assert planner.min_speed == pytest.approx(planner.feasible.low)
    assert planner.max_speed == pytest.approx(planner.feasible.high)
    assert len(planner.limit_notes) == 2 and 'raised' in planner.limit_notes[0]


def test_speed_limits_are_checked_together_against_the_feasible_range(subject):
    planner = StepPlanner(subject)
    low, high = planner.feasible.low, planner.feasible.high
    assert (planner.min_speed, planner.max_speed, planner.limit_notes) == (low, high, [])
    for options, message in ((PlannerOptions(min_speed=0.03, max_speed=0.05), 'max_speed: 0.05'),
                             (PlannerOptions(min_speed=2.3), 'min_speed: 2.3'),
                             (PlannerOptions(min_speed=1.2, max_speed=1.0), 'above max_speed')):
        with pytest.raises(ValueError, match=message):
            StepPlanner(subject, options)
    clamped = StepPlanner(subject, PlannerOptions(min_speed=0.05, max_speed=2.4))
    assert (clamped.min_speed, clamped.max_speed) == (low, high)
    assert len(clamped.limit_notes) == 2 and 'raised' in clamped.limit_notes[0]
    assert str(round(high, 3)) in clamped.limit_notes[1]
    with pytest.raises(ValueError, match='below the feasible minimum'):
        planner.set_limits(None, 0.05)
    assert planner.max_speed == high            # a refused change leaves the limits as they were


def test_bad_planner_options_name_the_option():
    with pytest.raises(ValueError, match=r'max_speed_change_per_step: 0\.0'):
        PlannerOptions(max_speed_change_per_step=0.0)
    with pytest.raises(ValueError, match=r'min_speed: -1\.0'):
        PlannerOptions(min_speed=-1.0)


def test_lookup_matches_exact_evaluation(subject):
    steps = steady_steps(subject, 1.1, 1)
    planned = PlannedStep(steps[0], 1000.0)
    for t in np.linspace(0.0, steps[0].duration, 37):
        row, _ = planned.lookup(t)
        exact, _ = steps[0].evaluate([t])
        assert np.abs(row - exact[0]).max() < 2e-5


def test_lookup_many_gives_what_lookup_gives(subject):
    steps = steady_steps(subject, 1.1, 1)
    planned = PlannedStep(steps[0], 1000.0, joints=True)
    times = np.concatenate([[-0.5, planned.start_time], np.linspace(
        planned.start_time, planned.end_time, 101), [planned.end_time, planned.end_time + 1.0]])
    rows = planned.lookup_many(times)
    assert rows.shape == (len(times), planned.values.shape[1])
    for t, row in zip(times, rows):
        assert np.array_equal(row, planned.lookup(t)[0])
    standing = Standing(subject, 2.0, 0.0, 0.1, -0.1, joints=True)
    assert np.array_equal(standing.lookup_many(times[:3]), np.tile(standing.row, (3, 1)))


def test_sampling_is_idempotent(subject):
    """Sampling twice at one time gives what sampling once does, also across a stop-restart."""
    once, twice = StepPlanner(subject), StepPlanner(subject)
    commands = {0.0: 0.8, 2.0: 0.0, 3.0: 1.0}
    for t in np.arange(0.0, 8.0, 0.002):
        for planner in (once, twice):
            for at, speed in commands.items():
                if abs(t - at) < 1e-9:
                    planner.command(speed)
        a, phase_a = once.sample(float(t))
        twice.sample(float(t))
        b, phase_b = twice.sample(float(t))
        assert (a == b).all() and phase_a == phase_b, t


def test_contact_state_matches_the_feet(subject):
    """A foot is in contact exactly when its phase says so, and then its sole touches down."""
    from saddle_planner.model.step import foot_contacts
    steps = steady_steps(subject, 1.3, 2)
    times = np.linspace(0.0, 2 * steps[0].duration, 2000)
    values, phase = sample_steps(steps, times)
    left, right = foot_contacts(phase)
    assert (left | right).all()                          # never airborne when walking
    assert (left & right).any() and (left & ~right).any() and (right & ~left).any()
    d = subject.foot_cor_distance
    # In contact the CoR is at most d above the ground (rocking about heel or toe) ...
    assert values[left, LEFT_Z].max() <= d + 1e-12
    # ... and in swing the foot is lifted off the ground.
    assert values[~left, LEFT_Z].min() > 0.005
