"""
The managed `saddle_planner` node: wires parameters, topics, timers and logging to the core.

Three threads share the planner. The tick thread only samples the latest immutable plan at the
clock's time (`Playhead`: no lock, no planning) and publishes reused messages. Commands plan on
the executor's thread and the segment after each boundary is planned on the planning thread
(`PlanAhead`), both under `_plan_lock`, which the tick never takes. Everything else
(diagnostics, visualisation, the command timeout, status) runs on a slow housekeeping timer, and
the session bag is written by a child process.
"""

from dataclasses import dataclass, replace
import functools
import gc
import math
import sys
import threading
import time
import traceback

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType, SetParametersResult)
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.qos_overriding_options import QoSOverridingOptions
from std_msgs.msg import Float64, UInt8
from std_srvs.srv import Trigger

from . import health, realtime
from .command_gate import CommandGate, FLOODED
from .fast_cdr import JointStateCdr, JointTrajectoryCdr, SetpointsCdr
from .messages import gait_markers, planned_path, trajectory_points
from .plan_ahead import PlanAhead
from .ticker import Ticker
from .. import __version__, session
from ..bag.topics import BagError
from ..bag.writer_process import BACKLOG_WARNING
from ..model import PHASE_NAMES, StepPlanner
from ..model.legs import JOINT_ANGLES, JOINT_VELOCITIES
from ..model.planner import Playhead
from ..model.step import CYCLE, SPEED
from ..session import message_class, NODE_NAME
from ..settings import check_value, settings_from, SPEC_BY_NAME, SPECS

HOUSEKEEPING_HZ = 20.0
#: Run-time parameters the planner itself applies (the others: Settings fields and diagnostics.*).
SPEED_LIMITS = ('min_speed', 'max_speed', 'max_speed_change_per_step')
MCAP_MISSING = ('log.enabled is true but the Python package {!r} is not installed: install it '
                'with rosdep (key mcap-ros2-support) or pip (mcap, which brings zstandard), or '
                'set log.enabled:=false')
#: Longest walk to standing that deactivation waits for (s): from the top speed, several steps.
STOP_WALK_LIMIT = 10.0


def said_if_raised(transition):
    """
    Log an exception a lifecycle callback raises, with its traceback, and fail the transition.

    rclpy 7.1 turns it into ERROR without a word (lifecycle/node.py: "TODO: log sth here"),
    which left a node in the error state with no reason given.
    """
    @functools.wraps(transition)
    def logged(self, state):
        try:
            return transition(self, state)
        except Exception as error:
            self.get_logger().error(f'{transition.__name__} failed: {error!r}\n'
                                    f'{traceback.format_exc()}')
            return TransitionCallbackReturn.ERROR
    return logged


