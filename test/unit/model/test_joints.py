"""Joint-space setpoints in the model: the leg model, IK/FK, reachability, feasibility reasons."""

import math

from conftest import REPO
import numpy as np
import pytest
from saddle_planner.model import (feasible_speed_range, gait_feasibility, GaitOptions,
                                  PlannerOptions, StepPlanner, SubjectError, SubjectParameters)
from saddle_planner.model.legs import (ANKLE_DORSIFLEXION, DEFAULT_JOINT_NAMES, HIP_FLEXION,
                                       hip_positions, JOINT_ANGLES, JOINT_VELOCITIES,
                                       KNEE_FLEXION, LEAD_DOUBLE_SUPPORT, LEAD_TIME, leg_angles,
                                       leg_excess, leg_points, LegGeometry, PELVIS_ANGLES,
                                       PELVIS_CENTRE, PELVIS_SLACK_RATIO, ROW_WITH_JOINTS,
                                       sample_joints, STANDING_EVENTS)
from saddle_planner.model.profiles import run_profile
from saddle_planner.model.step import (CHANNELS, COM_VX, COM_X, COM_Y, COM_Z, LEFT_PITCH,
                                       LEFT_X, RIGHT_PITCH, RIGHT_X)
from saddle_planner.model.stride import steady_steps
from saddle_planner.parameter_file import load_subject_file


PROFILE = [(0.0, 1.6), (4.0, 0.7), (8.0, 1.3), (11.0, 0.0)]


def planned(subject, rate=500.0):
    times, values, phase, _, planner = run_profile(subject, PROFILE, rate, 15.0)
    return times, values, planner


def test_forward_kinematics_of_the_angles_gives_back_the_plan(subject):
    _, values, _ = planned(subject)
    angles, centre = values[:, JOINT_ANGLES], values[:, PELVIS_CENTRE]
    points = leg_points(subject, centre, angles)
    geometry = LegGeometry.of(subject)
    for side, x, pitch in (('left', LEFT_X, LEFT_PITCH), ('right', RIGHT_X, RIGHT_PITCH)):
        foot = values[:, x:x + 3]
        # The published rows (the planner's 1 kHz table, interpolated): the target, 1 mm.
        assert np.abs(points[f'{side}_foot'] - foot).max() < 1e-3
        assert np.abs(points[f'{side}_pitch'] - values[:, pitch]).max() < 1e-3
        sign = 1.0 if side == 'left' else -1.0
        hip = np.stack(hip_positions(geometry, centre, angles[:, PELVIS_ANGLES], sign), axis=1)
        assert np.abs(points[f'{side}_hip'] - hip).max() < 1e-12
        # One body: the hips w/2 either side of the pelvis centre, which is over the CoM
        # sideways, within 3 cm fore-aft of its lead target (where the CoM will be LEAD_TIME
        # later in single support, LEAD_DOUBLE_SUPPORT of that in double support; docs/model.md
        # section 6), and hip_drop +- the slack below it.
        assert np.linalg.norm(hip - centre, axis=1) == pytest.approx(geometry.hip_half_width)
        assert np.abs(centre[:, 1] - values[:, COM_Y]).max() < 1e-12
        lead, target = centre[:, 0] - values[:, COM_X], LEAD_TIME * values[:, COM_VX]
        assert np.maximum(LEAD_DOUBLE_SUPPORT * target - lead, lead - target).max() < 0.03
        drop = values[:, COM_Z] - centre[:, 2]
        assert np.abs(drop - geometry.hip_drop).max() <= PELVIS_SLACK_RATIO * subject.body_height
        thigh = np.linalg.norm(points[f'{side}_knee'] - points[f'{side}_hip'], axis=1)
        shank = np.linalg.norm(points[f'{side}_ankle'] - points[f'{side}_knee'], axis=1)
        assert thigh == pytest.approx(geometry.thigh) and shank == pytest.approx(geometry.shank)


