"""Steps on demand: one step per trigger, rest in double support, continuity, refusals, legs."""

import math

from continuity import velocity_jump_ratio
import numpy as np
import pytest

from saddle_planner.model import PlannedStep, PlannerOptions, Standing, StepPlanner
from saddle_planner.model.legs import JOINT_VELOCITIES, step_limits
from saddle_planner.model.on_demand import RestStep
from saddle_planner.model.planner import (ACCEPTED, CLAMPED, CONTINUOUS, ON_DEMAND, QUEUED,
                                          REJECTED, Resting)
from saddle_planner.model.step import (COM_VX, COM_VY, COM_VZ, COM_X, COM_Y, CYCLE,
                                       DOUBLE_SUPPORT,
                                       LEFT_SUPPORT, LEFT_X, LEFT_Z, RIGHT_SUPPORT, RIGHT_X,
                                       RIGHT_Z, STANDING)

RATE = 1000.0


@pytest.fixture(scope='module')
def planners():
    """Planners are slow to make (the feasible range): one per option set, copied per test."""
    from saddle_planner.model import SubjectParameters
    subject = SubjectParameters()
    made = {}

    def make(queue=False, joints=True, mode=ON_DEMAND):
        key = (queue, joints, mode)
        if key not in made:
            made[key] = StepPlanner(subject, PlannerOptions(mode=mode, on_demand_queue=queue,
                                                            joints=joints))
        template = made[key]
        planner = StepPlanner.__new__(StepPlanner)
        planner.__dict__.update(template.__dict__)
        planner._requests = []
        planner._playhead = type(template._playhead)()
        return planner
    return make


def run(planner, events, until):
    """Sample at RATE; events {time: ('trigger', length) | ('stop',)}; rows, phases, results."""
    pending = sorted(events.items())
    rows, phases, results, segments = [], [], [], [planner.current]
    for t in np.arange(0.0, until, 1.0 / RATE):
        while pending and pending[0][0] <= t + 1e-12:
            _, (kind, *value) = pending.pop(0)
            results.append(planner.trigger(*value, now=float(t)) if kind == 'trigger'
                           else planner.command(0.0, float(t)))
        row, phase = planner.sample(float(t))
        rows.append(row)
        phases.append(phase)
        if not segments or segments[-1] is not planner.current:
            segments.append(planner.current)
    return np.array(rows), np.array(phases), results, segments


def single_supports(phases):
    """Count the single-support spells (one per step: the swing foot in the air)."""
    single = np.isin(phases, (LEFT_SUPPORT, RIGHT_SUPPORT))
    return int(np.sum(single[1:] & ~single[:-1]) + single[0])


def test_n_triggers_give_n_steps_of_the_planned_lengths_resting_in_double_support(planners):
    planner = planners()
    lengths = [0.0, 0.3, 0.25, 0.0, 0.35]
    events = {3.0 * i: ('trigger', length) for i, length in enumerate(lengths)}
    rows, phases, results, segments = run(planner, events, 3.0 * len(lengths))
    assert [r.status for r in results] == [ACCEPTED] * len(lengths), results
    taken = [r.length for r in results]
    assert taken[0] == taken[3] == pytest.approx(planner.on_demand.length)
    assert taken[1:3] + taken[4:] == [0.3, 0.25, 0.35]
    steps = [s for s in segments if isinstance(s, PlannedStep)]
    assert len(steps) == planner.step_count == single_supports(phases) == len(lengths)
    sides = [s.step.start.support_side for s in steps]
    assert all(a == -b for a, b in zip(sides, sides[1:]))          # the side alternates
    # Each rest: one foot a step ahead of the other, by the length just taken.
    for i, length in enumerate(taken):
        rest = int((3.0 * i + 2.9) * RATE)
        assert phases[rest] == DOUBLE_SUPPORT
        feet = sorted((rows[rest, LEFT_X], rows[rest, RIGHT_X]))
        assert feet[1] - feet[0] == pytest.approx(length, abs=1e-12)
        assert feet[1] == pytest.approx(sum(taken[:i + 1]), abs=1e-12)
        assert rows[rest, COM_X] == pytest.approx(sum(feet) / 2.0, abs=1e-12)
        assert np.abs(rows[rest, [COM_VX, COM_VY, COM_VZ]]).max() == 0.0
        assert np.abs(rows[rest, JOINT_VELOCITIES]).max() == 0.0
        assert rows[rest, LEFT_Z] == rows[rest, RIGHT_Z] == 0.0
    assert isinstance(planner.current, Resting) and planner.walking


