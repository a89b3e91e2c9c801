"""
`gait urdf`: the leg model as a URDF, parsed by yourdfpy, posed by the planner's joint angles.

The real check is forward kinematics: yourdfpy's link transforms at the planner's angles put the
knees, ankles and foot frames where legs.leg_points puts them.
"""

import math

from conftest import gait, REPO
import numpy as np
import pytest

yourdfpy = pytest.importorskip('yourdfpy')

from saddle_planner.model import SubjectParameters  # noqa: E402
from saddle_planner.model.legs import (  # noqa: E402
    DEFAULT_JOINT_NAMES, JOINT_ANGLES, JOINTS, leg_points, LegGeometry, LIMIT_KEYS,
    PELVIS_CENTRE, PELVIS_JOINTS)
from saddle_planner.model.profiles import run_profile  # noqa: E402

AXES = {'hip_abduction': (1, 0, 0), 'hip_flexion': (0, -1, 0), 'knee_flexion': (0, 1, 0),
        'ankle_dorsiflexion': (0, -1, 0), 'pelvis_tilt': (0, 1, 0), 'pelvis_list': (1, 0, 0),
        'pelvis_rotation': (0, 0, 1)}


def write(tmp_path, *args, name='legs.urdf'):
    path = tmp_path / name
    result = gait('urdf', '--out', path, *args)
    assert result.returncode == 0, result.stderr
    return yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False)


def test_the_urdf_has_the_eleven_joints_named_limited_and_signed_as_the_model(tmp_path):
    robot = write(tmp_path)
    assert robot.validate()
    assert robot.base_link == 'pelvis'
    assert sorted(robot.actuated_joint_names) == sorted(DEFAULT_JOINT_NAMES)
    subject = SubjectParameters()
    joints = {joint.name: joint for joint in robot.robot.joints}
    for leg, side in enumerate(('left', 'right')):
        sign = 1 if side == 'left' else -1
        for joint, (low, high) in zip(JOINTS, LIMIT_KEYS):
            entry = joints[DEFAULT_JOINT_NAMES[4 * leg + JOINTS.index(joint)]]
            assert entry.type == 'revolute'
            axis = np.array(AXES[joint]) * (sign if joint == 'hip_abduction' else 1)
            assert np.allclose(entry.axis, axis), (entry.name, entry.axis)
            assert entry.limit.lower == pytest.approx(getattr(subject, low), abs=1e-8)
            assert entry.limit.upper == pytest.approx(getattr(subject, high), abs=1e-8)
    for name in PELVIS_JOINTS:
        assert joints[name].type == 'revolute' and np.allclose(joints[name].axis, AXES[name])
    # R_z(rotation) R_y(tilt) R_x(list): the chain from the base runs rotation, tilt, list.
    assert [joints[n].parent for n in ('pelvis_rotation', 'pelvis_tilt', 'pelvis_list')] == [
        'pelvis', joints['pelvis_rotation'].child, joints['pelvis_tilt'].child]
    geometry = LegGeometry.of(subject)
    robot.update_cfg(dict.fromkeys(DEFAULT_JOINT_NAMES, 0.0))
    hip = robot.get_transform('left_hip', 'pelvis')[:3, 3]
    assert hip == pytest.approx([0.0, geometry.hip_half_width, 0.0])
    assert joints['left_knee_flexion'].origin[2, 3] == pytest.approx(-geometry.thigh)


def planned_samples(subject, speed, count=40):
    """Rows of a planned walk from standing: the start, speeding up, steady strides."""
    _, values, _, _, _ = run_profile(subject, [(0.0, speed)], 200.0, 5.0)
    return values[np.linspace(20, len(values) - 1, count).astype(int)]


