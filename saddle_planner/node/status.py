"""
What the node says about itself: the status values, /diagnostics and the status line.

Pure, no rclpy (message classes only). The values are read from the node's parts each time:
the planner and Settings, the Activation, the tick thread's Ticker and Playhead, the planning
thread's PlanAhead and the SessionLog (None when not logging). Diagnostics judge them over the
health window (health.py).
"""

import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from . import health
from .. import __version__
from ..bag.writer_process import BACKLOG_WARNING
from ..model import PHASE_NAMES
from ..model.step import SPEED
from ..session import NODE_NAME

DIAGNOSTIC_LEVELS = {health.OK: DiagnosticStatus.OK, health.WARN: DiagnosticStatus.WARN,
                     health.ERROR: DiagnosticStatus.ERROR}
#: Between two warnings that logging failed (s).
LOG_WARNING_PERIOD = 10.0
NO_PHASE = 'none'


def status_values(planner, settings, run, ticker, playhead, plan_ahead, log):
    """Return the current gait figures for diagnostics and the status line, by name."""
    counters, judged, row = run.gate.counts, run.judged, run.row
    phase = PHASE_NAMES[run.last_phase] if run.last_phase >= 0 else NO_PHASE
    writer = log.writer if log else None
    return {
        'achieved_rate_hz': judged.achieved_rate_hz if judged else 0.0,
        'late_ticks_percent_window': judged.late_percent if judged else 0.0,
        'window_s': judged.window_s if judged else 0.0,
        'late_ticks': ticker.late,
        'ticks': ticker.ticks,
        'plan_not_ready_ticks': playhead.starved,
        'tick_errors': run.tick_errors,
        'planning_errors': plan_ahead.errors if plan_ahead else 0,
        'rejected_commands': counters.rejected,
        'clamped_commands': counters.clamped,
        'flood_dropped_commands': counters.flood_dropped,
        'command_timeouts': counters.timeouts,
        'target_speed': planner.target_speed,
        'step_speed': row[SPEED] if row else 0.0,
        'step_count': planner.step_count,
        'phase': phase,
        'feasible_min_speed': planner.feasible.low,
        'feasible_max_speed': planner.feasible.high,
        'min_speed': planner.min_speed,
        'max_speed': planner.max_speed,
        'subject': settings.subject.name,
        'readings': settings.planner.gait.readings,
        'a_y_law': settings.planner.gait.a_y_law,
        'rate_hz': settings.rate_hz,
        'version': __version__,
        'log_directory': log.directory if log else 'not logging',
        'log_writer_pid': writer.pid if writer else 0,
        'log_messages': writer.written if writer else 0,
        'log_pending': writer.pending if writer else 0,
        'log_dropped': writer.dropped if writer else 0,
        'log_error': (writer.error or 'none') if writer else 'none',
    }


def log_problems(writer):
    """Return (why logging failed, how it falls behind) of a bag writer (or None); None each."""
    if writer is None:
        return None, None
    if writer.error:
        return f'{writer.error}; {writer.dropped} messages not logged', None
    if writer.dropped:                                  # fell behind beyond its queue
        return (f'{writer.dropped} messages not logged: the writer process fell behind '
                f'({writer.pending} waiting)'), None
    if writer.pending > BACKLOG_WARNING:
        return None, f'{writer.pending} messages wait for the writer process'
    return None, None


def judge(run, ticker, playhead, plan_ahead, log_error, log_behind, now=None):
    """Judge the health window with the counts now (monotonic s); keep and return the verdict."""
    counters = run.gate.counts
    run.judged = run.health.assess(
        health.Counters(time=time.monotonic() if now is None else now, ticks=ticker.ticks,
                        late=ticker.late, starved=playhead.starved, tick_errors=run.tick_errors,
                        plan_errors=plan_ahead.errors if plan_ahead else 0,
                        rejected=counters.rejected, flood_dropped=counters.flood_dropped),
        ticker.last_tick if ticker.started else None,
        planning_alive=plan_ahead is not None and plan_ahead.alive,
        log_error=log_error, log_behind=log_behind)
    return run.judged


def diagnostics(values, judged, stamp):
    """Return the DiagnosticArray of these status values and this verdict, stamped `stamp`."""
    status = DiagnosticStatus(name=f'{NODE_NAME}: gait', hardware_id=values['subject'])
    status.level = DIAGNOSTIC_LEVELS[judged.level]
    status.message = '; '.join(judged.problems) or (
        f'{values["phase"]} at {values["step_speed"]:.2f} m/s, '
        f'{values["achieved_rate_hz"]:.1f} Hz')
    status.values = [KeyValue(key=k, value=f'{v:.4g}' if isinstance(v, float) else str(v))
                     for k, v in values.items()]
    array = DiagnosticArray()
    array.header.stamp = stamp
    array.status = [status]
    return array


def status_line(values):
    """Return the one-line status the node prints every status_period."""
    return (f'speed {values["step_speed"]:.2f} m/s (target {values["target_speed"]:.2f}) | '
            f'steps {values["step_count"]} | {values["phase"]:<14} | '
            f'{values["achieved_rate_hz"]:7.1f} Hz | late {values["late_ticks"]}')


def log_closed(log):
    """Return the line that says a session log was closed: its count, and a failure if any."""
    writer = log.writer
    return (f'session log closed: {writer.written} messages in {log.directory}'
            + (f'; LOGGING FAILED: {writer.error}, {writer.dropped} messages not logged'
               if writer.error else ''))


def subject_line(settings, source):
    """Return the line naming the subject and where it came from (None: the default)."""
    return (f'subject {settings.subject.name!r} (h = {settings.subject.body_height:g} m) from '
            + (source if source else 'the embedded default (no subject in a parameter file)'))


def configured_line(settings, planner):
    """Return the line that says the node is configured: subject, rate, frame, speeds."""
    feasible, demand = planner.feasible, planner.on_demand
    return (f'configured: subject {settings.subject.name}, {settings.rate_hz:g} Hz in '
            f'{settings.frame_id!r}, speeds {planner.min_speed:.2f}-{planner.max_speed:.2f} m/s '
            f'(feasible {feasible.low:.2f}-{feasible.high:.2f})' + (
                f'; steps on demand: {demand.length:.3f} m in {demand.duration:.2f} s at '
                f'{demand.speed:g} m/s (at most {demand.longest:.3f} m)' if demand else ''))
