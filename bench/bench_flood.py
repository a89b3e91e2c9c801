#!/usr/bin/env python3
"""
Benchmark the setpoint stream under command floods (issue 8), against the same node unflooded.

For each flood rate (0 = the baseline, same run): the planner node at --rate-hz logging to a
temporary bag; after --settle s a flood process (bench/flood.py) sends target_speed commands at
that rate for --seconds; the node's own com_setpoint stamps (from its bag: exactly what it
published) are measured over the flood window. Figures: worst gap between setpoints, late ticks
(a gap of more than two periods), commands logged. Goal: the stream keeps its period within a
few ticks under any command rate.
Run: .venv/bin/python bench/bench_flood.py [--rates 0,1000,3000,10000] [--seconds 3]
"""

import argparse
import json
import os
import platform
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np

REPO = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..')
sys.path.insert(0, REPO)

from saddle_planner.bag.reader import Bag  # noqa: E402


def run_case(flood_hz, rate_hz, seconds, settle, workdir):
    namespace = f'/flood{os.getpid()}_{flood_hz}'
    bag = os.path.join(workdir, f'flood_{flood_hz}')
    env = dict(os.environ, PYTHONPATH=REPO)
    node = subprocess.Popen(
        [sys.executable, '-m', 'saddle_planner.node.main', '--ros-args', '-r',
         f'__ns:={namespace}', '-p', f'rate_hz:={rate_hz}', '-p', f'log.directory:={bag}',
         '-p', 'command_timeout:=0.0'], env=env, stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL, start_new_session=True)
    time.sleep(settle)
    window_start = time.time_ns()
    sent = ''
    if flood_hz:
        flood = subprocess.run(
            [sys.executable, os.path.join(REPO, 'bench', 'flood.py'),
             f'{namespace}/target_speed', str(flood_hz), str(seconds), '1.2'],
            env=env, capture_output=True, text=True, timeout=seconds + 60)
        sent = flood.stdout.strip()
    else:
        time.sleep(seconds)
    window_end = time.time_ns()
    time.sleep(0.5)
    node.send_signal(signal.SIGINT)
    node.wait(20)
    reader = Bag(bag)
    com = f'{namespace}/com_setpoint'
    stamps = np.array([log for _, _, _, log, _ in reader.messages({com})
                       if window_start <= log <= window_end], dtype=np.int64)
    gaps = np.diff(stamps) * 1e-9
    period = 1.0 / rate_hz
    commands = reader.topics.get(f'{namespace}/target_speed')
    return {'flood_hz': flood_hz, 'setpoints': int(stamps.size),
            'worst_gap_ms': float(gaps.max() * 1e3) if gaps.size else None,
            'p99_gap_ms': float(np.percentile(gaps, 99) * 1e3) if gaps.size else None,
            'late_ticks_pct': float(100.0 * np.mean(gaps > 2 * period)) if gaps.size else None,
            'commands_logged': commands.count if commands else 0, 'flood': sent}


def main():
    """Run every flood rate once; print one line each and a JSON summary."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--rates', default='0,1000,3000,10000')
    parser.add_argument('--rate-hz', type=float, default=1000.0)
    parser.add_argument('--seconds', type=float, default=3.0)
    parser.add_argument('--settle', type=float, default=2.0)
    args = parser.parse_args()
    os.environ.setdefault('ROS_DOMAIN_ID', str(os.getpid() % 90 + 1))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    print(f'machine: {platform.node()} {platform.machine()}, {os.cpu_count()} cores, '
          f'Python {platform.python_version()}; node at {args.rate_hz:g} Hz, logging on')
    results = []
    with tempfile.TemporaryDirectory() as workdir:
        for rate in (int(r) for r in args.rates.split(',')):
            result = run_case(rate, args.rate_hz, args.seconds, args.settle, workdir)
            results.append(result)
            print(f'flood {rate:>6} Hz: worst gap {result["worst_gap_ms"]:7.2f} ms, p99 '
                  f'{result["p99_gap_ms"]:5.2f} ms, late {result["late_ticks_pct"]:.2f} %, '
                  f'{result["setpoints"]} setpoints, {result["commands_logged"]} commands '
                  f'logged  {result["flood"]}', flush=True)
    print(json.dumps(results))


if __name__ == '__main__':
    main()
