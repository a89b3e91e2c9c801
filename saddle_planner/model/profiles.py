"""Running the planner without ROS: a speed profile (a `t,speed` CSV) sampled at a fixed rate."""

import math

import numpy as np

from .errors import InputError
from .planner import PlannerOptions, StepPlanner


class ProfileError(InputError):
    """A speed profile file is malformed."""


def read_profile(path):
    """Read a `t,speed` CSV (a header line is optional): sorted (t, speed) pairs."""
    rows = []
    try:
        with open(path, encoding='utf-8') as stream:
            lines = stream.read().splitlines()
    except OSError as error:
        raise ProfileError(f'{path}: cannot read the profile: {error.strerror}') from None
    except UnicodeDecodeError as error:
        raise ProfileError(f'{path}: not UTF-8 text (byte {error.start}); allowed: a `t,speed` '
                           f'CSV saved as UTF-8') from None
    for number, line in enumerate(lines, start=1):
        text = line.strip()
        if not text or text.startswith('#'):
            continue
        fields = [field.strip() for field in text.split(',')]
        if number == 1 and fields[:2] == ['t', 'speed']:
            continue
        if len(fields) != 2:
            raise ProfileError(
                f'{path}:{number}: expected two fields `t,speed`, got {len(fields)}: {text!r}')
        try:
            t, speed = float(fields[0]), float(fields[1])
        except ValueError:
            raise ProfileError(
                f'{path}:{number}: `t,speed` must be numbers, got {text!r}') from None
        if not (math.isfinite(t) and t >= 0.0):
            raise ProfileError(f'{path}:{number}: t = {fields[0]!r}; allowed: a finite t >= 0 s')
        if rows and t < rows[-1][0]:
            raise ProfileError(
                f'{path}:{number}: t = {t} goes back in time (previous row t = {rows[-1][0]})')
        if not (math.isfinite(speed) and speed >= 0.0):
            raise ProfileError(
                f'{path}:{number}: speed = {fields[1]!r}; allowed: a finite speed >= 0 m/s '
                f'(0 = stand)')
        rows.append((t, speed))
    if not rows:
        raise ProfileError(f'{path}: no `t,speed` rows')
    return rows


def run_profile(subject, profile, rate, duration=None, options=PlannerOptions(), progress=None):
    """
    Drive a fresh planner with (t, speed) commands and sample it at `rate` Hz.

    Returns times, values (n, channels), phase (n,), the command results and the planner. A command
    is applied before the sample at its time. `progress(done, total)` is called now and then.
    """
    if duration is None:
        duration = profile[-1][0]
    count = int(math.floor(duration * rate + 1e-9)) + 1
    times = np.arange(count) / rate
    planner = StepPlanner(subject, options)
    values = np.empty((count, planner.row_width))
    phase = np.empty(count, dtype=np.int8)
    results = []
    pending = list(profile)
    next_command = 0
    for i, t in enumerate(times):
        while next_command < len(pending) and pending[next_command][0] <= t + 1e-12:
            results.append((pending[next_command][0], planner.command(pending[next_command][1])))
            next_command += 1
        values[i], phase[i] = planner.sample(float(t))
        if progress is not None and i % 5000 == 0:
            progress(i, count)
    if progress is not None:
        progress(count, count)
    return times, values, phase, results, planner
