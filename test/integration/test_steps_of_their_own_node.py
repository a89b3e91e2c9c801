"""One session that turns, changes its symmetry and steps on demand, replanned to 0 m over DDS."""

from conftest import gait
from geometry_msgs.msg import PoseStamped
import pytest
from ros_harness import PlannerProcess, set_parameter
from saddle_planner.model.step import DOUBLE_SUPPORT, STANDING
from std_msgs.msg import Float64, UInt8
from std_srvs.srv import Trigger

pytestmark = pytest.mark.ros


def test_a_session_with_turns_symmetry_and_steps_on_demand_replans_to_zero(tmp_path, probe):
    com = probe.subscribe('com_setpoint', PoseStamped)
    phase = probe.subscribe('gait_phase', UInt8)
    bag = tmp_path / 'session'
    process = PlannerProcess(tmp_path, probe.namespace, '-p', f'log.directory:={bag}',
                             '-p', 'command_timeout:=0.0',
                             '-p', 'subject.step_length_asymmetry:=0.2',
                             '-p', 'subject.stance_asymmetry:=0.04')
    speed = probe.publisher('target_speed', Float64)
    yaw_rate = probe.publisher('target_yaw_rate', Float64)

    def step():
        return probe.call(Trigger, 'saddle_planner/step', Trigger.Request())
    try:
        assert probe.spin_until(lambda: len(com) > 0, 20.0), process.output()
        speed.publish(Float64(data=0.9))                    # walk, turning left
        probe.spin_for(1.0)
        yaw_rate.publish(Float64(data=0.25))
        probe.spin_for(4.0)
        assert set_parameter(probe, 'symmetry', 0.5).successful
        probe.spin_for(3.0)
        refused = set_parameter(probe, 'mode', 'on_demand')  # walking: refused
        assert not refused.successful and 'only while standing' in refused.reason
        speed.publish(Float64(data=0.0))
        assert probe.spin_until(lambda: phase and phase[-1][1].data == STANDING, 15.0)
        heading = com[-1][1].pose.orientation
        assert abs(heading.z) > 0.3, heading                # the walk turned (sin(yaw/2))
        assert set_parameter(probe, 'mode', 'on_demand').successful
        for _ in range(2):                                  # two steps along the new heading
            response = step()
            assert response.success, response.message
            probe.spin_for(2.6)
            assert phase[-1][1].data == DOUBLE_SUPPORT
        assert probe.call(Trigger, 'saddle_planner/stop', Trigger.Request()).success
        assert probe.spin_until(lambda: phase[-1][1].data == STANDING, 10.0)
        assert set_parameter(probe, 'mode', 'continuous').successful
        speed.publish(Float64(data=0.6))                    # and walk on
        probe.spin_for(3.0)
    finally:
        assert process.stop() == 0, process.output()
    result = gait('replan', bag)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert len(lines) >= 3, result.stdout
    for line in lines:
        assert 'largest deviation 0 m' in line, line
