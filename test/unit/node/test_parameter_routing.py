"""Run-time parameter changes, on their own: which goes where, and what is refused (no DDS)."""

import pytest
from saddle_planner.model import SubjectParameters
from saddle_planner.node.activation import Activation
from saddle_planner.node.parameter_routing import (limit_arguments, route, SPEED_LIMITS,
                                                   updated_settings)
from saddle_planner.settings import settings_from


@pytest.fixture
def settings():
    return settings_from({f'subject.{key}': value
                          for key, value in SubjectParameters().as_dict().items()})


def test_speed_limits_go_to_the_planner_diagnostics_to_their_options_the_rest_to_settings():
    routed = route([('max_speed', 1.5), ('diagnostics.window', 20.0), ('command_timeout', 2.0),
                    ('status_period', 1.0), ('diagnostics.late_warn_percent', 3.0)])
    assert routed.limits == {'max_speed': 1.5}
    assert routed.diagnostics == {'window': 20.0, 'late_warn_percent': 3.0}
    assert routed.settings == {'command_timeout': 2.0, 'status_period': 1.0}


def test_read_only_and_unknown_names_are_left_to_rclpy():
    routed = route([('rate_hz', 500.0), ('use_sim_time', True), ('no_such', 1)])
    assert not routed.limits and not routed.diagnostics and not routed.settings


def test_a_bad_value_is_refused_naming_the_parameter_before_anything_is_routed():
    with pytest.raises(ValueError, match=r'^max_command_rate: .*out of range'):
        route([('command_timeout', 2.0), ('max_command_rate', 0.0)])
    with pytest.raises(ValueError, match=r'^min_speed: expected a float'):
        route([('min_speed', 1)])


def test_the_limits_merge_with_the_current_values_and_zero_means_none():
    current = {'min_speed': 0.0, 'max_speed': 1.8, 'max_speed_change_per_step': 0.4, 'x': 1}
    assert limit_arguments(current, {'min_speed': 0.3}) == (0.3, 1.8, 0.4)
    assert limit_arguments(current, {'max_speed': 0.0}) == (None, None, 0.4)
    assert set(SPEED_LIMITS) == {'min_speed', 'max_speed', 'max_speed_change_per_step'}


def test_settings_take_the_changes_and_are_the_same_object_without_any(settings):
    routed = route([('command_timeout', 2.0), ('diagnostics.window', 20.0)])
    changed = updated_settings(settings, routed)
    assert changed.command_timeout == 2.0 and changed.diagnostics.window == 20.0
    assert changed.diagnostics.late_warn_percent == settings.diagnostics.late_warn_percent
    assert settings.command_timeout == 0.5                   # frozen: a new Settings
    assert updated_settings(settings, route([('max_speed', 1.0)])) is settings


def test_the_gate_and_health_window_in_use_take_the_changes_at_once(settings):
    run = Activation.start(settings, origin_ns=0)
    changed = updated_settings(settings, route([
        ('max_command_rate', 50.0), ('command_timeout', 3.0), ('diagnostics.window', 30.0),
        ('diagnostics.late_warn_percent', 2.5)]))
    run.retune(changed)
    assert (run.gate.max_rate, run.gate.timeout) == (50.0, 3.0)
    assert (run.health.window, run.health.late_warn_percent) == (30.0, 2.5)


def test_on_demand_parameters_go_to_the_planner_options(settings):
    routed = route([('mode', 'on_demand'), ('on_demand.speed', 0.3), ('on_demand.queue', True)])
    assert routed.on_demand == {'mode': 'on_demand', 'on_demand_speed': 0.3,
                                'on_demand_queue': True}
    assert not routed.settings and not routed.limits
    changed = updated_settings(settings, routed).planner
    assert (changed.mode, changed.on_demand_speed, changed.on_demand_queue) == (
        'on_demand', 0.3, True)
    with pytest.raises(ValueError, match=r"^mode: 'walk' is not allowed; allowed: continuous, "
                                         r'on_demand'):
        route([('mode', 'walk')])
    with pytest.raises(ValueError, match=r'^on_demand.speed: .*out of range'):
        route([('on_demand.speed', 5.0)])


def test_no_command_timeout_on_demand(settings):
    on_demand = updated_settings(settings, route([('mode', 'on_demand')]))
    assert Activation.start(settings, 0).gate.timeout == settings.command_timeout > 0.0
    assert Activation.start(on_demand, 0).gate.timeout == 0.0
