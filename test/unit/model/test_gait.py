"""
Per-speed gait parameters of the paper's subject: hand-checked values, readings, feasibility.

The typical-adult default and slow walking are tested in test_slow_walking.py.
"""

import math

import numpy as np
import pytest

from saddle_planner.model import (feasible_speed_range, gait_feasibility, gait_parameters,
                                  GaitOptions, InfeasibleGait, SubjectParameters)
from saddle_planner.model.gait import (com_height_steady, GRAVITY, heel_rocker_angle,
                                       toe_rocker_angle)
from saddle_planner.model.subject import PAPER_SUBJECT

SPEEDS = [0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.2]


@pytest.fixture
def subject():
    """Return the paper's subject: this file checks the paper's equations as read."""
    return PAPER_SUBJECT


@pytest.fixture
def gait(subject):
    return gait_parameters(subject, 1.4)


def test_eq1_regressions_at_1_4(gait):
    # d_SW = -0.009149 * 1.4 + 0.1072; d_SL = 2 (0.09399 * 1.4 + 0.1624); theta = 9.198 - 1.162*1.4
    assert gait.step_width == pytest.approx(0.0943914, abs=1e-7)
    assert gait.step_length == pytest.approx(0.587972, abs=1e-6)
    assert math.degrees(gait.heel_strike_angle) == pytest.approx(7.5712, abs=1e-4)


def test_eq3_timing_and_amplitude_at_1_4(gait):
    # Reading 7: t_Step = d_SL / v = 0.587972 / 1.4; reading 9: A_y = d_SW / (2 pi v).
    assert gait.step_time == pytest.approx(0.419980, abs=1e-6)
    assert gait.cadence == pytest.approx(142.86, abs=0.01)
    assert gait.a_y == pytest.approx(0.0943914 / (2 * math.pi * 1.4), rel=1e-9)
    assert gait.a_y == pytest.approx(0.010731, abs=1e-6)


def test_eq2_and_z_max_at_1_4(gait):
    # Reading 6: z_MAX = sqrt(1.016253^2 - 0.0471957^2 - 0.048837^2) = sqrt(1.0281575).
    assert gait.z_max == pytest.approx(1.013981, abs=2e-6)


def test_eq6_heel_strike_time_at_1_4(gait):
    # Reading 13: root in (0, t_Step) of d_SW v t - (d_SL - d cos th)(d_SW/2 - A_y cos(pi t/T)).
    # By hand: residual < 0 at 0.16 s, > 0 at 0.18 s; bisection gives 0.1637 s.
    assert gait.t_hs0 == pytest.approx(0.1637, abs=2e-4)
    reach = 0.587972 - 0.0921 * math.cos(math.radians(7.5712))
    residual = (0.0943914 * 1.4 * gait.t_hs0 - reach
                * (0.0471957 - 0.0107306 * math.cos(math.pi * gait.t_hs0 / 0.41998)))
    assert residual == pytest.approx(0.0, abs=1e-6)


def test_toe_off_follows_the_stance_fraction(subject, gait):
    # docs/model.md, "Toe-off": t_TO = t_HS0 + (2 stance - 1) t_Step, stance = -0.0611 v + 0.6723.
    stance = -0.0611 * 1.4 + 0.6723
    assert gait.toe_off_time == pytest.approx(gait.t_hs0 + (2 * stance - 1) * gait.step_time)
    assert gait.stance_fraction == pytest.approx(stance)
    assert gait.double_support_fraction == pytest.approx(2 * stance - 1)
    assert gait.swing_time == pytest.approx(2 * gait.step_time * (1 - stance))


def test_eq6_height_at_heel_strike_at_1_4(gait):
    # Reading 16 by hand: ankle 0.0795 sin(7.57 + 57.03 deg) = 0.0718 m above the ground;
    # dX_A = 0.588 - 0.0921 + 0.0341 - 1.4 * 0.1637 = 0.2988, dY = 0.0472 + 0.0107 cos(1.2245)
    # = 0.0508; L^2 = 0.94729^2 + 0.0472^2 = 0.89959;
    # z_HS = 0.0718 + sqrt(0.89959 - 0.0893 - 0.0026).
    assert gait.z_hs == pytest.approx(0.9699, abs=3e-4)
    assert gait.a_z == pytest.approx((gait.z_max - gait.z_hs) / 2.0)


