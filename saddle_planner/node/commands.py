"""
A speed command's way to the planner, for one activation: pure, no rclpy.

A command from a topic passes the command gate first (beyond `max_command_rate` a second it is
dropped, with a throttled warning): a speed, a yaw rate, or both (cmd_vel). The planner takes
each under the planning lock, at the plan's time read once the lock is held; a speed it takes
is logged on the applied-command topic and a yaw rate on the applied-yaw-rate one, its
verdict is counted, a changed next step is sent as the joint trajectory, and a rejected or
clamped command is warned about (throttled, one kind each). After a stop, the node waits for
the tick thread to walk the planner to standing.
"""

import time

from std_msgs.msg import Float64

from .command_gate import FLOODED
from ..model.planner import CLAMPED, REJECTED

#: What a command sets: the target speed, or the target yaw rate.
SPEED, YAW_RATE = 'speed', 'yaw_rate'


class Commands:
    """
    Commands into `planner` for the Activation `run`.

    `applied`: {SPEED: the applied-command Channel, YAW_RATE: the applied-yaw-rate one};
    `clock_ns()`: the node clock now (ns);
    `on_plan_changed()`: sends the trajectory; `warn(key, text)`: the warning throttle.
    """

    def __init__(self, planner, lock, run, applied, clock_ns, on_plan_changed, warn):
        self.planner, self.lock, self.run, self.applied = planner, lock, run, applied
        self.clock_ns, self.on_plan_changed, self.warn = clock_ns, on_plan_changed, warn

    def receive(self, values, source, now_ns):
        """
        Pass a command from topic `source` that arrived at `now_ns` through the gate.

        `values`: {SPEED or YAW_RATE: value} in the order to take them (a cmd_vel's yaw rate
        first, so that a walk it starts turns from its first step); return the CommandResults.
        """
        gate = self.run.gate
        if gate.admit(now_ns) == FLOODED:
            self.warn('flood', f'{source}: more than {gate.max_rate:g} commands/s; dropping')
            return None
        return [self.command(value, source, what) for what, value in values.items()]

    def command(self, value, source, what=None):
        """
        Command `value` from `source` (for the warnings); return the CommandResult.

        `what`: SPEED (m/s, the default) or YAW_RATE (rad/s).
        """
        planner, what = self.planner, what or SPEED
        take = planner.command_yaw_rate if what == YAW_RATE else planner.command
        with self.lock:
            before = planner.plan
            now_ns = self.clock_ns()
            result = take(value, self.run.plan_time(now_ns))
            if result.status != REJECTED:
                self.applied[what].publish_and_log(Float64(data=result.applied), now_ns)
        self.run.gate.judged(result.status)
        if planner.plan is not before:              # the next step changed: say so
            self.on_plan_changed()
        if result.status == REJECTED:
            self.warn(REJECTED, f'{source}: rejected: {result.reason}')
        elif result.status == CLAMPED:
            self.warn(CLAMPED, f'{source}: {result.reason}')
        return result

    def wait_until_standing(self, ticker, limit, settle, poll=0.01):
        """
        Wait while the planner walks and the tick thread ticks, at most `limit` s; then `settle`.

        The settling time lets a few standing setpoints out before they stop.
        """
        deadline = time.monotonic() + limit
        while self.planner.walking and time.monotonic() < deadline and ticker.running:
            time.sleep(poll)
        time.sleep(settle)
