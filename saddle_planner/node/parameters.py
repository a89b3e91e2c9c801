"""
The node's parameters: one table of specs, their ROS descriptors, and validation.

The table is the single source for declaration, the README's interface table and the check of a
parameter file before the node starts (so that a typo in a subject file stops the node, naming
the key, instead of being ignored).
"""

from dataclasses import dataclass
import math

import yaml

from .realtime import DEFAULT_PRIORITY
from ..model import GaitOptions, PlannerOptions, SubjectError, SubjectParameters
from ..model.gait import A_Y_LAWS, COM_HEIGHT_LAWS, READINGS
from ..model.legs import DEFAULT_JOINT_NAMES
from ..model.planner import HANDOVER_MARGIN
from ..model.subject import RANGES as SUBJECT_RANGES
from ..parameter_file import (ParameterFileError, resolve, section_applies,  # noqa: F401
                              subject_mapping)
from ..session import NODE_NAME, OVERRIDABLE

EXECUTORS = ('single_threaded', 'events')


@dataclass(frozen=True)
class Spec:
    """One parameter: name, default, meaning, whether it may change while running, range."""

    name: str
    default: object
    description: str
    read_only: bool = True
    low: float = None
    high: float = None
    choices: tuple = None
    #: Longest string accepted (characters): a huge value would stall logging and diagnostics.
    max_length: int = 256


SUBJECT_MEANINGS = {
    'body_height': 'h: body height (m)',
    'foot_cor_distance': 'd: foot CoR to the heel and to the metatarsus (m)',
    'pendulum_length_ratio': 'L_P0 / h: maximum pendulum (CoR to CoM) length over h',
    'ankle_heel_distance_ratio': 'd_xAH / h: ankle ahead of the heel, over h',
    'ankle_height_ratio': 'd_zA / h: ankle above the sole, over h',
    'step_width_slope': 'd_SW = slope v + intercept: slope (s)',
    'step_width_intercept': 'd_SW = slope v + intercept: intercept (m)',
    'lateral_sway_gain': "mediolateral CoM amplitude over the paper's A_y law",
    'step_length_slope': 'd_SL = slope v^exponent + intercept: slope (m (s/m)^exponent)',
    'step_length_intercept': 'd_SL = slope v^exponent + intercept: intercept (m)',
    'step_length_exponent': "d_SL = slope v^exponent + intercept: exponent (1: the paper's line)",
    'heel_strike_angle_slope': 'theta_MaxHS = slope v + intercept: slope (rad s/m)',
    'heel_strike_angle_intercept': 'theta_MaxHS = slope v + intercept: intercept (rad)',
    'stance_fraction_slope': 'stance share of the cycle = slope v + intercept: slope (s/m)',
    'stance_fraction_intercept': 'stance share of the cycle = slope v + intercept: intercept',
    'stance_fraction_slow_slope': 'stance share: its slope below slow_walking_speed (s/m)',
    'slow_walking_speed': 'speed below which the slow stance slope applies (m/s)',
    'toe_off_pitch_slope': 'foot pitch at toe-off = slope v + intercept: slope (rad s/m)',
    'toe_off_pitch_intercept': 'foot pitch at toe-off = slope v + intercept: intercept (rad)',
    'swing_heel_height_ratio': 'peak heel height in swing over h',
    'swing_clearance': 'toe (metatarsus) clearance at mid-swing, its lowest in swing (m)',
    'thigh_length_ratio': 'thigh (hip to knee joint) over h',
    'shank_length_ratio': 'shank (knee to ankle joint) over h',
    'hip_width_ratio': 'distance between the hip joint centres over h',
    'hip_drop_ratio': 'hip joint centres below the CoM over h',
}
for _joint in ('hip_flexion', 'hip_abduction', 'knee_flexion', 'ankle_dorsiflexion'):
    for _end, _word in (('min', 'lowest'), ('max', 'highest')):
        SUBJECT_MEANINGS[f'{_joint}_{_end}'] = (f'{_word} {_joint.replace("_", " ")} the legs '
                                                f'may be asked for (rad)')


def _subject_specs():
    defaults = SubjectParameters()
    specs = [Spec('subject.name', defaults.name, 'subject name, for logs and diagnostics',
                  max_length=128)]
    for name, (low, high, _) in SUBJECT_RANGES.items():
        specs.append(Spec(f'subject.{name}', getattr(defaults, name), SUBJECT_MEANINGS[name],
                          True, low, high))
    return specs


