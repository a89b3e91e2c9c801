"""Every speed people walk at: slow walking, the typical-adult default, the paper's readings."""

import math

from conftest import REPO, SLOW_SPEEDS
from continuity import planned_steps, velocity_jump_ratio
from gait_lab_synthetic import planned_markers, write_trc
import pytest

from saddle_planner.analysis.human_likeness import compare
from saddle_planner.analysis.typical_adult import fit_typical_adult
from saddle_planner.gaitlab.events import analyse
from saddle_planner.gaitlab.fit import fit_subject
from saddle_planner.gaitlab.markers import read_markers
from saddle_planner.model import (feasible_speed_range, gait_feasibility, gait_parameters,
                                  GaitOptions, SubjectParameters)
from saddle_planner.model.gait import LINE_LIMIT, sway_amplitudes
from saddle_planner.model.subject import PAPER_SUBJECT
from saddle_planner.norms import load_norms
from saddle_planner.parameter_file import load_subject_file


def test_the_default_walks_from_0_1_m_s_to_beyond_what_the_paper_subject_reaches():
    default = feasible_speed_range(SubjectParameters())
    assert default.low == 0.1 and 'slower than 0.1 m/s' in default.reason_low
    assert default.high > feasible_speed_range(PAPER_SUBJECT).high > 1.85
    for speed in SLOW_SPEEDS:
        assert gait_feasibility(SubjectParameters(), speed) is None


def test_slow_steps_follow_people():
    # Step length and cadence keep rising with speed; stance and double support bend upward
    # below the inflection (Smith & Lemaire 2018).
    subject = SubjectParameters()
    gaits = [gait_parameters(subject, v) for v in SLOW_SPEEDS]
    assert all(a.cadence < b.cadence for a, b in zip(gaits, gaits[1:]))
    assert all(a.step_length < b.step_length for a, b in zip(gaits, gaits[1:]))
    stance = [g.stance_fraction for g in gaits]
    slow_slope = (stance[3] - stance[1]) / 0.2
    fast_slope = (gait_parameters(subject, 1.4).stance_fraction
                  - gait_parameters(subject, 1.0).stance_fraction) / 0.4
    assert slow_slope < 3 * fast_slope < 0.0
    assert 0.75 < stance[1] < 0.8 and gaits[1].double_support_fraction > 0.5


def test_at_0_2_m_s_the_gait_is_inside_the_slow_walking_bands():
    rows = [r for r in compare(SubjectParameters(), [0.2])
            if r['quantity'] in ('cadence', 'stance_pct', 'double_support_pct')
            and r['source'] is not None]
    assert {r['quantity'] for r in rows} == {'cadence', 'stance_pct', 'double_support_pct'}
    assert all(r['in_band'] for r in rows), rows


def test_every_subject_set_row_of_the_default_is_inside_its_band():
    speeds = [0.2, 0.4, 0.6, 0.7, 1.0, 1.3, 1.6, 1.7]
    rows = [r for r in compare(SubjectParameters(), speeds)
            if r['set_by'] == 'subject' and r['source'] is not None]
    assert len(rows) > 30
    assert all(r['in_band'] for r in rows), [r for r in rows if not r['in_band']]
    slow = {r['speed'] for r in rows}
    assert {0.2, 0.4, 0.6} <= slow


def test_the_default_is_what_the_fit_to_the_norms_gives():
    assert fit_typical_adult(load_norms()) == SubjectParameters()
    assert load_subject_file(REPO / 'config/subjects/default.yaml') == SubjectParameters()


def test_sway_stays_inside_the_support_foot_and_the_line_runs_forward():
    # Readings 9b and 11b: at 0.1 m/s the paper's law would sway the CoM 17 cm to each side.
    subject = SubjectParameters()
    for speed in SLOW_SPEEDS:
        width = subject.step_width(speed)
        a_y, line = sway_amplitudes(subject, speed, width, subject.step_length(speed),
                                    GaitOptions())
        assert a_y < 0.9 * width / 2 and line < LINE_LIMIT * width / math.pi
    fast = gait_parameters(PAPER_SUBJECT, 1.4)
    assert fast.a_y == fast.line_amplitude == pytest.approx(
        PAPER_SUBJECT.step_width(1.4) / (2 * math.pi * 1.4))   # unchanged where 11 holds


