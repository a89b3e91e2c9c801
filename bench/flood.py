"""
Flood a speed topic with Float64 commands at a set rate, from its own process.

    python bench/flood.py TOPIC RATE_HZ SECONDS [SPEED]

Used by bench/bench_flood.py and by the hostile-input tests: a command source that sends far more
than `max_command_rate`. Prints how many it sent and at what rate it managed.
"""

import sys
import time

import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64


def main(argv):
    """Publish at the rate for the duration; exit 0."""
    topic, rate, seconds = argv[1], float(argv[2]), float(argv[3])
    speed = float(argv[4]) if len(argv) > 4 else 1.0
    rclpy.init()
    node = rclpy.create_node('saddle_planner_flood')
    publisher = node.create_publisher(Float64, topic, QoSProfile(
        depth=10, reliability=ReliabilityPolicy.RELIABLE))
    deadline = time.monotonic() + 10.0
    while publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
        time.sleep(0.01)
    message, sent = Float64(data=speed), 0
    start = time.monotonic()
    period = 1.0 / rate
    while True:
        now = time.monotonic()
        if now - start >= seconds:
            break
        due = int((now - start) / period) + 1
        while sent < due:
            publisher.publish(message)
            sent += 1
        time.sleep(max(0.0, start + due * period - time.monotonic()))
    print(f'flood: sent {sent} commands in {time.monotonic() - start:.2f} s '
          f'({sent / (time.monotonic() - start):.0f}/s) to {topic}')
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
