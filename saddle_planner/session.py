"""
The session contract: every topic the planner node publishes, subscribes to and logs.

One place for names, types, QoS, rates and what goes into the session bag; no ROS import. The
node creates its entities from these, the session log registers them, and the offline tools
(replan, session plots) find them in a bag by these names. Names are relative to the node's
namespace; `~/` marks a node-private name, `/` an absolute one.
"""

from dataclasses import dataclass
import importlib

#: The planner node's name; parameter files key their sections by it.
NODE_NAME = 'saddle_planner'


@dataclass(frozen=True)
class Qos:
    """The QoS a topic is offered or taken with (history keep-last)."""

    reliable: bool = True
    depth: int = 1
    transient_local: bool = False


SETPOINT_QOS = Qos(reliable=True, depth=1)              # latest only; QoS overrides allowed
LATCHED_QOS = Qos(reliable=True, depth=1, transient_local=True)
COMMAND_QOS = Qos(reliable=True, depth=10)
DIAGNOSTICS_QOS = Qos(reliable=True, depth=10)


@dataclass(frozen=True)
class TopicSpec:
    """One topic of the session: how it is named, typed, sent, and whether it is logged."""

    name: str
    type_name: str
    direction: str              # 'out' (published), 'in' (subscribed), 'log' (bag only)
    qos: Qos
    rate: str                   # when it is sent, in words (README table)
    logged: bool = True

    @property
    def last_name(self):
        """Return the name's last part (how offline tools find the topic in any namespace)."""
        return self.name.rsplit('/', 1)[-1]

    def resolved(self, namespace, node_name):
        """Return the absolute name in `namespace` for the node called `node_name`."""
        if self.name.startswith('/'):
            return self.name
        if self.name.startswith('~/'):
            return f'{namespace.rstrip("/")}/{node_name}/{self.name[2:]}'
        return f'{namespace.rstrip("/")}/{self.name}'


POSE = 'geometry_msgs/msg/PoseStamped'
COM_SETPOINT = TopicSpec('com_setpoint', POSE, 'out', SETPOINT_QOS, 'rate_hz')
LEFT_FOOT_SETPOINT = TopicSpec('left_foot_setpoint', POSE, 'out', SETPOINT_QOS, 'rate_hz')
RIGHT_FOOT_SETPOINT = TopicSpec('right_foot_setpoint', POSE, 'out', SETPOINT_QOS, 'rate_hz')
GAIT_PHASE = TopicSpec('gait_phase', 'std_msgs/msg/UInt8', 'out', LATCHED_QOS, 'on change')
GAIT_CYCLE = TopicSpec('gait_cycle', 'std_msgs/msg/Float64', 'out', SETPOINT_QOS,
                       'cycle_rate_hz')
PLANNED_PATH = TopicSpec('planned_path', 'nav_msgs/msg/Path', 'out', LATCHED_QOS,
                         'visualization_rate_hz')
GAIT_MARKERS = TopicSpec('gait_markers', 'visualization_msgs/msg/MarkerArray', 'out',
                         LATCHED_QOS, 'visualization_rate_hz')
DIAGNOSTICS = TopicSpec('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray', 'out',
                        DIAGNOSTICS_QOS, '1 Hz')
TARGET_SPEED = TopicSpec('target_speed', 'std_msgs/msg/Float64', 'in', COMMAND_QOS,
                         'as sent (logged as received)')
CMD_VEL = TopicSpec('cmd_vel', 'geometry_msgs/msg/Twist', 'in', COMMAND_QOS,
                    'as sent (logged as received)')
TARGET_YAW_RATE = TopicSpec('target_yaw_rate', 'std_msgs/msg/Float64', 'in', COMMAND_QOS,
                            'as sent (logged as received)')
APPLIED_COMMAND = TopicSpec('~/applied_command', 'std_msgs/msg/Float64', 'log', COMMAND_QOS,
                            'each speed the planner took, when it took it')
