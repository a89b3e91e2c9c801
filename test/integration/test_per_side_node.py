"""A per-side gait over real DDS: symmetry 0 and 1, a bad symmetry, and the session replanned."""

from conftest import gait
from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
from ros_harness import PlannerProcess, set_parameter

pytestmark = pytest.mark.ros
ASYMMETRY = 0.3


def footprints(messages, side):
    """Return (time the foot is first flat, side, x) of each place a foot stood flat."""
    prints, previous = [], None
    for _, message in messages:
        pose = message.pose
        flat = abs(pose.position.z) < 1e-9 and abs(pose.orientation.y) < 1e-12
        x = round(pose.position.x, 9)
        if flat and x != previous:
            stamp = message.header.stamp.sec + message.header.stamp.nanosec * 1e-9
            prints.append((stamp, side, pose.position.x))
        previous = x if flat else None
    return prints


def test_symmetry_zero_walks_each_side_one_blends_to_symmetric_and_replan_is_zero(
        tmp_path, probe):
    feet = {side: probe.subscribe(f'{side}_foot_setpoint', PoseStamped)
            for side in ('left', 'right')}
    bag = tmp_path / 'walk'
    process = PlannerProcess(tmp_path, probe.namespace, '-p', f'log.directory:={bag}',
                             '-p', 'initial_speed:=1.0', '-p', 'command_timeout:=0.0',
                             '-p', f'subject.step_length_asymmetry:={ASYMMETRY}',
                             '-p', 'subject.heel_strike_angle_asymmetry:=0.1')
    try:
        assert probe.spin_until(lambda: len(feet['left']) > 0, 20.0), process.output()
        probe.spin_for(9.0)
        refused = set_parameter(probe, 'symmetry', 1.5)
        assert not refused.successful and 'symmetry' in refused.reason, refused.reason
        refused = set_parameter(probe, 'symmetry', 'even')
        assert not refused.successful, refused.reason
        changed_at = probe.node.get_clock().now().nanoseconds * 1e-9
        assert set_parameter(probe, 'symmetry', 1.0).successful
        probe.spin_for(6.0)
    finally:
        assert process.stop() == 0, process.output()
    prints = sorted(footprints(feet['left'], 'left') + footprints(feet['right'], 'right'))
    latest, steps = {}, []          # each landing from the other foot's latest footprint
    for time, side, x in prints:
        other = 'right' if side == 'left' else 'left'
        if other in latest and side in latest:
            steps.append((time, side, x - latest[other]))
        latest[side] = x
    assert all(a[1] != b[1] for a, b in zip(steps, steps[1:])), steps   # sides alternate
    steady = [s for s in steps if prints[0][0] + 6.0 < s[0] < changed_at]
    after = [s for s in steps if s[0] > changed_at + 2.0]
    assert len(steady) >= 4 and len(after) >= 4, steps
    for earlier, later in zip(steady, steady[1:]):
        left = earlier if earlier[1] == 'left' else later
        right = later if left is earlier else earlier
        # The left step (1 + a/2) times the symmetric one, the right (1 - a/2).
        assert left[2] / right[2] == pytest.approx((1 + ASYMMETRY / 2) / (1 - ASYMMETRY / 2),
                                                   abs=1e-6)
        assert left[2] - right[2] == pytest.approx(ASYMMETRY * (left[2] + right[2]) / 2.0,
                                                   abs=1e-6)
    lengths = np.array([s[2] for s in after])
    assert np.ptp(lengths) < 1e-6, lengths
    assert lengths.mean() == pytest.approx((steady[0][2] + steady[1][2]) / 2.0, abs=1e-6)
    result = gait('replan', bag)
    assert result.returncode == 0, result.stderr
    for line in result.stdout.splitlines():
        assert 'largest deviation 0 m' in line, line