def qos_profile(qos):
    """Return the rclpy QoSProfile of a session contract Qos."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=qos.depth,
                      reliability=(ReliabilityPolicy.RELIABLE if qos.reliable
                                   else ReliabilityPolicy.BEST_EFFORT),
                      durability=(DurabilityPolicy.TRANSIENT_LOCAL if qos.transient_local
                                  else DurabilityPolicy.VOLATILE))


def descriptor(spec):
    """Build the ROS ParameterDescriptor of a Spec."""
    types = {bool: ParameterType.PARAMETER_BOOL, float: ParameterType.PARAMETER_DOUBLE,
             str: ParameterType.PARAMETER_STRING, int: ParameterType.PARAMETER_INTEGER,
             list: ParameterType.PARAMETER_STRING_ARRAY}
    result = ParameterDescriptor(name=spec.name, type=types[type(spec.default)],
                                 description=spec.description, read_only=spec.read_only)
    if isinstance(spec.default, int) and not isinstance(spec.default, bool):
        result.integer_range = [IntegerRange(from_value=spec.low, to_value=spec.high)]
    elif spec.low is not None:
        result.floating_point_range = [FloatingPointRange(from_value=float(spec.low),
                                                          to_value=float(spec.high))]
    if spec.choices:
        result.additional_constraints = 'one of: ' + ', '.join(spec.choices)
    elif isinstance(spec.default, str):
        result.additional_constraints = f'at most {spec.max_length} characters'
    elif isinstance(spec.default, list):
        result.additional_constraints = f'{len(spec.default)} distinct names'
    return result


@dataclass
class Activation:
    """What one activation of the node keeps: made in on_activate, dropped with it."""

    origin_ns: int                  # the plan's time origin (node clock)
    cycle_every: int                # publish gait_cycle every this many ticks
    gate: CommandGate
    health: health.HealthWindow
    last_phase: int = -1
    row: list = None                # the latest published planner row
    tick_errors: int = 0
    next_visual_ns: int = 0
    next_diagnostics_ns: int = 0
    next_status_ns: int = 0
    judged: health.Health = None    # the latest diagnostics verdict


DIAGNOSTIC_LEVELS = {health.OK: DiagnosticStatus.OK, health.WARN: DiagnosticStatus.WARN,
                     health.ERROR: DiagnosticStatus.ERROR}


class PlannerNode(LifecycleNode):
    """Target speed in; CoM, foot and pelvis PoseStamped setpoints out (README interfaces)."""

    def __init__(self, parameter_sources=None, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        for spec in SPECS:
            self.declare_parameter(spec.name, spec.default, descriptor(spec))
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._guard_change_state()
        #: {parameter name: the file it came from}, for the log (main's file check).
        self.parameter_sources = dict(parameter_sources or {})
        self.settings = None
        self.planner = None
        self._ticker = None
        self._playhead = None
        self._plan_ahead = None
        self._start_timer = None
        self._housekeeping_timer = None
        self.log = None
        self._plan_lock = threading.Lock()   # planning: executor and planning thread, not tick
        self._run = None                     # Activation, while active
        self._forget_entities()
        self._stop_service = None
        self._setpoints = self._phase_msg = self._cycle_msg = None
        self._warned = {}

    # ---- lifecycle ---------------------------------------------------------------------
    def _guard_change_state(self):
        """
        Answer every ~/change_state request, refusing invalid transitions instead of dying.

        rclpy 7.1 raises RCLError out of the executor for a transition id that is not valid
        in the current state, which ends the process and its setpoints; here such a request
        gets success = false and a warning naming the state and the valid transitions.
        """
        service = getattr(self, '_service_change_state', None)
        if service is None:
            return
        handle = service.callback

        def guarded(request, response):
            machine = self._state_machine
            state = machine.current_state[1]
            valid = {item[0]: item[1] for item in machine.available_transitions}
            wanted = request.transition.label or request.transition.id
            try:
                if not request.transition.label and request.transition.id not in valid:
                    raise ValueError('not valid')
                return handle(request, response)
            except Exception as error:
                self.get_logger().warning(
                    f'~/change_state: transition {wanted!r} refused in state {state!r} '
                    f'({error}); valid here: '
                    f'{", ".join(f"{i} {label}" for i, label in valid.items()) or "none"}')
                response.success = False
                return response
        service.callback = guarded

    def parameter_values(self):
        """Return the current value of every declared parameter, by name."""
        return {spec.name: self.get_parameter(spec.name).value for spec in SPECS}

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
        if settings.realtime.lock_memory:
            warning = realtime.lock_memory()
            if warning:
                self.get_logger().warning(warning)
            else:
                self.get_logger().info('realtime.lock_memory: process memory locked (mlockall)')
        source = self.parameter_sources.get('subject.body_height')
        self.get_logger().info(
            f'subject {settings.subject.name!r} (h = {settings.subject.body_height:g} m) from '
            + (source if source else 'the embedded default (no subject in a parameter file)'))
        for note in planner.limit_notes:
            self.get_logger().warning(note)
        self._create_entities()
        if settings.log.enabled:
            try:
                try:
                    import mcap  # noqa: F401 (only when logging: it has no apt package)
                    import zstandard  # noqa: F401 (mcap's, and the writer's compression)
                except ImportError as missing:
                    raise BagError(MCAP_MISSING.format(missing.name)) from None
                from .session_log import SessionLog
                self.log = SessionLog(settings, self.parameter_values(), self._logged_topics(),
                                      self._private_name(session.APPLIED_COMMAND),
                                      self._private_name(session.ACTIVATION))
                self.get_logger().info(f'logging the session to {self.log.directory}')
            except (BagError, OSError) as error:
                if settings.log.required:
                    self.get_logger().error(f'configure failed: {error}')
                    self._destroy_entities()
                    return TransitionCallbackReturn.FAILURE
                self.get_logger().error(f'NOT LOGGING this session: {error} (log.required is '
                                        f'false, so the planner runs anyway)')
        feasible = planner.feasible
        self.get_logger().info(
            f'configured: subject {settings.subject.name}, {settings.rate_hz:g} Hz in '
            f'{settings.frame_id!r}, speeds {planner.min_speed:.2f}-{planner.max_speed:.2f} m/s '
            f'(feasible {feasible.low:.2f}-{feasible.high:.2f})')
        return TransitionCallbackReturn.SUCCESS

    def _create_entities(self):
        """Create every publisher and subscription the session contract names."""
        overrides = QoSOverridingOptions.with_default_policies()
        callbacks = {session.TARGET_SPEED: self._on_target_speed,
                     session.CMD_VEL: self._on_cmd_vel}
        self._entities = {}
        joints = self.settings.planner.joints
        for topic in session.TOPICS:
            if topic in session.JOINT_TOPICS and not joints:
                continue
            kind, qos = message_class(topic.type_name), qos_profile(topic.qos)
            if topic.direction == 'out':
                options = ({'qos_overriding_options': overrides}
                           if topic in session.OVERRIDABLE else {})
                self._entities[topic] = self.create_lifecycle_publisher(
                    kind, topic.name, qos, **options)
            elif topic.direction == 'in':
                self._entities[topic] = self.create_subscription(
                    kind, topic.name, callbacks[topic], qos)
        entity = self._entities.get
        self.com_pub, self.left_pub, self.right_pub = (entity(t) for t in session.SETPOINTS)
        self.phase_pub, self.cycle_pub = entity(session.GAIT_PHASE), entity(session.GAIT_CYCLE)
        self.path_pub, self.marker_pub = (entity(session.PLANNED_PATH),
                                          entity(session.GAIT_MARKERS))
        self.diagnostics_pub = entity(session.DIAGNOSTICS)
        self.joint_pub = entity(session.JOINT_SETPOINTS)
        self.pelvis_pub = entity(session.PELVIS_SETPOINT)
        self.trajectory_pub = entity(session.JOINT_TRAJECTORY)
        self._joint_cdr = JointStateCdr(self.settings.joint_names) if joints else None
        self._trajectory_cdr = JointTrajectoryCdr(self.settings.joint_names) if joints else None
        self._command_subscriptions = [entity(t) for t in session.COMMANDS]
        self._stop_service = self.create_service(Trigger, '~/stop', self._on_stop)
        frame = self.settings.frame_id
        self._setpoints = SetpointsCdr(frame)
        self._phase_msg, self._cycle_msg = UInt8(), Float64()
        # Resolved names, looked up once (topic_name calls into rcl) for the per-tick log writes.
        self._log_topics = (self.com_pub.topic_name, self.left_pub.topic_name,
                            self.right_pub.topic_name, self.phase_pub.topic_name,
                            self.cycle_pub.topic_name,
                            self.joint_pub.topic_name if joints else None,
                            self.pelvis_pub.topic_name if joints else None)

    def _private_name(self, topic):
        """Return the resolved name of a node-private (`~/`) contract topic."""
        return f'{self.get_fully_qualified_name()}/{topic.name[2:]}'

    def _logged_topics(self):
        """Return (resolved name, type, QoSProfile) of every topic the contract logs."""
        entries = []
        for topic in session.LOGGED:
            if topic in session.JOINT_TOPICS and topic not in self._entities:
                continue                             # joints.enabled is false
            entity = self._entities.get(topic)
            if entity is None:                       # written to the bag only
                entries.append((self._private_name(topic), topic.type_name,
                                qos_profile(topic.qos)))
            else:                                    # as offered, overrides included
                qos = entity.qos_profile if topic.direction == 'out' else qos_profile(topic.qos)
                entries.append((entity.topic_name, topic.type_name, qos))
        return entries

    @said_if_raised
    def on_activate(self, state):
        super().on_activate(state)
        settings = self.settings
        origin_ns = self.get_clock().now().nanoseconds
        self._run = Activation(
            origin_ns=origin_ns,
            cycle_every=max(1, int(round(settings.rate_hz / settings.cycle_rate_hz))),
            gate=CommandGate(settings.max_command_rate, settings.command_timeout),
            health=health.HealthWindow(settings.diagnostics.window,
                                       settings.diagnostics.late_warn_percent,
                                       1.0 / settings.rate_hz),
            next_diagnostics_ns=origin_ns + 1_000_000_000)      # once ticks have run
        if self.log is not None:
            origin = Time()
            origin.sec, origin.nanosec = divmod(origin_ns, 1_000_000_000)
            self.log.write(self.log.activation_topic, origin, origin_ns)
        self._playhead = Playhead()
        self._plan_ahead = PlanAhead(self.planner, self._plan_lock, self._on_plan_error,
                                     on_planned=self._publish_trajectory,
                                     on_start=self._configure_planning_thread)
        if settings.initial_speed > 0.0:
            self._command(settings.initial_speed, 'initial_speed')
        gc.collect()
        gc.freeze()        # no full collections of start-up objects while walking (rclpy notes)
        self._ticker = Ticker(1.0 / settings.rate_hz, self._tick,
                              on_start=self._configure_tick_thread)
        # The tick thread starts from the executor once this transition has completed, so no
        # tick ever runs in a half-activated node.
        self._start_timer = self.create_timer(0.0, self._start_ticking)
        self._housekeeping_timer = self.create_timer(1.0 / HOUSEKEEPING_HZ, self._housekeeping)
        return TransitionCallbackReturn.SUCCESS

    def _configure_tick_thread(self):
        """Apply the realtime.* scheduling to the tick thread (runs on it, before it ticks)."""
        options = self.settings.realtime
        for refusal in realtime.configure_thread(options.priority, options.cpu):
            if realtime.refusal_is_a_fault(refusal, options.priority):
                self.get_logger().warning(refusal)
            else:
                self.get_logger().info(refusal)
        if options.priority or options.cpu >= 0:
            policy, priority, cpus = realtime.thread_policy()
            self.get_logger().info(f'tick thread: {policy} priority {priority} on CPU '
                                   f'{",".join(map(str, cpus))}')

    def _configure_planning_thread(self):
        """Run planning one SCHED_FIFO level below the tick (the tick's line reports refusals)."""
        priority = realtime.planning_priority(self.settings.realtime.priority)
        if priority > 0 and realtime.set_fifo(priority) is not None:
            self.get_logger().debug(f'planning thread: SCHED_FIFO {priority} refused')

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
        self._command(0.0, 'deactivate')
        self.get_logger().info('walking to standing before setpoints stop')
        deadline = time.monotonic() + STOP_WALK_LIMIT
        while self.planner.walking and time.monotonic() < deadline and self._ticker.running:
            time.sleep(0.01)
        time.sleep(3.0 / self.settings.rate_hz)     # a few standing setpoints out

    def stop_ticking(self):
        """Stop the tick thread at once (process exit; not a safe stop)."""
        if self._ticker is not None:
            self._ticker.stop()

    def close_log(self):
        """Finish the session bag (its index and final metadata), if one is open."""
        if self.log is not None:
            self.log.close()
            writer = self.log.writer
            text = (f'session log closed: {writer.written} messages in {self.log.directory}'
                    + (f'; LOGGING FAILED: {writer.error}, {writer.dropped} messages not logged'
                       if writer.error else ''))
            if self.context.ok():
                self.get_logger().info(text)
            else:                          # after Ctrl-C rosout is gone
                print(f'[saddle_planner] {text}', file=sys.stderr)
            self.log = None

    def _destroy_timers(self):
        if self._ticker is not None:
            self._ticker.stop()
        if self._plan_ahead is not None:
            self._plan_ahead.stop()
            self._plan_ahead = None
        for timer in (self._housekeeping_timer, self._start_timer):
            if timer is not None:
                self.destroy_timer(timer)
        self._ticker = self._housekeeping_timer = self._start_timer = None

    def _forget_entities(self):
        self._entities = {}              # contract TopicSpec -> publisher or subscription
        self.com_pub = self.left_pub = self.right_pub = None
        self.phase_pub = self.cycle_pub = self.path_pub = self.marker_pub = None
        self.diagnostics_pub = self.joint_pub = self.trajectory_pub = self.pelvis_pub = None
        self._joint_cdr = self._trajectory_cdr = None
        self._command_subscriptions = []

    def _destroy_entities(self):
        for topic, entity in self._entities.items():
            if topic.direction == 'out':
                self.destroy_lifecycle_publisher(entity)
            else:
                self.destroy_subscription(entity)
        self._forget_entities()
        if self._stop_service is not None:
            self.destroy_service(self._stop_service)
            self._stop_service = None

    # ---- the per-tick path ---------------------------------------------------------------
    def _tick(self):
        try:
            now_ns = self.get_clock().now().nanoseconds
            run = self._run
            row, phase, event = self._playhead.sample(
                self.planner.plan, (now_ns - run.origin_ns) * 1e-9)
            if event is not None:
                self._plan_ahead.notify(event)          # planned on the planning thread
            values = row.tolist()
            # Published and logged as CDR bytes: no message objects in the tick (fast_cdr.py).
            sec, nanosec = divmod(now_ns, 1_000_000_000)
            com, left, right = self._setpoints.serialize(values, sec, nanosec)
            self.com_pub.publish(com)
            self.left_pub.publish(left)
            self.right_pub.publish(right)
            log = self.log
            joint_cdr, joint_bytes = self._joint_cdr, None
            if joint_cdr is not None:                   # the pelvis is solved with the joints
                joint_bytes = joint_cdr.serialize(sec, nanosec, values[JOINT_ANGLES],
                                                  values[JOINT_VELOCITIES])
                pelvis = self._setpoints.pelvis(values, sec, nanosec)
                self.joint_pub.publish(joint_bytes)
                self.pelvis_pub.publish(pelvis)
            if log is not None:
                write = log.writer.write
                (com_topic, left_topic, right_topic, phase_topic, cycle_topic,
                 joint_topic, pelvis_topic) = self._log_topics
                write(com_topic, com, now_ns)
                write(left_topic, left, now_ns)
                write(right_topic, right, now_ns)
                if joint_bytes is not None:
                    write(joint_topic, joint_bytes, now_ns)
                    write(pelvis_topic, pelvis, now_ns)
            if phase != run.last_phase:
                self._phase_msg.data = phase
                self.phase_pub.publish(self._phase_msg)
                run.last_phase = phase
                if log is not None:
                    log.write(phase_topic, self._phase_msg, now_ns)
            if self._ticker.ticks % run.cycle_every == 0:
                self._cycle_msg.data = values[CYCLE]
                self.cycle_pub.publish(self._cycle_msg)
                if log is not None:
                    log.write(cycle_topic, self._cycle_msg, now_ns)
            run.row = values
        except Exception as error:          # never let a tick kill the node or the thread
            if not self.context.ok():       # Ctrl-C / SIGTERM: rclpy is shutting down
                self._ticker.stop()
                return
            self._run.tick_errors += 1
            self._warn_throttled('tick', f'tick failed: {error!r}')

    # ---- commands ---------------------------------------------------------------------
    def _on_target_speed(self, msg):
        self._receive(msg, msg.data, 0)

    def _on_cmd_vel(self, msg):
        self._receive(msg, msg.linear.x, 1)

    def _receive(self, msg, value, which):
        subscription = self._command_subscriptions[which]
        source = subscription.topic_name
        try:
            now_ns = self.get_clock().now().nanoseconds
            if self.log is not None:
                self.log.write(source, msg, now_ns)         # as received, bad ones too
            if self.planner is None or self._ticker is None:
                return
            if self._run.gate.admit(now_ns) == FLOODED:
                self._warn_throttled('flood', f'{source}: more than '
                                     f'{self.settings.max_command_rate:g} commands/s; dropping')
                return
            self._command(value, source)
        except Exception as error:
            self._warn_throttled('receive', f'{source}: command not handled: {error!r}')

    def _plan_time(self):
        """Return the plan's time now (s since activation), or None before any activation."""
        if self._run is None:
            return None
        return (self.get_clock().now().nanoseconds - self._run.origin_ns) * 1e-9

    def _command(self, value, source):
        with self._plan_lock:
            before = self.planner.plan
            now_ns = self.get_clock().now().nanoseconds
            result = self.planner.command(value, (now_ns - self._run.origin_ns) * 1e-9)
            if self.log is not None and result.status != 'rejected':
                self.log.write(self.log.applied_topic, Float64(data=result.applied), now_ns)
        self._run.gate.judged(result.status)
        if self.planner.plan is not before:         # the next step changed: say so
            self._publish_trajectory()
        if result.status == 'rejected':
            self._warn_throttled('rejected', f'{source}: rejected: {result.reason}')
        elif result.status == 'clamped':
            self._warn_throttled('clamped', f'{source}: {result.reason}')
        return result

    def _publish_trajectory(self):
        """Send (and log) the joints of the rest of this segment and all of the next."""
        publisher, run = self.trajectory_pub, self._run
        if publisher is None or run is None or not publisher.is_activated:
            return
        now_ns = self.get_clock().now().nanoseconds
        plan = self.planner.plan                     # immutable: no lock needed to read it
        from_now, rows = trajectory_points(plan, (now_ns - run.origin_ns) * 1e-9)
        sec, nanosec = divmod(now_ns, 1_000_000_000)
        data = self._trajectory_cdr.serialize(sec, nanosec, from_now, rows[:, JOINT_ANGLES],
                                              rows[:, JOINT_VELOCITIES])
        publisher.publish(data)                      # CDR bytes, as the tick's (fast_cdr.py)
        if self.log is not None:
            self.log.writer.write(publisher.topic_name, data, now_ns)

    def _on_stop(self, request, response):
        if self.planner is None or self._ticker is None:
            response.success, response.message = False, 'not active'
            return response
        self._command(0.0, '~/stop')
        response.success = True
        response.message = ('stopping: finishing the current step, then standing'
                            if self.planner.walking else 'already standing')
        return response

    # ---- housekeeping -------------------------------------------------------------------
    def _housekeeping(self):
        try:
            now = self.get_clock().now()
            now_ns, run = now.nanoseconds, self._run
            if run.gate.timed_out(now_ns):
                self._command(0.0, 'command_timeout')
                self.get_logger().warning(f'no command for {run.gate.timeout:g} s: stopping '
                                          f'safely')
            if now_ns >= run.next_visual_ns:
                run.next_visual_ns = now_ns + int(1e9 / self.settings.visualization_rate_hz)
                self._publish_visuals(now)
            if now_ns >= run.next_diagnostics_ns:
                run.next_diagnostics_ns = now_ns + 1_000_000_000
                self._publish_diagnostics(now)
            period = self.settings.status_period
            if period > 0.0 and now_ns >= run.next_status_ns:
                run.next_status_ns = now_ns + int(period * 1e9)
                self._print_status()
        except Exception as error:
            self._warn_throttled('housekeeping', f'housekeeping failed: {error!r}')

    def _publish_visuals(self, now):
        path = planned_path(self.planner.plan, self._run.origin_ns, self.settings.frame_id,
                            now.to_msg())
        self.path_pub.publish(path)
        if self.log is not None:                 # so that Foxglove and RViz show the session
            self.log.write(self.path_pub.topic_name, path, now.nanoseconds)
        if self._run.row is None:
            return
        markers = gait_markers(self._run.row, path.header,
                               self.settings.subject.foot_cor_distance)
        self.marker_pub.publish(markers)
        if self.log is not None:
            self.log.write(self.marker_pub.topic_name, markers, now.nanoseconds)

    def status_values(self):
        """Return the current gait figures for diagnostics and the status line."""
        planner, run = self.planner, self._run
        counters, judged, row = run.gate.counts, run.judged, run.row
        phase = PHASE_NAMES[run.last_phase] if run.last_phase >= 0 else 'none'
        writer = self.log.writer if self.log else None
        return {
            'achieved_rate_hz': judged.achieved_rate_hz if judged else 0.0,
            'late_ticks_percent_window': judged.late_percent if judged else 0.0,
            'window_s': judged.window_s if judged else 0.0,
            'late_ticks': self._ticker.late,
            'ticks': self._ticker.ticks,
            'plan_not_ready_ticks': self._playhead.starved,
            'tick_errors': run.tick_errors,
            'planning_errors': self._plan_ahead.errors if self._plan_ahead else 0,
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
            'subject': self.settings.subject.name,
            'readings': self.settings.planner.gait.readings,
            'a_y_law': self.settings.planner.gait.a_y_law,
            'rate_hz': self.settings.rate_hz,
            'version': __version__,
            'log_directory': self.log.directory if self.log else 'not logging',
            'log_writer_pid': writer.pid if writer else 0,
            'log_messages': writer.written if writer else 0,
            'log_pending': writer.pending if writer else 0,
            'log_dropped': writer.dropped if writer else 0,
            'log_error': (writer.error or 'none') if writer else 'none',
        }

    def _publish_diagnostics(self, now):
        run, ticker, writer = self._run, self._ticker, (self.log.writer if self.log else None)
        counters = run.gate.counts
        log_error = log_behind = None
        if writer is not None and writer.error:
            log_error = f'{writer.error}; {writer.dropped} messages not logged'
            self._warn_throttled('log', f'LOGGING FAILED: {log_error}', 10.0)
        elif writer is not None and writer.dropped:          # fell behind beyond its queue
            log_error = (f'{writer.dropped} messages not logged: the writer process fell '
                         f'behind ({writer.pending} waiting)')
            self._warn_throttled('log', f'LOGGING FAILED: {log_error}', 10.0)
        elif writer is not None and writer.pending > BACKLOG_WARNING:
            log_behind = f'{writer.pending} messages wait for the writer process'
        run.judged = judged = run.health.assess(
            health.Counters(time=time.monotonic(), ticks=ticker.ticks, late=ticker.late,
                            starved=self._playhead.starved, tick_errors=run.tick_errors,
                            plan_errors=self._plan_ahead.errors if self._plan_ahead else 0,
                            rejected=counters.rejected, flood_dropped=counters.flood_dropped),
            ticker.last_tick if ticker.started else None,
            planning_alive=self._plan_ahead is not None and self._plan_ahead.alive,
            log_error=log_error, log_behind=log_behind)
        values = self.status_values()
        status = DiagnosticStatus(name=f'{NODE_NAME}: gait', hardware_id=values['subject'])
        status.level = DIAGNOSTIC_LEVELS[judged.level]
        status.message = '; '.join(judged.problems) or (
            f'{values["phase"]} at {values["step_speed"]:.2f} m/s, '
            f'{values["achieved_rate_hz"]:.1f} Hz')
        status.values = [KeyValue(key=k, value=f'{v:.4g}' if isinstance(v, float) else str(v))
                         for k, v in values.items()]
        array = DiagnosticArray()
        array.header.stamp = now.to_msg()
        array.status = [status]
        self.diagnostics_pub.publish(array)
        if self.log is not None:
            self.log.write(self.diagnostics_pub.topic_name, array, now.nanoseconds)

    def _print_status(self):
        values = self.status_values()
        line = (f'speed {values["step_speed"]:.2f} m/s (target {values["target_speed"]:.2f}) | '
                f'steps {values["step_count"]} | {values["phase"]:<14} | '
                f'{values["achieved_rate_hz"]:7.1f} Hz | late {values["late_ticks"]}')
        end = '\r' if sys.stdout.isatty() else '\n'
        print(line, end=end, flush=True)

    def _warn_throttled(self, key, text, period=1.0):
        now = time.monotonic()
        if now - self._warned.get(key, -math.inf) >= period:
            self._warned[key] = now
            self.get_logger().warning(text)

    # ---- parameters at run time ------------------------------------------------------
    def _on_set_parameters(self, parameters):
        # Which parameters may change is Spec.read_only alone (rclpy refuses the others first);
        # each goes to the planner (speed limits), the diagnostics window, or Settings.
        limits, settings, diagnostics = {}, {}, {}
        for parameter in parameters:
            spec = SPEC_BY_NAME.get(parameter.name)
            if spec is None or spec.read_only:
                continue
            problem = check_value(spec, parameter.value)
            if problem:
                return SetParametersResult(successful=False,
                                           reason=f'{parameter.name}: {problem}')
            if parameter.name in SPEED_LIMITS:
                limits[parameter.name] = parameter.value
            elif parameter.name.startswith('diagnostics.'):
                diagnostics[parameter.name[len('diagnostics.'):]] = parameter.value
            else:
                settings[parameter.name] = parameter.value
        if limits and self.planner is not None:
            merged = {name: self.get_parameter(name).value for name in SPEED_LIMITS}
            merged.update(limits)
            try:
                with self._plan_lock:
                    notes = self.planner.set_limits(
                        merged['min_speed'] or None, merged['max_speed'] or None,
                        merged['max_speed_change_per_step'], now=self._plan_time())
            except ValueError as error:
                return SetParametersResult(successful=False, reason=str(error))
            for note in notes:
                self.get_logger().warning(note)
        if diagnostics and self.settings is not None:
            settings['diagnostics'] = replace(self.settings.diagnostics, **diagnostics)
            if self._run is not None:             # the window in use takes them at once
                self._run.health.window = settings['diagnostics'].window
                self._run.health.late_warn_percent = settings['diagnostics'].late_warn_percent
        if settings and self.settings is not None:
            self.settings = replace(self.settings, **settings)    # read afresh by every user
            if self._run is not None:             # the gate in use takes them at once
                self._run.gate.max_rate = self.settings.max_command_rate
                self._run.gate.timeout = self.settings.command_timeout
        return SetParametersResult(successful=True)
