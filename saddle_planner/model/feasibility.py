"""
Feasibility: at which speeds a subject has a physical gait (docs/model.md, "Feasibility").

A gait exists (gait.py), its CoM never needs the ground to pull, and the legs can follow a
steady step of it within their reach and ranges of motion (legs.py, on stride.py's steps).
"""

from dataclasses import dataclass
import functools

from .gait import gait_parameters, GaitOptions, GRAVITY, InfeasibleGait
from .legs import step_limits
from .stride import steady_steps
from .subject import PAPER_SPEEDS, SPEED_SPAN, SubjectParameters


def leg_feasibility(subject, speed, options):
    """
    Return None if the legs can follow a steady step at `speed`, else the reason.

    One step holds both legs over half a stride each: the steady gait is symmetric, so the
    other half of each leg's stride is the other leg's in this step.
    """
    reasons = step_limits(steady_steps(subject, speed, 1, options)[0])
    return f'speed {speed:.3f} m/s: {reasons[0]}' if reasons else None


@dataclass(frozen=True)
class FeasibleRange:
    """The speeds at which this subject has a physical gait under the options."""

    low: float
    high: float
    reason_low: str
    reason_high: str


def gait_feasibility(subject, speed, options=GaitOptions()):
    """Return None if the gait at `speed` is physical, else the reason it is not."""
    try:
        gait = gait_parameters(subject, speed, options)
    except InfeasibleGait as error:
        return str(error)
    limit = (1.0 - options.acceleration_margin) * GRAVITY
    if gait.max_downward_acceleration > limit:
        return (f'speed {speed:.3f} m/s: downward CoM acceleration '
                f'{gait.max_downward_acceleration:.3f} m/s^2 exceeds {limit:.3f} m/s^2 '
                f'((1 - {options.acceleration_margin}) g)')
    if options.check_legs:
        return leg_feasibility(subject, speed, options)
    return None


@functools.lru_cache(maxsize=64)
def feasible_speed_range(subject: SubjectParameters,
                         options: GaitOptions = GaitOptions()) -> FeasibleRange:
    """Find the feasible speeds inside SPEED_SPAN (0.01 m/s grid scan, then bisection)."""
    low, high = SPEED_SPAN
    count = int(round((high - low) / 0.01))
    grid = [low + (high - low) * i / count for i in range(count + 1)]
    ok = [gait_feasibility(subject, v, options) is None for v in grid]
    if not any(ok):
        raise InfeasibleGait(
            f'subject {subject.name!r}: no feasible speed in {SPEED_SPAN} m/s; at '
            f'{PAPER_SPEEDS[0]} m/s: {gait_feasibility(subject, PAPER_SPEEDS[0], options)}')
    # The longest run of feasible grid points.
    best, start = (0, 0), None
    for i, flag in enumerate(ok + [False]):
        if flag and start is None:
            start = i
        if not flag and start is not None:
            if i - start > best[1] - best[0]:
                best = (start, i)
            start = None
    first, last = best[0], best[1] - 1

    def edge(feasible, infeasible):
        # The reason is told at the first infeasible grid point, not at the bisected edge,
        # where the figure would equal its limit to the printed digits.
        reason = gait_feasibility(subject, infeasible, options)
        for _ in range(40):
            middle = (feasible + infeasible) / 2.0
            if gait_feasibility(subject, middle, options) is None:
                feasible = middle
            else:
                infeasible = middle
        return feasible, reason

    if first == 0:
        v_low, why_low = low, f'the planner does not walk slower than {low} m/s'
    else:
        v_low, why_low = edge(grid[first], grid[first - 1])
    if last == len(grid) - 1:
        v_high, why_high = high, f'the planner does not walk faster than {high} m/s'
    else:
        v_high, why_high = edge(grid[last], grid[last + 1])
    return FeasibleRange(v_low, v_high, why_low, why_high)
