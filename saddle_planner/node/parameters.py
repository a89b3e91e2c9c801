"""
The node's command line checked before rclpy sees it: its parameter files, `-p` and QoS overrides.

The files are resolved by the one resolver (saddle_planner.parameter_file) and every value is
checked against the one table of parameters (saddle_planner.settings), so that a typo in a
subject file stops the node, naming the key, instead of being ignored. ROS-free: what rclpy
would do with the arguments is worked out from them (remaps, node name, sections).
"""

import yaml

from ..model import SubjectError, SubjectParameters
from ..parameter_file import ParameterFileError, resolve, subject_mapping
from ..session import NODE_NAME, OVERRIDABLE
from ..settings import check_value, shown, SPEC_BY_NAME, SPECS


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