@pytest.mark.parametrize('law', ['smooth', 'paper'])
def test_eq8_passes_through_z_hs_and_z_max(gait, law):
    u_hs, u_ankle = gait.t_hs0 / gait.step_time, gait.ankle_lead_time / gait.step_time
    z, rate = com_height_steady(u_hs, u_ankle, gait.z_max, gait.a_z,
                                [u_hs, 1.0 - u_ankle, 0.0, 1.0], law)
    assert z[0] == pytest.approx(gait.z_hs, abs=1e-12)        # reading 18
    assert z[1] == pytest.approx(gait.z_max, abs=1e-12)       # reading 4: over the next ankle
    assert z[2] == pytest.approx(z[3], abs=1e-12)             # periodic
    assert rate[0] == pytest.approx(0.0, abs=1e-9) and rate[1] == pytest.approx(0.0, abs=1e-9)
    assert rate[2] == pytest.approx(rate[3], abs=1e-9)        # C1 across the step


def test_heel_strike_angle_comes_back_from_the_leg_constraint(subject, gait):
    # Reading 18: with z_HS the landing leg is exactly at length with the foot at theta_MaxHS.
    leg_sq = (gait.z_max - subject.ankle_height) ** 2 + (gait.step_width / 2) ** 2
    dy = gait.step_width / 2 + gait.a_y * math.cos(math.pi * gait.t_hs0 / gait.step_time)
    com_from_heel = 1.4 * gait.t_hs0 - gait.step_length + subject.foot_cor_distance
    angle = heel_rocker_angle(subject, com_from_heel, gait.z_hs, leg_sq - dy ** 2)
    assert angle == pytest.approx(gait.heel_strike_angle, abs=1e-9)


def test_eq8_smooth_reading_is_c2_and_gentler_than_the_cosines(subject, gait):
    # Reading 18b: quintic branches sharing the end accelerations: acceleration continuous.
    u_hs, u_ankle = gait.t_hs0 / gait.step_time, gait.ankle_lead_time / gait.step_time
    h = 1e-6
    for u in (u_hs, 1.0 - u_ankle):
        _, before = com_height_steady(u_hs, u_ankle, gait.z_max, gait.a_z, [u - 2 * h, u - h])
        _, after = com_height_steady(u_hs, u_ankle, gait.z_max, gait.a_z, [u + h, u + 2 * h])
        assert (before[1] - before[0]) / h == pytest.approx((after[1] - after[0]) / h, rel=1e-3)
    u = np.linspace(0.0, 1.0, 200001)
    _, rate = com_height_steady(u_hs, u_ankle, gait.z_max, gait.a_z, u)
    acceleration = np.gradient(rate, u) / gait.step_time ** 2
    assert -acceleration[2:-2].min() == pytest.approx(gait.max_downward_acceleration, rel=1e-4)
    paper = gait_parameters(subject, 1.4, GaitOptions(com_height_law='paper'))
    assert gait.max_downward_acceleration < 0.96 * paper.max_downward_acceleration
    assert paper.max_downward_acceleration == pytest.approx(
        paper.a_z * math.pi ** 2 / (paper.t_hs0 + paper.ankle_lead_time) ** 2)


def test_toe_off_angle_is_the_subject_law_where_the_leg_reaches(subject, gait):
    leg_sq = (gait.z_max - subject.ankle_height) ** 2 + (gait.step_width / 2) ** 2
    u_to = gait.toe_off_time / gait.step_time
    z, _ = com_height_steady(gait.t_hs0 / gait.step_time, gait.ankle_lead_time / gait.step_time,
                             gait.z_max, gait.a_z, u_to)
    dy = gait.step_width / 2 - gait.a_y * math.cos(math.pi * u_to)
    com_x = 1.4 * gait.toe_off_time - subject.foot_cor_distance
    phi = gait.toe_off_angle
    assert phi == pytest.approx(subject.toe_off_pitch(1.4))      # 56.1 deg, human-like
    needed = toe_rocker_angle(subject, com_x, float(z), leg_sq - dy ** 2)
    assert 0.0 <= needed < phi                 # a knee-less leg would need less heel rise
    # With a toe-off law below what the straight leg needs, the leg constraint wins.
    low = SubjectParameters(**dict(subject.as_dict(), toe_off_pitch_slope=0.0,
                                   toe_off_pitch_intercept=0.01))
    low_gait = gait_parameters(low, 1.4)
    if needed > 0.01:
        assert low_gait.toe_off_angle == pytest.approx(needed)
    # The ankle, rotated heel-up by `needed` about the metatarsus, is at leg length from the CoM.
    ankle_x = -subject.ankle_metatarsus_radius * math.cos(subject.ankle_metatarsus_angle + needed)
    ankle_z = subject.ankle_metatarsus_radius * math.sin(subject.ankle_metatarsus_angle + needed)
    assert (com_x - ankle_x) ** 2 + (float(z) - ankle_z) ** 2 + dy ** 2 == pytest.approx(leg_sq)


