"""Human-likeness: the readings where the paper is silent, the bundled norms, the measures."""

import math

from conftest import COMPARE_SPEEDS, REPO
from continuity import planned_steps, velocity_jump_ratio
import numpy as np
import pytest

from saddle_planner.analysis.human_likeness import compare, measure_gait, nearest_band_share
from saddle_planner.model import (gait_feasibility, gait_parameters, SubjectError,
                                  SubjectParameters)
from saddle_planner.model.profiles import run_profile
from saddle_planner.model.step import CHANNELS, HEEL_OFF, heel_rise, hermite, PUSH_OFF_RATE
from saddle_planner.model.subject import PAPER_SUBJECT
from saddle_planner.norms import load_norms, NormsError, parse_norms


NORMS = load_norms()


MODEL_QUANTITIES = [key for key, q in NORMS.quantities.items() if q.set_by == 'model']


def test_heel_rise_is_flat_then_still_rising_at_toe_off():
    s = np.linspace(0.0, 1.0, 10001)
    r = heel_rise(s)
    assert r[s <= HEEL_OFF].max() == 0.0 and r[-1] == pytest.approx(1.0)
    slope = np.gradient(r, s)
    assert slope[-1] == pytest.approx(PUSH_OFF_RATE, rel=1e-3)
    assert np.all(np.diff(r) >= -1e-15)                 # the heel only rises
    assert slope[np.searchsorted(s, HEEL_OFF)] == pytest.approx(0.0, abs=1e-3)


def test_hermite_meets_values_and_slopes():
    h = 1e-7
    p = hermite(np.array([0.0, h, 1.0 - h, 1.0]), 2.0, -3.0, 5.0, 7.0)
    assert p[0] == 2.0 and p[3] == pytest.approx(5.0)
    assert (p[1] - p[0]) / h == pytest.approx(-3.0, rel=1e-5)
    assert (p[3] - p[2]) / h == pytest.approx(7.0, rel=1e-5)


@pytest.mark.parametrize('speed', [0.6, 1.0, 1.4, 1.8])
def test_stance_law_sets_stance_and_swing_grows_as_speed_falls(subject, speed):
    gait = gait_parameters(subject, speed)
    assert gait.stance_fraction == pytest.approx(subject.stance_fraction(speed))
    assert gait.double_support_fraction == pytest.approx(2 * subject.stance_fraction(speed) - 1)
    faster = gait_parameters(subject, speed + 0.05)
    assert faster.swing_time < gait.swing_time


def test_stance_law_out_of_range_is_refused_and_no_double_support_is_infeasible(subject):
    for intercept, shown in ((0.95, '0.9500'), (0.25, '0.2500')):
        with pytest.raises(SubjectError, match=f'stance_fraction_slope: .* is {shown}; allowed'):
            SubjectParameters(**dict(subject.as_dict(), stance_fraction_slope=0.0,
                                     stance_fraction_slow_slope=0.0,
                                     stance_fraction_intercept=intercept))
    short = SubjectParameters(**dict(subject.as_dict(), stance_fraction_slope=-0.1,
                                     stance_fraction_slow_slope=-0.1,
                                     stance_fraction_intercept=0.7))
    assert 'leaves no double support' in gait_feasibility(short, 2.1)
    assert gait_feasibility(short, 1.5) is None
    # A long stance at speed leaves the CoM behind the trailing leg: infeasible, with why.
    long_stance = SubjectParameters(**dict(subject.as_dict(), stance_fraction_slope=0.0,
                                           stance_fraction_slow_slope=0.0,
                                           stance_fraction_intercept=0.74))
    reason = gait_feasibility(long_stance, 2.0)
    assert reason is not None and 'toe-off' in reason and 'trailing leg' in reason


#: Model quantities the default subject misses, and why (docs/model.md, sections 5 and 6): the
#: CoM is the paper's pendulum, which under human step lengths rises and falls more than
#: people's (the pelvis, not the CoM, follows the legs).
KNOWN_MISSES = {'com_z_ptp': 'rigid pendulum', 'com_acc_shape': 'rigid pendulum'}


