"""The node's status values, diagnostics and status line, on their own (no DDS)."""

from types import SimpleNamespace

from diagnostic_msgs.msg import DiagnosticStatus
import pytest
from saddle_planner import __version__
from saddle_planner.bag.writer_process import BACKLOG_WARNING
from saddle_planner.model import StepPlanner, SubjectParameters
from saddle_planner.model.planner import REJECTED
from saddle_planner.model.step import CYCLE, SPEED
from saddle_planner.node import status
from saddle_planner.node.activation import Activation
from saddle_planner.settings import settings_from


@pytest.fixture(scope='module')
def parts():
    settings = settings_from({f'subject.{key}': value
                              for key, value in SubjectParameters().as_dict().items()})
    return SimpleNamespace(settings=settings,
                           planner=StepPlanner(settings.subject, settings.planner))


def ticker(ticks=1000, late=2, started=True, last_tick=100.0):
    return SimpleNamespace(ticks=ticks, late=late, started=started, last_tick=last_tick)


def writer(error=None, dropped=0, pending=0):
    return SimpleNamespace(error=error, dropped=dropped, pending=pending, pid=4321, written=99)


def values(parts, log=None, run=None, plan_ahead=None):
    run = run or Activation.start(parts.settings, origin_ns=0)
    return status.status_values(parts.planner, parts.settings, run, ticker(),
                                SimpleNamespace(starved=3), plan_ahead, log)


def test_before_any_tick_or_verdict_the_figures_are_zero_and_the_phase_none(parts):
    shown = values(parts)
    assert shown['phase'] == status.NO_PHASE and shown['step_speed'] == 0.0
    assert shown['achieved_rate_hz'] == 0.0 and shown['window_s'] == 0.0
    assert (shown['ticks'], shown['late_ticks'], shown['plan_not_ready_ticks']) == (1000, 2, 3)
    assert shown['planning_errors'] == 0 and shown['version'] == __version__
    assert shown['log_directory'] == 'not logging' and shown['log_writer_pid'] == 0
    assert shown['log_error'] == 'none'
    assert shown['subject'] == parts.settings.subject.name
    assert shown['feasible_max_speed'] == parts.planner.feasible.high


def test_the_latest_row_phase_verdict_counts_and_log_are_reported(parts):
    run = Activation.start(parts.settings, origin_ns=0)
    run.row = [0.0] * (CYCLE + 1)
    run.row[SPEED], run.last_phase, run.tick_errors = 1.25, 2, 4
    run.gate.judged(REJECTED)
    run.judged = SimpleNamespace(achieved_rate_hz=999.5, late_percent=0.2, window_s=5.0)
    log = SimpleNamespace(directory='/tmp/bag', writer=writer(error='disk full', dropped=7))
    shown = values(parts, log, run, SimpleNamespace(errors=1))
    assert shown['step_speed'] == 1.25 and shown['phase'] == 'left_support'
    assert shown['rejected_commands'] == 1 and shown['tick_errors'] == 4
    assert shown['achieved_rate_hz'] == 999.5 and shown['planning_errors'] == 1
    assert (shown['log_directory'], shown['log_writer_pid'], shown['log_messages']) == (
        '/tmp/bag', 4321, 99)
    assert (shown['log_dropped'], shown['log_error']) == (7, 'disk full')


def test_a_failing_or_lagging_log_is_an_error_or_a_warning():
    assert status.log_problems(None) == (None, None)
    assert status.log_problems(writer()) == (None, None)
    assert status.log_problems(writer(error='disk full', dropped=3)) == (
        'disk full; 3 messages not logged', None)
    error, behind = status.log_problems(writer(dropped=5, pending=10))
    assert error.startswith('5 messages not logged: the writer process fell behind') and not behind
    assert status.log_problems(writer(pending=BACKLOG_WARNING + 1)) == (
        None, f'{BACKLOG_WARNING + 1} messages wait for the writer process')


def test_diagnostics_carry_the_level_the_problems_or_a_summary_and_every_value(parts):
    run = Activation.start(parts.settings, origin_ns=0)
    judged = status.judge(run, ticker(last_tick=100.0), SimpleNamespace(starved=0),
                          SimpleNamespace(errors=0, alive=True), None, None, now=100.001)
    assert run.judged is judged and judged.problems == ()
    shown = values(parts, run=run)
    array = status.diagnostics(shown, judged, stamp=SimpleNamespace())
    (message,) = array.status
    assert message.level == DiagnosticStatus.OK and message.name == 'saddle_planner: gait'
    assert message.message == 'none at 0.00 m/s, 0.0 Hz'
    assert {item.key for item in message.values} == set(shown)
    assert {item.key: item.value for item in message.values}['target_speed'] == \
        f'{shown["target_speed"]:.4g}'
    stalled = status.judge(run, ticker(started=False), SimpleNamespace(starved=0), None,
                           'disk full', None, now=200.0)
    (message,) = status.diagnostics(shown, stalled, stamp=SimpleNamespace()).status
    assert message.level == DiagnosticStatus.ERROR
    assert 'never ticked' in message.message and 'LOGGING FAILED: disk full' in message.message
    assert 'the planning thread has stopped' in message.message


def test_the_status_line_and_the_log_lines(parts):
    line = status.status_line(values(parts))
    assert line.startswith('speed 0.00 m/s (target ') and line.endswith('Hz | late 2')
    log = SimpleNamespace(directory='/tmp/bag', writer=writer())
    assert status.log_closed(log) == 'session log closed: 99 messages in /tmp/bag'
    log.writer.error, log.writer.dropped = 'disk full', 5
    assert status.log_closed(log).endswith('; LOGGING FAILED: disk full, 5 messages not logged')
    assert status.subject_line(parts.settings, None).endswith('the embedded default (no '
                                                              'subject in a parameter file)')
    assert status.subject_line(parts.settings, 'a.yaml').endswith(' m) from a.yaml')
    assert status.configured_line(parts.settings, parts.planner).startswith(
        f'configured: subject {parts.settings.subject.name}, ')
