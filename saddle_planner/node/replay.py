"""
`replay`: play a bag the way `ros2 bag play` does (this project's bags and rosbag2's alike).

Messages are published as recorded (serialised bytes, never decoded), scheduled by log time from
the bag's start, with the QoS they were offered with (or, as `ros2 bag play
--qos-profile-overrides-path`, with policies read from a YAML file). Services `~/pause`,
`~/resume` and `~/toggle_paused` (std_srvs/Trigger); the `rate` parameter may be changed while
playing.
"""

import math
import sys
import time

import yaml

from ..argparsing import OneLineParser
from ..bag.reader import Bag, BagReadError, refuse_damaged
from ..ros_entry import run_node
from ..session import message_class, Qos
from ..units import NS_PER_S

NODE_NAME = 'saddle_planner_replay'
#: /clock as ros2 bag play offers it: best effort, latest only.
CLOCK_QOS = Qos(reliable=False, depth=1)
#: Longest offset or duration accepted (s): a year, far beyond any bag, still exact in ns.
LONGEST = 365.0 * 86400.0
#: Longest the player blocks in the executor between messages, paused or waiting (s).
SPIN_PERIOD = 0.05
#: Messages between executor turns at full speed, and between signal checks while seeking.
SPIN_EVERY, SEEK_CHECK_EVERY = 200, 1000


#: The QoS policies an overrides file may set per topic, and the values each allows.
OVERRIDABLE_POLICIES = {
    'history': ('keep_last', 'keep_all'),
    'depth': 'an integer from 1 to 10000',
    'reliability': ('reliable', 'best_effort'),
    'durability': ('volatile', 'transient_local'),
}


def read_qos_overrides(path):
    """
    Return {topic: {policy: value}} from a `--qos-profile-overrides-path` YAML file.

    The file is ros2 bag play's: topic names mapping to policies by their short names. Raise
    ValueError naming the topic, policy and value, and what is allowed, for anything else.
    """
    option = '--qos-profile-overrides-path'
    try:
        with open(path, encoding='utf-8') as stream:
            overrides = yaml.safe_load(stream)
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as error:
        raise ValueError(f'{option} {path}: {str(error).splitlines()[0]}') from None
    if not isinstance(overrides, dict) or not all(
            isinstance(policies, dict) for policies in overrides.values()):
        raise ValueError(f'{option} {path}: expected a mapping of topic names to policies')
    for topic, policies in overrides.items():
        for policy, value in policies.items():
            allowed = OVERRIDABLE_POLICIES.get(policy)
            if allowed is None:
                raise ValueError(f'{option} {path}: {topic}: policy {policy!r} cannot be '
                                 f'overridden; allowed: {", ".join(OVERRIDABLE_POLICIES)}')
            good = (isinstance(value, int) and not isinstance(value, bool)
                    and 1 <= value <= 10000) if policy == 'depth' else value in allowed
            if not good:
                shown = allowed if isinstance(allowed, str) else ', '.join(allowed)
                raise ValueError(f'{option} {path}: {topic}: {policy} {value!r}; allowed: '
                                 f'{shown}')
    return overrides


def parse_args(argv):
    parser = OneLineParser(prog='replay', description=__doc__.splitlines()[1])
    parser.add_argument('bag', metavar='BAG', help='bag directory, .mcap file, split or torn')
    parser.add_argument('-r', '--rate', type=float, default=1.0, help='playback rate factor')
    parser.add_argument('-l', '--loop', action='store_true', help='play again at the end')
    parser.add_argument('--topics', nargs='+', metavar='TOPIC', help='only these topics')
    parser.add_argument('--exclude-topics', nargs='+', metavar='TOPIC', default=[],
                        help='all but these topics')
    parser.add_argument('--remap', nargs='+', metavar='OLD:=NEW', default=[],
                        help='publish a topic under another name')
    parser.add_argument('--start-offset', type=float, default=0.0, metavar='S',
                        help='skip this many seconds from the start')
    parser.add_argument('--playback-duration', type=float, default=0.0, metavar='S',
                        help='play only this many seconds (0: all)')
    parser.add_argument('--clock', type=float, nargs='?', const=40.0, default=0.0,
                        metavar='HZ', help='publish /clock at HZ (default 40)')
    parser.add_argument('--start-paused', action='store_true')
    parser.add_argument('--wait-for-subscribers', type=float, default=0.0, metavar='S',
                        help='wait up to S seconds for a subscriber on every topic first')
    parser.add_argument('--qos-profile-overrides-path', metavar='YAML',
                        help='QoS policies per topic (history, depth, reliability, durability) '
                             'instead of the recorded offers, as ros2 bag play reads them')
    args = parser.parse_args(argv)
    args.qos_overrides = {}
    if args.qos_profile_overrides_path:
        try:
            args.qos_overrides = read_qos_overrides(args.qos_profile_overrides_path)
        except ValueError as error:
            parser.error(str(error))
    for option, value, low, high, what in (
            ('--rate', args.rate, 1e-6, 1e6, 'a rate factor'),
            ('--start-offset', args.start_offset, 0.0, LONGEST, 'seconds'),
            ('--playback-duration', args.playback_duration, 0.0, LONGEST, 'seconds, 0 = all'),
            ('--clock', args.clock, 0.0, 10000.0, 'Hz, 0 = no /clock'),
            ('--wait-for-subscribers', args.wait_for_subscribers, 0.0, 3600.0, 'seconds')):
        if not (math.isfinite(value) and low <= value <= high):
            parser.error(f'{option} {value!r}: allowed: {low:g} to {high:g} ({what})')
    remapped = set()
    for item in args.remap:
        old, separator, new = item.partition(':=')
        if not separator or not old or not new:
            parser.error(f'--remap {item!r}: expected OLD:=NEW, both topic names')
        if old in remapped:
            parser.error(f'--remap {item!r}: {old} is remapped twice; allowed: once')
        remapped.add(old)
        for name in (old, new):
            problem = topic_name_problem(name)
            if problem:
                parser.error(f'--remap {item!r}: {problem}')
    for option, names in (('--topics', args.topics or []),
                          ('--exclude-topics', args.exclude_topics)):
        for name in names:
            problem = topic_name_problem(name)
            if problem:
                parser.error(f'{option} {name!r}: {problem}')
    return args