@pytest.mark.parametrize('quantity', [q for q in MODEL_QUANTITIES if q not in KNOWN_MISSES])
def test_default_subject_lands_in_the_human_band(quantity):
    rows = [r for r in compare(SubjectParameters(), COMPARE_SPEEDS)
            if r['quantity'] == quantity and r['source'] is not None]
    assert rows, f'{quantity}: no norm covers 0.7-1.6 m/s'
    for row in rows:
        if quantity == 'com_acc_shape':
            # Per step time and amplitude the planner is gentler than people (docs/model.md 5).
            assert row['planner'] <= row['high'], row
        else:
            assert row['in_band'], row


@pytest.mark.parametrize('quantity', sorted(KNOWN_MISSES))
def test_known_misses_are_reported_as_misses(quantity):
    # If a reading fixes one of them, this fails: move it to the in-band test and the docs.
    rows = [r for r in compare(SubjectParameters(), [1.3, 1.6])
            if r['quantity'] == quantity and r['source'] is not None]
    assert rows and not all(r['in_band'] for r in rows)


def test_what_was_right_stays_right():
    subject = PAPER_SUBJECT         # its short steps keep the CoM excursion human
    ptp = [measure_gait(subject, v).scalars['com_z_ptp'] for v in (0.7, 1.6)]
    assert 0.031 < ptp[0] < 0.036 and 0.047 < ptp[1] < 0.052     # 3.3-5.0 cm
    times, values, _, _, _ = run_profile(subject, [(0.0, 1.44)], 2000.0, 6.0)
    left_vx = np.gradient(values[:, CHANNELS.index('left_x')], times)
    assert 4.6 < left_vx.max() < 5.6                              # about 5 m/s
    # CoM lowest at or just after heel strike, highest in single support.
    x, z = measure_gait(subject, 1.3).curves['com_z_curve']
    first = x <= 50.0
    assert x[first][np.argmin(z[first])] <= 15.0
    assert 15.0 < x[first][np.argmax(z[first])] < 50.0


def test_continuous_through_speed_changes_start_and_stop():
    # The planned steps themselves, evaluated exactly (the planner's 1 kHz table interpolates).
    subject = SubjectParameters()
    steps = planned_steps(subject, {0: 1.6, 16000: 0.7, 32000: 1.3, 44000: 0.0}, 60000)
    assert [s.kind for s in steps][::len(steps) - 1] == ['start', 'stop']
    ratio = velocity_jump_ratio(subject, steps)
    assert max(ratio.values()) < 0.4, ratio


def test_norms_validate_every_point_and_source():
    assert set(NORMS.sources) >= {'schreiber2019', 'fukuchi2018', 'orendurff2004'}
    for quantity in NORMS.quantities.values():
        for series in quantity.series:
            assert series.source in NORMS.sources
            assert all(p.low <= p.mean <= p.high for p in series.points)
    band = NORMS.quantities['heel_height'].bands(1.3, 2.0)[0][1]
    assert band.mean == pytest.approx(2.0 / 1.71 * NORMS.quantities['heel_height'].bands(
        1.3, 1.71)[0][1].mean)                                  # scaled by body height


@pytest.mark.parametrize('change, message', [
    (lambda d: d['quantities']['stance_pct']['series'][0]['points'][0].update(low=80.0),
     'does not hold the mean'),
    (lambda d: d['quantities']['stance_pct']['series'][0].update(source='nobody2020'),
     "'nobody2020' is not in"),
    (lambda d: d['quantities']['stance_pct'].update(set_by='magic'), "set_by: 'magic'"),
    (lambda d: d['quantities']['com_z_ptp']['series'][0]['points'][1].update(speed=0.5),
     'must rise strictly'),
    (lambda d: d['quantities']['com_z_ptp']['series'][0]['points'][0].update(mean='x'),
     "'x' is not a finite number"),
])
def test_bad_norms_are_refused_naming_the_field(change, message):
    import yaml
    published = yaml.safe_load((REPO / 'saddle_planner/norms/published.yaml').read_text())
    lab = yaml.safe_load((REPO / 'saddle_planner/norms/gait_lab.yaml').read_text())
    change(published)
    with pytest.raises(NormsError, match=message.replace('(', r'\(')):
        parse_norms(published, lab)


