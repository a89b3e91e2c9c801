"""
What the node's slow housekeeping timer does when: pure, no rclpy. Times are node-clock ns.

On each run, in this order: stop the gait if the command source fell silent (the command gate's
timeout), then whatever is due of the visualisation (`visualization_rate_hz`), the diagnostics
(1 Hz, the first a second after activation, once ticks have run) and the status line
(`status_period`, 0: never).
"""

from ..units import NS_PER_S

#: Runs of the housekeeping timer per second.
HOUSEKEEPING_HZ = 20.0
#: Between two diagnostics messages (ns).
DIAGNOSTICS_PERIOD_NS = NS_PER_S
COMMAND_TIMEOUT, VISUALS, DIAGNOSTICS, STATUS = (
    'command_timeout', 'visuals', 'diagnostics', 'status')


class Schedule:
    """When each housekeeping task is next due, for one activation from `origin_ns`."""

    def __init__(self, origin_ns):
        self.next_visual_ns = 0
        self.next_diagnostics_ns = origin_ns + DIAGNOSTICS_PERIOD_NS
        self.next_status_ns = 0

    def due(self, now_ns, gate, settings):
        """
        Yield the tasks due at `now_ns`, in order; each is rescheduled as it is yielded.

        A task that fails (the caller stops iterating) leaves the later ones due at the next
        run. `gate`: the CommandGate (its timeout); `settings`: the node's Settings.
        """
        if gate.timed_out(now_ns):
            yield COMMAND_TIMEOUT
        if now_ns >= self.next_visual_ns:
            self.next_visual_ns = now_ns + int(NS_PER_S / settings.visualization_rate_hz)
            yield VISUALS
        if now_ns >= self.next_diagnostics_ns:
            self.next_diagnostics_ns = now_ns + DIAGNOSTICS_PERIOD_NS
            yield DIAGNOSTICS
        period = settings.status_period
        if period > 0.0 and now_ns >= self.next_status_ns:
            self.next_status_ns = now_ns + int(period * NS_PER_S)
            yield STATUS
