"""
A trigger's way to the planner (steps on demand), for one activation: pure, no rclpy.

A trigger (the `~/step` service, a `step_request` message) goes to the planner under the
planning lock, at the plan's time read once the lock is held, and is logged with its verdict
at that same time on the step-trigger topic (so `gait replan` can feed it back); a changed next
step is sent as the joint trajectory, and a refused trigger is warned about (throttled).
"""

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

from .command_gate import FLOODED
from ..model.planner import ACCEPTED, ON_DEMAND, REJECTED
from ..session import TRIGGER_LENGTH, TRIGGER_REQUESTED, TRIGGER_SPEED, TRIGGER_STATUS

#: The log's level of each verdict: taken as asked OK, clamped or queued WARN, refused ERROR.
LEVELS = {ACCEPTED: DiagnosticStatus.OK, REJECTED: DiagnosticStatus.ERROR}


def trigger_status(result, source, speed):
    """Return the logged record of a TriggerResult from `source` at on-demand `speed` (m/s)."""
    status = DiagnosticStatus()
    status.level = LEVELS.get(result.status, DiagnosticStatus.WARN)
    status.name = source
    status.message = result.reason or f'step of {result.length:.3f} m'
    status.values = [KeyValue(key=TRIGGER_REQUESTED, value=repr(result.requested)),
                     KeyValue(key=TRIGGER_LENGTH, value=repr(result.length)),
                     KeyValue(key=TRIGGER_STATUS, value=result.status),
                     KeyValue(key=TRIGGER_SPEED, value=repr(speed))]
    return status


def take_step(triggers, log, length, source, now_ns, gated=False):
    """
    Trigger one step from `source` through `triggers`; return (taken, the reason or the step).

    `triggers` is None while the node is not active: the refusal is logged on `log` (the
    step-trigger Channel, None unconfigured). `gated`: a topic's request, which passes the
    command gate first in on-demand mode (in continuous mode it would arm the timeout).
    """
    if triggers is None:
        reason = 'not active: steps are taken only while the node is active'
        if log is not None:
            log.publish_and_log(refusal(source, reason), now_ns)
        return False, reason
    if gated and triggers.planner.options.mode == ON_DEMAND:
        gate = triggers.run.gate
        if gate.admit(now_ns) == FLOODED:
            triggers.warn('flood', f'{source}: more than {gate.max_rate:g} requests/s; dropping')
            return False, 'dropped: too many requests'
    result = triggers.trigger(length, source)
    return result.status != REJECTED, result.reason or f'step of {result.length:.3f} m'


def refusal(source, reason):
    """Return the logged record of a trigger refused before the planner saw it."""
    status = DiagnosticStatus(level=DiagnosticStatus.ERROR, name=source, message=reason)
    status.values = [KeyValue(key=TRIGGER_STATUS, value=REJECTED)]
    return status


class Triggers:
    """
    Triggers into `planner` for the Activation `run`.

    `log`: the step-trigger Channel; `clock_ns()`, `on_plan_changed()` and `warn(key, text)` as
    commands.Commands'.
    """

    def __init__(self, planner, lock, run, log, clock_ns, on_plan_changed, warn):
        self.planner, self.lock, self.run, self.log = planner, lock, run, log
        self.clock_ns, self.on_plan_changed, self.warn = clock_ns, on_plan_changed, warn

    def trigger(self, length, source):
        """Trigger one step of `length` (m, 0: the subject's) from `source`; the TriggerResult."""
        planner = self.planner
        with self.lock:
            before = planner.plan
            planner.warm_trigger(length)            # the slow part, before the time is read
            now_ns = self.clock_ns()
            result = planner.trigger(length, self.run.plan_time(now_ns))
            self.log.publish_and_log(trigger_status(
                result, source, planner.options.on_demand_speed), now_ns)
        if planner.plan is not before:
            self.on_plan_changed()
        if result.status == REJECTED:
            self.warn('trigger', f'{source}: step refused: {result.reason}')
        return result
