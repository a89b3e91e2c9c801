"""
What happens to a speed command before the planner sees it: pure, no ROS.

The gate counts commands per wall-clock second and drops those beyond `max_rate` (a flood must
not starve the executor), remembers when the last one was taken so that a silent command source
stops the gait after `timeout`, and keeps the counts diagnostics report. Times are nanoseconds.
"""

from dataclasses import dataclass

from ..model.planner import CLAMPED, REJECTED
from ..units import NS_PER_S

TAKEN, FLOODED = 'taken', 'flooded'


@dataclass
class CommandCounts:
    """Monotonic counts of what happened to commands."""

    rejected: int = 0           # not a usable speed (NaN, negative, ...)
    clamped: int = 0            # outside the speed limits, clamped
    flood_dropped: int = 0      # beyond max_rate in one second
    timeouts: int = 0           # the source fell silent while walking


class CommandGate:
    """Flood limit and command timeout for one activation; see module docstring."""

    def __init__(self, max_rate, timeout):
        self.max_rate, self.timeout = max_rate, timeout
        self.counts = CommandCounts()
        self._second, self._in_second = None, 0
        self._last_taken_ns = None
        self._timed_out = False

    def admit(self, now_ns):
        """Return TAKEN or FLOODED for a command arriving at `now_ns`."""
        second = now_ns // NS_PER_S
        if second != self._second:
            self._second, self._in_second = second, 0
        self._in_second += 1
        if self._in_second > self.max_rate:
            self.counts.flood_dropped += 1
            return FLOODED
        self._last_taken_ns = now_ns
        self._timed_out = False
        return TAKEN

    def timed_out(self, now_ns):
        """Return True once when no command was taken for `timeout` s after one was (0: never)."""
        if (self.timeout > 0.0 and self._last_taken_ns is not None and not self._timed_out
                and now_ns - self._last_taken_ns > self.timeout * NS_PER_S):
            self._timed_out = True
            self.counts.timeouts += 1
            return True
        return False

    def judged(self, status):
        """Count the planner's verdict on a taken command (REJECTED, CLAMPED, ACCEPTED)."""
        if status == REJECTED:
            self.counts.rejected += 1
        elif status == CLAMPED:
            self.counts.clamped += 1
