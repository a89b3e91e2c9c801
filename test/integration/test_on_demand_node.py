"""Steps on demand over real DDS: ~/step and step_request take one step each, the bag replans."""

import math

from conftest import gait
from geometry_msgs.msg import PoseStamped
from lifecycle_msgs.msg import Transition
import numpy as np
import pytest
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from ros_harness import change_state, LATCHED, PlannerProcess, set_parameter
from saddle_planner import session
from saddle_planner.bag.reader import Bag
from saddle_planner.bag.tools import decode, typed_topics
from saddle_planner.model import PlannerOptions, StepPlanner, SubjectParameters
from std_msgs.msg import Float64, UInt8
from std_srvs.srv import Trigger

pytestmark = pytest.mark.ros
STANDING, DOUBLE_SUPPORT = 0, 1
#: Long enough for a step on demand at on_demand.speed 0.4 m/s (2.0 s) and its hand-over.
STEP_WAIT = 2.6


def set_queue(probe, value):
    parameter = Parameter(name='on_demand.queue',
                          value=ParameterValue(type=ParameterType.PARAMETER_BOOL,
                                               bool_value=value))
    return probe.call(SetParameters, 'saddle_planner/set_parameters',
                      SetParameters.Request(parameters=[parameter]), idempotent=True).results[0]


def lifts(messages):
    """Count the times a foot leaves the ground in its published setpoints."""
    z = np.array([m.pose.position.z for _, m in messages])
    up = z > 1e-6
    return int(np.sum(up[1:] & ~up[:-1]))


def test_steps_on_demand_over_dds(probe, tmp_path):
    subject = SubjectParameters()
    planner = StepPlanner(subject, PlannerOptions(mode='on_demand'))
    length, longest = planner.on_demand.length, planner.on_demand.longest
    feet = {side: probe.subscribe(f'{side}_foot_setpoint', PoseStamped)
            for side in ('left', 'right')}
    com = probe.subscribe('com_setpoint', PoseStamped)
    phase = probe.subscribe('gait_phase', UInt8, LATCHED)
    request = probe.publisher('step_request', Float64)
    bag = tmp_path / 'on_demand'
    process = PlannerProcess(tmp_path, probe.namespace, '-p', 'mode:=on_demand',
                             '-p', 'rate_hz:=200.0', '-p', f'log.directory:={bag}')
    try:
        assert probe.spin_until(lambda: len(com) > 0, 20.0), process.output()
        probe.spin_for(0.5)
        assert phase[-1][1].data == STANDING

        def step():
            return probe.call(Trigger, 'saddle_planner/step', Trigger.Request())

        def rest_gap():
            probe.spin_for(0.1)
            return abs(feet['left'][-1][1].pose.position.x - feet['right'][-1][1].pose.position.x)
        taken = []
        for _ in range(3):                              # three triggers: three steps
            response = step()
            assert response.success, response.message
            taken.append(length)
            probe.spin_for(STEP_WAIT)
            assert rest_gap() == pytest.approx(length, abs=1e-9)
            assert phase[-1][1].data == DOUBLE_SUPPORT
        assert lifts(feet['left']) + lifts(feet['right']) == 3

        response = step()                               # a trigger during a step: refused
        assert response.success
        taken.append(length)
        probe.spin_for(0.5)
        refused = step()
        assert not refused.success and 'under way' in refused.message, refused.message
        probe.spin_for(STEP_WAIT)

        request.publish(Float64(data=0.3))              # step_request: a step of its length
        taken.append(0.3)
        probe.spin_for(STEP_WAIT)
        assert rest_gap() == pytest.approx(0.3, abs=1e-9)

        count = len(com)                                # bad requests: refused, setpoints on
        for bad in (math.nan, -1.0, math.inf, 0.01):
            request.publish(Float64(data=bad))
            probe.spin_for(0.3)
        assert len(com) - count > 0.8 * 200 * 1.2, 'setpoints stopped'
        request.publish(Float64(data=5.0))              # too long: clamped to the legs' reach
        taken.append(longest)
        probe.spin_for(STEP_WAIT)
        assert rest_gap() == pytest.approx(longest, abs=1e-6)

        assert set_queue(probe, True).successful        # with the queue: one kept
        assert step().success
        probe.spin_for(0.5)
        queued = step()
        assert queued.success and 'queued' in queued.message, queued.message
        assert not step().success                      # at most one
        taken += [length, length]
        probe.spin_for(2 * STEP_WAIT)
        steps = lifts(feet['left']) + lifts(feet['right'])
        assert steps == len(taken)
        front = max(feet['left'][-1][1].pose.position.x, feet['right'][-1][1].pose.position.x)
        assert front == pytest.approx(sum(taken), abs=1e-6)
        assert phase[-1][1].data == DOUBLE_SUPPORT

        mode = set_parameter(probe, 'mode', 'continuous')    # not with the feet apart
        assert not mode.successful and 'only while standing' in mode.reason, mode.reason
        speed = set_parameter(probe, 'on_demand.speed', 2.2)  # beyond the feasible range
        assert not speed.successful and 'on_demand.speed: 2.2' in speed.reason, speed.reason
        probe.publisher('target_speed', Float64).publish(Float64(data=1.0))   # refused
        probe.spin_for(0.5)
        assert phase[-1][1].data == DOUBLE_SUPPORT
        assert probe.call(Trigger, 'saddle_planner/stop', Trigger.Request()).success
        probe.spin_for(STEP_WAIT)                       # the rear foot joins the front one
        assert phase[-1][1].data == STANDING
        assert lifts(feet['left']) + lifts(feet['right']) == len(taken) + 1
        assert feet['left'][-1][1].pose.position.x == pytest.approx(front, abs=1e-9)
        assert feet['right'][-1][1].pose.position.x == pytest.approx(front, abs=1e-9)
        assert process.stop() == 0, process.output()
    finally:
        process.stop()

    # The bag holds every trigger, accepted and refused, and replans to 0 m.
    record = Bag(bag)
    topics = typed_topics(record, (session.STEP_TRIGGER,))
    logged = [decode(data, kind, topic, log_time)
              for topic, _, data, log_time, _ in record.messages(set(topics))
              for _, kind in [topics[topic]]]
    verdicts = [session.logged_trigger(status)[0] for status in logged]
    assert verdicts.count('rejected') == 6          # during a step, 4 bad, beyond the queue
    assert verdicts.count('clamped') == 1 and verdicts.count('queued') == 1
    assert len(verdicts) == len(taken) + 6
    result = gait('replan', bag)
    assert result.returncode == 0, result.stderr
    for line in result.stdout.splitlines():
        assert 'largest deviation 0 m' in line, line