APPLIED_SYMMETRY = TopicSpec('~/applied_symmetry', 'std_msgs/msg/Float64', 'log', COMMAND_QOS,
                             'each symmetry the planner took (run-time parameter `symmetry`), '
                             'when it took it')
APPLIED_MODE = TopicSpec('~/applied_mode', 'std_msgs/msg/String', 'log', COMMAND_QOS,
                         'each mode the planner took (run-time parameter `mode`), when it took '
                         'it')
APPLIED_YAW_RATE = TopicSpec('~/applied_yaw_rate', 'std_msgs/msg/Float64', 'log', COMMAND_QOS,
                             'each yaw rate the planner took, when it took it')
ACTIVATION = TopicSpec('~/activation', 'builtin_interfaces/msg/Time', 'log', LATCHED_QOS,
                       "each activation: the plan's time origin")
STEP_REQUEST = TopicSpec('step_request', 'std_msgs/msg/Float64', 'in', COMMAND_QOS,
                         'as sent (logged as received)')
STEP_TRIGGER = TopicSpec('~/step_trigger', 'diagnostic_msgs/msg/DiagnosticStatus', 'log',
                         COMMAND_QOS, 'each trigger (~/step, step_request), accepted or refused, '
                         'when the planner judged it')
#: Keys of a step trigger's logged values (diagnostic_msgs/KeyValue; floats as repr, which
#: reads back exactly): the length asked for, the length taken, the verdict and the speed.
TRIGGER_REQUESTED, TRIGGER_LENGTH, TRIGGER_STATUS, TRIGGER_SPEED = (
    'requested_m', 'length_m', 'status', 'on_demand_speed_mps')


def logged_trigger(status):
    """Return (verdict, length taken in m, on-demand speed in m/s) of a logged trigger."""
    values = {pair.key: pair.value for pair in status.values}
    return (values[TRIGGER_STATUS], float(values.get(TRIGGER_LENGTH, 0.0)),
            float(values.get(TRIGGER_SPEED, 0.0)))


JOINT_SETPOINTS = TopicSpec('joint_setpoints', 'sensor_msgs/msg/JointState', 'out', SETPOINT_QOS,
                            'rate_hz (same stamp as the poses)')
PELVIS_SETPOINT = TopicSpec('pelvis_setpoint', POSE, 'out', SETPOINT_QOS,
                            'rate_hz (same stamp as the poses)')
JOINT_TRAJECTORY = TopicSpec('joint_trajectory', 'trajectory_msgs/msg/JointTrajectory', 'out',
                             LATCHED_QOS, 'at each step start and when a command changes the '
                             'next step')

SETPOINTS = (COM_SETPOINT, LEFT_FOOT_SETPOINT, RIGHT_FOOT_SETPOINT)
COMMANDS = (TARGET_SPEED, CMD_VEL, TARGET_YAW_RATE)
#: Published only with joints.enabled (the pelvis is solved with the joints).
JOINT_TOPICS = (JOINT_SETPOINTS, PELVIS_SETPOINT, JOINT_TRAJECTORY)
#: Poses published every tick that take QoS overrides: the setpoints, and the pelvis with joints.
OVERRIDABLE = SETPOINTS + (PELVIS_SETPOINT,)
TOPICS = SETPOINTS + (GAIT_PHASE, GAIT_CYCLE, PLANNED_PATH, GAIT_MARKERS, DIAGNOSTICS) + \
    COMMANDS + (APPLIED_COMMAND, APPLIED_YAW_RATE, APPLIED_SYMMETRY, APPLIED_MODE, ACTIVATION,
                STEP_REQUEST, STEP_TRIGGER) + JOINT_TOPICS
LOGGED = tuple(topic for topic in TOPICS if topic.logged)


def message_class(type_name):
    """Import the message class of `pkg/msg/Type`; ImportError naming it if not installed."""
    if not type_name:
        raise ImportError('(no schema recorded)')
    package, _, name = type_name.replace('/msg/', '/').partition('/')
    try:
        return getattr(importlib.import_module(f'{package}.msg'), name)
    except Exception:           # not installed, or not a type name at all
        raise ImportError(type_name) from None
