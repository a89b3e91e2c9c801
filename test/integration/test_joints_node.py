"""Joint-space setpoints beyond the model: `gait table`'s reasons, the node's topics, the bag."""

import math

from conftest import gait, subject_yaml
from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
from ros_harness import LATCHED, PlannerProcess, record_session
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory


def test_gait_table_shows_the_reachability_reason(tmp_path, subject):
    path = tmp_path / 'stiff.yaml'
    path.write_text(subject_yaml(dict(subject.as_dict(), ankle_dorsiflexion_max=0.2)))
    result = gait('table', '--subject', path, '--speeds', '1.0')
    assert 'ankle dorsiflexion' in result.stderr + result.stdout
    assert 'subject.ankle_dorsiflexion_max' in result.stderr + result.stdout


NAMES = ['lh_fe', 'lh_aa', 'lk', 'la', 'rh_fe', 'rh_aa', 'rk', 'ra', 'p_tilt', 'p_list',
         'p_rot']


@pytest.mark.ros
def test_node_publishes_joint_setpoints_and_trajectories(tmp_path, probe):
    states = probe.subscribe('joint_setpoints', JointState)
    poses = probe.subscribe('com_setpoint', PoseStamped)
    trajectories = probe.subscribe('joint_trajectory', JointTrajectory, LATCHED)
    params = tmp_path / 'names.yaml'
    params.write_text(f'{probe.namespace}/saddle_planner:\n  ros__parameters:\n'
                      f'    joints:\n      names: {NAMES}\n')
    process = PlannerProcess(tmp_path, probe.namespace, '--params-file', str(params), '-p',
                             'initial_speed:=1.2', '-p', 'rate_hz:=200.0')
    try:
        assert probe.spin_until(lambda: len(trajectories) >= 3 and len(states) > 400, 30.0), \
            process.output()
    finally:
        process.stop()
    message = states[-1][1]
    assert list(message.name) == NAMES
    assert len(message.position) == 11 and len(message.velocity) == 11
    stamp_of = {(m.header.stamp.sec, m.header.stamp.nanosec) for _, m in poses}
    joint_stamps = [(m.header.stamp.sec, m.header.stamp.nanosec) for _, m in states]
    assert sum(s in stamp_of for s in joint_stamps) > 0.95 * len(joint_stamps)   # same ticks
    knee = np.array([m.position[2] for _, m in states])
    assert knee.max() > math.radians(45.0) and knee.min() > -0.1      # walking: swing flexion
    trajectory = trajectories[-1][1]
    assert list(trajectory.joint_names) == NAMES and len(trajectory.points) > 20
    offsets = [p.time_from_start.sec + p.time_from_start.nanosec * 1e-9
               for p in trajectory.points]
    assert np.all(np.diff(offsets) > 0) and offsets[-1] > 0.5     # the rest of this step and next
    assert all(len(p.positions) == 11 and len(p.velocities) == 11 for p in trajectory.points)
    # The pelvis turns (about z) and lists (about x) in the first steps from standing.
    assert np.ptp([m.position[10] for _, m in states]) > math.radians(1.0)
    assert np.ptp([m.position[9] for _, m in states]) > math.radians(1.0)


@pytest.mark.ros
def test_joints_disabled_means_no_joint_topics(tmp_path, probe):
    states = probe.subscribe('joint_setpoints', JointState)
    poses = probe.subscribe('com_setpoint', PoseStamped)
    process = PlannerProcess(tmp_path, probe.namespace, '-p', 'joints.enabled:=false')
    try:
        assert probe.spin_until(lambda: len(poses) > 50, 20.0), process.output()
        probe.spin_for(0.5)
    finally:
        process.stop()
    assert not states
    assert not probe.node.get_publishers_info_by_topic(probe.topic('joint_setpoints'))
    assert not probe.node.get_publishers_info_by_topic(probe.topic('pelvis_setpoint'))


@pytest.mark.ros
@pytest.mark.parametrize('names, message', [
    (['a'] * 11, 'repeat; allowed: 11 distinct names'),
    (['a', 'b'], '2 names'),
    (list('abcdefgh'), '8 names'),                       # the names before the pelvis
    (['a b'] + list('bcdefghijk'), "name 'a b'; allowed: non-empty, no spaces"),
])
def test_bad_joint_names_are_refused_before_publishing(tmp_path, probe, names, message):
    params = tmp_path / 'bad.yaml'
    params.write_text(f'{probe.namespace}/saddle_planner:\n  ros__parameters:\n'
                      f'    joints:\n      names: {names}\n')
    process = PlannerProcess(tmp_path, probe.namespace, '--params-file', str(params))
    assert process.wait(20.0) == 2
    assert 'joints.names' in process.output() and message in process.output(), \
        process.output()


@pytest.mark.ros
def test_the_session_bag_holds_the_joint_topics(tmp_path):
    from saddle_planner.bag.reader import Bag
    session = record_session(tmp_path, [(1.2, 3.0)])
    bag = Bag(session['bag'])
    counts = {topic['name'].rsplit('/', 1)[-1]: topic for topic in bag.info()['topics']}
    assert counts['joint_setpoints']['type'] == 'sensor_msgs/msg/JointState'
    assert counts['joint_setpoints']['count'] > 500
    assert counts['joint_trajectory']['type'] == 'trajectory_msgs/msg/JointTrajectory'
    assert counts['joint_trajectory']['count'] >= 3
    assert counts['joint_setpoints']['count'] == pytest.approx(
        counts['com_setpoint']['count'], abs=2)
