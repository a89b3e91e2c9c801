"""
The node's parameters: one table of specs, their ROS descriptors, and validation.

The table is the single source for declaration, the README's interface table and the check of a
parameter file before the node starts (so that a typo in a subject file stops the node, naming
the key, instead of being ignored).
"""

from dataclasses import dataclass
import math
import os

from ..model import GaitOptions, PlannerOptions, SubjectError, SubjectParameters
from ..model.gait import A_Y_LAWS
from ..model.subject import load_parameter_file, RANGES as SUBJECT_RANGES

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


SUBJECT_MEANINGS = {
    'body_height': 'h: body height (m)',
    'foot_cor_distance': 'd: foot CoR to the heel and to the metatarsus (m)',
    'pendulum_length_ratio': 'L_P0 / h: maximum pendulum (CoR to CoM) length over h',
    'ankle_heel_distance_ratio': 'd_xAH / h: ankle ahead of the heel, over h',
    'ankle_height_ratio': 'd_zA / h: ankle above the sole, over h',
    'step_width_slope': 'd_SW = slope v + intercept: slope (s)',
    'step_width_intercept': 'd_SW = slope v + intercept: intercept (m)',
    'step_length_slope': 'd_SL = slope v + intercept: slope (s)',
    'step_length_intercept': 'd_SL = slope v + intercept: intercept (m)',
    'heel_strike_angle_slope': 'theta_MaxHS = slope v + intercept: slope (rad s/m)',
    'heel_strike_angle_intercept': 'theta_MaxHS = slope v + intercept: intercept (rad)',
    'swing_clearance': 'peak height of the swinging foot CoR (m)',
}


def _subject_specs():
    defaults = SubjectParameters()
    specs = [Spec('subject.name', defaults.name, 'subject name, for logs and diagnostics')]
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
    Spec('min_speed', 0.6, 'lowest walking speed (m/s); raised to the feasible range',
         False, 0.0, 2.2),
    Spec('max_speed', 2.2, 'highest walking speed (m/s); lowered to the feasible range',
         False, 0.0, 2.2),
    Spec('max_speed_change_per_step', 0.4, 'largest speed change from one step to the next '
         '(m/s)', False, 0.01, 2.0),
    Spec('command_timeout', 0.5, 'once a command has arrived, stop safely if none arrives for '
         'this long (s); 0 disables', False, 0.0, 60.0),
    Spec('max_command_rate', 200.0, 'commands per second accepted; more are dropped and '
         'counted (Hz)', False, 1.0, 10000.0),
    Spec('a_y_law', 'paper', 'mediolateral CoM amplitude law: paper or dimensional',
         choices=A_Y_LAWS),
    Spec('acceleration_margin', 0.1, 'feasible where downward CoM acceleration stays below '
         '(1 - margin) g', True, 0.0, 0.9),
    Spec('cycle_rate_hz', 100.0, 'rate of gait_cycle (Hz)', True, 1.0, 1000.0),
    Spec('visualization_rate_hz', 5.0, 'rate of planned_path and gait_markers (Hz)', True,
         0.1, 50.0),
    Spec('status_period', 0.0, 'print a one-line status this often (s); 0 disables', False,
         0.0, 60.0),
    Spec('log.enabled', True, 'log the session to a rosbag2 MCAP bag'),
    Spec('log.directory', '', 'bag directory (must not exist); empty: '
         'saddle_planner_<YYYY_MM_DD-HH_MM_SS> in the working directory'),
    Spec('log.required', True, 'fail configure if the bag cannot be created; false: warn and '
         'run without logging'),
    Spec('log.max_bag_size', 0, 'split files at this many bytes; 0: no split', True, 0,
         2 ** 62),
    Spec('log.max_bag_duration', 0.0, 'split files after this many seconds; 0: no split', True,
         0.0, 1e6),
    Spec('log.flush_period', 0.25, 'flush and rewrite metadata.yaml this often (s): the most '
         'a crash can lose', True, 0.05, 0.5),
]
SPEC_BY_NAME = {spec.name: spec for spec in SPECS}