def test_the_mode_is_set_before_configure_and_steps_need_an_active_node(probe, tmp_path):
    feet = {side: probe.subscribe(f'{side}_foot_setpoint', PoseStamped)
            for side in ('left', 'right')}
    process = PlannerProcess(tmp_path, probe.namespace, '-p', 'autostart:=false',
                             '-p', 'log.enabled:=false', '-p', 'rate_hz:=200.0')
    try:
        assert probe.spin_until(lambda: 'saddle_planner' in dict(
            probe.node.get_node_names_and_namespaces()), 20.0), process.output()
        assert set_parameter(probe, 'mode', 'on_demand').successful   # unconfigured: taken
        assert change_state(probe, Transition.TRANSITION_CONFIGURE)
        refused = probe.call(Trigger, 'saddle_planner/step', Trigger.Request())
        assert not refused.success and 'not active' in refused.message
        assert change_state(probe, Transition.TRANSITION_ACTIVATE)
        assert probe.spin_until(lambda: len(feet['left']) > 0, 10.0), process.output()
        assert probe.call(Trigger, 'saddle_planner/step', Trigger.Request()).success
        probe.spin_for(STEP_WAIT)
        assert lifts(feet['left']) + lifts(feet['right']) == 1
        # Deactivating with the feet apart closes them first (a step), then stops setpoints.
        assert change_state(probe, Transition.TRANSITION_DEACTIVATE)
        probe.spin_for(0.3)
        assert lifts(feet['left']) + lifts(feet['right']) == 2
        assert feet['left'][-1][1].pose.position.x == feet['right'][-1][1].pose.position.x
        assert process.stop() == 0, process.output()
    finally:
        process.stop()


def test_steps_are_refused_in_continuous_mode(probe, tmp_path):
    com = probe.subscribe('com_setpoint', PoseStamped)
    process = PlannerProcess(tmp_path, probe.namespace, '-p', 'log.enabled:=false',
                             '-p', 'initial_speed:=0.0', '-p', 'rate_hz:=200.0')
    try:
        assert probe.spin_until(lambda: len(com) > 0, 20.0), process.output()
        refused = probe.call(Trigger, 'saddle_planner/step', Trigger.Request())
        assert not refused.success and 'mode is continuous' in refused.message
        assert process.stop() == 0, process.output()
    finally:
        process.stop()
