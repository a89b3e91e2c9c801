"""
The real-time setpoint stream in the real node (issue 10).

The tick never plans, logging runs in a process of its own, the realtime.* parameters are
applied or refused cleanly (also for an unprivileged child process), and diagnostics judge a
window. The pure parts are in unit/: model/test_handover.py, node/test_health.py and
node/test_realtime.py; the planning thread's hand-over under real threads in
test_plan_ahead_threads.py (8 s, too slow for the unit set).
"""

import json
import os
import signal
import subprocess
import sys
import threading
import time

from conftest import python_env
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
import pytest
from ros_harness import PlannerProcess, set_parameter
from saddle_planner.node import realtime
from std_msgs.msg import Float64


UNPRIVILEGED = r"""
import json, os, resource, sys
sys.path.insert(0, sys.argv[1])
from saddle_planner.node import realtime
if os.geteuid() == 0:
    os.setgid(65534)
    os.setuid(65534)          # nobody: no CAP_SYS_NICE, no CAP_IPC_LOCK
resource.setrlimit(resource.RLIMIT_RTPRIO, (0, 0))
resource.setrlimit(resource.RLIMIT_MEMLOCK, (65536, 65536))
print(json.dumps({'thread': realtime.configure_thread(10, -1), 'lock': realtime.lock_memory()}))
"""