def test_inverse_and_forward_kinematics_agree_exactly_on_the_steps(subject):
    steps = steady_steps(subject, 1.5, 3)
    values, _ = sample_joints(steps, np.linspace(0.0, 3 * steps[0].duration, 900))
    assert leg_excess(subject, values).max() < 0.0
    points = leg_points(subject, values[:, PELVIS_CENTRE], values[:, JOINT_ANGLES])
    for side, x, pitch in (('left', LEFT_X, LEFT_PITCH), ('right', RIGHT_X, RIGHT_PITCH)):
        assert np.abs(points[f'{side}_foot'] - values[:, x:x + 3]).max() < 1e-9
        assert np.abs(points[f'{side}_pitch'] - values[:, pitch]).max() < 1e-9


def test_every_planned_sample_is_reachable_start_and_stop_included(subject):
    for who in (subject, load_subject_file(REPO / 'config/subjects/tall_subject.yaml')):
        _, values, _ = planned(who)
        assert leg_excess(who, values).max() < 0.0


def test_signs_follow_the_documented_conventions(subject):
    # Standing: straight-ish legs, feet flat. A forward foot flexes the hip; a heel-up foot
    # plantarflexes the ankle (negative dorsiflexion); a bent knee is positive.
    stand = StepPlanner(subject).sample(0.0)[0][None, :len(CHANNELS)]

    def joints(rows):
        return leg_angles(subject, rows, STANDING_EVENTS)
    angles, excess, _ = joints(stand)
    assert (excess < 0).all()
    forward = stand.copy()
    forward[0, LEFT_X] += 0.2
    assert joints(forward)[0][0, HIP_FLEXION] > angles[0, HIP_FLEXION] + 0.1
    heel_up = stand.copy()
    heel_up[0, LEFT_PITCH] = 0.3
    assert joints(heel_up)[0][0, ANKLE_DORSIFLEXION] < angles[0, ANKLE_DORSIFLEXION]
    # Standing, the pelvis is solved for nearly straight knees: a foot raised 5 cm lifts that
    # side of the pelvis (list + is the left side up) and bends its knee a little, wherever the
    # CoM is.
    raised = stand.copy()
    raised[0, LEFT_X + 2] += 0.05
    lifted = joints(raised)[0][0]
    assert lifted[KNEE_FLEXION] > angles[0, KNEE_FLEXION] + 0.005
    assert lifted[PELVIS_ANGLES][1] > angles[0, PELVIS_ANGLES][1] + 0.05
    lower = stand.copy()
    lower[0, COM_Z] -= 0.05
    assert joints(lower)[0][0, KNEE_FLEXION] == pytest.approx(angles[0, KNEE_FLEXION])
    # Abduction is positive away from the midline on both sides.
    apart = stand.copy()
    apart[0, LEFT_X + 1] += 0.1
    apart[0, RIGHT_X + 1] -= 0.1
    wide = joints(apart)[0][0]
    assert wide[1] > angles[0, 1] and wide[5] > angles[0, 5]


def test_joint_velocities_are_the_angles_rates_and_continuous(subject):
    times, values, _ = planned(subject, rate=1000.0)
    angles, rates = values[:, JOINT_ANGLES], values[:, JOINT_VELOCITIES]
    numeric = np.gradient(angles, times, axis=0)
    assert np.abs(numeric - rates)[2:-2].max() < 0.1             # rad/s, grid interpolation
    # Continuous in position and velocity: no jump between two samples 1 ms apart.
    assert np.abs(np.diff(angles, axis=0)).max() < 0.02
    assert np.abs(np.diff(rates, axis=0)).max() < 1.0          # below 1000 rad/s^2: no jump


def test_joint_speeds_stay_human(subject):
    # People's knees swing at up to 6-7 rad/s at 1.2-1.7 m/s (the bundled gait-lab mean curves:
    # 5.9 and 7.1), faster in single strides; an exoskeleton's actuators are sized for that.
    times, values, _ = planned(subject, rate=1000.0)
    rates = np.abs(values[:, JOINT_VELOCITIES])
    knees, hips, ankles = rates[:, [2, 6]], rates[:, [0, 4]], rates[:, [3, 7]]
    assert knees.max() < 10.0 and hips.max() < 5.0 and ankles.max() < 10.0


