"""The exact-step continuity check shared by the model tests: velocity jumps show at any rate."""

import numpy as np

from saddle_planner.model import PlannedStep, PlannerOptions, StepPlanner
from saddle_planner.model.planner import HANDOVER_MARGIN
from saddle_planner.model.step import (CHANNELS, COM_X, COM_Y, COM_Z, LEFT_X, LEFT_Z, RIGHT_X,
                                       RIGHT_Z)
from saddle_planner.model.stride import sample_steps

#: Position channels (CoM and both feet, pitch included; not the velocities).
POSITIONS = [CHANNELS.index(name) for name in CHANNELS[:14] if '_v' not in name]
#: ... and the headings of the path at the CoM and the feet (turning.py).
TURNING_POSITIONS = POSITIONS + [CHANNELS.index(name) for name in CHANNELS if 'yaw' in name]


def planned_segments(subject, commands, samples, rate=4000.0, options=None):
    """
    Drive a planner with {sample index: speed, or (speed, yaw rate)} at `rate`.

    Return the PlannedSteps it played, in order.
    """
    planner = StepPlanner(subject) if options is None else StepPlanner(subject, options)
    segments = []
    for i in range(samples):
        if i in commands:
            speed, *yaw_rate = np.atleast_1d(commands[i]).tolist()
            planner.command(speed)
            if yaw_rate:
                planner.command_yaw_rate(yaw_rate[0])
        planner.sample(i / rate)
        current = planner.current
        if isinstance(current, PlannedStep) and (not segments or segments[-1] is not current):
            segments.append(current)
    return segments


def planned_steps(subject, commands, samples, rate=4000.0, options=None):
    """Drive a planner with {sample index: speed} at `rate`; return the steps it planned."""
    return [segment.step for segment in planned_segments(subject, commands, samples, rate,
                                                         options)]


def sample_segments(segments, times):
    """Evaluate consecutive PlannedSteps exactly (not on their grid) at sorted world times."""
    values = np.empty((len(times), len(CHANNELS)))
    phase = np.empty(len(times), dtype=np.int8)
    for i, segment in enumerate(segments):
        low = np.searchsorted(times, segment.start_time)
        high = np.searchsorted(times, segment.end_time,
                               side='right' if i == len(segments) - 1 else 'left')
        if high > low:
            values[low:high], phase[low:high] = segment.exact(times[low:high]
                                                              - segment.start_time)
    return values, phase


def velocity_jump_ratio(subject, steps, positions=POSITIONS):
    """
    Largest velocity change between samples at 16 kHz over that at 4 kHz, per position channel.

    A velocity jump J shows as J at any rate, a finite acceleration shrinks with the sample
    interval (ratio 0.25); below 0.4 everywhere: position and velocity are continuous. Also
    checks that neither heel nor toe goes below the ground. `steps`: Steps (their unrolled
    rows), or PlannedSteps (laid onto their path, evaluated exactly). Returns the ratios.
    """
    planned = isinstance(steps[0], PlannedStep)
    start, end = ((steps[0].start_time, steps[-1].end_time) if planned else
                  (steps[0].start.time, steps[-1].start.time + steps[-1].duration))
    largest = {}
    for rate in (4000.0, 16000.0):
        times = np.arange(start, end, 1.0 / rate)
        values, _ = (sample_segments(steps, times) if planned else
                     sample_steps(steps, times, lambda step, tau: step.evaluate(tau)))
        largest[rate] = np.abs(np.diff(np.diff(values[:, positions], axis=0), axis=0)).max(
            axis=0) * rate
    d = subject.foot_cor_distance
    for z, pitch in ((8, 9), (12, 13)):
        assert (values[:, z] + d * np.sin(values[:, pitch])).min() > -1e-9
        assert (values[:, z] - d * np.sin(values[:, pitch])).min() > -1e-9
    fine, coarse = largest[16000.0], largest[4000.0]
    ratio = np.divide(fine, coarse, out=np.zeros_like(fine), where=coarse > 0.0)
    return dict(zip([CHANNELS[c] for c in positions], ratio))


#: The channels a hand-over between plans may not make jump: the CoM and both feet's x and z.
HANDOVER_POSITIONS = [COM_X, COM_Y, COM_Z, LEFT_X, LEFT_Z, RIGHT_X, RIGHT_Z]


def walking_planner(subject, speed=1.2, margin=HANDOVER_MARGIN):
    """Return a planner commanded to `speed` and sampled at its first step's start."""
    planner = StepPlanner(subject, PlannerOptions(handover_margin=margin))
    planner.command(speed, 0.0)
    planner.sample(margin)                  # the first step starts a margin after the command
    return planner
