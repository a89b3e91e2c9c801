"""Turning over DDS: cmd_vel's angular.z and target_yaw_rate turn the published walk."""

import math
import re
import subprocess
import sys

from conftest import gait, python_env
from geometry_msgs.msg import PoseStamped, Twist
import numpy as np
import pytest
from ros_harness import ensure_rclpy, PlannerProcess, Probe, unique_namespace
from rosbags.highlevel import AnyReader
from std_msgs.msg import Float64

pytestmark = pytest.mark.ros


def twist(speed, yaw_rate):
    message = Twist()
    message.linear.x, message.angular.z = speed, yaw_rate
    return message


def yaw_of(message):
    q = message.pose.orientation
    return 2.0 * math.atan2(q.z, q.w)


@pytest.fixture(scope='module')
def turning_session(tmp_path_factory):
    """Log a session: cmd_vel 0.8 m/s turning 0.3 rad/s, bad yaw rates, a stop."""
    ensure_rclpy()
    root = tmp_path_factory.mktemp('turning')
    namespace = unique_namespace()
    probe = Probe(namespace)
    com = probe.subscribe('com_setpoint', PoseStamped)
    left = probe.subscribe('left_foot_setpoint', PoseStamped)
    cmd_vel = probe.publisher('cmd_vel', Twist)
    yaw_rate = probe.publisher('target_yaw_rate', Float64)
    bag = root / 'walk'
    # No command timeout: cmd_vel is sent once here, not streamed as a teleop source does.
    process = PlannerProcess(root, namespace, '-p', f'log.directory:={bag}', '-p',
                             'rate_hz:=200.0', '-p', 'command_timeout:=0.0')
    marks = {}
    try:
        assert probe.spin_until(lambda: len(com) > 0, 20.0), process.output()
        marks['command'] = len(com)
        cmd_vel.publish(twist(0.8, 0.3))
        probe.spin_for(10.5)
        marks['bad'] = len(com)
        flowing = []
        for bad in (float('nan'), float('inf'), -float('inf'), 1e9):
            before = len(com)
            yaw_rate.publish(Float64(data=bad))
            probe.spin_for(0.6)
            flowing.append(len(com) - before)
        yaw_rate.publish(Float64(data=-0.2))
        probe.spin_for(3.0)
        cmd_vel.publish(twist(0.0, 0.0))
        probe.spin_for(4.0)
        assert process.stop() == 0, process.output()
        probe.spin_for(0.2)
    finally:
        process.stop()
        probe.close()
    return {'bag': bag, 'com': [m for _, m in com], 'left': [m for _, m in left],
            'marks': marks, 'flowing': flowing, 'namespace': namespace,
            'output': process.output()}


def test_cmd_vel_angular_z_turns_the_published_com_heading(turning_session):
    com = turning_session['com'][turning_session['marks']['command']:]
    times = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in com])
    yaw = np.unwrap([yaw_of(m) for m in com])
    # 3-10 s after the command the walk is at 0.8 m/s (the start ramps up in its first steps)
    # and turns at the commanded 0.3 rad/s: the path's curvature is 0.3 / 0.8 per m.
    window = (times > times[0] + 3.0) & (times < times[0] + 10.0)
    rate = np.polyfit(times[window], yaw[window], 1)[0]
    assert rate == pytest.approx(0.3, rel=0.05)
    # The CoM's own positions lie on a circle of radius v / omega = 0.8 / 0.3 m.
    x = np.array([m.pose.position.x for m in com])[window]
    y = np.array([m.pose.position.y for m in com])[window]
    a = np.column_stack((2.0 * x, 2.0 * y, np.ones_like(x)))
    cx, cy, c = np.linalg.lstsq(a, x * x + y * y, rcond=None)[0]
    assert math.sqrt(c + cx * cx + cy * cy) == pytest.approx(0.8 / 0.3, rel=0.05)
    assert abs(yaw[-1] - yaw[0]) > 1.5                  # it turned, and stands turned


def test_bad_yaw_rates_never_stop_setpoints_and_are_logged_as_received(turning_session):
    # 0.6 s at 200 Hz: about 120 setpoints after each bad yaw rate.
    assert min(turning_session['flowing']) > 90, turning_session['flowing']
    assert 'target_yaw_rate: rejected: yaw_rate: nan rad/s is not finite' in \
        turning_session['output']
    namespace = turning_session['namespace']
    with AnyReader([turning_session['bag']]) as reader:
        def values(topic):
            connections = [c for c in reader.connections if c.topic == topic]
            return [reader.deserialize(raw, c.msgtype).data
                    for c, _, raw in reader.messages(connections=connections)]
        received = values(f'{namespace}/target_yaw_rate')
        applied = values(f'{namespace}/saddle_planner/applied_yaw_rate')
    assert len(received) == 5 and math.isnan(received[0]) and received[1:4] == [
        math.inf, -math.inf, 1e9]
    # Taken: cmd_vel's 0.3, the clamped 1e9, -0.2 and the stop's 0 (nan and inf were not).
    assert len(applied) == 4 and applied[0] == 0.3 and applied[2:] == [-0.2, 0.0]
    assert 0.3 < applied[1] < 1.0


def test_replan_reproduces_the_turning_session(turning_session):
    result = gait('replan', turning_session['bag'])
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert len(lines) == 4
    for line in lines:
        # Positions exactly; orientations to the quaternion round trip's rounding.
        assert 'largest deviation 0 m' in line, line
        angles = [float(value) for value in re.findall(r' ([-+.e\d]+) rad', line)]
        assert angles and max(angles) < 1e-12, line
    assert 'yaw' in lines[0]


def test_the_turn_preset_of_speed_profile_turns_the_planner(probe, tmp_path):
    received = probe.subscribe('com_setpoint', PoseStamped)
    yaw_rates = probe.subscribe('target_yaw_rate', Float64)
    planner = PlannerProcess(tmp_path, probe.namespace, '-p', 'log.enabled:=false', '-p',
                             'initial_speed:=0.0')
    command = [sys.executable, '-m', 'saddle_planner.node.speed_profile', '--preset', 'turn',
               '--ros-args', '-r', f'__ns:={probe.namespace}']
    runner = subprocess.Popen(command, env=python_env(), stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True)
    try:
        assert probe.spin_until(lambda: len(received) > 0, 20.0), planner.output()
        # The preset turns left at 0.3 rad/s from 4 s: the CoM's heading passes 1 rad.
        assert probe.spin_until(lambda: yaw_of(received[-1][1]) > 1.0, 25.0), planner.output()
        assert {m.data for _, m in yaw_rates} >= {0.0, 0.3}
    finally:
        runner.kill()
        runner.communicate(timeout=20)
        assert planner.stop() == 0, planner.output()
