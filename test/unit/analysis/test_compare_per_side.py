"""`gait compare` per side: each leg of a per-side subject measured as the gait lab would."""

import math

import pytest

from saddle_planner.analysis.human_likeness import compare, measure_gait
from saddle_planner.model import gait_parameters, SubjectParameters
from saddle_planner.model.step import LEFT

KEYS = {'step_length_asymmetry': 0.2, 'stance_asymmetry': 0.04,
        'swing_clearance_asymmetry': 0.006, 'heel_strike_angle_asymmetry': 0.1}


def test_each_leg_of_a_per_side_subject_is_measured_with_its_own_figures():
    subject, plain = SubjectParameters(**KEYS), SubjectParameters()
    speed = 1.3
    gait = gait_parameters(plain, speed)
    left, right = (measure_gait(subject, speed, side=side).scalars for side in (LEFT, -LEFT))
    assert left['step_length'] == pytest.approx(gait.step_length * 1.1, abs=1e-6)
    assert right['step_length'] == pytest.approx(gait.step_length * 0.9, abs=1e-6)
    # Stance from the phase codes at 4 kHz: to a sample of the stride.
    assert left['stance_pct'] == pytest.approx(100.0 * (gait.stance_fraction + 0.02), abs=0.05)
    assert right['stance_pct'] == pytest.approx(100.0 * (gait.stance_fraction - 0.02), abs=0.05)
    assert left['toe_clearance'] - right['toe_clearance'] == pytest.approx(0.006, abs=1e-4)
    assert left['heel_strike_pitch'] - right['heel_strike_pitch'] == pytest.approx(
        math.degrees(0.1), abs=0.05)
    # The cycle is the same stride for both legs.
    assert left['cadence'] == pytest.approx(right['cadence'], rel=1e-3)


def test_compare_gives_the_right_leg_beside_the_left():
    sided = {row['quantity']: row for row in compare(SubjectParameters(**KEYS), [1.3])}
    assert sided['stance_pct']['planner'] - sided['stance_pct']['planner_right'] == \
        pytest.approx(4.0, abs=0.1)
    symmetric = compare(SubjectParameters(), [1.3])
    assert all(row['planner_right'] == row['planner'] for row in symmetric)
