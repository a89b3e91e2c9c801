"""
The real-time setpoint stream (issue 10).

The tick never plans, the hand-over never tears a plan, logging runs in a process of its own,
the realtime.* parameters are applied or refused cleanly, and diagnostics judge a window.
"""

import json
import os
import random
import signal
import subprocess
import sys
import threading
import time

from conftest import python_env
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
from ros_harness import PlannerProcess, set_parameter
from saddle_planner.model import PlannedStep, PlannerOptions, Standing, StepPlanner
from saddle_planner.model.planner import HANDOVER_MARGIN, Playhead
from saddle_planner.model.step import COM_X, COM_Y, COM_Z, LEFT_X, LEFT_Z, RIGHT_X, RIGHT_Z
from saddle_planner.node import health, realtime
from saddle_planner.node.plan_ahead import PlanAhead
from std_msgs.msg import Float64

POSITIONS = [COM_X, COM_Y, COM_Z, LEFT_X, LEFT_Z, RIGHT_X, RIGHT_Z]


def walking_planner(subject, speed=1.2, margin=HANDOVER_MARGIN):
    planner = StepPlanner(subject, PlannerOptions(handover_margin=margin))
    planner.command(speed, 0.0)
    planner.sample(margin)                  # the first step starts a margin after the command
    return planner


# ---- the hand-over, pure --------------------------------------------------------------------
def test_a_command_near_the_boundary_takes_effect_one_step_later(subject):
    planner = walking_planner(subject)
    planner.sample(0.5)
    step = planner.current
    assert isinstance(step, PlannedStep)
    planned = planner.plan.upcoming
    planner.command(1.0, step.end_time - 2 * HANDOVER_MARGIN)
    replanned = planner.plan.upcoming
    assert replanned is not planned                    # in time: replanned
    planner.command(1.5, step.end_time - HANDOVER_MARGIN / 2)
    assert planner.plan.upcoming is replanned          # too close: kept
    assert planner.plan.current is step and planner.target_speed == 1.5
    planner.sample(step.end_time)
    assert planner.current is replanned                # 1.5 m/s applies one step later
    assert planner.plan.upcoming.step.after.speed > replanned.step.after.speed


def test_a_start_from_standing_begins_a_margin_after_the_command(subject):
    planner = StepPlanner(subject, PlannerOptions(handover_margin=HANDOVER_MARGIN))
    planner.sample(3.0)
    planner.command(1.0, 3.0)
    assert isinstance(planner.plan.current, Standing)
    assert planner.plan.upcoming.start_time == pytest.approx(3.0 + HANDOVER_MARGIN)
    assert planner.sample(3.0 + HANDOVER_MARGIN / 2)[1] == planner.sample(2.0)[1]   # standing


def test_the_playhead_never_swaps_the_segment_it_plays(subject):
    """A plan made before the playhead entered a segment is not followed."""
    planner = walking_planner(subject)
    planner.sample(0.1)
    step = planner.current
    old_plan = planner.plan
    playhead = Playhead()
    playhead.sample(old_plan, step.end_time - 0.01)
    row, _, event = playhead.sample(old_plan, step.end_time + 0.001)
    assert event is old_plan.upcoming                  # entered the planned-ahead step
    planner.command(0.8, step.end_time - 1.0)          # a stale replan of that step
    stale = planner.plan
    assert stale.current is step and stale.upcoming is not old_plan.upcoming
    later, _, event = playhead.sample(stale, step.end_time + 0.002)
    assert event is None and playhead.playing is old_plan.upcoming
    assert np.abs(later - row)[POSITIONS].max() < 0.01   # no jump to the stale plan


def test_a_late_start_from_standing_is_planned_again_not_entered_part_way(subject):
    planner = StepPlanner(subject, PlannerOptions(handover_margin=HANDOVER_MARGIN))
    standing, _ = planner.sample(0.0)
    planner.command(1.0, 0.0)
    row, _ = planner.sample(50.0)                       # the clock jumped (simulated time)
    assert np.abs(row - standing)[POSITIONS].max() == 0.0
    assert planner.plan.upcoming.start_time == pytest.approx(50.0 + HANDOVER_MARGIN)