def test_exact_steps_have_continuous_joint_velocities(subject):
    # On exact evaluation (not the planner's table) a velocity jump would not shrink with dt.
    steps = steady_steps(subject, 1.3, 4)
    largest = {}
    for rate in (4000.0, 16000.0):
        times = np.arange(0.0, steps[-1].start.time + steps[-1].duration, 1.0 / rate)
        angles = sample_joints(steps, times)[0][:, JOINT_ANGLES]
        largest[rate] = np.abs(np.diff(angles, 2, axis=0)).max(axis=0) * rate
    moving = largest[4000.0] > 0.0                 # the pelvis tilt reference is still flat
    assert (largest[16000.0][moving] / largest[4000.0][moving]).max() < 0.4


def test_human_features_at_comfortable_speed(subject):
    from saddle_planner.analysis.human_likeness import measure_gait
    gait = measure_gait(subject, 1.3)
    _, knee = gait.curves['knee_curve']
    assert 55.0 < gait.scalars['knee_swing_peak'] < 70.0           # people: about 60-64 deg
    assert knee[:13].max() > knee[0] + 3.0                         # a loading-response flexion
    _, ankle = gait.curves['ankle_curve']
    at = int(np.argmin(ankle))
    assert 55 <= 2 * at <= 70                                      # plantarflexion at toe-off
    _, hip = gait.curves['hip_curve']
    assert 40 <= 2 * int(np.argmin(hip)) <= 65                     # extension peak, late stance


def test_short_legs_and_tight_joints_make_speeds_infeasible_with_reasons(subject):
    # Legs too short for the gait: the pelvis would have to drop out of the body.
    short = SubjectParameters(**dict(subject.as_dict(), thigh_length_ratio=0.19))
    reason = gait_feasibility(short, 1.4)
    assert reason and 'the pelvis would have to sit' in reason and 'below' in reason
    stiff = SubjectParameters(**dict(subject.as_dict(), knee_flexion_max=math.radians(45.0)))
    reason = gait_feasibility(stiff, 1.0)
    assert reason and 'knee flexion' in reason and 'subject.knee_flexion_max' in reason
    assert gait_feasibility(stiff, 1.0, GaitOptions(check_legs=False)) is None
    # The default's legs reach to beyond 2.0 m/s (issue 18): its pelvis limits it at 2.07.
    assert feasible_speed_range(subject).high >= 2.0


@pytest.mark.parametrize('change, message', [
    ({'thigh_length_ratio': -0.2}, 'thigh_length_ratio: -0.2 is out of range'),
    ({'knee_flexion_min': 1.0, 'knee_flexion_max': 0.5},
     'knee_flexion_min: 1.0 rad is not below knee_flexion_max 0.5 rad'),
    ({'hip_width_ratio': 0.0}, 'hip_width_ratio: 0.0 is out of range'),
])
def test_bad_leg_values_are_refused_at_load(subject, change, message):
    with pytest.raises(SubjectError, match=message.replace('(', r'\(')):
        SubjectParameters(**dict(subject.as_dict(), **change))


def test_leg_lengths_come_from_the_subject_file(subject):
    longer = SubjectParameters(**dict(subject.as_dict(), thigh_length_ratio=0.26))
    assert LegGeometry.of(longer).thigh == pytest.approx(0.26 * 1.71)
    stand = StepPlanner(subject).sample(0.0)[0][None, :len(CHANNELS)]
    # Standing on nearly straight knees, longer thighs hold the pelvis higher.
    higher = leg_angles(longer, stand, STANDING_EVENTS)[2][0, 2]
    assert higher > leg_angles(subject, stand, STANDING_EVENTS)[2][0, 2] + 0.01


def test_planner_without_joints_has_the_pose_row_only(subject):
    plain = StepPlanner(subject, PlannerOptions(joints=False))
    assert plain.row_width == len(CHANNELS) and len(plain.sample(0.0)[0]) == len(CHANNELS)
    assert StepPlanner(subject).row_width == ROW_WITH_JOINTS == 44


def test_default_joint_names_match_the_issue():
    assert DEFAULT_JOINT_NAMES[:4] == ('left_hip_flexion', 'left_hip_abduction',
                                       'left_knee_flexion', 'left_ankle_dorsiflexion')


def test_the_reference_gait_is_what_the_norms_give(repo):
    from saddle_planner.analysis.reference_gait import module_text
    assert (repo / 'saddle_planner/model/reference_gait.py').read_text() == module_text()
