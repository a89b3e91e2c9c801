"""The planner node over real DDS: the node in its own process, a probe node in this one."""

import math
import subprocess
import sys
import time

from conftest import DEFAULT_SUBJECT, python_env
from geometry_msgs.msg import PoseStamped, Twist
from lifecycle_msgs.msg import State, Transition
import numpy as np
import pytest
from ros_harness import (change_state, LATCHED, lifecycle_state, PlannerProcess,
                         set_parameter)
from saddle_planner.model import SubjectParameters
from std_msgs.msg import Float64, UInt8
from std_srvs.srv import Trigger

pytestmark = pytest.mark.ros
STANDING = 0


@pytest.fixture
def start(tmp_path, probe):
    processes = []

    def start(*ros_args, **kwargs):
        process = PlannerProcess(tmp_path, probe.namespace, *ros_args, **kwargs)
        processes.append(process)
        return process
    yield start
    for process in processes:
        process.stop()


def listen(probe):
    topics = {name: probe.subscribe(name, PoseStamped)
              for name in ('com_setpoint', 'left_foot_setpoint', 'right_foot_setpoint')}
    topics['gait_phase'] = probe.subscribe('gait_phase', UInt8, LATCHED)
    return topics


def stamps(messages):
    return np.array([m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for _, m in messages])


def xs(messages):
    return np.array([m.pose.position.x for _, m in messages])


def first_message(probe, store, process, timeout=15.0):
    assert probe.spin_until(lambda: len(store) > 0 or process.process.poll() is not None,
                            timeout), 'no setpoint arrived:\n' + process.output()
    assert store, 'planner exited:\n' + process.output()


def test_setpoints_arrive_at_the_rate_in_the_frame(probe, start):
    topics = listen(probe)
    process = start('-p', 'rate_hz:=200.0', '-p', 'frame_id:=treadmill')
    first_message(probe, topics['com_setpoint'], process)
    for store in topics.values():
        store.clear()
    probe.spin_for(3.0)
    for name in ('com_setpoint', 'left_foot_setpoint', 'right_foot_setpoint'):
        messages = topics[name]
        assert all(m.header.frame_id == 'treadmill' for _, m in messages)
        gaps = np.diff(stamps(messages))
        # The period itself (a drifting timer, like rclpy's at 5.46 ms, fails this) ...
        assert np.median(gaps) == pytest.approx(0.005, rel=0.02), name
        assert gaps.min() > 0.0
        # ... and the count, allowing for this VM's own stalls (docs/performance.md: a plain
        # sleep loop here misses up to ~1.5 % of deadlines, for up to ~110 ms each).
        rate = (len(messages) - 1) / (stamps(messages)[-1] - stamps(messages)[0])
        assert rate > 0.7 * 200.0, name


def test_com_advances_at_the_commanded_speed(probe, start):
    topics = listen(probe)
    command = probe.publisher('target_speed', Float64)
    process = start('-p', 'initial_speed:=1.0', '-p', 'rate_hz:=250.0')
    first_message(probe, topics['com_setpoint'], process)
    timer = probe.node.create_timer(0.05, lambda: command.publish(Float64(data=1.0)))
    probe.spin_for(4.0)                        # start step, then up to 1.0 m/s
    topics['com_setpoint'].clear()
    probe.spin_for(3.0)
    probe.node.destroy_timer(timer)
    messages = topics['com_setpoint']
    t, x = stamps(messages), xs(messages)
    assert (x[-1] - x[0]) / (t[-1] - t[0]) == pytest.approx(1.0, rel=0.04)
    vy = np.diff([m.pose.position.y for _, m in messages])
    assert np.abs(vy).max() < 0.01


def landings(messages):
    """Positions where a foot stood still (flat on the ground), one per stance."""
    x = xs(messages)
    z = np.array([m.pose.position.z for _, m in messages])
    flat = (z < 1e-9) & (np.abs(np.gradient(x)) < 1e-9)
    spots = []
    for value in x[flat]:
        if not spots or abs(value - spots[-1]) > 0.05:
            spots.append(value)
    return np.array(spots)