class ParameterFileError(ValueError):
    """A parameter file given to the node cannot be used."""


def flatten(mapping, prefix=''):
    """Flatten nested YAML mappings to dotted ROS parameter names."""
    flat = {}
    for key, value in mapping.items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            flat.update(flatten(value, name + '.'))
        else:
            flat[name] = value
    return flat


def check_value(spec, value):
    """Return None if `value` fits `spec`, else what is wrong with it."""
    kind = type(spec.default)
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            return f'expected an integer, got {type(value).__name__} {value!r}'
        if not spec.low <= value <= spec.high:
            return f'{value!r} is out of range; allowed: {spec.low} to {spec.high}'
    elif kind is float:
        if isinstance(value, bool) or not isinstance(value, float):
            hint = f' (write {float(value)!r})' if isinstance(value, int) and not isinstance(
                value, bool) else ''
            return f'expected a float{hint}, got {type(value).__name__} {value!r}'
        if not math.isfinite(value):
            return f'expected a finite float, got {value!r}'
        if spec.low is not None and not spec.low <= value <= spec.high:
            return f'{value!r} is out of range; allowed: {spec.low} to {spec.high}'
    elif not isinstance(value, kind):
        return f'expected {kind.__name__}, got {type(value).__name__} {value!r}'
    if spec.choices is not None and value not in spec.choices:
        return f'{value!r} is not allowed; allowed: {", ".join(spec.choices)}'
    return None


def parameter_files(argv):
    """Return the `--params-file` paths among the ROS arguments of `argv`."""
    files, in_ros = [], False
    for i, arg in enumerate(argv):
        if arg == '--ros-args':
            in_ros = True
        elif arg == '--':
            in_ros = False
        elif in_ros and arg == '--params-file' and i + 1 < len(argv):
            files.append(argv[i + 1])
    return files


def check_parameter_files(argv):
    """Validate every `--params-file` in `argv` before rclpy sees it; raise ParameterFileError."""
    for path in parameter_files(argv):
        if not os.path.isfile(path):
            raise ParameterFileError(f'--params-file {path}: no such file')
        try:
            parameters = load_parameter_file(path)
        except SubjectError as error:
            raise ParameterFileError(str(error)) from None
        flat = flatten(parameters)
        for name, value in flat.items():
            if name == 'use_sim_time' or name.startswith('qos_overrides.'):
                continue
            spec = SPEC_BY_NAME.get(name)
            if spec is None:
                raise ParameterFileError(
                    f'{path}: unknown parameter {name!r} (value {value!r}); allowed: '
                    f'{", ".join(s.name for s in SPECS)}')
        if 'subject' in parameters:
            try:
                SubjectParameters.from_mapping(parameters['subject'])
            except SubjectError as error:
                raise ParameterFileError(f'{path}: {error}') from None
        for name, value in flat.items():
            spec = SPEC_BY_NAME.get(name)
            if spec is not None and not name.startswith('subject.'):
                problem = check_value(spec, value)
                if problem:
                    raise ParameterFileError(f'{path}: parameter {name}: {problem}')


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
    log: dict


def settings_from(values):
    """Build Settings from a {name: value} mapping; raise ValueError naming the parameter."""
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
        gait=GaitOptions(a_y_law=values['a_y_law'],
                         acceleration_margin=values['acceleration_margin']),
        min_speed=values['min_speed'] or None, max_speed=values['max_speed'] or None,
        max_speed_change_per_step=values['max_speed_change_per_step'],
        sample_rate=1000.0)
    return Settings(subject, planner, values['rate_hz'], values['frame_id'],
                    values['initial_speed'], values['command_timeout'],
                    values['max_command_rate'], values['cycle_rate_hz'],
                    values['visualization_rate_hz'], values['status_period'],
                    values['executor'],
                    {name[4:]: value for name, value in values.items()
                     if name.startswith('log.')})
