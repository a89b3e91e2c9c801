"""Slow walking end to end: `gait table` and `gait fit` at slow speeds, the node at 0.2 m/s."""

import json
import math

from conftest import gait, SLOW_SPEEDS
import pytest

from saddle_planner.model import gait_parameters, GaitOptions
from saddle_planner.model.subject import PAPER_SUBJECT


#: The paper's Results: double support and stance (% of the cycle) per speed (m/s).
PAPER_RESULTS = {2.2: (14.0, 57.0), 1.8: (16.0, 58.0), 1.4: (18.0, 59.0), 1.0: (24.0, 62.0),
                 0.6: (46.0, 73.0)}


def test_the_table_header_agrees_with_its_rows():
    result = gait('table', '--speeds', ','.join(map(str, SLOW_SPEEDS)))
    assert result.returncode == 0, result.stderr
    header = result.stdout.splitlines()[0]
    assert 'feasible 0.10-' in header and 'human readings' in header
    rows = [line.split() for line in result.stdout.splitlines()[2:2 + len(SLOW_SPEEDS)]]
    assert [row[-1] for row in rows] == ['yes'] * len(SLOW_SPEEDS)
    speeds = ','.join(map(str, SLOW_SPEEDS))
    as_json = json.loads(gait('table', '--speeds', speeds, '--json').stdout)
    assert all(row['feasible'] for row in as_json)


def test_the_paper_readings_reproduce_the_papers_results():
    # Mirror toe-off, half-cosine eq. 8 and A_y as printed, on the paper's subject.
    options = GaitOptions(readings='paper')
    assert options.com_height_law == 'paper'
    stance_errors, support_errors = [], []
    for speed, (support, stance) in PAPER_RESULTS.items():
        walk = gait_parameters(PAPER_SUBJECT, speed, options)
        assert walk.toe_off_time == pytest.approx(walk.step_time - walk.t_hs0)
        support_errors.append(100 * walk.double_support_fraction - support)
        stance_errors.append(100 * walk.stance_fraction - stance)

    def rms(errors):
        return math.sqrt(sum(e * e for e in errors) / len(errors))
    assert rms(stance_errors) < 2.0            # 1.97 points
    assert rms(support_errors) < 4.0           # 3.93 points, as the earlier mirror rule
    # Below 0.5 m/s the paper's saddle line runs backwards: those rows say why.
    result = gait('table', '--readings', 'paper', '--speeds', '0.4,0.6,1.0,1.4,1.8,2.2')
    assert result.returncode == 0, result.stderr
    assert 'virtual_subject' in result.stdout and 'paper readings' in result.stdout
    assert '0.4 m/s: speed 0.400 m/s: A_y' in result.stdout and 'backwards' in result.stdout
    assert '2.2 m/s: speed 2.200 m/s: downward CoM acceleration' in result.stdout


@pytest.mark.ros
def test_the_node_walks_at_0_2_m_s_from_standing_and_back_with_joints(tmp_path):
    from mcap.reader import make_reader
    import numpy as np
    from ros_harness import record_session
    session = record_session(tmp_path, [(0.2, 10.0), (0.0, 7.0)], '-p', 'rate_hz:=500.0',
                             '-p', 'initial_speed:=0.0', '-p', 'command_timeout:=0.0')
    stamps = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
                       for m in session['received']])
    x = np.array([m.pose.position.x for m in session['received']])
    assert np.ptp(x[:3]) == 0.0 and x[-1] - x[0] > 1.0                     # from standing
    assert np.ptp(x[stamps > stamps[-1] - 1.0]) == 0.0                     # back to standing
    # Never faster than asked: over every 2 s window, the CoM's mean speed stays below 0.25.
    window = np.searchsorted(stamps, stamps + 2.0)
    inside = window < len(stamps)
    assert ((x[window[inside]] - x[inside]) / (stamps[window[inside]] - stamps[inside])).max() \
        < 0.25
    with open(next(session['bag'].glob('*.mcap')), 'rb') as stream:
        summary = make_reader(stream).get_summary()
    counts = {summary.channels[i].topic: n
              for i, n in summary.statistics.channel_message_counts.items()}
    joints = counts[f'{session["namespace"]}/joint_setpoints']
    assert joints >= 0.9 * 500.0 * (stamps[-1] - stamps[0])
    result = gait('replan', session['bag'])
    assert result.returncode == 0, result.stderr
    assert all('largest deviation 0 m' in line for line in result.stdout.splitlines()), \
        result.stdout + session['output']


def test_gait_fit_names_the_limit_that_stops_a_measured_speed(tmp_path):
    rows = ['speed,step_length,step_width,heel_strike_angle,stance_pct,trial',
            '0.5,0.45,0.10,15.0,65.0,slow', '1.2,0.66,0.09,19.0,60.0,comfortable',
            '2.4,0.88,0.09,21.0,52.0,brisk']
    path = tmp_path / 'trials.csv'
    path.write_text('\n'.join(rows) + '\n')
    out = tmp_path / 'person.yaml'
    result = gait('fit', path, '--height', '1.71', '--out', out, '--json')
    assert result.returncode == 0, result.stderr
    notes = json.loads(result.stdout)['notes']
    stopped = [note for note in notes if 'the person walked 2.40 m/s' in note]
    assert stopped and 'downward CoM acceleration' in stopped[0], notes
    assert 'walked 2.40 m/s' in out.read_text()