def test_stop_closes_the_feet_and_stands(planners):
    planner = planners()
    rows, phases, results, segments = run(planner, {0.0: ('trigger', 0.3), 3.0: ('stop',)}, 6.0)
    assert [r.status for r in results] == [ACCEPTED, ACCEPTED]
    assert isinstance(planner.current, Standing) and not planner.walking
    assert phases[-1] == STANDING
    assert rows[-1, LEFT_X] == rows[-1, RIGHT_X] == pytest.approx(0.3, abs=1e-12)
    assert planner.step_count == 2 == single_supports(phases)
    # A stop during a step closes the feet after it; a trigger meanwhile is refused.
    planner = planners()
    rows, phases, results, _ = run(planner, {0.0: ('trigger', 0.3), 0.5: ('stop',),
                                             1.0: ('trigger', 0.0)}, 6.0)
    assert results[2].status == REJECTED and 'closing the feet' in results[2].reason
    assert isinstance(planner.current, Standing) and planner.step_count == 2
    assert rows[-1, LEFT_X] == rows[-1, RIGHT_X]


def test_a_trigger_during_a_step_is_refused_or_queued(planners):
    planner = planners(queue=False)
    _, phases, results, _ = run(planner, {0.0: ('trigger', 0.0), 0.5: ('trigger', 0.0)}, 6.0)
    assert [r.status for r in results] == [ACCEPTED, REJECTED]
    assert 'under way' in results[1].reason and 'on_demand.queue' in results[1].reason
    assert planner.step_count == 1 == single_supports(phases)

    planner = planners(queue=True)
    rows, phases, results, segments = run(
        planner, {0.0: ('trigger', 0.2), 0.5: ('trigger', 0.3), 0.6: ('trigger', 0.25)}, 8.0)
    assert [r.status for r in results] == [ACCEPTED, QUEUED, REJECTED]
    assert 'at most one' in results[2].reason
    steps = [s.step for s in segments if isinstance(s, PlannedStep)]
    assert [s.length for s in steps] == [0.2, 0.3]
    # The queued step starts where the first one ends: no rest between them.
    assert steps[1].start.time == pytest.approx(steps[0].start.time + steps[0].duration)
    assert max(rows[-1, LEFT_X], rows[-1, RIGHT_X]) == pytest.approx(0.5, abs=1e-12)


@pytest.mark.parametrize('length, words', [
    (math.nan, 'not finite'), (math.inf, 'not finite'), (-0.2, 'negative'),
    (0.01, 'shorter than half a foot'), ('long', 'not a number'), (True, 'not a number')])
def test_bad_lengths_are_refused_naming_the_length(planners, length, words):
    planner = planners(joints=False)
    result = planner.trigger(length, 0.0)
    assert result.status == REJECTED and result.length == 0.0
    assert result.reason.startswith('length: ') and words in result.reason, result.reason
    assert 'allowed' in result.reason
    assert not planner.walking


def test_a_length_beyond_the_legs_is_clamped_to_the_longest_they_take(planners):
    planner = planners(joints=False)
    longest = planner.on_demand.longest
    result = planner.trigger(2.0, 0.0)
    assert result.status == CLAMPED and result.length == longest
    assert 'longer than the legs reach' in result.reason
    # The longest is the legs' limit: it passes, 5 mm more does not (rest to rest, both ways).
    width = planner.on_demand.width / 2.0

    def limits(length):
        return step_limits(RestStep(planner.subject, 0.0, 1, (0.0, width), (-length, -width),
                                    (length, -width), planner.on_demand.duration,
                                    planner.on_demand.swing_time, planner.on_demand.speed,
                                    planner.on_demand.heel_rise))
    assert not limits(longest)
    assert limits(longest + 0.005)


def test_modes_refuse_each_others_commands(planners):
    on_demand = planners(joints=False)
    result = on_demand.command(1.0, 0.0)
    assert result.status == REJECTED and 'on_demand' in result.reason
    assert not on_demand.walking
    continuous = planners(joints=False, mode='continuous')
    result = continuous.trigger(0.0, 0.0)
    assert result.status == REJECTED and 'mode is continuous' in result.reason
    assert not continuous.walking


def test_on_demand_speed_sets_the_next_step_and_is_checked(planners):
    planner = planners(joints=False)
    with pytest.raises(ValueError, match='on_demand.speed: 3.0 m/s; allowed: the feasible'):
        planner.set_on_demand(3.0)
    planner.set_on_demand(0.3)
    assert planner.on_demand.length == pytest.approx(planner.subject.step_length(0.3))
    result = planner.trigger(0.0, 0.0)
    assert result.length == pytest.approx(planner.subject.step_length(0.3))


