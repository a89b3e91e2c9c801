"""
Trials the gait events can use, read in process (issue 19, finding 6).

The lowest and a high allowed frame rate measure the gait; a non-finite C3D point is a gap, as
the c3d reader flags it. What is refused is in integration/test_fit_errors.py.
"""

from gait_lab_synthetic import planned_markers, write_c3d, write_trc
import numpy as np
import pytest
from saddle_planner.gaitlab.events import analyse
from saddle_planner.gaitlab.markers import read_markers
from saddle_planner.model import gait_parameters


@pytest.mark.parametrize('rate', [25.0, 1000.0])
def test_the_lowest_and_a_high_allowed_rate_measure_the_gait(tmp_path, subject, rate):
    time, markers = planned_markers(subject, 1.2, rate=rate)
    path = tmp_path / 'trial.trc'
    write_trc(path, time, markers)
    path.write_text(path.read_text().replace('100.0\t100.0', f'{rate}\t{rate}', 1))
    measured = analyse(read_markers(path), height=1.71)
    truth = gait_parameters(subject, 1.2)
    assert measured.step_length == pytest.approx(truth.step_length, abs=0.01)
    assert measured.cadence == pytest.approx(truth.cadence, rel=0.02)


def test_a_non_finite_c3d_point_is_a_gap_as_the_c3d_reader_flags_it(tmp_path, walk):
    # The c3d package marks a non-finite point invalid (residual -1): the format's gap.
    path = write_c3d(tmp_path / 'trial.c3d', *walk, damage=(30, 'R_FCC', 2, np.inf))
    assert read_markers(path).filled['R_FCC'] == 1