def topic_name_problem(name):
    """Return why `name` is not a valid ROS topic name (rcl's rule), or None."""
    from rclpy.impl.implementation_singleton import rclpy_implementation as rcl
    result = rcl.rclpy_get_validation_error_for_topic_name(name)
    if result is None:
        try:
            expanded = rcl.rclpy_expand_topic_name(name, NODE_NAME, '/')
        except Exception as error:          # rcl's ValueError: one line with the reason
            return f'not a valid topic name: {str(error).split(", at ")[0]}'
        result = rcl.rclpy_get_validation_error_for_full_topic_name(expanded)
        if result is None:
            return None
    message, index = result
    return f'not a valid topic name: {message} (at character {index + 1})'


def check_selection(bag, args):
    """
    Return why the arguments cannot play this bag (one line), or None.

    Checked before any node exists, so that a typo is one line, never a traceback, and a
    selection that leaves nothing to play (which with --loop would spin forever) is refused.
    """
    topics = ', '.join(sorted(bag.topics))
    for option, names in (('--topics', args.topics or []),
                          ('--exclude-topics', args.exclude_topics),
                          ('--remap', [item.partition(':=')[0] for item in args.remap]),
                          ('--qos-profile-overrides-path', list(args.qos_overrides))):
        unknown = sorted(set(names) - set(bag.topics))
        if unknown:
            return f'{option} {", ".join(unknown)}: no such topic in {bag.path}; it has {topics}'
    wanted = (set(args.topics) if args.topics else set(bag.topics)) - set(args.exclude_topics)
    if not wanted:
        return f'--topics / --exclude-topics leave no topic to play; the bag has {topics}'
    if args.start_offset > bag.duration_s:
        return (f'--start-offset {args.start_offset!r}: past the end of the bag; allowed: 0 to '
                f'{bag.duration_s:.9g} s (its duration)')
    return None


