"""The command gate, on its own: flood window, timeout and counts (no DDS)."""

from saddle_planner.model.planner import ACCEPTED, CLAMPED, REJECTED
from saddle_planner.node.command_gate import CommandGate, FLOODED, TAKEN
from saddle_planner.units import NS_PER_S as SECOND


def test_commands_beyond_the_rate_in_one_second_are_dropped_and_counted():
    gate = CommandGate(max_rate=3, timeout=0.5)
    verdicts = [gate.admit(5 * SECOND + i * 1000) for i in range(5)]
    assert verdicts == [TAKEN, TAKEN, TAKEN, FLOODED, FLOODED]
    assert gate.counts.flood_dropped == 2
    assert gate.admit(6 * SECOND) == TAKEN                # a new second, a new allowance


def test_a_silent_source_times_out_once_and_a_new_command_rearms_it():
    gate = CommandGate(max_rate=200, timeout=0.5)
    assert not gate.timed_out(10 * SECOND)                # nothing taken yet: no timeout
    gate.admit(10 * SECOND)
    assert not gate.timed_out(10 * SECOND + SECOND // 2)  # exactly the timeout: not yet
    assert gate.timed_out(10 * SECOND + SECOND // 2 + 1)
    assert not gate.timed_out(12 * SECOND)                # said once
    gate.admit(13 * SECOND)
    assert gate.timed_out(14 * SECOND) and gate.counts.timeouts == 2


def test_timeout_zero_never_stops_and_verdicts_are_counted():
    gate = CommandGate(max_rate=200, timeout=0.0)
    gate.admit(0)
    assert not gate.timed_out(3600 * SECOND)
    for status in (REJECTED, CLAMPED, CLAMPED, ACCEPTED):
        gate.judged(status)
    assert (gate.counts.rejected, gate.counts.clamped) == (1, 2)


def test_a_flooded_command_does_not_rearm_the_timeout():
    gate = CommandGate(max_rate=1, timeout=0.5)
    gate.admit(20 * SECOND)
    assert gate.admit(20 * SECOND + SECOND // 4) == FLOODED
    assert gate.timed_out(20 * SECOND + 3 * SECOND // 5)  # the dropped one did not count
