#!/usr/bin/env python3
"""
Benchmark the planner node's setpoint stream against baselines measured in the same run.

For each rate: the planner node (each executor) and, as baselines, a bare rclpy timer publishing
the same three PoseStamped and this VM's floor (a plain Python sleep loop, no ROS). A subscriber
in another process records the com_setpoint stamps. Figures: achieved rate, period error
p50/p99/max, late ticks (a gap of more than two periods: one period late), CPU per tick.
Node variants: logging on (each executor) and off, the realtime.* parameters, and without
gc.freeze; a helper process commands 1.0 / 1.4 m/s alternately every 2 s (--speed-change).
Targets (issue 10), at 1 kHz with logging on and the speed changes: late ticks <= 1.5x the bare
timer's and <= the floor + 0.1 percentage points; logging <= +10 % CPU and no added late ticks.
Issue 12: joint setpoints add <= 15 % CPU per tick (joints.enabled true against false).
Issue 20: the default node (which asks for SCHED_FIFO 50) late <= 1.5x bare + 0.05 pp.
Issue 21: a per-side gait (subject.*_asymmetry) against the default, in the same run; with
--yaw-rate R every variant also turns (R rad/s, left and right alternately every 2 s).
Run: .venv/bin/python bench/bench_node.py [--seconds 30] [--rates 500,1000] [--only TEXT]
"""

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np

REPO = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..')
TICKS = os.sysconf('SC_CLK_TCK')

BARE = r"""
import math, sys, time, rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
rclpy.init()
node = Node('bare_timer', namespace=sys.argv[2])
qos = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE)
pubs = [node.create_publisher(PoseStamped, n, qos)
        for n in ('com_setpoint', 'left_foot_setpoint', 'right_foot_setpoint')]
msgs = [PoseStamped() for _ in pubs]
def tick():
    stamp = node.get_clock().now().to_msg()
    for pub, msg in zip(pubs, msgs):
        msg.header.stamp = stamp
        msg.pose.position.x += 0.001
        msg.pose.orientation.y, msg.pose.orientation.w = math.sin(0.1), math.cos(0.1)
        pub.publish(msg)
node.create_timer(1.0 / float(sys.argv[1]), tick)
executor = SingleThreadedExecutor()
executor.add_node(node)
try:
    while rclpy.ok():
        executor.spin_once(timeout_sec=0.2)
except KeyboardInterrupt:
    pass
"""

FLOOR = r"""
import json, sys, time
period, seconds = 1.0 / float(sys.argv[1]), float(sys.argv[2])
stamps, deadline, end = [], time.monotonic(), time.monotonic() + seconds
while time.monotonic() < end:
    wait = deadline - time.monotonic()
    if wait > 0:
        time.sleep(wait)
    stamps.append(time.monotonic())
    deadline += period
json.dump(stamps, open(sys.argv[3], 'w'))
"""

TIMER_ONLY = r"""
import sys, time, rclpy
from rclpy.executors import SingleThreadedExecutor
rclpy.init()
node = rclpy.create_node('timer_drift')
count = [0]
node.create_timer(float(sys.argv[1]), lambda: count.__setitem__(0, count[0] + 1))
executor = SingleThreadedExecutor()
executor.add_node(node)
start = time.monotonic()
while time.monotonic() - start < 3.0:
    executor.spin_once(timeout_sec=0.2)
print(count[0] / (time.monotonic() - start))
"""

SUBSCRIBER = r"""
import json, sys, time, rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
rclpy.init()
node = Node('bench_subscriber', namespace=sys.argv[1])
stamps = []
qos = QoSProfile(depth=100, history=HistoryPolicy.KEEP_LAST,
                 reliability=ReliabilityPolicy.RELIABLE)
node.create_subscription(PoseStamped, 'com_setpoint', lambda m: stamps.append(
    m.header.stamp.sec + m.header.stamp.nanosec * 1e-9), qos)
executor = SingleThreadedExecutor()
executor.add_node(node)
end = None
while rclpy.ok():
    executor.spin_once(timeout_sec=0.05)
    if stamps and end is None:
        end = time.monotonic() + float(sys.argv[2]) + 1.0   # count after the first message
        first = len(stamps)
    if end is not None and time.monotonic() > end:
        break
json.dump(stamps[first:], open(sys.argv[3], 'w'))
"""


def descendants(pid):
    """Return pid and every live process below it (the node's bag writer process too)."""
    found, pending = [], [pid]
    while pending:
        current = pending.pop()
        found.append(current)
        try:
            for task in os.listdir(f'/proc/{current}/task'):
                with open(f'/proc/{current}/task/{task}/children') as stream:
                    pending.extend(int(child) for child in stream.read().split())
        except OSError:
            pass
    return found


def cpu_seconds(pid):
    """Return the CPU time (s) of the process and its live descendants."""
    total = 0
    for process in descendants(pid):
        try:
            with open(f'/proc/{process}/stat') as stream:
                fields = stream.read().rsplit(')', 1)[1].split()
        except OSError:
            continue
        total += int(fields[11]) + int(fields[12])
    return total / TICKS


