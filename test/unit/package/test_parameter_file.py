"""
One resolver for parameter files (issue 19, finding 1), in process.

Dotted subject keys, files with no section for the node, and the bounds on a file's size and on
QoS overrides, as the tools and the node's check read them. Against real rclpy, and the tools
and the running node on the same file: integration/test_parameter_file_rclpy.py.
"""

from conftest import DEFAULT_SUBJECT, section
import pytest
from saddle_planner.node.parameters import check_parameter_files
from saddle_planner.parameter_file import load_subject, MAX_FILE_BYTES, ParameterFileError, resolve


def test_dotted_subject_keys_are_read_by_the_tools_as_by_the_node(tmp_path):
    lines = [line.strip() for line in DEFAULT_SUBJECT.read_text().splitlines()
             if line.startswith('      ')]
    path = tmp_path / 'dotted.yaml'
    path.write_text(section('saddle_planner', [f'subject.{line}' for line in lines]))
    subject, _ = load_subject(str(path))
    assert subject.body_height == 1.71
    check_parameter_files(['p', '--ros-args', '--params-file', str(path)])


def test_a_file_with_no_section_for_the_node_is_refused_by_the_tools_too(tmp_path):
    path = tmp_path / 'other.yaml'
    path.write_text(DEFAULT_SUBJECT.read_text().replace('saddle_planner:', 'other_node:', 1))
    with pytest.raises(ValueError, match='no section applies to node /saddle_planner'):
        load_subject(str(path))


def test_a_huge_parameter_file_is_refused_with_the_bound(tmp_path):
    path = tmp_path / 'huge.yaml'
    path.write_text('saddle_planner:\n  ros__parameters:\n    x: "' + 'x' * MAX_FILE_BYTES
                    + '"\n')
    with pytest.raises(ParameterFileError, match=f'larger than {MAX_FILE_BYTES} bytes'):
        resolve([str(path)])


@pytest.mark.parametrize('override, message', [
    ('qos_overrides./com_setpoint.publisher.reliability:=fast',
     "parameter qos_overrides./com_setpoint.publisher.reliability: 'fast'; allowed: reliable, "
     'best_effort, system_default'),
    ('qos_overrides./com_setpoint.publisher.depth:=-3', 'allowed: an integer 1 to 100000'),
    ('qos_overrides./com_setpoint.publisher.history:=keep_some', 'allowed: keep_last'),
    ('qos_overrides./com_setpoint.publisher.durability:=transient_local',
     'no such override on this node'),
    ('qos_overrides./target_speed.subscription.reliability:=best_effort',
     'no such override on this node'),
])
def test_bad_qos_overrides_are_refused_naming_the_parameter(tmp_path, override, message):
    with pytest.raises(ParameterFileError, match=message.replace('.', r'\.')):
        check_parameter_files(['p', '--ros-args', '-p', override])
    name, _, value = override.partition(':=')
    path = tmp_path / 'qos.yaml'
    path.write_text(section('/**', [f'{name}: {value}']))
    with pytest.raises(ParameterFileError, match=f'section /\\*\\*: parameter {name}'):
        check_parameter_files(['p', '--ros-args', '--params-file', str(path)])


def test_good_qos_overrides_pass_for_the_namespaced_topic():
    check_parameter_files(['p', '--ros-args', '-r', '__ns:=/clinic', '-p',
                           'qos_overrides./clinic/com_setpoint.publisher.reliability:='
                           'best_effort', '-p', 'qos_overrides./clinic/left_foot_setpoint.'
                           'publisher.depth:=5'])
    with pytest.raises(ParameterFileError, match='no such override'):
        check_parameter_files(['p', '--ros-args', '-r', '__ns:=/clinic', '-p',
                               'qos_overrides./com_setpoint.publisher.reliability:=reliable'])