SPECS = _subject_specs() + [
    Spec('autostart', True, 'configure and activate at start; false: wait for lifecycle '
         'transitions'),
    Spec('executor', 'single_threaded', 'executor of commands, services and housekeeping: '
         'single_threaded (default) or events (rclpy.experimental.EventsExecutor: a little less '
         'CPU, known hangs in this rclpy); docs/performance.md', choices=EXECUTORS),
    Spec('rate_hz', 500.0, 'setpoint rate (Hz)', True, 1.0, 1000.0),
    Spec('frame_id', 'odom', 'frame of every setpoint (REP 105 odom: x forward at start)'),
    Spec('initial_speed', 1.2, 'speed commanded at activation (m/s, 0 = stand); takes '
         'effect at the next activation', False, 0.0, 2.2),
    Spec('min_speed', 0.0, "lowest walking speed (m/s); 0.0: the subject's feasible minimum; "
         'a value below it is raised to it (said in a warning), one above the feasible maximum '
         'is refused', False, 0.0, 2.5),
    Spec('max_speed', 0.0, "highest walking speed (m/s); 0.0: the subject's feasible maximum; "
         'a value above it is lowered to it (said in a warning), one below the feasible minimum '
         'is refused', False, 0.0, 2.5),
    Spec('max_speed_change_per_step', 0.4, 'largest speed change from one step to the next '
         '(m/s)', False, 0.01, 2.0),
    Spec('command_timeout', 0.5, 'once a command has arrived, stop safely if none arrives for '
         'this long (s); 0 disables', False, 0.0, 60.0),
    Spec('max_command_rate', 200.0, 'commands per second accepted; more are dropped and '
         'counted (Hz)', False, 1.0, 10000.0),
    Spec('a_y_law', 'paper', 'mediolateral CoM amplitude law: paper or dimensional',
         choices=A_Y_LAWS),
    Spec('joints.enabled', True, 'plan hip, knee and ankle angles and publish joint_setpoints '
         'and joint_trajectory'),
    Spec('joints.names', list(DEFAULT_JOINT_NAMES), 'the 11 joint names in the messages, in the '
         'order left hip flexion, hip abduction, knee flexion, ankle dorsiflexion, then right, '
         "then pelvis tilt, list, rotation: as the exoskeleton's URDF names them",
         max_length=128),
    Spec('readings', 'human', 'human: follow people where the paper is silent; paper: the '
         "paper's model alone (mirror toe-off, half-cosine eq. 8, A_y as printed), to "
         'reproduce its results (config/subjects/paper.yaml)', choices=READINGS),
    Spec('com_height_law', 'auto', 'shape of the vertical CoM (eq. 8): smooth (C2), paper '
         '(half cosines), or auto: paper with readings paper, else smooth',
         choices=('auto',) + COM_HEIGHT_LAWS),
    Spec('acceleration_margin', 0.1, 'feasible where downward CoM acceleration stays below '
         '(1 - margin) g', True, 0.0, 0.9),
    Spec('cycle_rate_hz', 100.0, 'rate of gait_cycle (Hz)', True, 1.0, 1000.0),
    Spec('visualization_rate_hz', 5.0, 'rate of planned_path and gait_markers (Hz)', True,
         0.1, 50.0),
    Spec('status_period', 0.0, 'print a one-line status this often (s); 0 disables', False,
         0.0, 60.0),
    Spec('log.enabled', True, 'log the session to a rosbag2 MCAP bag'),
    Spec('log.directory', '', 'bag directory (must not exist); empty: '
         'saddle_planner_<YYYY_MM_DD-HH_MM_SS> in the working directory', max_length=4096),
    Spec('log.required', True, 'fail configure if the bag cannot be created; false: warn and '
         'run without logging'),
    Spec('log.max_bag_size', 0, 'split files at this many bytes; 0: no split', True, 0,
         2 ** 62),
    Spec('log.max_bag_duration', 0.0, 'split files after this many seconds; 0: no split', True,
         0.0, 1e6),
    Spec('log.flush_period', 0.25, 'flush and rewrite metadata.yaml this often (s): the most '
         'a crash can lose', True, 0.05, 0.5),
    Spec('realtime.priority', DEFAULT_PRIORITY, 'SCHED_FIFO priority of the tick thread '
         '(1-98; the planning thread runs one below); 0: the normal scheduler. Needs '
         'CAP_SYS_NICE or an rtprio limit; where the OS refuses, one line says so and the node '
         'runs with the normal scheduler', True, 0, 98),
    Spec('realtime.cpu', -1, 'pin the tick thread to this CPU; -1: any CPU (a CPU this '
         'process may not use fails configure)', True, -1, 1023),
    Spec('realtime.lock_memory', False, 'lock the process memory (mlockall) so that no page '
         'fault stalls a tick; refused with a warning where not permitted'),
    Spec('diagnostics.window', 5.0, 'diagnostics report the achieved rate and late ticks over '
         'this last window (s)', False, 1.0, 600.0),
    Spec('diagnostics.late_warn_percent', 1.0, 'diagnostics WARN when more than this % of '
         'ticks in the window were late (more than one period)', False, 0.0, 100.0),
]
SPEC_BY_NAME = {spec.name: spec for spec in SPECS}


