"""
The node's parameters, ROS-free: one table of Specs, the check of a value, and Settings.

Made from the model's own definitions: the `subject.*` parameters from model.subject.SUBJECT_KEYS,
the gait options' defaults and choices from model.gait. The node declares its parameters and
their ROS descriptors from SPECS (node/descriptors.py), checks its parameter files against
them before rclpy sees them (node/parameters.py), and builds Settings with settings_from, as the
offline tools do from a session's recorded parameters (analysis/replan.py, animation.py); the
README's parameter table is parameter_table() (test/unit/package/test_docs.py). Parameter files
are read by parameter_file.py.

`python -m saddle_planner.settings README.md` rewrites the README's table from SPECS.
"""

from dataclasses import dataclass
import sys

from .model import GaitOptions, PlannerOptions, SubjectParameters
from .model.gait import A_Y_LAWS, ACCELERATION_MARGINS, COM_HEIGHT_LAWS, READINGS
from .model.legs import DEFAULT_JOINT_NAMES
from .model.planner import CONTINUOUS, HANDOVER_MARGIN, MODES
from .model.subject import float_problem, out_of_range, shown, SUBJECT_KEYS, SubjectKey

EXECUTORS = ('single_threaded', 'events')
#: realtime.priority's default: SCHED_FIFO 50 for the tick thread, as ros2_control's
#: controller_manager asks (node/realtime.py).
DEFAULT_PRIORITY = 50
#: com_height_law's value for GaitOptions.com_height_law None: the readings choose.
AUTO = 'auto'


@dataclass(frozen=True)
class Spec:
    """One parameter: name, default, meaning, whether it may change while running, range."""

    name: str
    default: object
    description: str
    read_only: bool = True
    #: The allowed range, closed at both ends (model.subject.out_of_range), as the descriptor's.
    low: float = None
    high: float = None
    choices: tuple = None
    #: Longest string accepted (characters): a huge value would stall logging and diagnostics.
    max_length: int = 256
    #: The subject key a `subject.*` parameter is (its reader checks the value); else None.
    key: SubjectKey = None


def subject_spec(key):
    """Return the node parameter `subject.<name>` of a subject key."""
    return Spec(f'subject.{key.name}', key.default, key.description, True, key.low, key.high,
                max_length=key.max_length, key=key)


SPECS = [subject_spec(key) for key in SUBJECT_KEYS] + [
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
    Spec('symmetry', 0.0, "per-side gait: 0.0 the subject's own (its subject.*_asymmetry "
         'keys), 1.0 its symmetric mean, between a blend ((1 - symmetry) times each left-minus-'
         'right difference); takes effect at the next step planned', False, 0.0, 1.0),
    Spec('command_timeout', 0.5, 'once a command has arrived, stop safely if none arrives for '
         'this long (s); 0 disables', False, 0.0, 60.0),
    Spec('max_command_rate', 200.0, 'commands per second accepted; more are dropped and '
         'counted (Hz)', False, 1.0, 10000.0),
    Spec('mode', CONTINUOUS, 'continuous: speed commands walk; on_demand: each ~/step call or '
         'step_request takes one step and the gait rests in double support, speed commands are '
         'refused (README "Steps on demand"); changes at run time only while standing with '
         'the feet together (refused walking)', False, choices=MODES),
    Spec('on_demand.speed', PlannerOptions.on_demand_speed, 'mode on_demand: the speed whose '
         "step a trigger takes (its length, the subject's step there, and its timing, two "
         "steps of that gait; m/s); must lie in the subject's feasible range; the next "
         'trigger takes a change', False, 0.1, 2.2),
    Spec('on_demand.queue', PlannerOptions.on_demand_queue, 'mode on_demand: keep one trigger '
         'that comes while a step is under way, for when it ends; false: refuse it', False),
    Spec('a_y_law', GaitOptions.a_y_law, 'mediolateral CoM amplitude law: paper or '
         'dimensional', choices=A_Y_LAWS),
    Spec('joints.enabled', True, 'plan hip, knee and ankle angles and publish joint_setpoints '
         'and joint_trajectory'),
    Spec('joints.names', list(DEFAULT_JOINT_NAMES), 'the 11 joint names in the messages, in the '
         'order left hip flexion, hip abduction, knee flexion, ankle dorsiflexion, then right, '
         "then pelvis tilt, list, rotation: as the exoskeleton's URDF names them",
         max_length=128),
    Spec('readings', GaitOptions.readings, 'human: follow people where the paper is silent; '
         "paper: the paper's model alone (mirror toe-off, half-cosine eq. 8, A_y as printed), "
         'to reproduce its results (config/subjects/paper.yaml)', choices=READINGS),
    Spec('com_height_law', GaitOptions.com_height_law or AUTO, 'shape of the vertical CoM '
         '(eq. 8): smooth (C2), paper (half cosines), or auto: paper with readings paper, else '
         'smooth', choices=(AUTO,) + COM_HEIGHT_LAWS),
    Spec('acceleration_margin', GaitOptions.acceleration_margin, 'feasible where downward CoM '
         'acceleration stays below (1 - margin) g', True, *ACCELERATION_MARGINS),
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


def check_value(spec, value):
    """Return None if `value` fits `spec`, else what is wrong with it."""
    if spec.key is not None:
        return spec.key.problem(value)
    kind = type(spec.default)
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            return f'expected an integer, got {type(value).__name__} {shown(value)}'
        return out_of_range(value, spec.low, spec.high)
    if kind is float:
        return float_problem(value, spec.low, spec.high)
    if kind is list:
        return _check_names(spec, value)
    if not isinstance(value, kind):
        return f'expected {kind.__name__}, got {type(value).__name__} {shown(value)}'
    if kind is str and len(value) > spec.max_length:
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
                         com_height_law=(None if values['com_height_law'] == AUTO
                                         else values['com_height_law'])),
        min_speed=values['min_speed'] or None, max_speed=values['max_speed'] or None,
        max_speed_change_per_step=values['max_speed_change_per_step'],
        symmetry=values['symmetry'], sample_rate=1000.0, handover_margin=HANDOVER_MARGIN,
        joints=values['joints.enabled'], mode=values['mode'],
        on_demand_speed=values['on_demand.speed'], on_demand_queue=values['on_demand.queue'])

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


def replace_parameter_table(readme):
    """Return the README text `readme` with its parameter table made anew by parameter_table()."""
    table = parameter_table()
    start = readme.index(table.split('\n', 1)[0] + '\n')
    lines = readme[start:].splitlines(keepends=True)
    end = next((i for i, line in enumerate(lines) if not line.startswith('|')), len(lines))
    return readme[:start] + table + ''.join(lines[end:])


if __name__ == '__main__':
    for path in sys.argv[1:]:
        with open(path, encoding='utf-8') as stream:
            text = stream.read()
        with open(path, 'w', encoding='utf-8') as stream:
            stream.write(replace_parameter_table(text))
