"""The housekeeping schedule, on its own: what runs when, and in which order (no DDS)."""

from types import SimpleNamespace

from saddle_planner.node.command_gate import CommandGate
from saddle_planner.node.housekeeping import (COMMAND_TIMEOUT, DIAGNOSTICS, DIAGNOSTICS_PERIOD_NS,
                                              Schedule, STATUS, VISUALS)
from saddle_planner.units import NS_PER_S

ORIGIN = 1_000 * NS_PER_S
SETTINGS = SimpleNamespace(visualization_rate_hz=5.0, status_period=0.5)


def quiet_gate():
    return CommandGate(max_rate=200, timeout=0.0)


def test_visuals_and_status_at_once_diagnostics_a_second_after_activation():
    schedule, gate = Schedule(ORIGIN), quiet_gate()
    assert list(schedule.due(ORIGIN, gate, SETTINGS)) == [VISUALS, STATUS]
    assert list(schedule.due(ORIGIN + NS_PER_S // 20, gate, SETTINGS)) == []
    assert list(schedule.due(ORIGIN + NS_PER_S // 5, gate, SETTINGS)) == [VISUALS]
    assert list(schedule.due(ORIGIN + NS_PER_S // 2, gate, SETTINGS)) == [VISUALS, STATUS]
    assert list(schedule.due(ORIGIN + DIAGNOSTICS_PERIOD_NS, gate, SETTINGS)) == [
        VISUALS, DIAGNOSTICS, STATUS]
    assert schedule.next_diagnostics_ns == ORIGIN + 2 * DIAGNOSTICS_PERIOD_NS


def test_each_task_is_rescheduled_from_when_it_ran_at_its_own_rate():
    schedule, gate = Schedule(ORIGIN), quiet_gate()
    settings = SimpleNamespace(visualization_rate_hz=3.0, status_period=0.25)
    list(schedule.due(ORIGIN + 7, gate, settings))
    assert schedule.next_visual_ns == ORIGIN + 7 + int(NS_PER_S / 3.0)
    assert schedule.next_status_ns == ORIGIN + 7 + NS_PER_S // 4


def test_status_period_zero_never_prints():
    schedule, gate = Schedule(ORIGIN), quiet_gate()
    settings = SimpleNamespace(visualization_rate_hz=5.0, status_period=0.0)
    seen = [task for second in range(5)
            for task in schedule.due(ORIGIN + second * NS_PER_S, gate, settings)]
    assert STATUS not in seen and seen.count(DIAGNOSTICS) == 4


def test_a_silent_command_source_is_stopped_first():
    schedule, gate = Schedule(ORIGIN), CommandGate(max_rate=200, timeout=0.5)
    gate.admit(ORIGIN)
    assert list(schedule.due(ORIGIN + NS_PER_S, gate, SETTINGS)) == [
        COMMAND_TIMEOUT, VISUALS, DIAGNOSTICS, STATUS]
    assert COMMAND_TIMEOUT not in schedule.due(ORIGIN + 2 * NS_PER_S, gate, SETTINGS)


def test_a_task_that_fails_leaves_the_later_ones_due_at_the_next_run():
    schedule, gate = Schedule(ORIGIN), quiet_gate()
    now = ORIGIN + DIAGNOSTICS_PERIOD_NS
    for task in schedule.due(now, gate, SETTINGS):
        assert task == VISUALS
        break                                       # visuals raised: the run ends here
    assert list(schedule.due(now + 1, gate, SETTINGS)) == [DIAGNOSTICS, STATUS]
