"""
The managed `saddle_planner` node: lifecycle hooks and callbacks that delegate to its parts.

Three threads share the planner. The tick thread only samples the latest immutable plan at the
clock's time (`Playhead`: no lock, no planning) and publishes reused messages. Commands plan on
the executor's thread and the segment after each boundary is planned on the planning thread
(`PlanAhead`), both under `_plan_lock`, which the tick never takes. Everything else
(diagnostics, visualisation, the command timeout, status) runs on a slow housekeeping timer, and
the session bag is written by a child process.

Its parts: entities.py (publishers and subscriptions from the session contract, and the one
publish-and-log path), stream.py (what is sent from the plan), commands.py (a command's way to
the planner), triggers.py (a trigger's, for steps on demand), inputs.py (their callbacks and
~/stop, armed while active), activation.py, housekeeping.py
(what runs when), status.py (status values, diagnostics, the status line),
parameter_routing.py (run-time parameter changes), throttle.py, lifecycle.py (transition
guards), descriptors.py; and the ROS-free command gate, health window, tick and planning
threads, message builders and real-time settings.
"""

import gc
import sys
import threading

from rcl_interfaces.msg import SetParametersResult
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn

from . import housekeeping, parameter_routing, realtime, status
from .activation import Activation
from .descriptors import declare_all
from .entities import Entities
from .inputs import Inputs
from .lifecycle import guard_change_state, said_if_raised
from .parameter_routing import SPEED_LIMITS
from .plan_ahead import PlanAhead
from .run_time import RunTimeChanges
from .stream import SetpointStream
from .throttle import WarningThrottle
from .ticker import Ticker
from .. import session
from ..bag.topics import BagError
from ..model import StepPlanner
from ..model.planner import ON_DEMAND, Playhead
from ..session import NODE_NAME
from ..settings import settings_from, SPECS

#: Longest walk to standing that deactivation waits for (s): from the top speed, several steps.
STOP_WALK_LIMIT = 10.0


