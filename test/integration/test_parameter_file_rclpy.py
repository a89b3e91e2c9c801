"""
One resolver for parameter files (issue 19, finding 1): the node and the offline tools agree.

The resolver is checked against real rclpy on files with several sections, several files,
dotted and nested names, repeated keys and `-p`; then `gait table`/`compare` and the running
node are shown to take the same subject from a file where two sections set it.
"""

from conftest import DEFAULT_SUBJECT, gait, section
import pytest
import rclpy
from rclpy.node import Node
from ros_harness import output_once_publishing
from saddle_planner.node.parameters import check_parameter_files
from saddle_planner.parameter_file import (load_subject, MAX_DEPTH, ParameterFileError,
                                           read_parameter_document, resolve)


SCENARIOS = {
    'node then /**': [section('saddle_planner', ['a.b: 1', 'a.c: 1'])
                      + section('/**', ['a.b: 2'])],
    '/** then node': [section('/**', ['a.b: 2']) + section('saddle_planner', ['a.b: 1'])],
    'first appearance orders entries across files': [
        section('/**', ['a.b: 1']) + section('saddle_planner', ['a.b: 2']),
        section('/**', ['a.b: 3', 'a.c: 3'])],
    'later file, other entry': [section('saddle_planner', ['a.b: 2']),
                                section('/**', ['a.b: 3'])],
    'relative and absolute key are two entries': [
        section('/saddle_planner', ['a.b: 1']) + section('/**', ['a.b: 5'])
        + section('saddle_planner', ['a.b: 2', 'a.c: 7'])],
    'dotted then nested': [section('saddle_planner', ['a.b: 1', 'a:', '  b: 2'])],
    'nested then dotted': [section('saddle_planner', ['a:', '  b: 2', 'a.b: 1'])],
    'a repeated section key merges': [section('saddle_planner', ['a.b: 1', 'a.c: 9'])
                                      + section('saddle_planner', ['a.b: 4'])],
    'a repeated name': [section('saddle_planner', ['a:', '  b: 2', '  b: 5'])],
    'wildcards': [section('/*', ['a.b: 1']) + section('/**/saddle_planner', ['a.c: 2'])
                  + section('/**', ['a.b: 3']) + section('/other', ['a.b: 9'])],
}


def rclpy_overrides(paths, extra=()):
    """Return {name: value} rclpy gives node `saddle_planner` from these files."""
    argv = ['probe', '--ros-args']
    for path in paths:
        argv += ['--params-file', str(path)]
    context = rclpy.Context()
    rclpy.init(args=argv + list(extra), context=context)
    try:
        node = Node('saddle_planner', context=context, enable_rosout=False,
                    start_parameter_services=False)
        values = {name: p.value for name, p in node._parameter_overrides.items()}
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
    return values


@pytest.mark.ros
@pytest.mark.parametrize('name', SCENARIOS)
def test_the_resolver_gives_what_rclpy_gives(tmp_path, name):
    paths = []
    for i, text in enumerate(SCENARIOS[name]):
        paths.append(tmp_path / f'f{i}.yaml')
        paths[-1].write_text(text)
    assert resolve([str(p) for p in paths]).values == rclpy_overrides(paths)


@pytest.mark.ros
def test_command_line_parameters_win_over_every_file(tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_text(section('saddle_planner', ['a.b: 1']) + section('/**', ['a.b: 2']))
    resolution = resolve([str(path)], overrides=[('a.b', 7)])
    assert resolution.values == rclpy_overrides([path], ['-p', 'a.b:=7']) == {'a.b': 7}


def two_subjects(tmp_path, late_height=1.95):
    """Write a file whose node section sets the default subject and a later `/**` its height."""
    text = DEFAULT_SUBJECT.read_text().replace('saddle_planner:', '/**/saddle_planner:', 1)
    text += section('/**', [f'subject.body_height: {late_height}'])
    path = tmp_path / 'two.yaml'
    path.write_text(text)
    return path


def test_one_file_gives_the_tools_and_the_node_check_one_subject(tmp_path):
    path = two_subjects(tmp_path)
    subject, where = load_subject(str(path))
    assert subject.body_height == 1.95
    assert where == f'{path} (sections /**/saddle_planner, /**)'
    sources = check_parameter_files(['p', '--ros-args', '--params-file', str(path)])
    assert sources['subject.body_height'] == where
    for command in (['table'], ['compare', '--speeds', '1.0']):
        result = gait(*command, '--subject', path)
        assert result.returncode == 0, result.stderr
        assert 'h = 1.95 m' in result.stdout, result.stdout
        assert f"subject 'typical_adult' (h = 1.95 m) from {where}" in result.stderr


@pytest.mark.ros
def test_the_running_node_walks_the_subject_the_tools_show(tmp_path, probe):
    path = two_subjects(tmp_path)
    output = output_once_publishing(tmp_path, probe, '--params-file', str(path),
                                    '-p', 'log.enabled:=false')
    assert f'(h = 1.95 m) from {path} (sections /**/saddle_planner, /**)' in output, output


@pytest.mark.parametrize('text, message', [
    ('a:\n' + ''.join('  ' * i + f'  k{i}:\n' for i in range(1, 1000)) + '  ' * 1000 + '  v\n',
     f'nested more than {MAX_DEPTH} levels deep'),
    ('[' * 100_000 + ']' * 100_000 + '\n', f'nested more than {MAX_DEPTH} levels deep'),
])
def test_deep_nesting_is_refused_quickly_with_the_bound(tmp_path, text, message):
    path = tmp_path / 'deep.yaml'
    path.write_text(text)
    with pytest.raises(ParameterFileError, match=message):
        read_parameter_document(str(path))
    result = gait('table', '--subject', path)
    assert result.returncode == 2 and message in result.stderr and \
        result.stderr.count('\n') == 1, result.stderr