def shown(value, limit=60):
    """Return repr(value), shortened for an error message if it is long."""
    text = repr(value)
    if len(text) <= limit:
        return text
    return f'{text[:limit]}... ({len(value) if isinstance(value, str) else len(text)} characters)'


def check_value(spec, value):
    """Return None if `value` fits `spec`, else what is wrong with it."""
    kind = type(spec.default)
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            return f'expected an integer, got {type(value).__name__} {shown(value)}'
        if not spec.low <= value <= spec.high:
            return f'{value!r} is out of range; allowed: {spec.low} to {spec.high}'
    elif kind is float:
        if isinstance(value, bool) or not isinstance(value, float):
            hint = f' (write {float(value)!r})' if isinstance(value, int) and not isinstance(
                value, bool) else ''
            return f'expected a float{hint}, got {type(value).__name__} {shown(value)}'
        if not math.isfinite(value):
            return f'expected a finite float, got {value!r}'
        if spec.low is not None and not spec.low <= value <= spec.high:
            return f'{value!r} is out of range; allowed: {spec.low} to {spec.high}'
    elif kind is list:
        return _check_names(spec, value)
    elif not isinstance(value, kind):
        return f'expected {kind.__name__}, got {type(value).__name__} {shown(value)}'
    elif kind is str and len(value) > spec.max_length:
        return f'{shown(value)} is too long; allowed: at most {spec.max_length} characters'
    if spec.choices is not None and value not in spec.choices:
        return f'{shown(value)} is not allowed; allowed: {", ".join(spec.choices)}'
    return None


def _check_names(spec, value):
    count = len(spec.default)
    if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
        return f'expected a list of {count} strings, got {shown(value)}'
    if len(value) != count:
        return f'{len(value)} names {shown(value)}; allowed: exactly {count}'
    for name in value:
        if not name or len(name) > spec.max_length or any(c.isspace() for c in name):
            return (f'name {shown(name)}; allowed: non-empty, no spaces, at most '
                    f'{spec.max_length} characters')
    if len(set(value)) != count:
        return f'names {shown(value)} repeat; allowed: {count} distinct names'
    return None


def ros_arguments(argv):
    """Return the arguments inside `--ros-args ... [--]` sections of `argv`, in order."""
    found, inside = [], False
    for arg in argv:
        if arg == '--ros-args':
            inside = True
        elif arg == '--':
            inside = False
        elif inside:
            found.append(arg)
    return found


def parameter_files(argv):
    """Return the `--params-file` paths among the ROS arguments of `argv`."""
    args = ros_arguments(argv)
    return [args[i + 1] for i, arg in enumerate(args[:-1]) if arg == '--params-file']


def node_fully_qualified_name(argv, name=NODE_NAME, namespace='/'):
    """
    Return the node's name after the remap rules of `argv`, as rcl applies them.

    `-r __ns:=/x`, `-r __node:=n` (or `__name`), and the same prefixed with this node's name
    (`-r saddle_planner:__ns:=/x`); the last rule of each kind wins.
    """
    args = ros_arguments(argv)
    new_name, new_namespace = name, namespace
    for i, arg in enumerate(args[:-1]):
        if arg not in ('-r', '--remap'):
            continue
        left, separator, value = args[i + 1].partition(':=')
        target, _, what = left.rpartition(':')
        if not separator or (target and target != name) or \
                what not in ('__ns', '__node', '__name'):
            continue
        if what == '__ns':
            new_namespace = value if value.startswith('/') else '/' + value
        else:
            new_name = value
    return new_namespace.rstrip('/') + '/' + new_name