@pytest.mark.parametrize('commands, samples', [
    ({0: 0.1, 60000: 0.0}, 120000),
    ({0: 0.2, 40000: 0.0}, 90000),
    ({0: 0.3, 30000: 0.0}, 70000),
    ({0: 0.2, 20000: 1.2, 60000: 0.2, 100000: 0.0}, 150000),
], ids=['0.1', '0.2', '0.3', 'ramp 0.2-1.2-0.2'])
def test_continuous_through_slow_walking_start_and_stop(commands, samples):
    subject = SubjectParameters()
    steps = planned_steps(subject, commands, samples)
    assert [s.kind for s in steps][::len(steps) - 1] == ['start', 'stop']
    ratio = velocity_jump_ratio(subject, steps)
    assert max(ratio.values()) < 0.4, ratio


@pytest.fixture(scope='module')
def slow_to_fast_trials(tmp_path_factory):
    """Synthetic TRC trials of the default subject at 0.4-1.7 m/s (1 mm marker noise)."""
    folder = tmp_path_factory.mktemp('slow_trials')
    paths = []
    for i, speed in enumerate((0.4, 0.7, 1.0, 1.3, 1.7)):
        time, markers = planned_markers(SubjectParameters(), speed, seed=20 + i)
        paths.append(folder / f'walk_{speed}.trc')
        write_trc(paths[-1], time, markers)
    return paths


def test_a_fit_over_0_4_to_1_7_m_s_walks_each_trial_as_measured(slow_to_fast_trials):
    trials = [analyse(read_markers(path)) for path in slow_to_fast_trials]
    subject, regressions, notes = fit_subject(trials, 1.71, 'slow_to_fast')
    assert any('two slopes fitted' in note for note in notes)
    feasible = feasible_speed_range(subject)
    assert feasible.low <= 0.4 and feasible.high >= 1.7
    for trial in trials:
        planned = gait_parameters(subject, trial.speed)
        assert planned.step_length == pytest.approx(trial.step_length, rel=0.05)
        assert planned.cadence == pytest.approx(trial.cadence, rel=0.05)
        assert abs(planned.stance_fraction - trial.stance_fraction) < 0.02


def test_the_readings_parameter_selects_the_papers_model():
    from saddle_planner.node.parameters import check_parameter_files
    from saddle_planner.settings import settings_from, SPEC_BY_NAME
    subject = {f'subject.{key}': value for key, value in PAPER_SUBJECT.as_dict().items()}
    assert SPEC_BY_NAME['readings'].read_only
    human = settings_from(dict(subject)).planner.gait
    assert (human.readings, human.com_height_law) == ('human', 'smooth')
    paper = settings_from(dict(subject, readings='paper')).planner.gait
    assert (paper.readings, paper.com_height_law) == ('paper', 'paper')
    mixed = settings_from(dict(subject, readings='paper', com_height_law='smooth')).planner.gait
    assert mixed.com_height_law == 'smooth'
    with pytest.raises(ValueError, match="parameter readings: 'papers' is not allowed; "
                                         'allowed: human, paper'):
        settings_from(dict(subject, readings='papers'))
    check_parameter_files(['--ros-args', '--params-file',
                           str(REPO / 'config/subjects/paper.yaml')])


@pytest.mark.parametrize('speed', [0.1, 0.2])
def test_long_slow_steps_are_gridded_coarser_and_still_interpolate_within_0_05_mm(speed):
    import numpy as np
    from saddle_planner.model import PlannedStep, StepPlanner
    planner = StepPlanner(SubjectParameters())
    planner.command(speed, 0.0)
    planner.sample(0.0)
    planned = [planner.current]                         # the start from standing
    for _ in range(3):                                  # then steps at this speed
        planner.sample(planner.current.end_time)
        planned.append(planner.current)
    assert planned[-1].step.steady
    for segment in planned:
        step = segment.step
        assert len(segment.times) <= PlannedStep.MAX_GRID_SAMPLES + 1
        times = np.sort(np.random.default_rng(3).uniform(0.0, step.duration, 300))
        exact, _ = step.evaluate(times)
        looked = np.array([segment.lookup(step.start.time + t)[0][:14] for t in times])
        assert np.abs(looked - exact[:, :14]).max() < 5e-5
