"""
The step planner: a world-frame sequence of steps fed by a commanded speed.

Stateful but pure (no ROS, no clock): the caller passes times. A command takes effect at the
next step boundary (at once when standing). Each step is planned once, vectorised, on a fixed
grid; a sample is a linear lookup into that grid, cheap enough for a 1 kHz control loop.
"""

from collections import OrderedDict
from dataclasses import dataclass, field, replace
import math

import numpy as np

from .gait import feasible_speed_range, gait_parameters, GaitOptions
from .step import (CHANNELS, COM_X, CYCLE, GaitEnd, LEFT, LEFT_X, LEFT_Y, RIGHT_X, RIGHT_Y,
                   SPEED, STANDING, Step, StepStart)
from .subject import SubjectParameters

ACCEPTED, CLAMPED, REJECTED = 'accepted', 'clamped', 'rejected'


@dataclass(frozen=True)
class PlannerOptions:
    """How the planner turns commands into steps."""

    gait: GaitOptions = field(default_factory=GaitOptions)
    #: Walking speed limits (m/s); None: the subject's feasible range. Clamped into that range.
    min_speed: float = None
    max_speed: float = None
    #: Largest change of step speed from one step to the next (m/s).
    max_speed_change_per_step: float = 0.4
    #: Grid on which each step is planned (Hz).
    sample_rate: float = 1000.0
    #: Support foot of the first step from standing.
    first_support: int = LEFT

    def __post_init__(self):
        for name in ('min_speed', 'max_speed'):
            value = getattr(self, name)
            if value is not None and not (isinstance(value, float) and math.isfinite(value)
                                          and value > 0.0):
                raise ValueError(f'{name}: {value!r}; allowed: a finite float > 0 (m/s), or None')
        change = self.max_speed_change_per_step
        if not (isinstance(change, float) and 0.0 < change <= 2.0):
            raise ValueError(
                f'max_speed_change_per_step: {change!r}; allowed: a float in (0, 2] m/s')
        if not (isinstance(self.sample_rate, float) and 50.0 <= self.sample_rate <= 10000.0):
            raise ValueError(
                f'sample_rate: {self.sample_rate!r}; allowed: a float in [50, 10000] Hz')
        if self.first_support not in (LEFT, -LEFT):
            raise ValueError(f'first_support: {self.first_support!r}; allowed: 1 (left), -1')


@dataclass(frozen=True)
class CommandResult:
    """What the planner made of a commanded speed."""

    requested: float
    applied: float      # the speed the planner now aims at (the previous one if rejected)
    status: str         # ACCEPTED, CLAMPED or REJECTED
    reason: str = ''


class PlannedStep:
    """
    A step sampled on a grid, with a constant-time lookup.

    The grid is planned relative to the support foot and cached: at constant speed every step is
    the one before it moved forward, so after the first two steps planning is a cache hit plus a
    shift of the x channels.
    """

    _grids = OrderedDict()
    _grid_cache_size = 64

    def __init__(self, step: Step, sample_rate: float):
        self.step = step
        self.start_time = step.start.time
        self.end_time = step.start.time + step.duration
        self.rate = sample_rate
        self.times, relative, self.phase, self._slopes = self._grid(step, sample_rate)
        values = relative.copy()
        for column in (COM_X, LEFT_X, RIGHT_X):
            values[:, column] += step.start.support_x
        self.values = values
        self._last = len(self.times) - 2

    @classmethod
    def _grid(cls, step, sample_rate):
        start = step.start
        key = (step.subject, step.before, step.after, start.support_side, start.support_y,
               start.other_y, sample_rate)
        grid = cls._grids.get(key)
        if grid is not None:
            cls._grids.move_to_end(key)
            return grid
        count = int(math.floor(step.duration * sample_rate)) + 1
        times = np.arange(count) / sample_rate
        if times[-1] < step.duration - 1e-9:
            times = np.append(times, step.duration)
        else:
            times[-1] = step.duration
        values, phase = step.evaluate(times)
        for column in (COM_X, LEFT_X, RIGHT_X):
            values[:, column] -= start.support_x
        slopes = np.diff(values, axis=0) / np.diff(times)[:, None]
        for array in (times, values, phase, slopes):
            array.flags.writeable = False
        grid = cls._grids[key] = (times, values, phase, slopes)
        if len(cls._grids) > cls._grid_cache_size:
            cls._grids.popitem(last=False)
        return grid

    def lookup(self, t: float):
        """Return the interpolated channels (a 16-vector) and phase code at world time `t`."""
        tau = min(max(t - self.start_time, 0.0), self.times[-1])
        i = int(tau * self.rate)
        if i > self._last:
            i = self._last
        offset = tau - self.times[i]
        return self.values[i] + offset * self._slopes[i], int(self.phase[i])