#: The QoS policies a setpoint publisher lets a parameter override (rclpy's default policies),
#: and the values each accepts.
QOS_POLICIES = {'reliability': ('reliable', 'best_effort', 'system_default'),
                'history': ('keep_last', 'keep_all', 'system_default'),
                'depth': (1, 100000)}


def check_qos_override(name, value, node):
    """
    Return None if `qos_overrides.<topic>.publisher.<policy>` can be honoured, else why not.

    rclpy applies an override only to a topic that offers it (the setpoints and
    pelvis_setpoint; session.OVERRIDABLE), keyed by the
    topic's resolved name, and fails the node with a message that names no parameter for a bad
    value; an override nothing offers is ignored without a word.
    """
    namespace = node.rsplit('/', 1)[0]
    topics = [f'{namespace}/{topic.name}' for topic in OVERRIDABLE]
    allowed = ', '.join(f'qos_overrides.{t}.publisher.{p}' for t in topics[:1]
                        for p in QOS_POLICIES)
    rest, _, policy = name[len('qos_overrides.'):].rpartition('.')
    topic, _, entity = rest.rpartition('.')
    if topic not in topics or entity != 'publisher' or policy not in QOS_POLICIES:
        return (f'no such override on this node; allowed: {allowed} (and the same for '
                f'{", ".join(topics[1:])})')
    choices = QOS_POLICIES[policy]
    if policy == 'depth':
        if isinstance(value, bool) or not isinstance(value, int) or \
                not choices[0] <= value <= choices[1]:
            return f'{shown(value)}; allowed: an integer {choices[0]} to {choices[1]}'
    elif value not in choices:
        return f'{shown(value)}; allowed: {", ".join(choices)}'
    return None


def _command_line_parameters(argv):
    """Yield (text, name, value) of each `-p name:=value` meant for this node."""
    args = ros_arguments(argv)
    for i, arg in enumerate(args[:-1]):
        if arg not in ('-p', '--param'):
            continue
        name, separator, value = args[i + 1].partition(':=')
        target, _, name = name.rpartition(':')
        if separator and (not target or target == NODE_NAME):
            try:                # rcl reads the value as YAML
                value = yaml.safe_load(value)
            except yaml.YAMLError:
                pass
            yield args[i + 1], name, value


def check_parameter_files(argv):
    """
    Validate every `--params-file` and `-p` in `argv` before rclpy sees them.

    The files are resolved by the one resolver (saddle_planner.parameter_file), as rclpy
    applies them; every applying section must hold only known parameters with valid values, and
    a file with no section for this node is refused (rclpy would ignore it and walk the default
    subject). Raise ParameterFileError; return {parameter name: where its value comes from}.
    """
    node = node_fully_qualified_name(argv)
    overrides = []
    for text, name, value in _command_line_parameters(argv):    # a typo is as silent
        if name.startswith('qos_overrides.'):
            problem = check_qos_override(name, value, node)
            if problem:
                raise ParameterFileError(f'-p {shown(text)}: parameter {name}: {problem}')
        elif name not in SPEC_BY_NAME and name != 'use_sim_time':
            raise ParameterFileError(
                f'-p {shown(text)}: unknown parameter {name!r}; allowed: '
                f'{", ".join(s.name for s in SPECS)}')
        overrides.append((name, value))
    resolution = resolve(parameter_files(argv), node)
    for section in resolution.sections:
        for name, value in section.parameters:
            where = f'{section.path}: section {section.key}: parameter {name}'
            if name == 'use_sim_time':
                continue
            if name.startswith('qos_overrides.'):
                problem = check_qos_override(name, value, node)
                if problem:
                    raise ParameterFileError(f'{where}: {problem}')
                continue
            spec = SPEC_BY_NAME.get(name)
            if spec is None:
                raise ParameterFileError(
                    f'{section.path}: section {section.key}: unknown parameter {name!r} (value '
                    f'{shown(value)}); allowed: {", ".join(s.name for s in SPECS)}')
            problem = check_value(spec, value)
            if problem:
                raise ParameterFileError(f'{where}: {problem}')
    subject = subject_mapping(resolution)
    if subject:                 # a subject is given whole, so that none is half default
        try:
            SubjectParameters.from_mapping(subject)
        except SubjectError as error:
            raise ParameterFileError(f'{resolution.used("subject.")}: {error}') from None
    sources = {name: f'{path} (section {key})' for name, (path, key)
               in resolution.sources.items()}
    if subject:
        sources['subject.body_height'] = resolution.used('subject.')
    return sources