def test_phase_fractions(gait):
    # Stance (T - t_HS0 + t_TO) / 2T; double support (t_TO - t_HS0) / T, human at 1.4 m/s.
    assert gait.double_support_fraction == pytest.approx(
        (gait.toe_off_time - gait.t_hs0) / gait.step_time)
    assert gait.stance_fraction == pytest.approx(
        (gait.step_time - gait.t_hs0 + gait.toe_off_time) / (2 * gait.step_time))
    assert 0.15 < gait.double_support_fraction < 0.2


def test_trends_the_captions_state(subject):
    gaits = [gait_parameters(subject, v) for v in SPEEDS]
    a_y = [g.a_y for g in gaits]
    a_z = [g.a_z for g in gaits[2:]]
    stance = [g.stance_fraction for g in gaits]
    assert a_y == sorted(a_y, reverse=True) and a_y[0] > 3 * a_y[-1]    # mediolateral falls
    assert a_z == sorted(a_z)                                            # vertical rises
    assert stance == sorted(stance, reverse=True)                        # support share falls
    cadence = [g.cadence for g in gaits]
    assert 80 < cadence[0] < 84 and 176 < cadence[-1] < 181              # reading 7: 82-179


def test_notes_table_of_numbers(subject):
    # model-notes.md "Scale of the numbers".
    for v, t_step, length, width, a_y, z_max in [
            (0.6, 0.729, 0.438, 0.1017, 0.0270, 1.0138),
            (1.4, 0.420, 0.588, 0.0944, 0.0107, 1.0140),
            (2.2, 0.336, 0.738, 0.0871, 0.0063, 1.0141)]:
        g = gait_parameters(subject, v)
        assert (g.step_time, g.step_length, g.step_width, g.a_y, g.z_max) == pytest.approx(
            (t_step, length, width, a_y, z_max), abs=6e-4)


def test_dimensional_a_y_law_is_nearly_constant(subject):
    options = GaitOptions(a_y_law='dimensional')
    values = [gait_parameters(subject, v, options).a_y for v in (0.6, 1.4, 2.2)]
    assert values[0] == pytest.approx(subject.step_width(0.6) / (2 * math.pi))
    assert max(values) / min(values) < 1.2


def test_unknown_a_y_law_names_the_allowed_ones():
    with pytest.raises(ValueError, match=r"a_y_law: 'cubic'.*allowed: paper, dimensional"):
        GaitOptions(a_y_law='cubic')


def test_feasible_range_respects_gravity(subject):
    feasible = feasible_speed_range(subject)
    assert feasible.low == 0.1 and 'slower than 0.1 m/s' in feasible.reason_low
    assert 1.6 < feasible.high < 2.0
    limit = 0.9 * GRAVITY
    assert gait_parameters(subject, feasible.high).max_downward_acceleration <= limit + 1e-6
    beyond = gait_parameters(subject, feasible.high + 0.01).max_downward_acceleration
    assert beyond > limit
    assert 'downward CoM acceleration' in feasible.reason_high
    assert gait_feasibility(subject, 2.2) is not None and gait_feasibility(subject, 1.4) is None


def test_a_larger_margin_narrows_the_range(subject):
    wide = feasible_speed_range(subject, GaitOptions(acceleration_margin=0.0))
    narrow = feasible_speed_range(subject, GaitOptions(acceleration_margin=0.3))
    assert narrow.high < wide.high


def test_no_gait_at_zero_or_nan(subject):
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(InfeasibleGait, match='speed'):
            gait_parameters(subject, bad)


def test_below_half_a_metre_per_second_the_papers_saddle_line_runs_backwards(subject):
    # Reading 11: x_int is monotonic only while A_y < d_SW / pi, i.e. v > 0.5 m/s (paper law);
    # the paper's readings keep that limit, the human ones bound the line's sway (11b).
    paper = GaitOptions(readings='paper')
    with pytest.raises(InfeasibleGait, match='saddle line would run backwards'):
        gait_parameters(subject, 0.45, paper)
    assert gait_parameters(subject, 0.55, paper).a_y < subject.step_width(0.55) / math.pi
    human = gait_parameters(subject, 0.45)
    assert human.line_amplitude < subject.step_width(0.45) / math.pi < human.a_y
