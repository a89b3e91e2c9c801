"""
Running the planner without ROS: a speed profile sampled at a fixed rate.

A profile is a CSV of `t,speed` rows, or `t,speed,yaw_rate` rows (rad/s, + turns left; a row
without a yaw rate walks straight), one command each; a header line is optional.
"""

import math

import numpy as np

from .errors import InputError
from .planner import PlannerOptions, StepPlanner


class ProfileError(InputError):
    """A speed profile file is malformed."""


#: The header lines a profile may start with.
HEADERS = (['t', 'speed'], ['t', 'speed', 'yaw_rate'])


def read_profile(path):
    """Read a profile CSV: sorted (t, speed) or (t, speed, yaw_rate) rows, as written."""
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
        if number == 1 and fields in HEADERS:
            continue
        if len(fields) not in (2, 3):
            raise ProfileError(
                f'{path}:{number}: expected two fields `t,speed` or three `t,speed,yaw_rate`, '
                f'got {len(fields)}: {text!r}')
        try:
            numbers = [float(field) for field in fields]
        except ValueError:
            raise ProfileError(
                f'{path}:{number}: `t,speed[,yaw_rate]` must be numbers, got {text!r}') from None
        t, speed = numbers[:2]
        if not (math.isfinite(t) and t >= 0.0):
            raise ProfileError(f'{path}:{number}: t = {fields[0]!r}; allowed: a finite t >= 0 s')
        if rows and t < rows[-1][0]:
            raise ProfileError(
                f'{path}:{number}: t = {t} goes back in time (previous row t = {rows[-1][0]})')
        if not (math.isfinite(speed) and speed >= 0.0):
            raise ProfileError(
                f'{path}:{number}: speed = {fields[1]!r}; allowed: a finite speed >= 0 m/s '
                f'(0 = stand)')
        if len(numbers) == 3 and not math.isfinite(numbers[2]):
            raise ProfileError(
                f'{path}:{number}: yaw_rate = {fields[2]!r}; allowed: a finite yaw rate '
                f'(rad/s, + turns left)')
        rows.append(tuple(numbers))
    if not rows:
        raise ProfileError(f'{path}: no `t,speed` rows')
    return rows


def run_profile(subject, profile, rate, duration=None, options=PlannerOptions(), progress=None):
    """
    Drive a fresh planner with (t, speed[, yaw_rate]) commands and sample it at `rate` Hz.

    Returns times, values (n, channels), phase (n,), the command results and the planner. A command
    is applied before the sample at its time: its speed, then its yaw rate (0 without one), each
    result listed. `progress(done, total)` is called now and then.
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
            at, speed, *yaw_rate = pending[next_command]
            results.append((at, planner.command(speed)))
            results.append((at, planner.command_yaw_rate(yaw_rate[0] if yaw_rate else 0.0)))
            next_command += 1
        values[i], phase[i] = planner.sample(float(t))
        if progress is not None and i % 5000 == 0:
            progress(i, count)
    if progress is not None:
        progress(count, count)
    return times, values, phase, results, planner
