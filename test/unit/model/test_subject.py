"""Subject parameters: the embedded default, the shipped files and every kind of bad input."""

import pytest

from saddle_planner.model import SubjectError, SubjectParameters
from saddle_planner.model.subject import SUBJECT_KEYS
from saddle_planner.parameter_file import load_subject_file
from saddle_planner.settings import check_value, SPEC_BY_NAME


def test_default_file_is_the_embedded_default(repo):
    assert load_subject_file(repo / 'config/subjects/default.yaml') == SubjectParameters()


def test_every_shipped_subject_loads(repo):
    files = sorted((repo / 'config/subjects').glob('*.yaml'))
    assert len(files) >= 2
    names = {load_subject_file(path).name for path in files}
    assert len(names) == len(files)


def test_derived_constants_follow_the_readings(subject):
    # Notes 1-3: d in metres, L_P0 = 0.5943 h, d_xA = d - d_xAH, d_xAMT = 2d - d_xAH.
    assert subject.pendulum_length == pytest.approx(1.016253)
    assert subject.ankle_heel_distance == pytest.approx(0.043263)
    assert subject.ankle_height == pytest.approx(0.06669)
    assert subject.ankle_cor_distance == pytest.approx(0.048837)
    assert subject.ankle_metatarsus_distance == pytest.approx(0.140937)


def test_missing_key(write_subject, subject):
    values = subject.as_dict()
    del values['body_height']
    with pytest.raises(SubjectError, match=r'subject\.body_height: missing'):
        load_subject_file(write_subject(values))


def test_unknown_key(write_subject, subject):
    values = dict(subject.as_dict(), leg_colour=0.5)
    with pytest.raises(SubjectError, match=r'subject\.leg_colour: unknown .*0\.5.*allowed: name'):
        load_subject_file(write_subject(values))


def test_integer_where_a_float_is_expected(write_subject, subject):
    values = dict(subject.as_dict(), body_height=2)
    with pytest.raises(SubjectError,
                       match=r'subject\.body_height: expected a float \(write 2\.0, not 2\)'):
        load_subject_file(write_subject(values))


def test_string_where_a_float_is_expected(write_subject, subject):
    values = dict(subject.as_dict(), foot_cor_distance='long')
    with pytest.raises(SubjectError, match=r'subject\.foot_cor_distance: expected a float.*long'):
        load_subject_file(write_subject(values))


@pytest.mark.parametrize('key', ['body_height', 'foot_cor_distance', 'pendulum_length_ratio',
                                 'ankle_height_ratio', 'swing_clearance'])
def test_non_positive_lengths(write_subject, subject, key):
    values = dict(subject.as_dict(), **{key: -0.1})
    with pytest.raises(SubjectError, match=rf'subject\.{key}: -0\.1 is out of range; allowed'):
        load_subject_file(write_subject(values))


def test_half_step_width_beyond_the_leg(write_subject, subject):
    values = dict(subject.as_dict(), step_width_intercept=2.1, step_width_slope=0.0)
    with pytest.raises(SubjectError, match=r'subject\.step_width_intercept: half the step width'):
        load_subject_file(write_subject(values))


def test_ankle_ahead_of_the_foot_cor(write_subject, subject):
    values = dict(subject.as_dict(), ankle_heel_distance_ratio=0.06)
    with pytest.raises(SubjectError, match=r'ankle_heel_distance_ratio: 0\.06 puts the ankle'):
        load_subject_file(write_subject(values))


def test_step_shorter_than_a_foot(write_subject, subject):
    values = dict(subject.as_dict(), step_length_intercept=0.01, step_length_slope=0.0)
    with pytest.raises(SubjectError, match=r'step_length_slope: the step length at 0\.1 m/s is '
                                           r'0\.0100 m; allowed: longer than half a foot'):
        load_subject_file(write_subject(values))


def test_not_yaml(tmp_path):
    path = tmp_path / 'broken.yaml'
    path.write_text('saddle_planner: [unclosed\n')
    with pytest.raises(SubjectError, match='not valid YAML'):
        load_subject_file(path)


def test_missing_file(tmp_path):
    with pytest.raises(SubjectError, match='cannot read the parameter file'):
        load_subject_file(tmp_path / 'absent.yaml')


def test_wrong_top_level(tmp_path):
    path = tmp_path / 'other.yaml'
    path.write_text('other_node:\n  ros__parameters:\n    rate_hz: 500.0\n')
    with pytest.raises(SubjectError, match='no section applies to node /saddle_planner'):
        load_subject_file(path)


def test_wildcard_node_name_is_accepted(tmp_path, subject):
    from conftest import subject_yaml
    path = tmp_path / 'wild.yaml'
    path.write_text(subject_yaml(subject.as_dict(), node='/**'))
    assert load_subject_file(path) == subject


def ros_accepts(spec, value):
    """Whether rclpy's own range check takes `value` under the descriptor the node declares."""
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from saddle_planner.node.descriptors import descriptor
    (allowed,) = descriptor(spec).floating_point_range
    assert (allowed.from_value, allowed.to_value) == (spec.low, spec.high)
    # Node's range check reads nothing of a node but the class's tolerance: no DDS needed.
    return Node._apply_floating_point_range(Node, Parameter(spec.name, value=value),
                                            allowed).successful


def range_accepts(key, value):
    """Whether the subject check lets `value` of `key` past its range (geometry may still not)."""
    try:
        SubjectParameters(**dict(SubjectParameters().as_dict(), **{key.name: value}))
    except SubjectError as error:
        return not str(error).startswith(f'{key.name}: {value!r} is out of range')
    return True


@pytest.mark.parametrize('key', [key for key in SUBJECT_KEYS if key.low is not None],
                         ids=lambda key: key.name)
def test_the_subject_check_the_node_check_and_ros_agree_at_both_ends(key):
    """Each bound is in (closed ranges), and a step beyond it is out, for all three checks."""
    spec = SPEC_BY_NAME[f'subject.{key.name}']
    assert (spec.low, spec.high, spec.default) == (key.low, key.high, key.default)
    for bound, outwards in ((key.low, -1.0), (key.high, 1.0)):
        # Beyond rclpy's tolerance (a relative 1e-6, in which it takes a value as the bound).
        beyond = bound + outwards * 1e-4 * max(abs(bound), 1.0)
        for value, accepted in ((bound, True), (beyond, False)):
            verdicts = (range_accepts(key, value), check_value(spec, value) is None,
                        ros_accepts(spec, value))
            assert verdicts == (accepted,) * 3, (key.name, value, verdicts)


def test_body_height_at_its_lower_bound_loads_as_ros_accepts_it():
    """Once passed by ROS and refused by the subject check (which was open at 0.5)."""
    spec = SPEC_BY_NAME['subject.body_height']
    assert ros_accepts(spec, 0.5) and check_value(spec, 0.5) is None
    values = dict(SubjectParameters().as_dict(), body_height=0.5)
    assert SubjectParameters.from_mapping(values).body_height == 0.5
