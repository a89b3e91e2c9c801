"""
ROS 2 parameter files resolved exactly as rclpy applies them to a node: the one resolver.

The node checks its `--params-file`s with it before rclpy sees them and the offline tools
(`gait table --subject FILE` and the rest) read a subject with it, so that a file with several
sections gives the node and the tools the same subject. rclpy's rules, measured on this
machine's rclpy and tested against it (test/integration/test_parameter_file_rclpy.py):

- A section key is a node name or a pattern, absolute (a leading `/` is implied); `*` stands
  for one name token, `**` for any number (none too).
- Sections of the same key as written, in one file or several, merge into one entry (a later
  value replaces an earlier one), and entries apply in the order their key first appeared: the
  last applying entry to set a parameter wins, so a later `/**:` overrides an earlier node
  section. `saddle_planner` and `/saddle_planner` are two entries (both apply).
- Within a section, nested (`subject: body_height:`) and dotted (`subject.body_height:`) names
  are the same parameter; the later one wins. `-p name:=value` wins over every file.

ROS-free: PyYAML only.
"""

from dataclasses import dataclass, field
import os
import re

import yaml

from .model.errors import InputError
from .model.subject import SubjectError, SubjectParameters

#: The node these files are for, by default (session.NODE_NAME, absolute).
DEFAULT_NODE = '/saddle_planner'
#: Largest parameter file read (bytes): parsing is pure Python, about 1 MB/s.
MAX_FILE_BYTES = 4 * 1024 * 1024
#: Deepest nesting of mappings and lists accepted (a parameter name has a few levels).
MAX_DEPTH = 32


class ParameterFileError(InputError):
    """A parameter file cannot be used; the message names the file and why."""


def _check_events(path, text):
    """Refuse, in one line, anchors and aliases (rcl cannot parse them) and deep nesting."""
    depth = 0
    for event in yaml.parse(text, Loader=yaml.SafeLoader):
        line = event.start_mark.line + 1
        if isinstance(event, yaml.AliasEvent) or getattr(event, 'anchor', None):
            raise ParameterFileError(
                f'{path}:{line}: YAML anchors and aliases (&name, *name) are not supported by '
                f'ROS parameter files; write the values out')
        if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            depth += 1
            if depth > MAX_DEPTH:
                raise ParameterFileError(
                    f'{path}:{line}: nested more than {MAX_DEPTH} levels deep; allowed: at most '
                    f'{MAX_DEPTH} (a parameter file has a few)')
        elif isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            depth -= 1


def _read_text(path):
    try:
        with open(path, 'rb') as stream:
            raw = stream.read(MAX_FILE_BYTES + 1)
    except OSError as error:
        raise ParameterFileError(f'{path}: cannot read the parameter file: '
                                 f'{error.strerror}') from None
    if len(raw) > MAX_FILE_BYTES:
        raise ParameterFileError(f'{path}: larger than {MAX_FILE_BYTES} bytes; allowed: a '
                                 f'parameter file of at most {MAX_FILE_BYTES // 1024 ** 2} MiB')
    try:
        return raw.decode('utf-8')
    except UnicodeDecodeError as error:
        raise ParameterFileError(f'{path}: not UTF-8 text (byte {raw[error.start]:#04x} at '
                                 f'offset {error.start}); save the file as UTF-8') from None


def _yaml_error(path, error):
    mark = getattr(error, 'problem_mark', None)
    where = f':{mark.line + 1}' if mark is not None else ''
    problem = getattr(error, 'problem', None) or str(error).splitlines()[0]
    return ParameterFileError(f'{path}{where}: not valid YAML: {problem}')


def _compose(path):
    """Return (loader, root node) of a parameter file; every refusal is one line."""
    text = _read_text(path)
    try:
        _check_events(path, text)
        loader = yaml.SafeLoader(text)
        root = loader.get_single_node()
    except yaml.YAMLError as error:
        raise _yaml_error(path, error) from None
    if not isinstance(root, yaml.MappingNode):
        raise ParameterFileError(f'{path}: expected a mapping with `saddle_planner:` (or '
                                 f'another node name) at the top')
    return loader, root


def read_parameter_document(path) -> dict:
    """Read a ROS 2 parameter YAML as a mapping (duplicate keys: the last, as PyYAML does)."""
    loader, root = _compose(path)
    try:
        return loader.construct_document(root)
    except yaml.YAMLError as error:
        raise _yaml_error(path, error) from None
    finally:
        loader.dispose()


@dataclass
class Section:
    """One top-level section of a file: its key and its parameters in file order."""

    path: str
    key: str
    #: [(dotted name, value)], duplicates kept in order; None: no `ros__parameters:` mapping.
    parameters: list


def _flatten(loader, node, prefix, out):
    for key_node, value_node in node.value:
        name = f'{prefix}{loader.construct_object(key_node, deep=True)}'
        if isinstance(value_node, yaml.MappingNode):
            _flatten(loader, value_node, name + '.', out)
        else:
            out.append((name, loader.construct_object(value_node, deep=True)))