def test_random_admissible_sequences_are_continuous_and_within_the_legs(planners):
    rng = np.random.default_rng(21)
    for queue in (False, True):
        planner = planners(queue=queue, joints=False)
        longest, d = planner.on_demand.longest, planner.subject.foot_cor_distance
        events, t = {}, 0.0
        for _ in range(8):
            t += float(rng.uniform(0.2, 2.6))
            events[round(t, 3)] = ('trigger', float(rng.choice([0.0, rng.uniform(d, longest)])))
        events[round(t + 3.0, 3)] = ('stop',)
        _, _, _, segments = run(planner, events, t + 7.0)
        steps = [s.step for s in segments if isinstance(s, PlannedStep)]
        assert len(steps) >= 4 and steps[-1].closes
        ratio = velocity_jump_ratio(planner.subject, steps)
        assert max(ratio.values()) < 0.4, ratio
        for step in steps:
            assert not step_limits(step), step_limits(step)


def test_the_planner_rows_continue_exactly_across_trigger_rest_and_stop(planners):
    planner = planners(joints=True)
    rows, _, _, segments = run(planner, {0.0: ('trigger', 0.0), 3.0: ('trigger', 0.3),
                                         6.0: ('stop',)}, 9.0)
    for before, after in zip(segments, segments[1:]):
        t = after.start_time
        if isinstance(before, PlannedStep):
            end, _ = before.lookup(before.end_time)
        else:
            end, _ = before.lookup(t)
        start, _ = after.lookup(t)
        jump = np.abs(end - start)
        jump[JOINT_VELOCITIES] = 0.0      # the grid's rate at a step's end is ~0, a rest's is 0
        # The cycle wraps at 1; standing has none (0), as after a stop in continuous mode.
        jump[CYCLE] = 0.0 if isinstance(after, Standing) else min(jump[CYCLE], 1 - jump[CYCLE])
        assert jump.max() < 1e-9, (type(before).__name__, type(after).__name__, jump.max())
    assert [type(s).__name__ for s in segments] == ['Standing', 'PlannedStep', 'Resting',
                                                    'PlannedStep', 'Resting', 'PlannedStep',
                                                    'Standing']
    assert np.abs(rows[:, COM_Y]).max() < planner.on_demand.width / 2.0


@pytest.mark.parametrize('length', [0.0, 0.3])
def test_a_warmed_trigger_plans_from_the_cache_and_warming_changes_nothing(planners, length):
    """The node warms a trigger before reading its time: the trigger then builds no grid."""
    planner = planners()
    for start in (0.0, 3.0):                    # from standing, then from a rest, feet apart
        PlannedStep._grids.clear()
        before, requests = planner.plan, list(planner._requests)
        planner.warm_trigger(length)
        assert planner.plan is before and planner._requests == requests
        warmed = dict(PlannedStep._grids)
        assert len(warmed) == 1
        assert planner.trigger(length, start).status == ACCEPTED
        assert dict(PlannedStep._grids) == warmed     # a cache hit: nothing new was gridded
        for t in np.arange(start, start + 2.9, 0.01):
            planner.sample(float(t))
    busy = planners()
    busy.trigger(0.0, 0.0)
    busy.sample(0.2)
    PlannedStep._grids.clear()
    busy.warm_trigger(length)                   # a step under way: nothing to warm
    assert not PlannedStep._grids


def test_the_mode_changes_only_standing_with_the_feet_together(planners):
    planner = planners(mode=CONTINUOUS)
    planner.command(1.0, 0.0)
    planner.sample(0.5)
    with pytest.raises(ValueError, match='only while standing'):
        planner.set_mode(ON_DEMAND)
    with pytest.raises(ValueError, match="mode: 'hopping'"):
        planner.set_mode('hopping')
    standing = planners(mode=CONTINUOUS)
    standing.set_mode(ON_DEMAND, 0.0)
    assert standing.trigger(0.0, 0.0).status == ACCEPTED
    for t in np.arange(0.0, 2.5, 0.01):
        standing.sample(float(t))
    with pytest.raises(ValueError, match='feet apart'):      # resting, the feet a step apart
        standing.set_mode(CONTINUOUS)
    standing.command(0.0, 2.5)
    for t in np.arange(2.5, 5.0, 0.01):
        standing.sample(float(t))
    standing.set_mode(CONTINUOUS)
    assert standing.trigger(0.0, 5.0).status == REJECTED
    assert standing.command(0.8, 5.0).status == ACCEPTED
