"""
Real rclpy in the test process and the planner in its own process, over real DDS.

Each test uses its own namespace, so a process left over from another test cannot be mistaken
for this one; the domain is the run's own (conftest).
"""

import itertools
import os
import signal
import subprocess
import sys
import time

from conftest import python_env, REPO
from geometry_msgs.msg import PoseStamped
from lifecycle_msgs.srv import ChangeState, GetState
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64

_names = itertools.count()
RELIABLE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                      reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def unique_namespace():
    """Return a namespace no other test of this run uses."""
    return f'/t{os.getpid()}_{next(_names)}'


class Probe:
    """A test-side node that records messages with their receive times."""

    def __init__(self, namespace):
        self.namespace = namespace
        self.node = Node(f'probe_{namespace.strip("/")}', namespace=namespace)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.received = {}
        self._clients = {}

    def topic(self, name):
        return name if name.startswith('/') else f'{self.namespace}/{name}'

    def subscribe(self, name, kind, qos=RELIABLE):
        store = self.received.setdefault(name, [])
        self.node.create_subscription(
            kind, self.topic(name), lambda msg: store.append((time.monotonic(), msg)), qos)
        return store

    def publisher(self, name, kind, qos=RELIABLE):
        return self.node.create_publisher(kind, self.topic(name), qos)

    def spin_for(self, seconds):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.01)

    def spin_until(self, predicate, timeout=10.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.01)
        return predicate()

    def call(self, kind, name, request, timeout=15.0, idempotent=False):
        """
        Call a service of the planner and return its response.

        rmw_fastrtps drops a response when the server's reply writer has not yet matched this
        client's reply reader, though wait_for_service said the server was there (the server
        prints "failed to send response (timeout)"; ros2/rmw_fastrtps#842, open). So each client
        is made once and given half a second of discovery before its first request, and a
        request that is safe to repeat (`idempotent`) is sent again if no answer comes.
        """
        client = self._clients.get((kind, name))
        if client is None:
            client = self.node.create_client(kind, self.topic(name))
            assert client.wait_for_service(timeout_sec=10.0), f'no service {self.topic(name)}'
            self.spin_for(0.5)
            self._clients[(kind, name)] = client
        attempts = 3 if idempotent else 1
        for _ in range(attempts):
            future = client.call_async(request)
            if self.spin_until(future.done, timeout / attempts):
                return future.result()
            client.remove_pending_request(future)
        raise AssertionError(f'{name} did not answer')

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()


class PlannerProcess:
    """The planner executable in its own process (python -m, as installed by the venv)."""

    def __init__(self, tmp_path, namespace, *ros_args, command=None, cwd=None, preexec=None):
        self.stdout_path = tmp_path / f'{namespace.strip("/")}.out'
        self.stderr_path = tmp_path / f'{namespace.strip("/")}.err'
        command = command or [sys.executable, '-m', 'saddle_planner.node.main']
        args = command + ['--ros-args', '-r', f'__ns:={namespace}', *ros_args]
        self.process = subprocess.Popen(
            args, stdout=open(self.stdout_path, 'w'), stderr=open(self.stderr_path, 'w'),
            env=python_env(), cwd=cwd or tmp_path, start_new_session=True, preexec_fn=preexec)

    def output(self):
        return self.stdout_path.read_text() + self.stderr_path.read_text()

    def wait(self, timeout=20.0):
        return self.process.wait(timeout)

    def stop(self, sig=signal.SIGINT, timeout=10.0):
        if self.process.poll() is None:
            self.process.send_signal(sig)
            try:
                self.process.wait(timeout)
            except subprocess.TimeoutExpired:
                os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait(5.0)
        return self.process.returncode


def set_parameter(probe, name, value):
    """Set one float or string parameter of the planner in the probe's namespace."""
    kind = {float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING}
    parameter = Parameter(name=name, value=ParameterValue(type=kind[type(value)]))
    if isinstance(value, float):
        parameter.value.double_value = value
    else:
        parameter.value.string_value = value
    request = SetParameters.Request(parameters=[parameter])
    return probe.call(SetParameters, 'saddle_planner/set_parameters', request,
                      idempotent=True).results[0]      # setting a value twice sets it once


def change_state(probe, transition_id):
    """Ask the planner in the probe's namespace for a lifecycle transition; return its success."""
    request = ChangeState.Request()
    request.transition.id = transition_id
    return probe.call(ChangeState, 'saddle_planner/change_state', request).success


def lifecycle_state(probe):
    """Return the planner's lifecycle state (lifecycle_msgs/State; asked again if lost)."""
    return probe.call(GetState, 'saddle_planner/get_state', GetState.Request(),
                      idempotent=True).current_state


def ensure_rclpy():
    """Initialise rclpy once for the test process."""
    if not rclpy.ok():
        rclpy.init()


def output_once_publishing(tmp_path, probe, *ros_args, setpoints=1):
    """Start the planner, wait for `setpoints` com_setpoints, stop it; return its output."""
    received = probe.subscribe('com_setpoint', PoseStamped)
    process = PlannerProcess(tmp_path, probe.namespace, *ros_args)
    try:
        assert probe.spin_until(lambda: len(received) >= setpoints, 20.0), process.output()
    finally:
        process.stop()
    return process.output()


def record_session(root, commands, *ros_args):
    """
    Run a real planner session logged to `root/walk` and return what it and a subscriber saw.

    `commands`: (speed, seconds) pairs: publish target_speed `speed` (None: nothing), then wait.
    Returns {'bag', 'received' (com_setpoint messages), 'namespace', 'output'}.
    """
    ensure_rclpy()
    namespace = unique_namespace()
    probe = Probe(namespace)
    received = probe.subscribe('com_setpoint', PoseStamped)
    command = probe.publisher('target_speed', Float64)
    bag = root / 'walk'
    process = PlannerProcess(root, namespace, '-p', f'log.directory:={bag}', *ros_args)
    try:
        assert probe.spin_until(lambda: len(received) > 0, 20.0), process.output()
        for speed, seconds in commands:
            if speed is not None:
                command.publish(Float64(data=speed))
            probe.spin_for(seconds)
        assert process.stop() == 0, process.output()
        probe.spin_for(0.2)
    finally:
        process.stop()
        probe.close()
    return {'bag': bag, 'received': [m for _, m in received], 'namespace': namespace,
            'output': process.output()}


__all__ = ['change_state', 'ensure_rclpy', 'LATCHED', 'lifecycle_state', 'output_once_publishing',
           'PlannerProcess', 'Probe', 'record_session', 'RELIABLE', 'REPO', 'set_parameter',
           'unique_namespace']
