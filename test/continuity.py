"""The exact-step continuity check shared by the model tests: velocity jumps show at any rate."""

import numpy as np

from saddle_planner.model import PlannerOptions, StepPlanner
from saddle_planner.model.planner import HANDOVER_MARGIN
from saddle_planner.model.step import (CHANNELS, COM_X, COM_Y, COM_Z, LEFT_X, LEFT_Z, RIGHT_X,
                                       RIGHT_Z)
from saddle_planner.model.stride import sample_steps

#: Position channels (CoM and both feet, pitch included; not the velocities).
POSITIONS = [CHANNELS.index(name) for name in CHANNELS[:14] if '_v' not in name]


def planned_steps(subject, commands, samples, rate=4000.0, options=None):
    """Drive a planner with {sample index: speed} at `rate`; return the steps it planned."""
    planner = StepPlanner(subject) if options is None else StepPlanner(subject, options)
    steps = []
    for i in range(samples):
        if i in commands:
            planner.command(commands[i])
        planner.sample(i / rate)
        step = getattr(planner.current, 'step', None)
        if step is not None and (not steps or steps[-1] is not step):
            steps.append(step)
    return steps


def velocity_jump_ratio(subject, steps):
    """
    Largest velocity change between samples at 16 kHz over that at 4 kHz, per position channel.

    A velocity jump J shows as J at any rate, a finite acceleration shrinks with the sample
    interval (ratio 0.25); below 0.4 everywhere: position and velocity are continuous. Also
    checks that neither heel nor toe goes below the ground. Returns (ratio, values at 16 kHz).
    """
    start, end = steps[0].start.time, steps[-1].start.time + steps[-1].duration
    largest = {}
    for rate in (4000.0, 16000.0):
        values, _ = sample_steps(steps, np.arange(start, end, 1.0 / rate),
                                 lambda step, tau: step.evaluate(tau))   # any step kind
        largest[rate] = np.abs(np.diff(np.diff(values[:, POSITIONS], axis=0), axis=0)).max(
            axis=0) * rate
    d = subject.foot_cor_distance
    for z, pitch in ((8, 9), (12, 13)):
        assert (values[:, z] + d * np.sin(values[:, pitch])).min() > -1e-9
        assert (values[:, z] - d * np.sin(values[:, pitch])).min() > -1e-9
    fine, coarse = largest[16000.0], largest[4000.0]
    ratio = np.divide(fine, coarse, out=np.zeros_like(fine), where=coarse > 0.0)
    return dict(zip([CHANNELS[c] for c in POSITIONS], ratio))


#: The channels a hand-over between plans may not make jump: the CoM and both feet's x and z.
HANDOVER_POSITIONS = [COM_X, COM_Y, COM_Z, LEFT_X, LEFT_Z, RIGHT_X, RIGHT_Z]


def walking_planner(subject, speed=1.2, margin=HANDOVER_MARGIN):
    """Return a planner commanded to `speed` and sampled at its first step's start."""
    planner = StepPlanner(subject, PlannerOptions(handover_margin=margin))
    planner.command(speed, 0.0)
    planner.sample(margin)                  # the first step starts a margin after the command
    return planner