def test_speed_change_lengthens_the_next_steps_without_jumps(probe, start):
    topics = listen(probe)
    command = probe.publisher('target_speed', Float64)
    speed = {'value': 0.7}
    process = start('-p', 'initial_speed:=0.7', '-p', 'rate_hz:=250.0',
                    '-p', 'max_speed_change_per_step:=0.2')
    first_message(probe, topics['com_setpoint'], process)
    timer = probe.node.create_timer(0.05, lambda: command.publish(Float64(data=speed['value'])))
    probe.spin_for(9.0)                 # from standing, 0.2 m/s a step up to 0.7, then held
    speed['value'] = 1.3
    probe.spin_for(6.0)
    probe.node.destroy_timer(timer)
    for name in ('com_setpoint', 'left_foot_setpoint', 'right_foot_setpoint'):
        messages = topics[name]
        position = np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z]
                             for _, m in messages])
        dt = np.diff(stamps(messages))
        speed_of = np.linalg.norm(np.diff(position, axis=0), axis=1) / dt
        assert speed_of.max() < 7.0, name                  # no jump: feet peak near 5 m/s
    left = landings(topics['left_foot_setpoint'])
    strides = np.diff(left)
    assert len(strides) >= 6
    # From standing the walk ramps up (0.2 m/s a step) to strides at 0.7 m/s, holds them, then
    # lengthens them up to 1.3 m/s: the default's step lengths.
    subject = SubjectParameters()
    at_first_speed = 2 * subject.step_length(0.7)
    assert np.sum(np.abs(strides - at_first_speed) < 0.01) >= 2
    assert strides[-1] == pytest.approx(2 * subject.step_length(1.3), abs=0.01)
    assert np.all(np.diff(strides[1:]) > -1e-3)


def current_phase(topics):
    phases = topics['gait_phase']
    return phases[-1][1].data if phases else None


def walking(topics):
    return current_phase(topics) not in (None, STANDING)


def wait_standing(probe, topics, timeout=12.0):
    return probe.spin_until(lambda: current_phase(topics) == STANDING, timeout)


def assert_still(probe, topics):
    # Setpoints published just before the phase turned to standing may reach the probe after
    # the phase message (no order across topics): let them arrive before measuring.
    probe.spin_for(0.3)
    topics['com_setpoint'].clear()
    probe.spin_for(0.5)
    messages = topics['com_setpoint']
    positions = np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z]
                          for _, m in messages])
    assert len(messages) > 50                             # setpoints go on while standing
    assert np.abs(positions - positions[0]).max() < 1e-9  # zero velocity


def test_stop_service_ends_standing(probe, start):
    topics = listen(probe)
    process = start('-p', 'initial_speed:=1.2')
    first_message(probe, topics['com_setpoint'], process)
    probe.spin_for(2.0)
    response = probe.call(Trigger, 'saddle_planner/stop', Trigger.Request())
    assert response.success and 'stopping' in response.message
    assert wait_standing(probe, topics)
    assert_still(probe, topics)


def test_speed_zero_ends_standing_and_cmd_vel_restarts(probe, start):
    topics = listen(probe)
    twist = probe.publisher('cmd_vel', Twist)
    process = start('-p', 'initial_speed:=0.0', '-p', 'command_timeout:=0.0')
    first_message(probe, topics['com_setpoint'], process)
    assert wait_standing(probe, topics, 3.0)
    message = Twist()
    message.linear.x = 0.9
    twist.publish(message)
    assert probe.spin_until(lambda: walking(topics), 5.0)
    probe.spin_for(2.0)
    message.linear.x = 0.0
    twist.publish(message)
    assert wait_standing(probe, topics)
    assert_still(probe, topics)


def test_stale_command_stops_the_gait(probe, start):
    topics = listen(probe)
    command = probe.publisher('target_speed', Float64)
    process = start('-p', 'initial_speed:=0.0', '-p', 'command_timeout:=0.0')
    first_message(probe, topics['com_setpoint'], process)
    result = set_parameter(probe, 'command_timeout', 0.3)     # takes effect at run time
    assert result.successful, result.reason
    timer = probe.node.create_timer(0.05, lambda: command.publish(Float64(data=1.0)))
    assert probe.spin_until(lambda: walking(topics), 5.0)
    probe.spin_for(1.5)
    probe.node.destroy_timer(timer)          # the command source goes silent
    assert wait_standing(probe, topics)
    assert 'no command for 0.3 s' in process.output() or probe.spin_until(
        lambda: 'no command for 0.3 s' in process.output(), 3.0)


