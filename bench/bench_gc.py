#!/usr/bin/env python3
"""
Measure garbage collection in the planner node while it ticks, and whether it makes ticks late.

Runs the node (1 kHz, logging on) in a child process with gc.callbacks recording every
collection and the tick function recording when each tick began; then reports collections per
generation during ticking (count, rate, median and worst duration) and how many late ticks (a
gap of more than two periods) had a collection inside them. With `--no-freeze` gc.freeze() at
activation does nothing, for comparison in the same run.
Run: .venv/bin/python bench/bench_gc.py [--seconds 15]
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

INSTRUMENTED = r"""
import atexit, gc, json, sys, time
out, freeze = sys.argv.pop(1), sys.argv.pop(1) == 'freeze'
if not freeze:
    gc.freeze = lambda: None
from saddle_planner.node import planner_node
events, ticks, clock = [], [], time.monotonic
gc.callbacks.append(lambda phase, info: events.append((clock(), phase, info['generation'])))
tick = planner_node.PlannerNode._tick
def timed_tick(self):
    ticks.append(clock())
    tick(self)
planner_node.PlannerNode._tick = timed_tick
atexit.register(lambda: json.dump({'events': events, 'ticks': ticks}, open(out, 'w')))
from saddle_planner.node.main import main
sys.exit(main())
"""


def run(freeze, seconds, env, workdir):
    out = os.path.join(workdir, f'gc_{freeze}.json')
    process = subprocess.Popen(
        [sys.executable, '-c', INSTRUMENTED, out, freeze, '--ros-args', '-r', '__ns:=/gc',
         '-p', 'rate_hz:=1000.0', '-p', 'command_timeout:=0.0'], env=env, cwd=workdir,
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(seconds + 2.0)
    process.send_signal(signal.SIGINT)
    process.wait(30)
    data = json.load(open(out))
    ticks = np.asarray(data['ticks'])
    first, last = ticks[0], ticks[-1]
    gaps = np.diff(ticks)
    late = [(ticks[i], ticks[i + 1]) for i in np.nonzero(gaps > 0.002)[0]]
    starts, durations = {}, {0: [], 1: [], 2: []}
    hits = 0
    for when, phase, generation in data['events']:
        if phase == 'start':
            starts[generation] = when
        elif generation in starts:
            begin = starts.pop(generation)
            if first <= begin <= last:
                durations[generation].append(when - begin)
                hits += any(a - 0.001 <= begin <= b for a, b in late)
    return ticks, late, durations, hits


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--seconds', type=float, default=15.0)
    args = parser.parse_args()
    env = dict(os.environ, ROS_DOMAIN_ID=os.environ.get('ROS_DOMAIN_ID', '95'),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               PYTHONPATH=REPO + os.pathsep + os.environ.get('PYTHONPATH', ''))
    print(f'machine: {os.cpu_count()} cores, Python {sys.version.split()[0]}; node at 1 kHz, '
          f'logging on, {args.seconds:g} s')
    with tempfile.TemporaryDirectory() as workdir:
        for freeze in ('freeze', 'no-freeze'):
            ticks, late, durations, hits = run(freeze, args.seconds, env, workdir)
            span = ticks[-1] - ticks[0]
            print(f'\ngc.freeze at activation: {"yes" if freeze == "freeze" else "no"}; '
                  f'{len(ticks)} ticks, {len(late)} late ({100 * len(late) / len(ticks):.3f} %),'
                  f' {hits} of them with a collection inside')
            for generation, values in durations.items():
                values = np.asarray(values) * 1e6
                if values.size:
                    print(f'  generation {generation}: {values.size} collections '
                          f'({values.size / span:.1f}/s), median {np.median(values):.0f} us, '
                          f'max {values.max():.0f} us')
                else:
                    print(f'  generation {generation}: none while ticking')


if __name__ == '__main__':
    main()
