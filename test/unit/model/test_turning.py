"""Turning: the walking path's curvature, the feet along it, its limits and its continuity."""

import math

from continuity import planned_segments, TURNING_POSITIONS, velocity_jump_ratio
import numpy as np
import pytest

from saddle_planner.model import (gait_parameters, PlannerOptions, Standing, StepPlanner,
                                  SubjectParameters)
from saddle_planner.model.planner import CLAMPED, REJECTED
from saddle_planner.model.step import (COM_VX, COM_VY, COM_X, COM_Y, COM_YAW, LEFT_X, LEFT_Y,
                                       LEFT_YAW, LEFT_Z, RIGHT_X, RIGHT_Y, RIGHT_YAW, RIGHT_Z,
                                       StepShape)
from saddle_planner.model.turning import heading, path

pytestmark = pytest.mark.unit
SUBJECT = SubjectParameters()


def circle_fit(x, y):
    """Least-squares circle (Kasa): centre and radius."""
    a = np.column_stack((2.0 * x, 2.0 * y, np.ones_like(x)))
    cx, cy, c = np.linalg.lstsq(a, x * x + y * y, rcond=None)[0]
    return cx, cy, math.sqrt(c + cx * cx + cy * cy)


def walk(commands, duration, rate=500.0, joints=False):
    """Sample a planner at `rate` for `duration` s; commands {time: (speed, yaw rate)}."""
    planner = StepPlanner(SUBJECT, PlannerOptions(joints=joints))
    times = np.arange(0.0, duration, 1.0 / rate)
    rows = []
    for t in times:
        for when, (speed, yaw_rate) in commands.items():
            if abs(t - when) < 0.5 / rate:
                planner.command(speed, t)
                planner.command_yaw_rate(yaw_rate, t)
        rows.append(planner.sample(t)[0])
    return planner, times, np.array(rows)


@pytest.fixture(scope='module')
def steady_turn():
    """0.8 m/s at 0.2 rad/s from standing, 30 s; the window 12-22 s is steady walking."""
    planner, times, rows = walk({0.0: (0.8, 0.2)}, 30.0)
    window = (times >= 12.0) & (times < 22.0)
    # 0.2 / 0.8, steady
    assert planner.current.step.shape == StepShape(curvature_start=0.25, curvature_end=0.25)
    return times[window], rows[window]


def test_ten_seconds_at_0_8_and_0_2_turn_2_rad_on_a_4_m_circle(steady_turn):
    times, rows = steady_turn
    # The direction of the CoM's velocity, unwrapped, turns 0.2 rad/s on average (the sway
    # swings it either side; a straight-line fit over the 10 s averages it out).
    direction = np.unwrap(np.arctan2(rows[:, COM_VY], rows[:, COM_VX]))
    rate = np.polyfit(times, direction, 1)[0]
    assert rate * 10.0 == pytest.approx(2.0, rel=0.05)
    assert rows[-1, COM_YAW] - rows[0, COM_YAW] == pytest.approx(2.0, rel=0.05)
    _, _, radius = circle_fit(rows[:, COM_X], rows[:, COM_Y])
    assert radius == pytest.approx(4.0, rel=0.05)


def test_the_inside_foot_steps_shorter_and_the_feet_keep_their_width(steady_turn):
    times, rows = steady_turn
    cx, cy, _ = circle_fit(rows[:, COM_X], rows[:, COM_Y])
    left = np.hypot(rows[:, LEFT_X] - cx, rows[:, LEFT_Y] - cy)
    right = np.hypot(rows[:, RIGHT_X] - cx, rows[:, RIGHT_Y] - cy)
    # A left turn: the left foot walks the inner circle, never crossing to the outer one, the
    # gait's step width apart at every sample (both feet at their own arc length).
    width = SUBJECT.step_width(0.8)
    assert (right - left).min() > width - 1e-3
    # Where each foot stands flat: the inside foot's strides are (R - w/2) / (R + w/2) of the
    # outside foot's (the same heading change on a circle w nearer the centre).
    strides = {}
    for name, x, z in (('left', LEFT_X, LEFT_Z), ('right', RIGHT_X, RIGHT_Z)):
        flat = rows[:, z] == 0.0
        starts = np.flatnonzero(flat[1:] & ~flat[:-1]) + 1
        rest = rows[starts[:-1]][:, [x, x + 1]]
        strides[name] = np.hypot(*np.diff(rest, axis=0).T)
    inside, outside = strides['left'].mean(), strides['right'].mean()
    assert len(strides['left']) >= 5
    assert inside / outside == pytest.approx((4.0 - width / 2) / (4.0 + width / 2), abs=0.002)
    assert inside < outside


def test_feet_headings_stay_within_a_step_of_the_com(steady_turn):
    # What a leg without hip rotation must absorb: the foot turned against the path at the CoM.
    _, rows = steady_turn
    for column in (LEFT_YAW, RIGHT_YAW):
        twist = np.abs(rows[:, column] - rows[:, COM_YAW])
        assert 0.02 < twist.max() <= SUBJECT.max_heading_change_per_step


def test_path_integral_against_a_fine_trapezoid():
    shape, length = StepShape(curvature_start=-0.4, curvature_end=0.9), 0.7
    s = np.linspace(-0.05, length + 0.05, 200001)
    theta = heading(shape, length, s)
    zero = np.searchsorted(s, 0.0)
    x = np.concatenate(([0.0], np.cumsum(np.diff(s) * (np.cos(theta[1:]) + np.cos(
        theta[:-1])) / 2.0)))
    y = np.concatenate(([0.0], np.cumsum(np.diff(s) * (np.sin(theta[1:]) + np.sin(
        theta[:-1])) / 2.0)))
    x0, y0, _ = path(shape, length, s[zero:zero + 1])
    probe = slice(None, None, 997)
    px, py, ptheta = path(shape, length, s[probe])
    assert np.abs(px - (x[probe] - x[zero] + x0[0])).max() < 1e-9
    assert np.abs(py - (y[probe] - y[zero] + y0[0])).max() < 1e-9
    assert np.abs(ptheta - theta[probe]).max() == 0.0


