"""
The node's warning throttle: at most one warning per kind per period. Pure: no rclpy.

A fault that repeats every tick or every command (a flood, a failing log) says so once a period
rather than once a millisecond; the counts in diagnostics say how often it happened.
"""

import math
import time

#: Default period between two warnings of one kind (s).
PERIOD = 1.0


class WarningThrottle:
    """Pass a warning of one kind (`key`) on to `warn` at most once per period."""

    def __init__(self, warn, clock=time.monotonic):
        self._warn, self._clock = warn, clock
        self._last = {}

    def __call__(self, key, text, period=PERIOD):
        """Warn `text` unless a warning of this `key` went out less than `period` s ago."""
        now = self._clock()
        if now - self._last.get(key, -math.inf) >= period:
            self._last[key] = now
            self._warn(text)
