"""
A thread that calls a function at absolute deadlines.

rclpy's timers (7.1.5 here) re-arm from the moment they fire, so every period grows by the wake-up
latency: on one host a 5 ms timer ran at 183 Hz (docs/performance.md). Sleeping to
absolute deadlines keeps the configured rate; a tick more than one period late is counted and
the missed deadlines are skipped rather than burst.
"""

import threading
import time


class Ticker:
    """Call `function()` every `period` seconds on a daemon thread until stop()."""

    def __init__(self, period, function, name='saddle_planner_tick', on_start=None):
        """`on_start()` runs first on the new thread (e.g. to set its scheduling)."""
        self.period = period
        self.function = function
        self.on_start = on_start
        self.ticks = 0
        self.late = 0
        #: Monotonic time of the latest tick (of creation before the first).
        self.last_tick = time.monotonic()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def start(self):
        """Start ticking (the first tick is immediate)."""
        self._thread.start()
        return self

    @property
    def started(self):
        """Whether start() was called."""
        return self._thread.ident is not None

    def stop(self, timeout=2.0):
        """Stop after the tick under way; wait for the thread (if it ever started)."""
        self._stop.set()
        if self.started and self._thread.is_alive() and \
                self._thread is not threading.current_thread():
            self._thread.join(timeout)

    @property
    def running(self):
        """Whether the thread is ticking."""
        return self._thread.is_alive() and not self._stop.is_set()

    def _run(self):
        if self.on_start is not None:
            self.on_start()
        period, stop, sleep, clock = self.period, self._stop, time.sleep, time.monotonic
        deadline = clock()
        while not stop.is_set():
            wait = deadline - clock()
            if wait > 0.0:
                sleep(wait)
            self.last_tick = woke = clock()
            lateness = woke - deadline
            if lateness > period:
                self.late += 1
                deadline += period * int(lateness / period)
            self.ticks += 1
            self.function()
            deadline += period