def test_infeasible_speed_rows_say_no_gait():
    rows = compare(SubjectParameters(), [2.3])
    assert rows and all(r['planner'] is None and r['in_band'] is None for r in rows)
    assert math.isclose(rows[0]['speed'], 2.3)


# ---- the joints against the gait lab (issue 18) --------------------------------------------

JOINT_SPEEDS = [0.7, 1.3, 1.6]


@pytest.mark.parametrize('speed', JOINT_SPEEDS)
def test_the_knee_and_hip_have_every_human_feature(subject, speed):
    gait = measure_gait(subject, speed)
    x, knee = gait.curves['knee_curve']
    _, hip = gait.curves['hip_curve']
    stance = gait.scalars['stance_pct']
    assert 0.0 <= knee[0] <= 6.0                        # nearly straight at heel strike
    assert 10.0 <= knee[x <= 25.0].max() <= 20.0        # the loading-response peak
    assert knee[(x >= 25.0) & (x <= 50.0)].min() <= 11.0   # late stance: people 4-8, band to 11
    assert 55.0 <= knee[x >= stance].max() <= 70.0      # the swing peak
    # Extension in late stance: people about -10 to -15 deg at 1.2-1.7 m/s, less when slower
    # (the gait-lab band's upper edge, -4.7 deg).
    assert hip[(x >= 30.0) & (x <= 70.0)].min() <= (-10.0 if speed >= 1.3 else -4.7)
    assert 18.0 <= hip.max() <= 32.0                    # flexion about heel strike


@pytest.mark.parametrize('speed', JOINT_SPEEDS)
def test_the_ankle_has_every_human_feature(subject, speed):
    gait = measure_gait(subject, speed)
    x, ankle = gait.curves['ankle_curve']
    stance = gait.scalars['stance_pct']
    # Dorsiflexion in stance peaks below about 15 deg (people; the planner asked 19-20 deg while
    # its heel stayed flat until 44 % of the cycle), then the ankle plantarflexes about toe-off:
    # at least 4 deg where the gait lab has walkers (band -22 to -1 at 1.24 and 1.71 m/s); at
    # 0.7 m/s, slower than any of them, inside the nearest group's band (-3.4 deg there).
    assert 8.0 <= ankle[x <= stance].max() <= 15.0
    assert gait.scalars['ankle_push_off_peak'] <= (-4.0 if speed >= 1.3 else -1.0)


@pytest.mark.parametrize('key, speed', [(k, v) for k in ('knee_curve', 'hip_curve', 'ankle_curve')
                                        for v in JOINT_SPEEDS])
def test_each_joint_curve_lies_in_the_gait_lab_band(subject, key, speed):
    # Issue 18: over at least 80 % of the cycle, against the band of the nearest gait-lab group.
    assert nearest_band_share(NORMS, measure_gait(subject, speed), key) >= 80.0


#: Share of the cycle the solved list must keep inside the gait-lab band (69-77 % measured).
LIST_SHARE = 65.0


@pytest.mark.parametrize('speed', JOINT_SPEEDS)
def test_the_pelvic_list_follows_peoples(subject, speed):
    # The list reference is the gait lab's curve (swing side down about 4 deg in loading
    # response); solved, the list stays within +-6 deg (people +-4-5) and mostly in its band.
    gait = measure_gait(subject, speed)
    _, pelvis_list = gait.curves['list_curve']
    assert np.abs(pelvis_list).max() <= 6.5
    assert nearest_band_share(NORMS, gait, 'list_curve') >= LIST_SHARE