@dataclass(frozen=True)
class LogOptions:
    """The `log.*` parameters."""

    enabled: bool
    directory: str
    required: bool
    max_bag_size: int
    max_bag_duration: float
    flush_period: float


@dataclass(frozen=True)
class RealtimeOptions:
    """The `realtime.*` parameters: what the tick thread and process ask of the OS."""

    priority: int
    cpu: int
    lock_memory: bool


@dataclass(frozen=True)
class DiagnosticsOptions:
    """The `diagnostics.*` parameters."""

    window: float
    late_warn_percent: float


@dataclass(frozen=True)
class Settings:
    """Everything the node needs, validated, from its parameter values."""

    subject: SubjectParameters
    planner: PlannerOptions
    rate_hz: float
    frame_id: str
    initial_speed: float
    command_timeout: float
    max_command_rate: float
    cycle_rate_hz: float
    visualization_rate_hz: float
    status_period: float
    executor: str
    log: LogOptions
    realtime: RealtimeOptions
    joint_names: tuple
    diagnostics: DiagnosticsOptions


def settings_from(values):
    """
    Build Settings from a {name: value} mapping; raise ValueError naming the parameter.

    A parameter missing from the mapping (a bag recorded before it existed) takes its default.
    """
    values = {**{spec.name: spec.default for spec in SPECS if not spec.name.startswith(
        'subject.')}, **values}
    for name, value in values.items():
        spec = SPEC_BY_NAME.get(name)
        problem = spec and check_value(spec, value)
        if problem:
            raise ValueError(f'parameter {name}: {problem}')
    subject = SubjectParameters.from_mapping(
        {name[len('subject.'):]: value for name, value in values.items()
         if name.startswith('subject.')})
    if not values['frame_id']:
        raise ValueError("parameter frame_id: '' is empty; allowed: a frame name like odom")
    planner = PlannerOptions(
        gait=GaitOptions(readings=values['readings'], a_y_law=values['a_y_law'],
                         acceleration_margin=values['acceleration_margin'],
                         com_height_law=(None if values['com_height_law'] == 'auto'
                                         else values['com_height_law'])),
        min_speed=values['min_speed'] or None, max_speed=values['max_speed'] or None,
        max_speed_change_per_step=values['max_speed_change_per_step'],
        sample_rate=1000.0, handover_margin=HANDOVER_MARGIN, joints=values['joints.enabled'])

    def section(kind, prefix):
        return kind(**{name[len(prefix):]: value for name, value in values.items()
                       if name.startswith(prefix)})
    return Settings(
        subject=subject, planner=planner, rate_hz=values['rate_hz'],
        frame_id=values['frame_id'], initial_speed=values['initial_speed'],
        command_timeout=values['command_timeout'], max_command_rate=values['max_command_rate'],
        cycle_rate_hz=values['cycle_rate_hz'],
        visualization_rate_hz=values['visualization_rate_hz'],
        status_period=values['status_period'], executor=values['executor'],
        log=section(LogOptions, 'log.'), realtime=section(RealtimeOptions, 'realtime.'),
        diagnostics=section(DiagnosticsOptions, 'diagnostics.'),
        joint_names=tuple(values['joints.names']))


def parameter_table():
    """Return the README's parameter table (markdown) from SPECS: one source for both."""
    kinds = {bool: 'bool', float: 'double', int: 'integer', str: 'string', list: 'string array'}
    rows = ['| parameter | type | default | range / values | at run time | meaning |',
            '|---|---|---|---|---|---|']
    for spec in SPECS:
        default = spec.default
        if isinstance(default, bool):
            shown_default = 'true' if default else 'false'
        elif isinstance(default, str):
            shown_default = f'`{default}`' if default else "`''`"
        elif isinstance(default, list):
            shown_default = ', '.join(f'`{name}`' for name in default)
        else:
            shown_default = repr(default)
        if spec.choices:
            allowed = ', '.join(spec.choices)
        elif spec.low is not None:
            allowed = f'{spec.low:g} to {spec.high:g}'
        elif isinstance(default, list):
            allowed = f'{len(default)} distinct names'
        else:
            allowed = ''
        rows.append(f'| `{spec.name}` | {kinds[type(default)]} | {shown_default} | {allowed} | '
                    f'{"read-only" if spec.read_only else "yes"} | {spec.description} |')
    return '\n'.join(rows) + '\n'