def figures(stamps, rate, seconds):
    stamps = np.asarray(stamps)
    period = 1.0 / rate
    gaps = np.diff(stamps)
    error = np.abs(gaps - period)
    return {
        'rate': (len(stamps) - 1) / (stamps[-1] - stamps[0]),
        'p50_ms': float(np.percentile(error, 50) * 1e3),
        'p99_ms': float(np.percentile(error, 99) * 1e3),
        'max_ms': float(error.max() * 1e3),
        'late': int((gaps > 2 * period).sum()),
        'late_pct': float(100.0 * (gaps > 2 * period).sum() / max(len(gaps), 1)),
        'ticks': len(stamps),
    }


def run_publisher(command, namespace, rate, seconds, env, workdir):
    out = os.path.join(workdir, 'stamps.json')
    publisher = subprocess.Popen(command, env=env, cwd=workdir, stdout=subprocess.DEVNULL,
                                 stderr=subprocess.DEVNULL, start_new_session=True)
    subscriber = subprocess.Popen([sys.executable, '-c', SUBSCRIBER, namespace, str(seconds),
                                   out], env=env, cwd=workdir)
    time.sleep(3.0)                                  # start-up and discovery
    cpu_start, wall_start = cpu_seconds(publisher.pid), time.monotonic()
    subscriber.wait(timeout=seconds + 60)
    cpu = cpu_seconds(publisher.pid) - cpu_start
    wall = time.monotonic() - wall_start
    publisher.send_signal(signal.SIGINT)
    try:
        publisher.wait(10)
    except subprocess.TimeoutExpired:
        os.killpg(publisher.pid, signal.SIGKILL)
    result = figures(json.load(open(out)), rate, seconds)
    result['cpu_pct'] = 100.0 * cpu / wall
    result['cpu_us_per_tick'] = 1e6 * cpu / (wall * rate)
    return result


SPEED_CHANGER = r"""
import sys, time, rclpy
from std_msgs.msg import Float64
from rclpy.qos import QoSProfile, ReliabilityPolicy
rclpy.init()
node = rclpy.create_node('bench_speed_changer')
publisher = node.create_publisher(Float64, sys.argv[1], QoSProfile(
    depth=10, reliability=ReliabilityPolicy.RELIABLE))
period, speeds, i = float(sys.argv[2]), tuple(float(v) for v in sys.argv[3].split(',')), 0
try:
    while rclpy.ok():
        publisher.publish(Float64(data=speeds[i % 2]))
        i += 1
        time.sleep(period)
except KeyboardInterrupt:
    pass
"""

#: A node process whose gc.freeze() at activation does nothing (to measure what it buys).
NO_GC_FREEZE = ('import gc, sys; gc.freeze = lambda: None; '
                'from saddle_planner.node.main import main; sys.exit(main())')


