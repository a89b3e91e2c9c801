"""The health window: what diagnostics judge over their window, and how they name a problem."""

import pytest
from saddle_planner.node import health


def snapshot(t, ticks, **counts):
    return health.Counters(time=t, ticks=ticks, **counts)


def test_health_is_ok_when_healthy_and_judges_only_the_window():
    window = health.HealthWindow(window=5.0, late_warn_percent=1.0, period=0.001)
    judged = window.assess(snapshot(0.0, 0), last_tick=0.0)
    assert judged.level == health.OK
    judged = window.assess(snapshot(1.0, 1000, late=20), last_tick=1.0)
    assert judged.level == health.WARN and '2.00 % late ticks' in judged.problems[0]
    assert judged.achieved_rate_hz == pytest.approx(1000.0)
    t, ticks = 1.0, 1000
    for _ in range(6):                                  # five clean seconds later: OK again
        t, ticks = t + 1.0, ticks + 1000
        judged = window.assess(snapshot(t, ticks, late=20), last_tick=t)
    assert judged.level == health.OK and judged.late_percent == 0.0, judged
    judged = window.assess(snapshot(t + 1, ticks + 1000, late=25), last_tick=t + 1)
    assert judged.level == health.OK                    # 5 late in 5000: 0.1 %, under 1 %


def test_health_window_spans_the_setting_to_within_half_a_snapshot_interval():
    window = health.HealthWindow(window=4.0, late_warn_percent=1.0, period=0.005)
    spans = []
    for k in range(40):                 # snapshots 1.05 s apart, as a 20 Hz housekeeping gives
        t = 1.05 * k
        spans.append(window.assess(snapshot(t, 200 * k), last_tick=t).window_s)
    assert max(spans) == pytest.approx(4.2) and min(spans[8:]) == pytest.approx(4.2)
    window.window = 2.0                 # narrowed at run time: the next judgement follows
    assert window.assess(snapshot(42.0, 8400), last_tick=42.0).window_s == pytest.approx(2.1)
    window.window = 10.0                # widened: the span grows as history allows
    assert window.assess(snapshot(43.05, 8610), last_tick=43.05).window_s < 4.0


def test_health_errors_name_what_is_wrong():
    window = health.HealthWindow(window=5.0, late_warn_percent=1.0, period=0.002)
    window.assess(snapshot(0.0, 0), last_tick=0.0)
    judged = window.assess(snapshot(1.0, 400), last_tick=0.8)
    assert judged.level == health.ERROR and 'stalled' in judged.problems[0]
    judged = window.assess(snapshot(2.0, 900, starved=3), last_tick=2.0,
                           log_error='No space left on device')
    assert judged.level == health.ERROR
    assert any('plan not ready: 3' in p for p in judged.problems)
    assert any('LOGGING FAILED: No space' in p for p in judged.problems)
    judged = window.assess(snapshot(3.0, 1400, starved=3, rejected=2), last_tick=3.0,
                           planning_alive=False)
    assert judged.level == health.ERROR
    assert any('planning thread has stopped' in p for p in judged.problems)
    assert any('2 rejected' in p for p in judged.problems)
    judged = window.assess(snapshot(9.0, 4400, starved=3, rejected=2), last_tick=9.0,
                           log_behind='25000 messages wait')
    assert judged.level == health.WARN
    assert judged.problems == ('logging falls behind: 25000 messages wait',)