class Player:
    """Plays one bag through an rclpy node (see module docstring)."""

    def __init__(self, node, bag, args):
        from std_srvs.srv import Trigger
        from ..ros_qos import offered_qos, overridden_qos, profile
        self.node, self.bag, self.args = node, bag, args
        remap = dict(item.split(':=', 1) for item in args.remap)
        wanted = set(args.topics) if args.topics else set(bag.topics)
        wanted -= set(args.exclude_topics)
        self.publishers, missing = {}, {}
        for name in sorted(wanted):
            info = bag.topics[name]
            try:
                kind = message_class(info.type)
            except ImportError as error:
                missing.setdefault(str(error), []).append(name)
                continue
            qos = offered_qos(info.qos)
            if name in args.qos_overrides:
                qos = overridden_qos(qos, args.qos_overrides[name])
            self.publishers[name] = node.create_publisher(kind, remap.get(name, name), qos)
        self.missing = missing
        self.paused = args.start_paused
        self.published = 0
        node.declare_parameter('rate', args.rate)
        for name, state in (('pause', True), ('resume', False), ('toggle_paused', None)):
            node.create_service(Trigger, f'~/{name}', self._pauser(state))
        self.clock_pub = None
        if args.clock > 0.0:
            from rosgraph_msgs.msg import Clock
            self.clock_pub = node.create_publisher(Clock, '/clock', profile(CLOCK_QOS))
            self.clock_msg = Clock()

    def _pauser(self, state):
        def service(request, response):
            self.paused = (not self.paused) if state is None else state
            response.success = True
            response.message = 'paused' if self.paused else 'playing'
            return response
        return service

    def play_once(self, executor, ok):
        """Play the bag from the start offset to the end or the duration; False if stopped."""
        args = self.args
        start = self.bag.start_ns + int(args.start_offset * NS_PER_S)
        end = (start + int(args.playback_duration * NS_PER_S) if args.playback_duration > 0
               else None)
        clock_period = 1.0 / args.clock if args.clock > 0 else None
        anchor_bag, anchor_wall, rate = start, time.monotonic(), self._rate()
        next_clock = anchor_wall
        counter, published = 0, self.published
        for topic, _, data, log_time, _ in self.bag.messages(set(self.publishers)):
            if log_time < start:
                counter += 1
                if counter % SEEK_CHECK_EVERY == 0 and not ok():     # SIGTERM while seeking
                    return False
                continue
            if end is not None and log_time > end:
                break
            while True:
                if not ok():
                    return False
                now = time.monotonic()
                new_rate = self._rate()
                if self.paused or new_rate != rate:
                    bag_now = anchor_bag + int((now - anchor_wall) * rate * NS_PER_S)
                    anchor_bag, anchor_wall, rate = bag_now, now, new_rate
                if clock_period and now >= next_clock:
                    self._publish_clock(anchor_bag + int((now - anchor_wall) * rate * NS_PER_S))
                    next_clock = now + clock_period
                if self.paused:
                    executor.spin_once(timeout_sec=SPIN_PERIOD)
                    continue
                wait = anchor_wall + (log_time - anchor_bag) / NS_PER_S / rate - now
                if wait <= 0.0:
                    break
                executor.spin_once(timeout_sec=min(wait, SPIN_PERIOD, clock_period or SPIN_PERIOD))
            self.publishers[topic].publish(data)
            self.published += 1
            counter += 1
            if counter % SPIN_EVERY == 0:
                executor.spin_once(timeout_sec=0.0)
        if self.published == published:
            # Nothing in the window: a loop would spin at full speed and never see a signal.
            raise BagReadError(f'{self.bag.path}: no message to play in the '
                               f'--playback-duration {args.playback_duration:g} s from '
                               f'--start-offset {args.start_offset:g} s')
        return ok()

    def wait_for_acks(self, seconds=5.0):
        """Let reliable subscribers acknowledge everything before the writers go away."""
        from rclpy.duration import Duration
        for publisher in self.publishers.values():
            publisher.wait_for_all_acked(Duration(nanoseconds=int(seconds * NS_PER_S)))

    def _rate(self):
        rate = self.node.get_parameter('rate').value
        return float(rate) if isinstance(rate, (int, float)) and rate > 0 else self.args.rate

    def _publish_clock(self, bag_ns):
        self.clock_msg.clock.sec, self.clock_msg.clock.nanosec = divmod(bag_ns, NS_PER_S)
        self.clock_pub.publish(self.clock_msg)

    def wait_for_subscribers(self, executor, seconds, settle=0.5):
        """
        Wait until every topic has a subscriber, then `settle` s more.

        Messages sent in the first ~60 ms after matching are often lost (rclpy notes).
        """
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            if all(p.get_subscription_count() > 0 for p in self.publishers.values()):
                break
            executor.spin_once(timeout_sec=SPIN_PERIOD)
        end = time.monotonic() + settle
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=SPIN_PERIOD)


def main(args=None):
    """Entry point of the `replay` executable."""
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    argv = list(sys.argv if args is None else args)
    # Split by hand: rclpy would take our `--remap OLD:=NEW` for (deprecated) ROS remaps.
    split = argv.index('--ros-args') if '--ros-args' in argv else len(argv)
    options = parse_args(argv[1:split])
    ros_argv = argv[:1] + argv[split:]
    try:
        bag = Bag(options.bag)
        refuse_damaged(bag, 'replay')
        if not bag.message_count:
            raise BagReadError(f'{options.bag}: the bag holds no messages')
        problem = check_selection(bag, options)
        if problem:
            raise BagReadError(problem)
    except (BagReadError, OSError) as error:
        print(f'replay: error: {error}', file=sys.stderr)
        return 2

    def spin(node):
        player = Player(node, bag, options)
        missing = [f'message type {type_name} '
                   f'{"has no schema" if type_name.startswith("(") else "is not installed"}; '
                   f'not playing {", ".join(topics)}'
                   for type_name, topics in player.missing.items()]
        if not player.publishers:
            print(f'replay: error: nothing to play: {"; ".join(missing)}', file=sys.stderr)
            return 2
        for line in missing:
            print(f'replay: error: {line}', file=sys.stderr)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        try:
            if options.wait_for_subscribers:
                player.wait_for_subscribers(executor, options.wait_for_subscribers)
            while player.play_once(executor, rclpy.ok) and options.loop:
                pass
            if not rclpy.ok():          # SIGTERM or Ctrl-C: the context is gone, end quietly
                return 0
            player.wait_for_acks()
        except (KeyboardInterrupt, ExternalShutdownException):
            raise
        except Exception as error:     # a damaged bag or a fault: one line, never a traceback
            if not rclpy.ok():          # a signal shut the context down under a publish
                return 0
            print(f'replay: error: {error if isinstance(error, BagReadError) else repr(error)}',
                  file=sys.stderr)
            return 2
        print(f'replay: published {player.published} messages', file=sys.stderr)
        return 1 if player.missing else 0
    return run_node(ros_argv, lambda: rclpy.create_node(NODE_NAME), spin)


if __name__ == '__main__':
    sys.exit(main())
