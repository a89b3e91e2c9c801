"""What one activation of the node keeps: made in on_activate, dropped with it. Pure: no rclpy."""

from dataclasses import dataclass

from builtin_interfaces.msg import Time

from . import health
from .command_gate import CommandGate
from .housekeeping import Schedule
from ..model.planner import ON_DEMAND
from ..units import NS_PER_S, S_PER_NS


def command_timeout(settings):
    """Return the gate's command timeout (s): none on demand, where no command walks."""
    return 0.0 if settings.planner.mode == ON_DEMAND else settings.command_timeout


@dataclass
class Activation:
    """The plan's time origin, the command gate, the health window and what the tick saw."""

    origin_ns: int                  # the plan's time origin (node clock)
    cycle_every: int                # publish gait_cycle every this many ticks
    gate: CommandGate
    health: health.HealthWindow
    schedule: Schedule              # the housekeeping timer's
    last_phase: int = -1
    row: list = None                # the latest published planner row
    tick_errors: int = 0
    judged: health.Health = None    # the latest diagnostics verdict

    @classmethod
    def start(cls, settings, origin_ns):
        """Return the activation of a node with these Settings whose plan starts at origin_ns."""
        return cls(origin_ns=origin_ns,
                   cycle_every=max(1, int(round(settings.rate_hz / settings.cycle_rate_hz))),
                   gate=CommandGate(settings.max_command_rate, command_timeout(settings)),
                   health=health.HealthWindow(settings.diagnostics.window,
                                              settings.diagnostics.late_warn_percent,
                                              1.0 / settings.rate_hz),
                   schedule=Schedule(origin_ns))

    def origin(self):
        """Return the plan's time origin as a Time message (logged at each activation)."""
        origin = Time()
        origin.sec, origin.nanosec = divmod(self.origin_ns, NS_PER_S)
        return origin

    def plan_time(self, now_ns):
        """Return the plan's time (s since the origin) at node-clock `now_ns`."""
        return (now_ns - self.origin_ns) * S_PER_NS

    def retune(self, settings):
        """Let the gate and the health window in use take changed run-time Settings at once."""
        self.gate.max_rate = settings.max_command_rate
        self.gate.timeout = command_timeout(settings)
        self.health.window = settings.diagnostics.window
        self.health.late_warn_percent = settings.diagnostics.late_warn_percent