def node_variants(rate, executors):
    """Return {name: command} of the planner node runs (logging on unless said otherwise)."""
    base = ['--ros-args', '-r', '__ns:=/bench', '-p', f'rate_hz:={rate}', '-p',
            'initial_speed:=1.2', '-p', 'command_timeout:=0.0']
    module = [sys.executable, '-m', 'saddle_planner.node.main']
    cpu = sorted(os.sched_getaffinity(0))[-1]
    variants = {}
    for executor in executors:
        variants[f'planner node, {executor}, log on'] = module + base + [
            '-p', f'executor:={executor}']
    variants['planner node, log off'] = module + base + ['-p', 'log.enabled:=false']
    # A per-side gait (issue 21): every step planned with its side's shape, legs checked.
    variants[f'planner node, {executors[0]}, log on, per side'] = module + base + [
        '-p', 'subject.step_length_asymmetry:=-0.18', '-p', 'subject.stance_asymmetry:=0.04',
        '-p', 'subject.swing_clearance_asymmetry:=0.004', '-p',
        'subject.heel_strike_angle_asymmetry:=0.08', '-p', f'executor:={executors[0]}']
    # Joint setpoints (issue 12): the same runs without them, for the same-run ratio.
    variants['planner node, log on, joints off'] = module + base + ['-p', 'joints.enabled:=false']
    variants['planner node, log off, joints off'] = module + base + [
        '-p', 'log.enabled:=false', '-p', 'joints.enabled:=false']
    # The default tries SCHED_FIFO 50 (issue 20); the normal scheduler as the node ran before.
    variants['planner node, log on, realtime.priority 0'] = module + base + [
        '-p', 'realtime.priority:=0']
    variants[f'planner node, log on, FIFO 50 + CPU {cpu} + mlockall'] = module + base + [
        '-p', 'realtime.priority:=50', '-p', f'realtime.cpu:={cpu}', '-p',
        'realtime.lock_memory:=true']
    variants['planner node, log on, no gc.freeze'] = [
        sys.executable, '-c', NO_GC_FREEZE] + base
    return variants


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--seconds', type=float, default=30.0)
    parser.add_argument('--rates', default='500,1000')
    parser.add_argument('--executors', default='single_threaded,events')
    parser.add_argument('--yaw-rate', type=float, default=0.0,
                        help='also turn: command this yaw rate (rad/s), left and right '
                             'alternately every 2 s (0: walk straight)')
    parser.add_argument('--speed-change', type=float, default=2.0,
                        help='command 1.0 / 1.4 m/s alternately this often (s); 0: never')
    parser.add_argument('--only', default='', help='run only node variants containing this')
    args = parser.parse_args()
    env = dict(os.environ, ROS_DOMAIN_ID=os.environ.get('ROS_DOMAIN_ID', '97'),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               PYTHONPATH=REPO + os.pathsep + os.environ.get('PYTHONPATH', ''))
    commit = subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], cwd=REPO,
                            capture_output=True, text=True).stdout.strip()
    print(f'machine: {os.cpu_count()} cores, {os.uname().release}, Python '
          f'{sys.version.split()[0]}; commit {commit}; {args.seconds:g} s per run; speed '
          f'change every {args.speed_change:g} s')
    header = (f'{"what":46} {"rate":>8} {"err p50":>8} {"p99":>7} {"max":>7} {"late":>6} '
              f'{"late %":>7} {"CPU %":>6} {"us/tick":>8}')
    print('\nrclpy timer alone (3 s each): period -> achieved rate')
    for period in (0.01, 0.005, 0.002, 0.001):
        achieved = float(subprocess.run([sys.executable, '-c', TIMER_ONLY, str(period)],
                                        env=env, capture_output=True, text=True).stdout)
        print(f'  {period * 1e3:5.1f} ms: {achieved:7.1f} Hz (asked {1 / period:6.1f}), '
              f'{1e3 / achieved:.3f} ms per period')
    results = {}
    changer = None
    if args.speed_change > 0:
        changer = subprocess.Popen([sys.executable, '-c', SPEED_CHANGER, '/bench/target_speed',
                                    str(args.speed_change), '1.0,1.4'], env=env)
    turner = None
    if args.yaw_rate > 0:                   # issue 21: turning left and right, every 2 s
        turner = subprocess.Popen([sys.executable, '-c', SPEED_CHANGER,
                                   '/bench/target_yaw_rate', '2.0',
                                   f'{args.yaw_rate},{-args.yaw_rate}'], env=env)
    try:
        with tempfile.TemporaryDirectory() as workdir:
            for rate in [float(r) for r in args.rates.split(',')]:
                print(f'\n{rate:g} Hz\n{header}')
                floor_out = os.path.join(workdir, 'floor.json')
                subprocess.run([sys.executable, '-c', FLOOR, str(rate), str(args.seconds),
                                floor_out], check=True)
                floor_name, bare_name = ('floor: python sleep loop, no ROS',
                                         'baseline: bare rclpy timer, 3 poses')
                rows = {floor_name: dict(
                    figures(json.load(open(floor_out)), rate, args.seconds),
                    cpu_pct=float('nan'), cpu_us_per_tick=float('nan'))}
                rows[bare_name] = run_publisher(
                    [sys.executable, '-c', BARE, str(rate), '/bare'], '/bare', rate,
                    args.seconds, env, workdir)
                for name, command in node_variants(rate, args.executors.split(',')).items():
                    if args.only in name:
                        rows[name] = run_publisher(command, '/bench', rate, args.seconds, env,
                                                   workdir)
                for name, row in rows.items():
                    print(f'{name:46} {row["rate"]:8.1f} {row["p50_ms"]:8.3f} '
                          f'{row["p99_ms"]:7.3f} {row["max_ms"]:7.2f} {row["late"]:6d} '
                          f'{row["late_pct"]:7.3f} {row["cpu_pct"]:6.1f} '
                          f'{row["cpu_us_per_tick"]:8.1f}')
                bare, floor = rows[bare_name], rows[floor_name]
                print(f'  targets: late <= 1.5x bare ({1.5 * bare["late_pct"]:.3f} %) and <= '
                      f'floor + 0.1 pp ({floor["late_pct"] + 0.1:.3f} %)')
                for name, row in rows.items():
                    if name.startswith('planner'):
                        ratio = row['late_pct'] / bare['late_pct'] if bare['late_pct'] else \
                            float('inf')
                        print(f'  {name}: late {row["late_pct"]:.3f} % = {ratio:.2f}x bare, '
                              f'floor {"+" if row["late_pct"] >= floor["late_pct"] else "-"}'
                              f'{abs(row["late_pct"] - floor["late_pct"]):.3f} pp; CPU per '
                              f'tick {row["cpu_us_per_tick"] / bare["cpu_us_per_tick"]:.2f}x '
                              f'bare')
                on = rows.get(f'planner node, {args.executors.split(",")[0]}, log on')
                off = rows.get('planner node, log off')
                if on and off:
                    print(f'  logging costs {on["cpu_pct"] - off["cpu_pct"]:+.1f} CPU points '
                          f'({100 * (on["cpu_pct"] / off["cpu_pct"] - 1):+.1f} % of the node) '
                          f'and {on["late_pct"] - off["late_pct"]:+.3f} pp late ticks')
                results[rate] = rows
    finally:
        for helper in (changer, turner):
            if helper is not None:
                helper.send_signal(signal.SIGINT)
                helper.wait(10)
    return results


if __name__ == '__main__':
    main()