class PlannerNode(LifecycleNode):
    """Target speed in; CoM, foot and pelvis PoseStamped setpoints out (README interfaces)."""

    def __init__(self, parameter_sources=None, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        declare_all(self, SPECS)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        guard_change_state(self)
        #: {parameter name: the file it came from}, for the log (main's file check).
        self.parameter_sources = dict(parameter_sources or {})
        self.settings = self.planner = self.log = None
        self._ticker = self._playhead = self._plan_ahead = None
        self._start_timer = self._housekeeping_timer = None
        self._plan_lock = threading.Lock()   # planning: executor and planning thread, not tick
        self._run = None                     # Activation, from on_activate
        self._entities = self._stream = None  # Entities and SetpointStream, while configured
        self._inputs = None                  # Inputs, while configured (armed while active)
        self._warn_throttled = WarningThrottle(self.get_logger().warning)
        self._tasks = {housekeeping.COMMAND_TIMEOUT: self._on_command_timeout,
                       housekeeping.VISUALS: self._publish_visuals,
                       housekeeping.DIAGNOSTICS: self._publish_diagnostics,
                       housekeeping.STATUS: self._print_status}

    def parameter_values(self):
        """Return the current value of every declared parameter, by name."""
        return {spec.name: self.get_parameter(spec.name).value for spec in SPECS}

    # ---- lifecycle ---------------------------------------------------------------------
    @said_if_raised
    def on_configure(self, state):
        try:
            settings = settings_from(self.parameter_values())
            planner = StepPlanner(settings.subject, settings.planner)
            problem = realtime.check_cpu(settings.realtime.cpu)
            if problem:
                raise ValueError(problem)
        except ValueError as error:
            self.get_logger().error(f'configure failed: {error}')
            return TransitionCallbackReturn.FAILURE
        self.settings, self.planner = settings, planner
        locked = realtime.lock_memory_line(settings.realtime)
        if locked:
            self._say(*locked)
        self.get_logger().info(status.subject_line(
            settings, self.parameter_sources.get('subject.body_height')))
        for note in planner.limit_notes:
            self.get_logger().warning(note)
        self._create_entities()
        if settings.log.enabled:
            try:
                from .session_log import SessionLog
                self.log = SessionLog(settings, self.parameter_values(), self._entities.logged())
                self._entities.log_to(self.log)
                self.get_logger().info(f'logging the session to {self.log.directory}')
            except (BagError, OSError) as error:
                if settings.log.required:
                    self.get_logger().error(f'configure failed: {error}')
                    self._destroy_entities()
                    return TransitionCallbackReturn.FAILURE
                self.get_logger().error(f'NOT LOGGING this session: {error} (log.required is '
                                        f'false, so the planner runs anyway)')
        self.get_logger().info(status.configured_line(settings, planner))
        return TransitionCallbackReturn.SUCCESS

    def _say(self, line, fault):
        (self.get_logger().warning if fault else self.get_logger().info)(line)

    def _create_entities(self):
        """Create every publisher and subscription the contract names, ~/stop and ~/step."""
        inputs = Inputs(self.planner, self._plan_lock, self._now_ns, self._publish_trajectory,
                        self._warn_throttled)
        self._entities = inputs.entities = Entities(
            self, inputs.subscriptions(), self.settings.planner.joints, inputs.services())
        self._inputs, self._stream = inputs, SetpointStream(self._entities, self.settings)

    def _destroy_entities(self):
        if self._entities is not None:
            self._entities.destroy()
            self._entities = self._stream = self._inputs = None

    @said_if_raised
    def on_activate(self, state):
        super().on_activate(state)
        settings = self.settings
        origin_ns = self._now_ns()
        self._run = Activation.start(settings, origin_ns)
        self._entities[session.ACTIVATION].publish_and_log(self._run.origin(), origin_ns)
        self._playhead = Playhead()
        self._plan_ahead = PlanAhead(self.planner, self._plan_lock, self._on_plan_error,
                                     on_planned=self._publish_trajectory,
                                     on_start=self._configure_planning_thread)
        self._inputs.arm(self._run)
        if settings.initial_speed > 0.0 and settings.planner.mode != ON_DEMAND:
            self._inputs.commands.command(settings.initial_speed, 'initial_speed')
        gc.collect()
        gc.freeze()        # no full collections of start-up objects while walking (rclpy notes)
        self._ticker = Ticker(1.0 / settings.rate_hz, self._tick,
                              on_start=self._configure_tick_thread)
        # The tick thread starts from the executor once this transition has completed, so no
        # tick ever runs in a half-activated node.
        self._start_timer = self.create_timer(0.0, self._start_ticking)
        self._housekeeping_timer = self.create_timer(1.0 / housekeeping.HOUSEKEEPING_HZ,
                                                     self._housekeeping)
        return TransitionCallbackReturn.SUCCESS

    def _configure_tick_thread(self):
        """Apply the realtime.* scheduling to the tick thread (runs on it, before it ticks)."""
        for line, fault in realtime.configure_tick_thread(self.settings.realtime):
            self._say(line, fault)

    def _configure_planning_thread(self):
        """Run planning one SCHED_FIFO level below the tick (the tick's line reports refusals)."""
        refusal = realtime.configure_planning_thread(self.settings.realtime)
        if refusal:
            self.get_logger().debug(refusal)

    def _on_plan_error(self, error):
        if not self.context.ok():   # Ctrl-C / SIGTERM shut rclpy down under a publish: not a fault
            return
        self._warn_throttled('plan', f'planning the next step failed: {error!r}')

    def _start_ticking(self):
        if self._start_timer is not None:
            self.destroy_timer(self._start_timer)
            self._start_timer = None
        if self._ticker is not None and not self._ticker.started:
            # Said first: a SCHED_FIFO tick thread may publish before this thread logs again.
            self.get_logger().info('active: publishing setpoints')
            self._ticker.start()

    @said_if_raised
    def on_deactivate(self, state):
        self._walk_to_standing()
        self._destroy_timers()
        super().on_deactivate(state)
        self.get_logger().info('inactive: standing, setpoints stopped')
        return TransitionCallbackReturn.SUCCESS

    @said_if_raised
    def on_cleanup(self, state):
        self.close_log()
        self._destroy_entities()
        self.planner = self.settings = None
        return TransitionCallbackReturn.SUCCESS

    @said_if_raised
    def on_shutdown(self, state):
        if self._ticker is not None:
            self._walk_to_standing()
            self._destroy_timers()
        self.close_log()
        self._destroy_entities()
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state):
        self._destroy_timers()
        self.close_log()                   # keep what was logged: finish the bag
        self.get_logger().error('error: setpoints stopped')
        return TransitionCallbackReturn.SUCCESS

    def _walk_to_standing(self):
        """Stop safely before setpoints stop: command 0, let the tick thread walk to standing."""
        if self.planner is None or self._ticker is None or not self.planner.walking:
            return
        if self.get_parameter('use_sim_time').value:
            self.get_logger().warning('deactivating while walking on simulated time: the clock '
                                      'cannot advance here; holding the last setpoint')
            return
        commands = self._inputs.commands
        commands.command(0.0, 'deactivate')
        self.get_logger().info('walking to standing before setpoints stop')
        commands.wait_until_standing(self._ticker, STOP_WALK_LIMIT,
                                     settle=3.0 / self.settings.rate_hz)

    def stop_ticking(self):
        """Stop the tick thread at once (process exit; not a safe stop)."""
        if self._ticker is not None:
            self._ticker.stop()

    def close_log(self):
        """Finish the session bag (its index and final metadata), if one is open."""
        if self.log is not None:
            self.log.close()
            line = status.log_closed(self.log)
            if self.context.ok():
                self.get_logger().info(line)
            else:                          # after Ctrl-C rosout is gone
                print(f'[saddle_planner] {line}', file=sys.stderr)
            self.log = None
            if self._entities is not None:
                self._entities.log_to(None)

    def _destroy_timers(self):
        if self._inputs is not None:
            self._inputs.disarm()
        for thread in (self._ticker, self._plan_ahead):
            if thread is not None:
                thread.stop()
        for timer in (self._housekeeping_timer, self._start_timer):
            if timer is not None:
                self.destroy_timer(timer)
        self._ticker = self._plan_ahead = self._housekeeping_timer = self._start_timer = None

    # ---- the per-tick path ---------------------------------------------------------------
    def _tick(self):
        try:
            now_ns = self.get_clock().now().nanoseconds
            run = self._run
            row, phase, event = self._playhead.sample(self.planner.plan, run.plan_time(now_ns))
            if event is not None:
                self._plan_ahead.notify(event)          # planned on the planning thread
            self._stream.tick(row.tolist(), phase, run, self._ticker.ticks, now_ns)
        except Exception as error:          # never let a tick kill the node or the thread
            if not self.context.ok():       # Ctrl-C / SIGTERM: rclpy is shutting down
                self._ticker.stop()
                return
            self._run.tick_errors += 1
            self._warn_throttled('tick', f'tick failed: {error!r}')

    def _now_ns(self):
        return self.get_clock().now().nanoseconds

    def _plan_time_now(self):
        """Return (the clock now in ns, the plan's time then: None before any activation)."""
        now_ns = self._now_ns()
        return now_ns, self._run.plan_time(now_ns) if self._run else None

    def _publish_trajectory(self):
        """Send (and log) the joints of the rest of this segment and all of the next."""
        if self._run is not None and self._stream is not None:   # the plan is immutable
            self._stream.trajectory(self.planner.plan, self._run,
                                    self._now_ns())

    # ---- housekeeping -------------------------------------------------------------------
    def _housekeeping(self):
        try:
            now = self.get_clock().now()
            for task in self._run.schedule.due(now.nanoseconds, self._run.gate, self.settings):
                self._tasks[task](now)
        except Exception as error:
            self._warn_throttled('housekeeping', f'housekeeping failed: {error!r}')

    def _on_command_timeout(self, now):
        self._inputs.commands.command(0.0, 'command_timeout')
        self.get_logger().warning(f'no command for {self._run.gate.timeout:g} s: stopping safely')

    def _publish_visuals(self, now):
        self._stream.visuals(self.planner.plan, self._run, now.to_msg(), now.nanoseconds)

    def status_values(self):
        """Return the current gait figures for diagnostics and the status line."""
        return status.status_values(self.planner, self.settings, self._run, self._ticker,
                                    self._playhead, self._plan_ahead, self.log)

    def _publish_diagnostics(self, now):
        log_error, log_behind = status.log_problems(self.log.writer if self.log else None)
        if log_error:
            self._warn_throttled('log', f'LOGGING FAILED: {log_error}', status.LOG_WARNING_PERIOD)
        judged = status.judge(self._run, self._ticker, self._playhead, self._plan_ahead,
                              log_error, log_behind)
        self._entities[session.DIAGNOSTICS].publish_and_log(
            status.diagnostics(self.status_values(), judged, now.to_msg()), now.nanoseconds)

    def _print_status(self, now):
        print(status.status_line(self.status_values()),
              end='\r' if sys.stdout.isatty() else '\n', flush=True)

    # ---- parameters at run time ------------------------------------------------------
    def _on_set_parameters(self, parameters):
        try:
            routed = parameter_routing.route((p.name, p.value) for p in parameters)
            if self.planner is not None and self._entities is not None:    # configured
                changes = RunTimeChanges(self.planner, self._plan_lock, self._plan_time_now,
                                         self._publish_trajectory)
                changes.on_demand(routed.on_demand, self._entities[session.APPLIED_MODE])
                for note in changes.limits(routed.limits, {
                        name: self.get_parameter(name).value for name in SPEED_LIMITS}):
                    self.get_logger().warning(note)
                changes.symmetry(routed.symmetry, self._entities[session.APPLIED_SYMMETRY])
        except ValueError as error:
            return SetParametersResult(successful=False, reason=str(error))
        if self.settings is not None:
            self.settings = parameter_routing.updated_settings(self.settings, routed)
            if self._run is not None:             # the gate and window in use take them at once
                self._run.retune(self.settings)
        return SetParametersResult(successful=True)