def test_bad_commands_do_not_interrupt_setpoints(probe, start):
    from diagnostic_msgs.msg import DiagnosticArray
    topics = listen(probe)
    diagnostics = probe.subscribe('/diagnostics', DiagnosticArray)
    command = probe.publisher('target_speed', Float64)
    process = start('-p', 'initial_speed:=1.0', '-p', 'rate_hz:=200.0',
                    '-p', 'max_command_rate:=100.0')
    first_message(probe, topics['com_setpoint'], process)
    topics['com_setpoint'].clear()
    bad = [math.nan, math.inf, -math.inf, -1.0, 1e9, -0.0]
    for round_ in range(40):
        for value in bad:
            command.publish(Float64(data=value))
        probe.spin_for(0.02)
    for _ in range(600):                   # a flood: far above max_command_rate
        command.publish(Float64(data=1.0))
    probe.spin_for(2.0)
    gaps = np.diff(stamps(topics['com_setpoint']))
    # Setpoints never stopped: no gap beyond this VM's own stalls (a plain sleep loop here
    # stalls for up to ~110 ms; docs/performance.md), and almost every period on time.
    assert gaps.max() < 0.25
    assert np.mean(gaps < 0.011) > 0.95
    assert process.process.poll() is None

    def counts():
        mine = [s for _, a in diagnostics for s in a.status if s.name == 'saddle_planner: gait'
                and any(v.key == 'rejected_commands' and v.value != '0' for v in s.values)]
        return {v.key: v.value for v in mine[-1].values} if mine else None
    assert probe.spin_until(lambda: counts() and counts()['flood_dropped_commands'] != '0', 4.0)
    values = counts()
    # 240 bad commands in 0.8 s, at most 100/s pass the flood limit; 4 of each 6 are invalid.
    assert int(values['rejected_commands']) >= 50
    assert int(values['clamped_commands']) >= 1
    assert 'rejected' in process.output()


def settles(probe, messages, quiet=0.3, timeout=5.0):
    """Spin until `messages` stops growing for `quiet` s; False if it still grows at timeout."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        count = len(messages)
        probe.spin_for(quiet)
        if len(messages) == count:
            return True
    return False


def test_lifecycle_transitions(probe, start):
    topics = listen(probe)
    start('-p', 'autostart:=false', '-p', 'initial_speed:=1.0')
    assert probe.spin_until(lambda: probe.node.count_publishers(
        probe.topic('com_setpoint')) == 0, 5.0)
    assert lifecycle_state(probe).id == State.PRIMARY_STATE_UNCONFIGURED
    probe.spin_for(0.5)
    assert not topics['com_setpoint']
    assert change_state(probe, Transition.TRANSITION_CONFIGURE)
    assert lifecycle_state(probe).id == State.PRIMARY_STATE_INACTIVE
    probe.spin_for(0.5)
    assert not topics['com_setpoint']                       # inactive: nothing published
    assert change_state(probe, Transition.TRANSITION_ACTIVATE)
    assert probe.spin_until(lambda: len(topics['com_setpoint']) > 100, 10.0)
    probe.spin_for(1.5)                                     # walking
    assert walking(topics)
    assert change_state(probe, Transition.TRANSITION_DEACTIVATE)   # walks to standing first
    assert lifecycle_state(probe).id == State.PRIMARY_STATE_INACTIVE
    assert settles(probe, topics['com_setpoint'])           # the last ones in flight arrive
    last = topics['com_setpoint'][-1][1]
    count = len(topics['com_setpoint'])
    assert current_phase(topics) == STANDING
    probe.spin_for(0.5)
    assert len(topics['com_setpoint']) == count             # setpoints stopped after standing
    final = topics['com_setpoint'][-3:]                     # the standing ticks
    assert np.ptp(xs(final)) < 1e-9 and last.pose.position.z > 0.9
    assert change_state(probe, Transition.TRANSITION_CLEANUP)
    assert lifecycle_state(probe).id == State.PRIMARY_STATE_UNCONFIGURED
    assert change_state(probe, Transition.TRANSITION_CONFIGURE)
    assert change_state(probe, Transition.TRANSITION_INACTIVE_SHUTDOWN)
    assert lifecycle_state(probe).id == State.PRIMARY_STATE_FINALIZED


def test_parameters_at_run_time(probe, start):
    topics = listen(probe)
    process = start('-p', 'initial_speed:=1.0')
    first_message(probe, topics['com_setpoint'], process)
    result = set_parameter(probe, 'max_speed', 0.8)
    assert result.successful, result.reason
    result = set_parameter(probe, 'rate_hz', 100.0)
    assert not result.successful and 'read-only' in result.reason
    result = set_parameter(probe, 'max_speed', 9.0)
    assert not result.successful and '9.0' in result.reason
    # Limits that would leave nothing to walk are refused with the reason (issue 8) ...
    result = set_parameter(probe, 'max_speed', 0.05)
    assert not result.successful and 'below the feasible minimum' in result.reason
    result = set_parameter(probe, 'min_speed', 1.0)
    assert not result.successful and 'above max_speed' in result.reason
    # ... and 0.0 means the subject's feasible limit, as the README says.
    result = set_parameter(probe, 'max_speed', 0.0)
    assert result.successful, result.reason
    result = set_parameter(probe, 'command_timeout', 'soon')
    assert not result.successful


def for_node(probe, text):
    """Key a `saddle_planner:` parameter file for the planner in the probe's namespace."""
    return text.replace('saddle_planner:', f'{probe.namespace}/saddle_planner:', 1)