class Standing:
    """Standing still: constant channels until a speed command arrives."""

    def __init__(self, subject: SubjectParameters, time: float, feet_x: float,
                 left_y: float, right_y: float):
        self.start_time, self.end_time = time, math.inf
        self.stance = GaitEnd.stand(subject, abs(left_y - right_y))
        row = np.zeros(len(CHANNELS))
        row[COM_X:COM_X + 3] = feet_x, (left_y + right_y) / 2.0, self.stance.z_max
        row[LEFT_X], row[LEFT_Y], row[RIGHT_X], row[RIGHT_Y] = feet_x, left_y, feet_x, right_y
        row[SPEED], row[CYCLE] = 0.0, 0.0
        self.row = row
        self.feet_x, self.left_y, self.right_y = feet_x, left_y, right_y

    def lookup(self, t: float):
        """Return the standing pose (a copy) and phase STANDING."""
        return self.row.copy(), STANDING


class StepPlanner:
    """Plans steps as time passes; see module docstring."""

    def __init__(self, subject: SubjectParameters, options: PlannerOptions = PlannerOptions(),
                 start_time: float = 0.0, start_x: float = 0.0):
        self.subject, self.options = subject, options
        self.feasible = feasible_speed_range(subject, options.gait)
        self.min_speed, self.max_speed, self.limit_notes = self._speed_limits()
        width = subject.step_width(self.min_speed)
        self.current = Standing(subject, start_time, start_x, width / 2.0, -width / 2.0)
        self.target_speed = 0.0
        self.step_count = 0
        self._preview = None

    def _speed_limits(self):
        """
        Return (min, max, notes): the limits asked for, checked together against the range.

        None means the subject's feasible limit. A limit outside the range on the side that
        only narrows it is clamped and said in a note; one that would leave no speed to walk
        (max below the feasible minimum, min above the feasible maximum, min above max) is
        refused with ValueError: walking faster or slower than asked is never silent.
        """
        low, high = self.feasible.low, self.feasible.high
        allowed = f'allowed: 0 (the feasible limit) or {low:.3f}-{high:.3f} m/s'
        notes = []
        want_low = self.options.min_speed if self.options.min_speed is not None else low
        want_high = self.options.max_speed if self.options.max_speed is not None else high
        if want_high < low:
            raise ValueError(f'max_speed: {want_high!r} m/s is below the feasible minimum '
                             f'{low:.3f} m/s of subject {self.subject.name}; {allowed}')
        if want_low > high:
            raise ValueError(f'min_speed: {want_low!r} m/s is above the feasible maximum '
                             f'{high:.3f} m/s of subject {self.subject.name}; {allowed}')
        if want_low > want_high:
            raise ValueError(f'min_speed: {want_low!r} m/s is above max_speed {want_high!r} '
                             f'm/s; allowed: min_speed <= max_speed')
        if want_low < low:
            notes.append(f'min_speed {want_low} m/s raised to the feasible minimum {low:.3f} '
                         f'm/s: {self.feasible.reason_low}')
        if want_high > high:
            notes.append(f'max_speed {want_high} m/s lowered to the feasible maximum '
                         f'{high:.3f} m/s: {self.feasible.reason_high}')
        return max(want_low, low), min(want_high, high), notes

    def set_limits(self, min_speed=None, max_speed=None, max_speed_change_per_step=None):
        """Change the speed limits: the target is re-clamped, the next step obeys them."""
        options = replace(self.options, min_speed=min_speed, max_speed=max_speed,
                          max_speed_change_per_step=(max_speed_change_per_step or
                                                     self.options.max_speed_change_per_step))
        previous = (self.options, self.min_speed, self.max_speed, self.limit_notes)
        self.options = options
        try:
            self.min_speed, self.max_speed, self.limit_notes = self._speed_limits()
        except ValueError:
            self.options, self.min_speed, self.max_speed, self.limit_notes = previous
            raise
        if self.target_speed > 0.0:
            self.command(self.target_speed)
        return self.limit_notes

    # ---- commands --------------------------------------------------------------------
    def command(self, speed) -> CommandResult:
        """Set the target speed (m/s, 0 = stop); takes effect at the next step boundary."""
        if isinstance(speed, bool) or not isinstance(speed, (int, float)):
            return CommandResult(math.nan, self.target_speed, REJECTED,
                                 f'speed: {speed!r} is not a number')
        speed = float(speed)
        if not math.isfinite(speed):
            return CommandResult(speed, self.target_speed, REJECTED,
                                 f'speed: {speed!r} m/s is not finite; allowed: 0 (stop) or '
                                 f'{self.min_speed:.3f}-{self.max_speed:.3f} m/s')
        if speed < 0.0:
            return CommandResult(speed, self.target_speed, REJECTED,
                                 f'speed: {speed!r} m/s is negative; backward walking is not '
                                 f'modelled; allowed: 0 (stop) or '
                                 f'{self.min_speed:.3f}-{self.max_speed:.3f} m/s')
        self._preview = None
        if speed == 0.0:
            self.target_speed = 0.0
            return CommandResult(speed, 0.0, ACCEPTED)
        applied = min(max(speed, self.min_speed), self.max_speed)
        self.target_speed = applied
        if applied != speed:
            edge = 'below the minimum' if speed < applied else 'above the maximum'
            return CommandResult(speed, applied, CLAMPED,
                                 f'speed: {speed!r} m/s is {edge}; clamped to {applied:.3f} '
                                 f'(allowed {self.min_speed:.3f}-{self.max_speed:.3f} m/s)')
        return CommandResult(speed, applied, ACCEPTED)

    # ---- sampling --------------------------------------------------------------------
    def sample(self, t: float):
        """Channels (16-vector, see step.CHANNELS) and phase code at time `t` (s)."""
        while True:         # settle fully, so that sampling twice at t changes nothing
            if isinstance(self.current, Standing):
                if self.target_speed <= 0.0:
                    break
                self._advance(t)
            elif t >= self.current.end_time:
                self._advance(self.current.end_time)
            else:
                break
        return self.current.lookup(t)

    @property
    def walking(self) -> bool:
        """Whether the planner is in a step (not standing)."""
        return isinstance(self.current, PlannedStep)

    def _advance(self, now):
        self.current = self._next_after(self.current, self.target_speed, now)
        self._preview = None
        if isinstance(self.current, PlannedStep):
            self.step_count += 1

    def _next_after(self, current, target, now):
        """Plan the step (or standing) that follows `current` under the target speed."""
        change = self.options.max_speed_change_per_step
        launch = max(self.min_speed, change)
        if isinstance(current, Standing):
            if target <= 0.0:
                return current
            side = self.options.first_support
            support_y = current.left_y if side == LEFT else current.right_y
            other_y = current.right_y if side == LEFT else current.left_y
            start = StepStart(now, side, current.feet_x, support_y, other_y)
            after = self._gait(min(target, max(launch, self.min_speed)))
            return PlannedStep(Step(self.subject, start, current.stance, after),
                               self.options.sample_rate)
        step = current.step
        start = step.next_start()
        if step.kind == 'stop':
            left_y, right_y = ((start.support_y, start.other_y) if start.support_side == LEFT
                               else (start.other_y, start.support_y))
            return Standing(self.subject, start.time, start.support_x, left_y, right_y)
        v0 = step.after.speed
        before = step.after
        if target <= 0.0 and v0 <= launch + 1e-9:
            after = GaitEnd.stand(self.subject, before.step_width)
        else:
            goal = target if target > 0.0 else self.min_speed
            v1 = min(max(goal, v0 - change), v0 + change)
            after = self._gait(min(max(v1, self.min_speed), self.max_speed))
        return PlannedStep(Step(self.subject, start, before, after), self.options.sample_rate)

    def _gait(self, speed):
        return GaitEnd.walking(gait_parameters(self.subject, speed, self.options.gait))

    def preview(self):
        """Return the step that would follow the current one under this command, or None."""
        if not self.walking:
            return None
        if self._preview is None:
            following = self._next_after(self.current, self.target_speed, self.current.end_time)
            self._preview = following if isinstance(following, PlannedStep) else False
        return self._preview or None
