"""The node's message builders on their own (no DDS): setpoints, path and markers."""

import math

from builtin_interfaces.msg import Time
import numpy as np
import pytest

from saddle_planner.model import PlannerOptions, StepPlanner
from saddle_planner.model.frames import pitch_quaternion, quaternion_pitch
from saddle_planner.model.step import CHANNELS, COM_X, LEFT_PITCH, LEFT_X
from saddle_planner.node.messages import (gait_markers, planned_path, pose_stamped,
                                          trajectory_points)


def test_pitch_and_quaternion_are_inverse_and_rotate_about_y():
    for pitch in (-0.9, -0.1, 0.0, 0.3, 1.2):
        y, w = pitch_quaternion(pitch)
        assert math.isclose(y * y + w * w, 1.0)
        assert math.isclose(quaternion_pitch(y, w), pitch, abs_tol=1e-12)
    assert pitch_quaternion(0.4)[0] > 0.0            # toes down is +y (REP 103)


def test_planned_path_covers_the_current_and_the_planned_ahead_step(subject):
    planner = StepPlanner(subject, PlannerOptions())
    planner.command(1.2, 0.0)
    planner.sample(0.5)
    path = planned_path(planner.plan, 10**9, 'odom', Time(sec=1))
    stamps = [p.header.stamp.sec + p.header.stamp.nanosec * 1e-9 for p in path.poses]
    assert 40 <= len(path.poses) <= 60 and stamps == sorted(stamps)
    assert stamps[-1] - 1.0 > planner.plan.current.end_time         # reaches into the next
    xs = np.array([p.pose.position.x for p in path.poses])
    assert (np.diff(xs) >= 0.0).all()


def test_markers_are_two_pitched_feet_and_the_com(subject):
    row = np.zeros(len(CHANNELS))
    row[LEFT_X], row[LEFT_PITCH] = 0.3, 0.5
    pose = pose_stamped('odom', 0, row, COM_X)
    markers = gait_markers(row, pose.header, subject.foot_cor_distance).markers
    assert [m.id for m in markers] == [0, 1, 2]
    assert markers[0].pose.position.x == 0.3
    assert math.isclose(quaternion_pitch(markers[0].pose.orientation.y,
                                         markers[0].pose.orientation.w), 0.5)
    assert markers[0].scale.x == 2.0 * subject.foot_cor_distance


def test_trajectory_points_cover_the_rest_of_this_step_and_the_next(subject):
    planner = StepPlanner(subject, PlannerOptions(joints=True))
    planner.command(1.2, 0.0)
    planner.sample(0.5)
    plan, now = planner.plan, 0.5
    from_now, rows = trajectory_points(plan, now)
    assert from_now[0] == 0 and np.all(np.diff(from_now) > 0)
    assert from_now[-1] * 1e-9 + now == pytest.approx(plan.upcoming.end_time)
    assert np.diff(from_now).max() <= 0.0100001e9              # TRAJECTORY_SPACING apart
    for offset, row in zip(from_now[::7], rows[::7]):          # the rows the tick would play
        t = now + offset * 1e-9
        segment = plan.current if t <= plan.current.end_time else plan.upcoming
        assert np.allclose(row, segment.lookup(t)[0], atol=1e-9)
    standing = StepPlanner(subject, PlannerOptions(joints=True))
    from_now, rows = trajectory_points(standing.plan, 0.2)
    assert from_now.tolist() == [0] and np.array_equal(rows[0], standing.plan.current.row)