def subject_file(tmp_path, text):
    path = tmp_path / 'params.yaml'
    path.write_text(text)
    return path


GOOD = (
    'saddle_planner:\n  ros__parameters:\n    rate_hz: 250.0\n    subject:\n'
    + ''.join(f'      {line.strip()}\n' for line in DEFAULT_SUBJECT.read_text()
              .split('subject:\n', 1)[1].splitlines()))


@pytest.mark.parametrize('mangle, message', [
    (lambda t: t.replace('      body_height: 1.71', ''), 'subject.body_height: missing'),
    (lambda t: t.replace('body_height: 1.71', 'body_height: 2'),
     'subject.body_height: expected a float (write 2.0, not 2)'),
    (lambda t: t.replace('rate_hz: 250.0', 'rate_hz: 5000.0'),
     'parameter rate_hz: 5000.0 is out of range; allowed: 1.0 to 1000.0'),
    (lambda t: t.replace('rate_hz: 250.0', 'rate_hx: 250.0'), "unknown parameter 'rate_hx'"),
    (lambda t: t.replace('rate_hz: 250.0', 'rate_hz: 250'),
     'parameter rate_hz: expected a float (write 250.0, not 250)'),
    (lambda t: t.replace('a_y_law', 'x').replace('rate_hz: 250.0', 'a_y_law: "cubic"'),
     "parameter a_y_law: 'cubic' is not allowed; allowed: paper, dimensional"),
])
def test_bad_parameter_file_exits_before_publishing(probe, start, tmp_path, mangle, message):
    topics = listen(probe)
    text = mangle(GOOD)
    assert text != GOOD
    process = start('--params-file', str(subject_file(tmp_path, for_node(probe, text))))
    assert process.wait(20.0) == 2
    assert message in process.output(), process.output()
    probe.spin_for(0.3)
    assert not topics['com_setpoint']


def test_missing_parameter_file_exits(probe, start, tmp_path):
    process = start('--params-file', str(tmp_path / 'nowhere.yaml'))
    assert process.wait(20.0) == 2
    assert 'nowhere.yaml: no such file' in process.output()


def test_good_parameter_file_runs(probe, start, tmp_path):
    topics = listen(probe)
    process = start('--params-file', str(subject_file(tmp_path, for_node(probe, GOOD))))
    first_message(probe, topics['com_setpoint'], process)
    assert '250 Hz' in process.output()           # the file's values were applied