def worst_errors(robot, subject, centre, angles, names=DEFAULT_JOINT_NAMES):
    """Largest URDF-minus-model error (m) of hips, knees, ankles, feet, and of foot rotation."""
    points = leg_points(subject, centre, angles)
    position_error = rotation_error = 0.0
    for k, pose in enumerate(angles):
        robot.update_cfg(dict(zip(names, pose)))
        for side in ('left', 'right'):
            for link, point in (('hip', 'hip'), ('shank', 'knee'), ('foot', 'ankle'),
                                ('foot_cor', 'foot')):
                frame = robot.get_transform(f'{side}_{link}', 'pelvis')
                # The base link is the pelvis centre in the heading frame.
                planned = points[f'{side}_{point}'][k] - centre[k]
                position_error = max(position_error, np.abs(frame[:3, 3] - planned).max())
            rotation = robot.get_transform(f'{side}_foot_cor', 'pelvis')[:3, :3]
            pitch = points[f'{side}_pitch'][k]
            level = np.array([[math.cos(pitch), 0.0, math.sin(pitch)], [0.0, 1.0, 0.0],
                              [-math.sin(pitch), 0.0, math.cos(pitch)]])
            rotation_error = max(rotation_error, np.abs(rotation - level).max())
    return position_error, rotation_error


@pytest.mark.parametrize('speed', [0.6, 1.3, 1.8])
def test_urdf_forward_kinematics_puts_the_feet_where_the_planner_does(tmp_path, speed):
    subject = SubjectParameters()
    robot = write(tmp_path)
    rows = planned_samples(subject, speed)
    angles = rows[:, JOINT_ANGLES]
    assert np.ptp(angles[:, -1]) > 0.02 and np.ptp(angles[:, -2]) > 0.01   # turns and lists
    position_error, rotation_error = worst_errors(robot, subject, rows[:, PELVIS_CENTRE], angles)
    assert position_error < 1e-6            # hips, knees, ankles and feet: exact
    assert rotation_error < 1e-6            # the foot frame is level in roll, pitched as planned


def test_any_pelvis_pose_tilt_included_poses_the_urdf_as_the_model(tmp_path):
    """Random joint angles with tilt, list and rotation of up to 0.3 rad (the model's FK)."""
    subject = SubjectParameters()
    robot = write(tmp_path)
    rng = np.random.default_rng(18)
    angles = rng.uniform(-0.3, 0.3, (60, len(DEFAULT_JOINT_NAMES)))
    knees = [4 * leg + JOINTS.index('knee_flexion') for leg in range(2)]
    angles[:, knees] = rng.uniform(0.0, 1.2, (60, 2))
    centre = rng.uniform(-1.0, 1.0, (60, 3))
    position_error, rotation_error = worst_errors(robot, subject, centre, angles)
    assert position_error < 1e-6 and rotation_error < 1e-6


def test_a_subject_file_and_joint_names_are_used(tmp_path):
    names = [f'exo_{k}' for k in range(11)]
    subject_file = REPO / 'config/subjects/tall_subject.yaml'
    robot = write(tmp_path, '--subject', subject_file, '--names', ','.join(names))
    assert sorted(robot.actuated_joint_names) == sorted(names)
    from saddle_planner.parameter_file import load_subject
    subject, _ = load_subject(str(subject_file))
    knee = {joint.name: joint for joint in robot.robot.joints}['exo_2']
    assert knee.origin[2, 3] == pytest.approx(-LegGeometry.of(subject).thigh)
    rows = planned_samples(subject, 1.2)
    errors = worst_errors(robot, subject, rows[:, PELVIS_CENTRE], rows[:, JOINT_ANGLES], names)
    assert max(errors) < 1e-6


@pytest.mark.parametrize('args, message', [
    (['--out', 'legs.xml'], 'ending in .urdf'),
    (['--out', 'legs.urdf', '--names', 'a,b,c'], '3 names; allowed: 11'),
    (['--out', 'legs.urdf', '--names', 'a,b,c,d,e,f,g,h'], '8 names; allowed: 11'),
    (['--out', 'legs.urdf', '--names', 'a,a,b,c,d,e,f,g,h,i,j'], 'given twice'),
    (['--out', 'legs.urdf', '--names', 'a,b,c,d,e,f,g,h,i,j,bad name'], "'bad name'"),
    (['--out', 'legs.urdf', '--names', 'a,b,c,d,e,f,g,h,i,j,pelvis_body'], 'pelvis_body: the'),
    (['--out', 'no_such_dir/legs.urdf'], 'cannot write'),
])
def test_bad_arguments_are_one_line_and_exit_2(tmp_path, args, message):
    args = [str(tmp_path / a) if a.startswith(('legs.', 'no_such')) else a for a in args]
    result = gait('urdf', *args)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('gait urdf: error:'), result.stderr
    assert message in lines[0], lines[0]
