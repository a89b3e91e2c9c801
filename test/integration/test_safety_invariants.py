"""
The safety direction of every limit, on random command sequences through the real planner.

No command, parameter change or limit makes the person walk faster than commanded by more than
0.05 m/s, step longer than the subject's law at the step's speeds, or turn a joint outside its
range (README, "What bad input gets"). Speeds ramp by at most `max_speed_change_per_step` a
step, so a slower command slows the walk over a few steps: "faster than commanded" is judged
on what each new step aims at, and the CoM's speed is held to the speeds its step blends.
"""

import math

import numpy as np

from saddle_planner.model import PlannerOptions, StepPlanner, SubjectParameters
from saddle_planner.model.legs import JOINT_ANGLES, LIMIT_KEYS
from saddle_planner.model.planner import SLOW_COMMAND_TOLERANCE
from saddle_planner.model.step import COM_VX

COMMANDS = 10_000
SAMPLE_RATE = 50.0          # Hz: every planned step is sampled many times over


def random_sequence(rng, feasible):
    """Yield (time step, action, value): speed commands, limit changes and stops."""
    for _ in range(COMMANDS):
        dt = float(rng.choice([0.02, 0.1, 0.3, 0.8, 2.0]))
        roll = rng.random()
        if roll < 0.08:
            yield dt, 'stop', 0.0
        elif roll < 0.14:
            low = float(rng.uniform(feasible.low, feasible.high))
            high = float(rng.uniform(low, feasible.high))
            yield dt, 'limits', (low if rng.random() < 0.7 else None,
                                 high if rng.random() < 0.7 else None)
        elif roll < 0.17:
            yield dt, 'speed', float(rng.choice([math.nan, math.inf, -0.5, 5.0]))
        else:
            yield dt, 'speed', float(rng.uniform(0.0, 2.6))


def test_random_commands_never_walk_faster_step_longer_or_leave_a_joint_range():
    subject = SubjectParameters()
    rng = np.random.default_rng(1)
    planner = StepPlanner(subject, PlannerOptions(joints=True))
    lows = np.array([getattr(subject, low) for low, _ in LIMIT_KEYS] * 2)
    highs = np.array([getattr(subject, high) for _, high in LIMIT_KEYS] * 2)
    t, last, steps, samples = 0.0, None, 0, 0
    commanded = 0.0         # the latest command the planner accepted or clamped
    for dt, action, value in random_sequence(rng, planner.feasible):
        before_action = planner.target_speed
        if action == 'stop':
            planner.command(0.0, t)
            commanded = 0.0
        elif action == 'limits':
            try:
                planner.set_limits(*value, now=t)
            except ValueError:
                pass                        # refused: the limits stay as they were
        else:
            result = planner.command(value, t)
            if result.status != 'rejected':
                commanded = value
        assert planner.target_speed <= commanded + SLOW_COMMAND_TOLERANCE + 1e-9
        for tick in np.arange(t, t + dt, 1.0 / SAMPLE_RATE):
            row, _ = planner.sample(float(tick))
            samples += 1
            angles = row[JOINT_ANGLES][:len(lows)]          # the legs' 8 (then the pelvis)
            assert np.all(angles >= lows - 1e-6) and np.all(angles <= highs + 1e-6), (tick, row)
            step = getattr(planner.current, 'step', None)
            if step is None:
                continue
            top = max(step.before.speed, step.after.speed)
            assert row[COM_VX] <= top + 1e-9
            if step is not last:
                last, steps = step, steps + 1
                # The new step aims no faster than the target it was planned for (the target
                # before or after this command) unless it is still slowing from a faster walk,
                # and no target is faster than the command plus the tolerance.
                target = max(before_action, planner.target_speed)
                assert step.after.speed <= max(step.before.speed, target) + 1e-9
                # Foot to foot, a step is never longer than the law at its faster end.
                assert step.travel <= subject.step_length(top) + 1e-9
        t += dt
    assert samples > 100_000 and steps > 1000