def test_out_of_range_override_on_the_command_line_exits(probe, start):
    process = start('-p', 'rate_hz:=0.5')
    assert process.wait(20.0) == 2
    assert 'rate_hz' in process.output()


def test_sigterm_exits_cleanly(probe, start):
    import signal
    topics = listen(probe)
    process = start()
    first_message(probe, topics['com_setpoint'], process)
    assert process.stop(signal.SIGTERM) == 0


def test_setpoints_follow_simulated_time(probe, start):
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    topics = listen(probe)
    clock = probe.publisher('/clock', Clock,
                            QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
    sim = {'ns': 5_000 * 1_000_000_000}

    def advance():            # simulated time runs at half the wall clock's speed
        sim['ns'] += 5_000_000
        message = Clock()
        message.clock.sec, message.clock.nanosec = divmod(sim['ns'], 1_000_000_000)
        clock.publish(message)
    timer = probe.node.create_timer(0.01, advance)
    process = start('-p', 'use_sim_time:=true', '-p', 'rate_hz:=100.0',
                    '-p', 'initial_speed:=1.0')
    first_message(probe, topics['com_setpoint'], process)
    probe.spin_for(4.0)
    topics['com_setpoint'].clear()
    probe.spin_for(4.0)
    probe.node.destroy_timer(timer)
    messages = topics['com_setpoint']
    stamps_s = stamps(messages)
    assert stamps_s.min() > 5_000.0 and stamps_s.max() <= sim['ns'] * 1e-9 + 1e-6
    assert stamps_s[-1] - stamps_s[0] == pytest.approx(2.0, abs=0.3)   # 4 s wall = 2 s sim
    x = xs(messages)
    # The plan follows simulated time: CoM advance matches sim-time elapsed at <= 1 m/s.
    assert 0.3 < x[-1] - x[0] <= 1.0 * (stamps_s[-1] - stamps_s[0]) + 0.05


WITHOUT = ('import sys; sys.modules["{}"] = None; '     # import it: ImportError
           'from saddle_planner.node.main import main; sys.exit(main())')


@pytest.mark.parametrize('module', ['mcap', 'zstandard'])
def test_runs_with_logging_off_where_mcap_is_not_installed(probe, tmp_path, module):
    received = probe.subscribe('com_setpoint', PoseStamped)
    command = [sys.executable, '-c', WITHOUT.format(module)]
    process = PlannerProcess(tmp_path, probe.namespace, '-p', 'log.enabled:=false',
                             command=command)
    try:
        assert probe.spin_until(lambda: len(received) > 10, 20.0), process.output()
    finally:
        assert process.stop() == 0, process.output()
    logging = PlannerProcess(tmp_path, probe.namespace + '_log', command=command)
    assert logging.wait(30) == 2, logging.output()
    assert f"log.enabled is true but the Python package '{module}' is not installed" in \
        logging.output()


def test_speed_profile_exits_when_no_planner_listens(probe, tmp_path):
    received = probe.subscribe('com_setpoint', PoseStamped)
    planner = PlannerProcess(tmp_path, probe.namespace, '-p', 'log.enabled:=false', '-p',
                             'initial_speed:=0.0')
    # Long enough for the profile to discover the planner on a loaded machine (1.5 s was not).
    command = [sys.executable, '-m', 'saddle_planner.node.speed_profile', '--preset', 'demo',
               '--no-planner-timeout', '4', '--ros-args', '-r', f'__ns:={probe.namespace}']
    runner = subprocess.Popen(command, env=python_env(), stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True)
    try:
        assert probe.spin_until(lambda: len(received) > 0, 20.0), planner.output()
        start = received[-1][1].pose.position.x
        assert probe.spin_until(lambda: received[-1][1].pose.position.x > start + 0.5, 20.0)
        assert runner.poll() is None                   # driving the planner
        assert planner.stop() == 0
        output, _ = runner.communicate(timeout=20)
    finally:
        runner.kill()
        planner.stop()
    assert runner.returncode == 1, output
    assert 'no planner has subscribed to' in output and 'for 4 s' in output