@pytest.mark.parametrize('commands, samples', [
    ({0: (0.8, 0.3), 40000: (0.0, 0.3)}, 80000),
    ({0: (1.2, -0.5), 20000: (1.2, 0.5), 36000: (0.0, 0.0)}, 80000),
], ids=['start and stop in a left turn', 'right to left, stop straightening'])
def test_start_and_stop_while_turning_are_continuous(commands, samples):
    segments = planned_segments(SUBJECT, commands, samples)
    assert [s.step.kind for s in segments][::len(segments) - 1] == ['start', 'stop']
    assert any(s.step.shape.curvature_end != 0.0 for s in segments)
    ratio = velocity_jump_ratio(SUBJECT, segments, TURNING_POSITIONS)
    assert max(ratio.values()) < 0.4, ratio


@pytest.mark.parametrize('seed', [1, 2, 3])
def test_random_admissible_speeds_and_yaw_rates_are_continuous(seed):
    rng = np.random.default_rng(seed)
    rate, commands, at = 4000, {}, 0
    for _ in range(5):
        commands[at] = (float(rng.uniform(0.4, 1.6)), float(rng.uniform(-0.8, 0.8)))
        at += int(rng.uniform(1.5, 4.0) * rate)
    commands[at] = (0.0, float(rng.uniform(-0.8, 0.8)))
    segments = planned_segments(SUBJECT, commands, at + 5 * rate)
    assert segments[-1].step.kind == 'stop'
    ratio = velocity_jump_ratio(SUBJECT, segments, TURNING_POSITIONS)
    assert max(ratio.values()) < 0.4, (seed, ratio)
    for segment in segments:            # every step within the subject's turn limits
        shape, step = segment.step.shape, segment.step
        assert abs(shape.curvature_end) <= 1.0 / SUBJECT.min_turn_radius + 1e-12
        change = (shape.curvature_start + shape.curvature_end) / 2.0 * step.travel
        assert abs(change) <= SUBJECT.max_heading_change_per_step + 1e-12
        end = segment.exact([step.duration])[0][0]
        assert end[COM_YAW] == pytest.approx(segment.end_pose[2], abs=1e-12)


def test_standing_after_a_turn_keeps_the_pose_it_stopped_in():
    planner, times, rows = walk({0.0: (1.0, 0.4), 6.0: (0.0, 0.4)}, 14.0, joints=True)
    assert isinstance(planner.current, Standing)
    heading_ = planner.current.pose[2]
    assert heading_ > 1.0
    assert rows[-1, COM_YAW] == rows[-1, LEFT_YAW] == rows[-1, RIGHT_YAW] == heading_
    stop = times.searchsorted(planner.current.start_time)
    jump = np.abs(rows[stop] - rows[stop - 1])
    assert jump[[COM_X, COM_Y, LEFT_X, LEFT_Y, RIGHT_X, RIGHT_Y]].max() < 2e-3   # 2 ms apart
    # The feet stand side by side across the heading, the stance width apart.
    across = np.array([-math.sin(heading_), math.cos(heading_)])
    gap = rows[-1, [LEFT_X, LEFT_Y]] - rows[-1, [RIGHT_X, RIGHT_Y]]
    along = np.array([math.cos(heading_), math.sin(heading_)])
    assert gap @ across > 0.05 and abs(gap @ along) < 1e-9


def test_yaw_rate_commands_are_checked_and_clamped_with_reasons():
    planner = StepPlanner(SUBJECT, PlannerOptions(joints=False))
    for bad in (math.nan, math.inf, -math.inf, 'left', True):
        result = planner.command_yaw_rate(bad)
        assert result.status == REJECTED and 'yaw_rate' in result.reason
        assert planner.target_yaw_rate == 0.0
    standing = planner.command_yaw_rate(0.3)
    assert 'turning in place' in standing.reason and not planner.walking
    planner.command(0.8, 0.0)
    result = planner.command_yaw_rate(5.0, 0.0)
    # At 0.8 m/s the 1 m radius allows 0.8 rad/s, 25 deg a step at its step rate less.
    steps_per_s = gait_parameters(SUBJECT, 0.8).frequency
    limit = min(0.8 / 1.0, math.radians(25.0) * steps_per_s)
    assert limit < 0.8
    assert result.status == CLAMPED and result.applied == pytest.approx(limit, rel=1e-5)
    assert 'min_turn_radius' in result.reason and 'max_heading_change_per_step' in result.reason
    assert planner.command_yaw_rate(-5.0, 0.0).applied == pytest.approx(-limit, rel=1e-5)
    assert planner.command_yaw_rate(0.5, 0.0).status == 'accepted'
    planner.command(1.6, 0.0)       # faster: the radius limit is 1.6 rad/s, the step one less
    assert planner.command_yaw_rate(5.0, 0.0).applied == pytest.approx(
        math.radians(25.0) * gait_parameters(SUBJECT, 1.6).frequency, rel=1e-5)


def test_no_yaw_rate_keeps_straight_walking_straight():
    _, _, rows = walk({0.0: (1.2, 0.0)}, 6.0)
    assert np.all(rows[:, COM_YAW:RIGHT_YAW + 1] == 0.0)
    assert np.all(rows[:, COM_Y] == rows[:, COM_Y])
    assert np.abs(rows[:, COM_Y]).max() < 0.05
