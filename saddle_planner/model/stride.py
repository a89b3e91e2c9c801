"""
Steady strides without the planner: consecutive steady steps and their samples.

Below the legs and feasibility (which check two steady steps), above the single step.
"""

import numpy as np

from .gait import gait_parameters, GaitOptions
from .step import CHANNELS, GaitEnd, LEFT, Step, StepStart
from .subject import SubjectParameters


def steady_steps(subject: SubjectParameters, speed: float, count: int = 2,
                 options: GaitOptions = GaitOptions()):
    """`count` consecutive steady steps at `speed`, the first on the left foot, from x = 0."""
    gait = GaitEnd.walking(gait_parameters(subject, speed, options))
    half = gait.step_width / 2.0
    start = StepStart(0.0, LEFT, 0.0, half, -half)
    steps = []
    for _ in range(count):
        step = Step(subject, start, gait, gait)
        steps.append(step)
        start = step.next_start()
    return steps


def sample_steps(steps, times, evaluate=Step.evaluate, width=len(CHANNELS)):
    """
    Evaluate consecutive steps at sorted world times inside them: (n, width), (n,) phase.

    `evaluate(step, times since its start)` gives each step's rows (legs.sample_joints passes
    the evaluation with joints).
    """
    times = np.asarray(times, dtype=float)
    end = steps[-1].start.time + steps[-1].duration
    if times.size and (times[0] < steps[0].start.time or times[-1] > end + 1e-12):
        raise ValueError(f'times {times[0]}..{times[-1]} s fall outside the steps '
                         f'{steps[0].start.time}..{end} s')
    values = np.empty((times.size, width))
    phase = np.empty(times.size, dtype=np.int8)
    edges = [step.start.time for step in steps] + [steps[-1].start.time + steps[-1].duration]
    for i, step in enumerate(steps):
        low = np.searchsorted(times, edges[i])
        high = np.searchsorted(times, edges[i + 1], side='right' if i == len(steps) - 1
                               else 'left')
        if high > low:
            values[low:high], phase[low:high] = evaluate(step, times[low:high] - edges[i])
    return values, phase


def steady_stride(subject, speed, samples=400, options=GaitOptions()):
    """One stride (left step then right step) at `speed`: times, values and phase."""
    steps = steady_steps(subject, speed, 2, options)
    period = steps[0].duration + steps[1].duration
    times = np.linspace(0.0, period, samples)
    values, phase = sample_steps(steps, times)
    return times, values, phase
