"""A speed command's way to the planner, on its own: gate, planner, log, warnings (no DDS)."""

from dataclasses import replace
import threading
from types import SimpleNamespace

import pytest
from saddle_planner.model import StepPlanner, SubjectParameters
from saddle_planner.model.planner import ACCEPTED, CLAMPED, REJECTED
from saddle_planner.node.activation import Activation
from saddle_planner.node.commands import Commands, SPEED, YAW_RATE
from saddle_planner.settings import settings_from
from saddle_planner.units import NS_PER_S


class Recorder:
    """A Channel stand-in: what was published and logged."""

    def __init__(self):
        self.sent = []

    def publish_and_log(self, message, time_ns):
        self.sent.append((message.data, time_ns))


@pytest.fixture
def path():
    settings = settings_from({f'subject.{key}': value
                              for key, value in SubjectParameters().as_dict().items()})
    settings = replace(settings, max_command_rate=2.0)
    planner = StepPlanner(settings.subject, settings.planner)
    run = Activation.start(settings, origin_ns=10 * NS_PER_S)
    clock = SimpleNamespace(ns=10 * NS_PER_S)
    out = SimpleNamespace(applied=Recorder(), yaw=Recorder(), changed=[], warned=[], run=run,
                          clock=clock, planner=planner)
    out.commands = Commands(planner, threading.Lock(), run,
                            {SPEED: out.applied, YAW_RATE: out.yaw}, lambda: clock.ns,
                            lambda: out.changed.append(planner.plan),
                            lambda key, text: out.warned.append((key, text)))
    return out


def test_a_taken_speed_is_logged_at_the_clock_time_and_a_changed_step_sent(path):
    path.clock.ns += NS_PER_S // 2
    result = path.commands.command(1.2, 'target_speed')
    assert result.status == ACCEPTED and path.planner.walking
    assert path.applied.sent == [(1.2, 10 * NS_PER_S + NS_PER_S // 2)]
    assert path.changed == [path.planner.plan] and not path.warned


def test_a_rejected_speed_is_counted_and_warned_but_not_logged_as_applied(path):
    result = path.commands.command(-1.0, 'cmd_vel')
    assert result.status == REJECTED and not path.applied.sent
    assert path.run.gate.counts.rejected == 1
    assert path.warned == [(REJECTED, f'cmd_vel: rejected: {result.reason}')]


def test_a_clamped_speed_is_applied_clamped_counted_and_warned(path):
    result = path.commands.command(path.planner.max_speed + 0.5, 'target_speed')
    assert result.status == CLAMPED and path.run.gate.counts.clamped == 1
    assert path.applied.sent == [(path.planner.max_speed, path.clock.ns)]
    assert path.warned == [(CLAMPED, f'target_speed: {result.reason}')]


def test_commands_beyond_the_rate_are_dropped_before_the_planner(path):
    now = path.clock.ns
    results = [path.commands.receive({SPEED: 1.0}, '/ns/target_speed', now + i)
               for i in range(3)]
    assert [r is None for r in results] == [False, False, True]
    assert path.warned[-1] == ('flood', '/ns/target_speed: more than 2 commands/s; dropping')
    assert len(path.applied.sent) == 2 and path.run.gate.counts.flood_dropped == 1


def test_waiting_for_standing_ends_when_the_tick_thread_stops(path):
    path.commands.command(1.2, 'target_speed')
    stopped = SimpleNamespace(running=False)
    path.commands.wait_until_standing(stopped, limit=60.0, settle=0.0)   # returns at once
    assert path.planner.walking


def test_cmd_vel_sets_speed_then_yaw_rate_each_logged_on_its_own_topic(path):
    path.clock.ns += 1000
    results = path.commands.receive({SPEED: 1.0, YAW_RATE: 0.3}, 'cmd_vel', path.clock.ns)
    assert [r.status for r in results] == [ACCEPTED, ACCEPTED]
    assert path.applied.sent == [(1.0, path.clock.ns)] and path.yaw.sent == [(0.3, path.clock.ns)]
    assert path.planner.target_yaw_rate == 0.3
    assert path.planner.plan.upcoming.step.shape.curvature_end == pytest.approx(
        0.3 / path.planner.plan.upcoming.step.after.speed)


def test_a_bad_yaw_rate_is_rejected_counted_and_warned_a_huge_one_clamped(path):
    path.commands.command(1.0, 'target_speed')
    result = path.commands.command(float('nan'), 'target_yaw_rate', YAW_RATE)
    assert result.status == REJECTED and not path.yaw.sent
    assert path.run.gate.counts.rejected == 1
    assert path.warned == [(REJECTED, f'target_yaw_rate: rejected: {result.reason}')]
    result = path.commands.command(1e9, 'target_yaw_rate', YAW_RATE)
    assert result.status == CLAMPED and path.run.gate.counts.clamped == 1
    assert path.yaw.sent == [(result.applied, path.clock.ns)] and 0.0 < result.applied < 2.0