def test_the_plan_is_immutable_and_replaced_whole(subject):
    planner = walking_planner(subject)
    plan = planner.plan
    with pytest.raises(Exception):
        plan.upcoming = None
    planner.sample(plan.current.end_time)
    assert planner.plan is not plan and planner.plan.current is plan.upcoming


#: The command thread's speeds: mostly walking, with stops (0.0) among them.
COMMANDED_SPEEDS = [0.0, 0.6, 0.9, 1.2, 1.5, 0.6, 0.9, 1.2, 1.5]


def test_hand_over_under_concurrent_commands_keeps_continuity(subject):
    """
    Real threads: a fast playhead, the planning thread and a command thread hammering speeds.

    Segments are played in order (each starts where the one before ended), and every sample
    follows the one before within what the fastest channel can move in that time, except right
    after a tick the planner was late for (counted, never silent).
    """
    planner = walking_planner(subject)
    lock = threading.Lock()
    errors = []
    plan_ahead = PlanAhead(planner, lock, errors.append)
    playhead = Playhead()
    stop = threading.Event()
    planned_by = set()
    original = StepPlanner._next_after

    def recording(self, *args):
        planned_by.add(threading.current_thread().name)
        return original(self, *args)

    def commander():
        generator = random.Random(7)
        while not stop.is_set():
            with lock:
                planner.command(generator.choice(COMMANDED_SPEEDS), clock[0])
            time.sleep(generator.uniform(0.0, 0.004))

    clock = [0.0]
    StepPlanner._next_after = recording
    thread = threading.Thread(target=commander, name='commands')
    try:
        thread.start()
        rows, played, starved_at = [], [], set()
        for i in range(12_000):                       # 12 s of a 1 kHz stream
            t = i * 0.001
            clock[0] = t
            starved = playhead.starved
            row, _, event = playhead.sample(planner.plan, t)
            if event is not None:
                plan_ahead.notify(event)
            if playhead.starved != starved:
                starved_at.add(i)
            if not played or played[-1] is not playhead.playing:
                played.append(playhead.playing)
            rows.append(row)
            time.sleep(0.0002)                        # 5x faster than real time
    finally:
        stop.set()
        thread.join()
        plan_ahead.stop()
        StepPlanner._next_after = original
    assert not errors
    assert 'MainThread' not in planned_by and 'saddle_planner_plan' in planned_by
    # How many steps 12 s hold depends on when the stops fell; more than 8 segments (steps
    # and standing) means hand-overs went on all along.
    assert sum(isinstance(segment, PlannedStep) for segment in played) > 4
    assert len(played) > 8
    for before, after in zip(played, played[1:]):
        if isinstance(before, PlannedStep):
            assert after.start_time == pytest.approx(before.end_time)
    jumps = np.abs(np.diff(np.asarray(rows)[:, POSITIONS], axis=0)).max(axis=1)
    smooth = [jump for i, jump in enumerate(jumps, start=1)
              if i not in starved_at and i - 1 not in starved_at]
    assert max(smooth) < 0.02, max(smooth)             # 1 ms at <= 6 m/s swing foot speed
    assert len(starved_at) <= 0.01 * len(rows)


# ---- health ---------------------------------------------------------------------------------
def snapshot(t, ticks, **counts):
    return health.Counters(time=t, ticks=ticks, **counts)


def test_health_is_ok_when_healthy_and_judges_only_the_window():
    window = health.HealthWindow(window=5.0, late_warn_percent=1.0, period=0.001)
    judged = window.assess(snapshot(0.0, 0), last_tick=0.0)
    assert judged.level == health.OK
    judged = window.assess(snapshot(1.0, 1000, late=20), last_tick=1.0)
    assert judged.level == health.WARN and '2.00 % late ticks' in judged.problems[0]
    assert judged.achieved_rate_hz == pytest.approx(1000.0)
    t, ticks = 1.0, 1000
    for _ in range(6):                                  # five clean seconds later: OK again
        t, ticks = t + 1.0, ticks + 1000
        judged = window.assess(snapshot(t, ticks, late=20), last_tick=t)
    assert judged.level == health.OK and judged.late_percent == 0.0, judged
    judged = window.assess(snapshot(t + 1, ticks + 1000, late=25), last_tick=t + 1)
    assert judged.level == health.OK                    # 5 late in 5000: 0.1 %, under 1 %


