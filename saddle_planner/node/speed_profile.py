"""
`speed_profile`: publish `target_speed` (and `target_yaw_rate`) from a CSV or a named preset.

A newcomer's way to watch the planner change speed and turn. The CSV has `t,speed` rows, or
`t,speed,yaw_rate` rows (as for gait generate). It republishes the current speed at `--rate` Hz
(so the planner's command timeout stays quiet), and the current yaw rate with it where the
profile has yaw rates (0 on a row without one), and exits after the last row, or with
status 1 once nothing has subscribed to `target_speed` for `--no-planner-timeout` seconds (the
planner has gone, or was never there).
"""

import sys
import time

import rclpy
from rclpy.node import Node
from std_msgs.msg import Float64

from ..argparsing import OneLineParser
from ..model.profiles import ProfileError, read_profile
from ..ros_entry import run_node
from ..units import S_PER_NS

PRESETS = {
    # ramp up, hold, ramp down, stop
    'demo': [(0.0, 0.8), (5.0, 1.2), (10.0, 1.6), (16.0, 1.2), (21.0, 0.8), (26.0, 0.0),
             (31.0, 0.0)],
    'ramp': [(0.1 * i, 0.6 + 0.01 * i) for i in range(101)]
    + [(15.0, 1.6)] + [(15.0 + 0.1 * i, 1.6 - 0.01 * i) for i in range(1, 101)]
    + [(27.0, 0.0), (32.0, 0.0)],
    'stop': [(0.0, 0.0), (1.0, 0.0)],
    # walk, turn left on a 3.3 m radius (1.0 m/s at 0.3 rad/s), then right, straighten, stop
    'turn': [(0.0, 0.8, 0.0), (4.0, 1.0, 0.3), (14.0, 1.0, -0.3), (24.0, 0.8, 0.0),
             (28.0, 0.0, 0.0), (33.0, 0.0, 0.0)],
}


def row_at(profile, t):
    """Return the last row at or before `t` (the first row before it)."""
    current = profile[0]
    for row in profile:
        if row[0] > t:
            break
        current = row
    return current


class SpeedProfile(Node):
    """Publishes the profile's speed on `target_speed` (and yaw rate) at a fixed rate."""

    def __init__(self, profile, rate, loop, no_planner_timeout):
        super().__init__('speed_profile')
        self.profile, self.loop = profile, loop
        self.no_planner_timeout = no_planner_timeout
        self.last_heard = time.monotonic()          # when a subscriber was last seen
        self.abandoned = False
        self.publisher = self.create_publisher(Float64, 'target_speed', 10)
        self.turns = any(len(row) > 2 for row in profile)
        self.yaw_publisher = (self.create_publisher(Float64, 'target_yaw_rate', 10)
                              if self.turns else None)
        self.yaw_message = Float64()
        self.start_ns = self.get_clock().now().nanoseconds
        self.finished = False
        self.message = Float64()
        self.create_timer(1.0 / rate, self.tick)

    def tick(self):
        now = time.monotonic()
        if self.publisher.get_subscription_count() > 0:
            self.last_heard = now
        elif now - self.last_heard > self.no_planner_timeout:
            self.abandoned = True
            return
        t = (self.get_clock().now().nanoseconds - self.start_ns) * S_PER_NS
        end = self.profile[-1][0]
        if t > end:
            if not self.loop:
                self.finished = True
                return
            t %= max(end, 1e-3)
        row = row_at(self.profile, t)
        self.message.data = float(row[1])
        self.publisher.publish(self.message)
        if self.turns:
            self.yaw_message.data = float(row[2]) if len(row) > 2 else 0.0
            self.yaw_publisher.publish(self.yaw_message)


def main(args=None):
    """Run `speed_profile`; see --help."""
    argv = sys.argv if args is None else args
    parser = OneLineParser(prog='speed_profile', description=__doc__.splitlines()[1])
    source = parser.add_mutually_exclusive_group()
    source.add_argument('--preset', choices=sorted(PRESETS), default='demo')
    source.add_argument('--csv', metavar='FILE', help='a `t,speed` or `t,speed,yaw_rate` CSV '
                                                      '(as for gait generate)')
    parser.add_argument('--rate', type=float, default=20.0, help='publish rate (Hz)')
    parser.add_argument('--loop', action='store_true', help='start over after the last row')
    parser.add_argument('--no-planner-timeout', type=float, default=10.0, metavar='S',
                        help='exit with status 1 when nothing has subscribed to target_speed '
                             'for this long (s)')
    options = parser.parse_args(rclpy.utilities.remove_ros_args(argv)[1:])
    try:
        profile = read_profile(options.csv) if options.csv else PRESETS[options.preset]
    except ProfileError as error:
        print(f'speed_profile: error: {error}', file=sys.stderr)
        return 2
    if not 0.0 < options.rate <= 1000.0:
        print(f'speed_profile: error: --rate {options.rate}; allowed: 0 < rate <= 1000 Hz',
              file=sys.stderr)
        return 2
    if not 0.0 < options.no_planner_timeout <= 86400.0:
        print(f'speed_profile: error: --no-planner-timeout {options.no_planner_timeout}; '
              f'allowed: 0 < seconds <= 86400', file=sys.stderr)
        return 2

    def spin(node):
        while rclpy.ok() and not node.finished and not node.abandoned:
            rclpy.spin_once(node, timeout_sec=0.1)
        if node.abandoned:
            print(f'speed_profile: no planner has subscribed to {node.publisher.topic_name} '
                  f'for {options.no_planner_timeout:g} s; is it running, with the same '
                  f'ROS_DOMAIN_ID and namespace? Exiting.', file=sys.stderr)
            return 1
        return 0
    return run_node(argv, lambda: SpeedProfile(profile, options.rate, options.loop,
                                               options.no_planner_timeout), spin)


if __name__ == '__main__':
    sys.exit(main())
