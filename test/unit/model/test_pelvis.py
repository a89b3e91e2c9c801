"""
The pelvis in the model: forward kinematics of planner rows give back the feet.

Over 60 s of planner rows the pelvis pose (the quaternion turned back into tilt, list and
rotation) and the leg joints put the feet where the plan does, and the hips turn as the
quaternion says. The published topics and the bag: integration/test_pelvis_node.py.
"""

from geometry_msgs.msg import PoseStamped
import numpy as np
from rclpy.serialization import deserialize_message
from saddle_planner.model.frames import quaternion_pelvis
from saddle_planner.model.legs import (hip_positions, JOINT_ANGLES, leg_points, LegGeometry,
                                       PELVIS_ANGLES, PELVIS_CENTRE)
from saddle_planner.model.profiles import run_profile
from saddle_planner.model.step import LEFT_PITCH, LEFT_X, RIGHT_PITCH, RIGHT_X
from saddle_planner.node.fast_cdr import SetpointsCdr


def test_fk_of_planner_rows_over_60_s_with_the_quaternion_round_trip(subject):
    """The node test's check (integration/test_pelvis_node.py) on planner rows, as CDR bytes."""
    profile = [(0.0, 0.8), (8.0, 1.4), (16.0, 0.6), (24.0, 1.7), (34.0, 1.0), (42.0, 0.3),
               (50.0, 0.0)]
    _, values, _, _, _ = run_profile(subject, profile, 100.0, 60.0)
    cdr = SetpointsCdr('odom')
    poses = [deserialize_message(cdr.pelvis(row.tolist(), 0, 0), PoseStamped).pose
             for row in values]
    centre = np.array([[p.position.x, p.position.y, p.position.z] for p in poses])
    assert np.array_equal(centre, values[:, PELVIS_CENTRE])
    turned = np.array([quaternion_pelvis(p.orientation.x, p.orientation.y, p.orientation.z,
                                         p.orientation.w) for p in poses])
    assert np.abs(turned - values[:, JOINT_ANGLES][:, PELVIS_ANGLES]).max() < 1e-12
    angles = np.hstack([values[:, JOINT_ANGLES][:, :8], turned])
    points = leg_points(subject, centre, angles)
    for side, x, pitch in (('left', LEFT_X, LEFT_PITCH), ('right', RIGHT_X, RIGHT_PITCH)):
        assert np.linalg.norm(points[f'{side}_foot'] - values[:, x:x + 3], axis=1).max() < 1e-3
        assert np.abs(points[f'{side}_pitch'] - values[:, pitch]).max() < 1e-3


def test_hips_turn_as_the_published_quaternion_says(subject):
    """hip_positions is centre + R(quaternion) (0, side w/2, 0), for any tilt too."""
    rng = np.random.default_rng(18)
    geometry = LegGeometry.of(subject)
    angles = rng.uniform(-0.5, 0.5, (200, 3))
    centre = rng.uniform(-1.0, 1.0, (200, 3))
    cdr = SetpointsCdr('odom')
    for side in (1, -1):
        hips = np.stack(hip_positions(geometry, centre, angles, side), axis=1)
        for hip, c, (tilt, list_, rotation) in zip(hips, centre, angles):
            row = [0.0] * JOINT_ANGLES.stop
            row[PELVIS_CENTRE], row[JOINT_ANGLES.start + 8:JOINT_ANGLES.stop] = (
                c.tolist(), [tilt, list_, rotation])
            q = deserialize_message(cdr.pelvis(row, 0, 0), PoseStamped).pose.orientation
            offset = rotate((q.x, q.y, q.z, q.w), (0.0, side * geometry.hip_half_width, 0.0))
            assert np.abs(hip - c - offset).max() < 1e-12


def rotate(q, v):
    """Turn vector v by unit quaternion q = (x, y, z, w)."""
    u, w = np.array(q[:3]), q[3]
    v = np.array(v)
    return v + 2.0 * w * np.cross(u, v) + 2.0 * np.cross(u, np.cross(u, v))