def read_sections(path):
    """Return the file's sections in order, each flattened to dotted names (see Section)."""
    loader, root = _compose(path)
    sections = []
    try:
        for key_node, value_node in root.value:
            key = str(loader.construct_object(key_node, deep=True))
            parameters = None
            if isinstance(value_node, yaml.MappingNode):
                for inner_key, inner in value_node.value:
                    if loader.construct_object(inner_key) == 'ros__parameters' and \
                            isinstance(inner, yaml.MappingNode):
                        parameters = [] if parameters is None else parameters
                        _flatten(loader, inner, '', parameters)
            sections.append(Section(path, key, parameters))
    except yaml.YAMLError as error:
        raise _yaml_error(path, error) from None
    finally:
        loader.dispose()
    return sections


def absolute_key(key):
    """Return a section key as rcl stores it: with its leading `/`."""
    key = str(key)
    return key if key.startswith('/') else '/' + key


def section_applies(key, fully_qualified_name):
    """
    Whether a parameter file's top key applies to the node, by rclpy's rule (measured).

    `*` stands for one name token, `**` for any number of them (none too), so `/**` applies to
    every node.
    """
    pattern = ''
    for token in absolute_key(key).split('/')[1:]:
        if token == '**':
            pattern += '(/[^/]+)*'
        elif token == '*':
            pattern += '/[^/]+'
        else:
            pattern += '/' + re.escape(token)
    return re.fullmatch(pattern, fully_qualified_name) is not None


@dataclass
class Resolution:
    """What a node gets from its parameter files, and where each value came from."""

    node: str
    #: {parameter name: value} as the node will see it.
    values: dict = field(default_factory=dict)
    #: {parameter name: (path, section key)} of the value that wins.
    sources: dict = field(default_factory=dict)
    #: Every applying Section, in the order rclpy applies them.
    sections: list = field(default_factory=list)

    def used(self, prefix=''):
        """Return 'file (section, section)' texts of the sections that set names under prefix."""
        by_file = {}
        for name, (path, key) in self.sources.items():
            if name.startswith(prefix):
                keys = by_file.setdefault(path, [])
                if key not in keys:
                    keys.append(key)
        return '; '.join(f'{path} (section{"s" if len(keys) > 1 else ""} {", ".join(keys)})'
                         for path, keys in by_file.items())


def resolve(paths, node=DEFAULT_NODE, overrides=()):
    """
    Resolve parameter files for the node `node` (fully qualified) as rclpy does.

    `overrides`: (name, value) from `-p name:=value`, applied last. Raises ParameterFileError
    for a file that cannot be read or has no section for the node (rclpy would ignore it).
    """
    entries = {}        # key as written -> [(name, value, Section)], in first-appearance order
    resolution = Resolution(node)
    for path in paths:
        if not os.path.isfile(path):
            raise ParameterFileError(f'{path}: no such file; cannot read the parameter file')
        sections = read_sections(path)
        applying = [s for s in sections if section_applies(s.key, node)]
        if not applying:
            keys = ', '.join(repr(s.key)[:40] for s in sections)
            raise ParameterFileError(
                f'{path}: no section applies to node {node} (the file has {keys}); key it '
                f'`{node}:` or `/**:`')
        for section in applying:
            if section.parameters is None:
                raise ParameterFileError(f'{path}: section {section.key!r} has no '
                                         f'`ros__parameters:` mapping')
            resolution.sections.append(section)
            entries.setdefault(section.key, []).extend(
                (name, value, section) for name, value in section.parameters)
    rank = {key: i for i, key in enumerate(entries)}
    resolution.sections.sort(key=lambda s: rank[s.key])     # a stable sort
    for items in entries.values():
        for name, value, section in items:
            resolution.values[name] = value
            resolution.sources[name] = (section.path, section.key)
    for name, value in overrides:
        resolution.values[name] = value
        resolution.sources[name] = ('-p', name)
    return resolution


def subject_mapping(resolution):
    """Return the `subject.*` values of a resolution as {field: value}."""
    return {name[len('subject.'):]: value for name, value in resolution.values.items()
            if name.startswith('subject.')}


def load_subject(path, node=DEFAULT_NODE):
    """
    Return (SubjectParameters, where) from a parameter file, exactly as the node would read it.

    `where` names the file and the sections the subject came from.
    """
    resolution = resolve([path], node)
    subject = subject_mapping(resolution)
    if not subject:
        raise ParameterFileError(
            f'{path}: no `subject` parameters in the sections that apply to {node} '
            f'({", ".join(s.key for s in resolution.sections)})')
    return SubjectParameters.from_mapping(subject), resolution.used('subject.')


def load_subject_file(path):
    """Return the subject of a node parameter file, as the node resolves it; SubjectError."""
    try:
        return load_subject(path)[0]
    except ParameterFileError as error:
        raise SubjectError(str(error)) from None
