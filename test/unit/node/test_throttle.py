"""The warning throttle, on its own: one warning per kind per period (no DDS)."""

from saddle_planner.node.throttle import PERIOD, WarningThrottle


class Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_a_repeated_warning_goes_out_once_per_period_and_each_kind_has_its_own():
    said, clock = [], Clock()
    warn = WarningThrottle(said.append, clock)
    warn('flood', 'a')
    warn('flood', 'b')                          # within the period: dropped
    warn('tick', 'c')                           # another kind: its own period
    clock.now = 100.0 + PERIOD / 2
    warn('flood', 'd')
    clock.now = 100.0 + PERIOD
    warn('flood', 'e')                          # exactly one period later: out
    assert said == ['a', 'c', 'e']


def test_a_longer_period_holds_a_kind_back_longer():
    said, clock = [], Clock()
    warn = WarningThrottle(said.append, clock)
    warn('log', 'first', 10.0)
    clock.now += 5.0
    warn('log', 'held', 10.0)
    clock.now += 5.0
    warn('log', 'again', 10.0)
    assert said == ['first', 'again']


def test_the_first_warning_of_a_kind_always_goes_out():
    said = []
    WarningThrottle(said.append, lambda: 0.0)('x', 'at time zero')
    assert said == ['at time zero']
