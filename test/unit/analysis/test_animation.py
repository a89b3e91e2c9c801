"""`gait animate`'s walk from a logged session, in process: the legs posed as planned."""

import numpy as np
from session_bags import write_session_bag


def test_the_session_walk_poses_the_legs_as_the_planned_one():
    """The bag path rebuilds the planner's rows: legs from logged joints land on the feet."""
    import tempfile
    from saddle_planner.analysis.animation import session_walk
    from saddle_planner.model.legs import JOINT_ANGLES, leg_points, PELVIS_CENTRE
    from saddle_planner.model.profiles import run_profile
    with tempfile.TemporaryDirectory() as folder:
        import pathlib
        walk = session_walk(write_session_bag(pathlib.Path(folder) / 'walk', seconds=3.0))
    _, values, _, _, _ = run_profile(walk.subject, [(0.0, 1.2)], 100.0, 3.0)
    assert walk.angles.shape == (len(values), 11)
    assert np.abs(walk.centre - values[:, PELVIS_CENTRE]).max() < 1e-12
    assert np.abs(walk.angles - values[:, JOINT_ANGLES]).max() < 1e-9
    points = leg_points(walk.subject, walk.centre, walk.angles)
    for side, column in (('left', 6), ('right', 10)):
        error = np.abs(points[f'{side}_foot'] - values[:, column:column + 3])
        assert error.max() < 1e-3, (side, error.max())


def test_a_session_logged_before_the_pelvis_pose_is_drawn_with_the_old_pelvis(tmp_path):
    """No pelvis_setpoint: level, hip_drop below the CoM, turned by the rotation law."""
    from saddle_planner import session
    from saddle_planner.analysis.animation import session_walk
    from saddle_planner.model.legs import LegGeometry
    walk = session_walk(write_session_bag(tmp_path / 'old', seconds=2.0, topics=(
        session.COM_SETPOINT, session.JOINT_SETPOINTS, session.GAIT_CYCLE, session.GAIT_PHASE)))
    drop = LegGeometry.of(walk.subject).hip_drop
    assert np.abs(walk.centre[:, 2] - (walk.values[:, 2] - drop)).max() < 1e-12
    assert not walk.angles[:, 8:10].any() and np.abs(walk.angles[:, 10]).max() > 0.02