def test_health_window_spans_the_setting_to_within_half_a_snapshot_interval():
    window = health.HealthWindow(window=4.0, late_warn_percent=1.0, period=0.005)
    spans = []
    for k in range(40):                 # snapshots 1.05 s apart, as a 20 Hz housekeeping gives
        t = 1.05 * k
        spans.append(window.assess(snapshot(t, 200 * k), last_tick=t).window_s)
    assert max(spans) == pytest.approx(4.2) and min(spans[8:]) == pytest.approx(4.2)
    window.window = 2.0                 # narrowed at run time: the next judgement follows
    assert window.assess(snapshot(42.0, 8400), last_tick=42.0).window_s == pytest.approx(2.1)
    window.window = 10.0                # widened: the span grows as history allows
    assert window.assess(snapshot(43.05, 8610), last_tick=43.05).window_s < 4.0


def test_health_errors_name_what_is_wrong():
    window = health.HealthWindow(window=5.0, late_warn_percent=1.0, period=0.002)
    window.assess(snapshot(0.0, 0), last_tick=0.0)
    judged = window.assess(snapshot(1.0, 400), last_tick=0.8)
    assert judged.level == health.ERROR and 'stalled' in judged.problems[0]
    judged = window.assess(snapshot(2.0, 900, starved=3), last_tick=2.0,
                           log_error='No space left on device')
    assert judged.level == health.ERROR
    assert any('plan not ready: 3' in p for p in judged.problems)
    assert any('LOGGING FAILED: No space' in p for p in judged.problems)
    judged = window.assess(snapshot(3.0, 1400, starved=3, rejected=2), last_tick=3.0,
                           planning_alive=False)
    assert judged.level == health.ERROR
    assert any('planning thread has stopped' in p for p in judged.problems)
    assert any('2 rejected' in p for p in judged.problems)
    judged = window.assess(snapshot(9.0, 4400, starved=3, rejected=2), last_tick=9.0,
                           log_behind='25000 messages wait')
    assert judged.level == health.WARN
    assert judged.problems == ('logging falls behind: 25000 messages wait',)


# ---- realtime.*, pure -------------------------------------------------------------------------
def test_cpu_pinning_is_checked_against_the_cpus_this_process_may_use():
    allowed = sorted(os.sched_getaffinity(0))
    assert realtime.check_cpu(-1) is None and realtime.check_cpu(allowed[0]) is None
    problem = realtime.check_cpu(max(allowed) + 1)
    assert problem.startswith(f'realtime.cpu: {max(allowed) + 1} is not a CPU')
    assert ', '.join(map(str, allowed)) in problem


def test_thread_scheduling_applies_to_that_thread_alone_or_says_why_not():
    result = {}

    def worker():
        result['warnings'] = realtime.configure_thread(5, sorted(os.sched_getaffinity(0))[0])
        result['policy'] = realtime.thread_policy()
    thread = threading.Thread(target=worker)
    thread.start()
    thread.join()
    assert realtime.thread_policy()[0] == 'SCHED_OTHER'          # this thread is untouched
    if result['warnings']:
        assert all(w.startswith('realtime.') and 'refused by the OS' in w
                   for w in result['warnings'])
    else:
        assert result['policy'][:2] == ('SCHED_FIFO', 5)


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


def test_only_a_refusal_of_the_default_priority_is_not_a_fault():
    refused = 'realtime.priority: SCHED_FIFO {} refused by the OS (Operation not permitted)'
    assert not realtime.refusal_is_a_fault(refused.format(50), realtime.DEFAULT_PRIORITY)
    assert realtime.refusal_is_a_fault(refused.format(10), 10)
    assert realtime.refusal_is_a_fault('realtime.cpu: 3 refused by the OS', 50)
    assert realtime.planning_priority(50) == 49 and realtime.planning_priority(1) == 0
    assert realtime.planning_priority(0) == 0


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