def test_realtime_requests_the_os_refuses_are_warnings_that_say_what_would_allow_them(repo):
    result = subprocess.run([sys.executable, '-c', UNPRIVILEGED, str(repo)], env=python_env(),
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    answer = json.loads(result.stdout)
    assert answer['thread'] and answer['thread'][0].startswith(
        'realtime.priority: SCHED_FIFO 10 refused by the OS')
    assert 'CAP_SYS_NICE' in answer['thread'][0]
    assert answer['lock'].startswith('realtime.lock_memory: mlockall refused by the OS')


# ---- the node, over DDS ---------------------------------------------------------------------
INSTRUMENTED = r"""
import atexit, json, sys, threading
from saddle_planner.model.planner import PlannedStep, StepPlanner
callers = {}
def record(function):
    def wrapper(*args, **kwargs):
        name = threading.current_thread().name
        callers[name] = callers.get(name, 0) + 1
        return function(*args, **kwargs)
    return wrapper
StepPlanner._next_after = record(StepPlanner._next_after)
PlannedStep._grid = classmethod(record(PlannedStep._grid.__func__))
out = sys.argv.pop(1)
atexit.register(lambda: json.dump(callers, open(out, 'w')))
from saddle_planner.node.main import main
sys.exit(main())
"""


def test_the_tick_thread_never_plans(tmp_path, probe):
    """The planner's planning path, instrumented in the real node, is never on the tick."""
    received = probe.subscribe('com_setpoint', PoseStamped)
    command = probe.publisher('target_speed', Float64)
    out = tmp_path / 'callers.json'
    process = PlannerProcess(tmp_path, probe.namespace, '-p', 'rate_hz:=1000.0', '-p',
                             'log.enabled:=false', '-p', 'command_timeout:=0.0',
                             command=[sys.executable, '-c', INSTRUMENTED, str(out)])
    try:
        assert probe.spin_until(lambda: len(received) > 0, 20.0), process.output()
        for speed in (0.8, 1.4, 1.0, 0.0, 1.2, 1.6, 0.9):
            command.publish(Float64(data=speed))
            probe.spin_for(1.2)
    finally:
        assert process.stop() == 0, process.output()
    callers = json.loads(out.read_text())
    assert 'saddle_planner_tick' not in callers, callers
    assert callers.get('saddle_planner_plan', 0) >= 8, callers      # a step per ~0.5 s
    xs = [m.pose.position.x for _, m in received]
    assert xs[-1] - xs[0] > 2.0                                     # and it walked


def diagnostics_of(probe):
    return probe.subscribe('/diagnostics', DiagnosticArray)


def latest_status(store, namespace):
    for _, array in reversed(store):
        for status in array.status:
            values = {kv.key: kv.value for kv in status.values}
            if status.hardware_id and values.get('log_directory', '').find(namespace) >= 0:
                return status, values
    return None, None


def test_a_killed_writer_process_is_an_error_and_setpoints_go_on(tmp_path, probe):
    received = probe.subscribe('com_setpoint', PoseStamped)
    diagnostics = diagnostics_of(probe)
    bag = tmp_path / probe.namespace.strip('/')
    process = PlannerProcess(tmp_path, probe.namespace, '-p', 'rate_hz:=500.0', '-p',
                             f'log.directory:={bag}', '-p', 'command_timeout:=0.0')
    try:
        assert probe.spin_until(lambda: latest_status(diagnostics, str(bag))[0], 20.0), \
            process.output()
        status, values = latest_status(diagnostics, str(bag))
        writer = int(values['log_writer_pid'])
        assert writer != process.process.pid
        with open(f'/proc/{writer}/stat') as stream:        # a child of the node
            assert int(stream.read().rsplit(')', 1)[1].split()[1]) == process.process.pid
        assert os.sched_getscheduler(writer) == os.SCHED_IDLE    # never delays the tick
        os.kill(writer, signal.SIGKILL)

        def failed():
            status, _ = latest_status(diagnostics, str(bag))
            return status is not None and status.level == DiagnosticStatus.ERROR and \
                'bag writer process' in status.message
        assert probe.spin_until(failed, 10.0), process.output()
        status, values = latest_status(diagnostics, str(bag))
        assert 'killed by signal 9' in status.message and 'LOGGING FAILED' in status.message
        received.clear()
        probe.spin_for(1.0)
        assert len(received) > 400                  # ~500 Hz after the writer died
        assert process.process.poll() is None
    finally:
        assert process.stop() == 0, process.output()
    assert 'LOGGING FAILED' in process.output()


def test_sigkill_of_the_node_alone_leaves_a_finished_bag(tmp_path, probe):
    """The writer process outlives the node, writes everything it was sent, and closes."""
    received = probe.subscribe('com_setpoint', PoseStamped)
    bag = tmp_path / 'killed'
    process = PlannerProcess(tmp_path, probe.namespace, '-p', 'rate_hz:=500.0', '-p',
                             f'log.directory:={bag}')
    assert probe.spin_until(lambda: len(received) > 0, 20.0), process.output()
    probe.spin_for(2.0)
    process.process.send_signal(signal.SIGKILL)      # the node only, not its process group
    process.process.wait(10)
    probe.spin_for(0.3)
    last_published = max(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                         for _, m in received)
    deadline = time.monotonic() + 20.0
    while time.monotonic() < deadline and not (bag / 'metadata.yaml').exists():
        time.sleep(0.1)
    from saddle_planner.bag.reader import Bag
    while time.monotonic() < deadline:
        opened = Bag(str(bag))
        if not opened.torn:
            break
        time.sleep(0.2)
    assert not opened.torn and not opened.damage
    com = f'{probe.namespace}/com_setpoint'
    logged = [log for _, _, _, log, _ in opened.messages({com})]
    assert (last_published - max(logged)) * 1e-9 <= 0.15
    fastdds = os.path.join(os.path.dirname(sys.executable), 'fastdds')
    if os.path.exists(fastdds):
        subprocess.run([fastdds, 'shm', 'clean'], capture_output=True, timeout=30)


def test_realtime_parameters_are_applied_to_the_tick_thread(tmp_path, probe):
    received = probe.subscribe('com_setpoint', PoseStamped)
    cpu = sorted(os.sched_getaffinity(0))[0]
    process = PlannerProcess(tmp_path, probe.namespace, '-p', 'log.enabled:=false', '-p',
                             'realtime.priority:=10', '-p', f'realtime.cpu:={cpu}', '-p',
                             'realtime.lock_memory:=true')
    try:
        assert probe.spin_until(lambda: len(received) > 100, 20.0), process.output()
    finally:
        assert process.stop() == 0, process.output()
    output = process.output()
    if os.geteuid() == 0:
        assert f'tick thread: SCHED_FIFO priority 10 on CPU {cpu}' in output, output
        assert 'process memory locked' in output
    else:
        assert 'realtime.priority: SCHED_FIFO 10 refused by the OS' in output


def fifo_priorities(pid):
    """Return the SCHED_FIFO priorities of the threads of process `pid`."""
    priorities = []
    for tid in os.listdir(f'/proc/{pid}/task'):
        try:
            if os.sched_getscheduler(int(tid)) == os.SCHED_FIFO:
                priorities.append(os.sched_getparam(int(tid)).sched_priority)
        except OSError:                 # the thread ended meanwhile
            pass
    return sorted(priorities)


def may_use_fifo():
    """Whether this process may use SCHED_FIFO (tried on a thread of its own, then ended)."""
    answer = []
    thread = threading.Thread(target=lambda: answer.append(realtime.set_fifo(1) is None))
    thread.start()
    thread.join()
    return answer[0]


def test_a_default_start_asks_for_sched_fifo_and_never_warns_about_it(tmp_path, probe):
    received = probe.subscribe('com_setpoint', PoseStamped)
    process = PlannerProcess(tmp_path, probe.namespace, '-p', 'log.enabled:=false')
    try:
        assert probe.spin_until(lambda: len(received) > 100, 20.0), process.output()
        priorities = fifo_priorities(process.process.pid)
    finally:
        assert process.stop() == 0, process.output()
    output = process.output()
    assert '[WARN]' not in output, output
    if may_use_fifo():
        assert priorities == [realtime.DEFAULT_PRIORITY - 1, realtime.DEFAULT_PRIORITY]
        assert 'tick thread: SCHED_FIFO priority 50' in output, output
    else:
        assert priorities == []
        assert '[INFO]' in output and 'realtime.priority: SCHED_FIFO 50 refused' in output


@pytest.mark.parametrize('arguments, expected', [
    (['realtime.cpu:=4096'], 'realtime.cpu'),
    (['realtime.priority:=99'], 'realtime.priority'),
    (['realtime.cpu:=1000'], 'realtime.cpu: 1000 is not a CPU this process may run on'),
    (['diagnostics.late_warn_percent:=-1.0'], 'diagnostics.late_warn_percent'),
])
def test_bad_realtime_and_diagnostics_parameters_exit_with_one_line(tmp_path, probe, arguments,
                                                                    expected):
    extra = [item for argument in arguments for item in ('-p', argument)]
    process = PlannerProcess(tmp_path, probe.namespace, '-p', 'log.enabled:=false', *extra)
    assert process.wait(30) == 2, process.output()
    assert expected in process.output()


def test_a_healthy_node_reports_ok_over_its_window(tmp_path, probe):
    diagnostics = diagnostics_of(probe)
    bag = tmp_path / probe.namespace.strip('/')
    process = PlannerProcess(tmp_path, probe.namespace, '-p', 'rate_hz:=200.0', '-p',
                             f'log.directory:={bag}', '-p', 'command_timeout:=0.0', '-p',
                             'diagnostics.window:=2.0')
    try:
        assert probe.spin_until(lambda: len(diagnostics) >= 4, 20.0), process.output()
        status, values = latest_status(diagnostics, str(bag))
        assert set_parameter(probe, 'diagnostics.window', 4.0).successful
        assert not set_parameter(probe, 'diagnostics.window', 0.5).successful
        diagnostics.clear()
        assert probe.spin_until(lambda: len(diagnostics) >= 4, 20.0), process.output()
        widened = latest_status(diagnostics, str(bag))[1]
    finally:
        assert process.stop() == 0, process.output()
    assert status.level == DiagnosticStatus.OK, status.message
    assert float(values['achieved_rate_hz']) == pytest.approx(200.0, rel=0.05)
    # diagnostics come about once a second: the span is the window to within half of that
    assert float(values['window_s']) == pytest.approx(2.0, abs=0.6)
    assert 'm/s' in status.message and 'Hz' in status.message
    assert float(widened['window_s']) == pytest.approx(4.0, abs=0.6)   # changed at run time
