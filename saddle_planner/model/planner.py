"""
The step planner: a world-frame sequence of steps fed by a commanded speed.

Stateful but pure (no ROS, no clock): the caller passes times. A command takes effect at the
next step boundary (at once when standing). Each step is planned once, vectorised, on a fixed
grid; a sample is a linear lookup into that grid, cheap enough for a 1 kHz control loop.

Planning and sampling are split so that they can run on different threads: the planner keeps an
immutable `Plan` (the segment under way and the one after it, planned ahead) and replaces it
whole, by one attribute assignment, whenever a command or a boundary changes it. A `Playhead`
samples a plan and never plans: when it passes into the next segment it says so, and the
planner (on another thread, or at once in `StepPlanner.sample`) plans the one after.
"""

from collections import OrderedDict
import copy
from dataclasses import dataclass, field, replace
import functools
import math

import numpy as np

from .feasibility import feasible_speed_range
from .gait import gait_parameters, GaitOptions
from .legs import (evaluate_with_joints, JOINT_ANGLES, JOINT_VELOCITIES, leg_angles,
                   PELVIS_CENTRE, ROW_WITH_JOINTS, STANDING_EVENTS, step_limits)
from .on_demand import RestStep
from .step import (CHANNELS, COM_X, CYCLE, DOUBLE_SUPPORT, GaitEnd, LEFT, LEFT_X, LEFT_Y,
                   RIGHT_X, RIGHT_Y, SPEED, STANDING, Step, StepShape, StepStart, STRAIGHT)
from .subject import SubjectParameters
from .turning import compose, map_rows, path_end, place, turning, unrolled

ACCEPTED, CLAMPED, REJECTED = 'accepted', 'clamped', 'rejected'
#: A trigger taken while a step is under way, for when that step ends (on_demand.queue).
QUEUED = 'queued'
#: The planner's modes: speed commands walk (continuous), or each trigger takes one step.
CONTINUOUS, ON_DEMAND = 'continuous', 'on_demand'
MODES = (CONTINUOUS, ON_DEMAND)
#: Bisection steps of the longest step on demand the legs can take (to about 0.1 mm).
LONGEST_STEP_ITERATIONS = 12
#: How long before a segment starts a command may still change it (s), when the planner runs
#: beside a real-time playhead: longer than any planning takes, so the playhead has never
#: entered the segment a command replaces (a start step from standing, the longest to plan,
#: takes 5-12 ms with joints at 1.2-0.1 m/s on the benchmark machine; docs/performance.md). A
#: command closer to the boundary takes effect one step later; a start from standing begins
#: this long after the command.
HANDOVER_MARGIN = 0.05
#: A speed change whose step the legs cannot follow is halved this many times before the step
#: keeps its speed (docs/model.md, section 4).
REACH_RETRIES = 4
#: A command below the lowest speed walks at that speed only if this close to it (m/s), and
#: otherwise stands: walking faster than asked is the unsafe direction for a person in an
#: exoskeleton (docs/model.md, section 4).
SLOW_COMMAND_TOLERANCE = 0.05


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
    #: How long before a planned segment starts a command may still replace it (s): 0 where
    #: sampling runs on the planner's thread, HANDOVER_MARGIN beside a real-time playhead.
    handover_margin: float = 0.0
    #: Plan the legs' joint angles and velocities too (rows of legs.ROW_WITH_JOINTS columns).
    joints: bool = True
    #: CONTINUOUS: speed commands walk; ON_DEMAND: each trigger takes one step (trigger()).
    mode: str = CONTINUOUS
    #: The speed whose steady step and timing a trigger takes (m/s; in the feasible range).
    on_demand_speed: float = 0.4
    #: Keep one trigger that arrives while a step is under way, for when that step ends.
    on_demand_queue: bool = False
    #: From the subject's own per-side gait (0) to its symmetric mean (1): the per-side
    #: differences planned are (1 - symmetry) times the subject's (docs/model.md, section 8).
    symmetry: float = 0.0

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
        if not (isinstance(self.handover_margin, float) and 0.0 <= self.handover_margin <= 1.0):
            raise ValueError(f'handover_margin: {self.handover_margin!r}; allowed: a float in '
                             f'[0, 1] s')
        problem = symmetry_problem(self.symmetry)
        if problem:
            raise ValueError(problem)
        if self.first_support not in (LEFT, -LEFT):
            raise ValueError(f'first_support: {self.first_support!r}; allowed: 1 (left), -1')
        if self.mode not in MODES:
            raise ValueError(f'mode: {self.mode!r}; allowed: {", ".join(MODES)}')
        speed = self.on_demand_speed
        if not (isinstance(speed, float) and math.isfinite(speed) and speed > 0.0):
            raise ValueError(f'on_demand_speed: {speed!r}; allowed: a finite float > 0 (m/s)')
        if not isinstance(self.on_demand_queue, bool):
            raise ValueError(f'on_demand_queue: {self.on_demand_queue!r}; allowed: true, false')


def symmetry_problem(value):
    """Return what is wrong with `value` as a symmetry (a float in [0, 1]), or None."""
    if isinstance(value, bool) or not isinstance(value, float) or not 0.0 <= value <= 1.0:
        return (f"symmetry: {value!r}; allowed: a float in [0, 1] (0: the subject's own "
                f'per-side gait, 1: its symmetric mean)')
    return None


@dataclass(frozen=True)
class CommandResult:
    """What the planner made of a commanded speed."""

    requested: float
    applied: float      # the speed the planner now aims at (the previous one if rejected)
    status: str         # ACCEPTED, CLAMPED or REJECTED
    reason: str = ''


@dataclass(frozen=True)
class TriggerResult:
    """What the planner made of a trigger for one step on demand."""

    requested: float    # the length asked for (m; 0 = the subject's step)
    length: float       # the length the step takes (m; 0 if refused)
    status: str         # ACCEPTED, CLAMPED, QUEUED or REJECTED
    reason: str = ''


@dataclass(frozen=True)
class OnDemandStep:
    """A step on demand at one speed: the subject's gait there, and the longest the legs take."""

    speed: float        # on_demand.speed (m/s)
    length: float       # the subject's step length at that speed (m): a trigger's default
    duration: float     # two steps of that gait (s), as a start or stop step from standing
    swing_time: float   # that gait's swing (s)
    width: float        # that gait's step width (m)
    heel_rise: float    # that gait's toe-off pitch (rad): the swing heel's rise by lift-off
    longest: float      # the longest step the legs can take from rest to rest (m)


class PlannedStep:
    """
    A step sampled on a grid, with a constant-time lookup.

    The grid is planned relative to the support foot and cached: at constant speed every step is
    the one before it moved forward, so after the first two steps planning is a cache hit plus a
    shift of the x channels. A step longer than MAX_GRID_SAMPLES samples at `sample_rate` (only
    a start at 0.1 m/s, 3.6 s, at 1 kHz) is gridded more coarsely, so that planning cost stays
    bounded; the interpolated positions stay within 0.05 mm of the exact ones (tested). The
    cap is 2 s at 1 kHz because the legs' late-swing knee extension is as quick at 0.1 m/s as
    at speed: on a coarser grid the interpolated joint angles and rates disagree (0.15 rad/s
    at 444 Hz, against 0.1 allowed).
    """

    _grids = OrderedDict()
    _grid_cache_size = 64
    MAX_GRID_SAMPLES = 2000

    def __init__(self, step: Step, sample_rate: float, joints: bool = False, pose=None):
        self.step = step
        self.start_time = step.start.time
        self.end_time = step.start.time + step.duration
        sample_rate = min(sample_rate, self.MAX_GRID_SAMPLES / step.duration)
        self.rate = sample_rate
        #: Where the step's path piece begins: (x, y, heading) in the plan's frame; the default
        #: is a straight walk along +x (turning.py).
        self.pose = (step.start.support_x, 0.0, 0.0) if pose is None else pose
        self.times, relative, self.phase, slopes = self._grid(step, sample_rate, joints)
        values = relative.copy()
        place(values, self.pose, joints)
        if self.pose[2] != 0.0:         # turned: the slopes turn with the rows
            slopes = np.diff(values, axis=0) / np.diff(self.times)[:, None]
        self.values, self._slopes = values, slopes
        self._last = len(self.times) - 2

    @property
    def end_pose(self):
        """Return the path pose (x, y, heading) where this step's path piece ends."""
        return compose(self.pose, path_end(self.step.shape, self.step.travel))

    @classmethod
    def _grid(cls, step, sample_rate, joints):
        key = step.grid_key() + (sample_rate, joints)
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
        values, phase = _local_rows(step, times, joints)
        slopes = np.diff(values, axis=0) / np.diff(times)[:, None]
        for array in (times, values, phase, slopes):
            array.flags.writeable = False
        grid = cls._grids[key] = (times, values, phase, slopes)
        if len(cls._grids) > cls._grid_cache_size:
            cls._grids.popitem(last=False)
        return grid

    def exact(self, tau, joints=False):
        """Return the rows and phase codes at sorted `tau` (s from step start), not gridded."""
        values, phase = _local_rows(self.step, np.atleast_1d(np.asarray(tau, dtype=float)),
                                    joints)
        place(values, self.pose, joints)
        return values, phase

    def lookup(self, t: float):
        """Return the interpolated row (see StepPlanner.row_width) and phase code at time `t`."""
        tau = min(max(t - self.start_time, 0.0), self.times[-1])
        i = int(tau * self.rate)
        if i > self._last:
            i = self._last
        offset = tau - self.times[i]
        return self.values[i] + offset * self._slopes[i], int(self.phase[i])

    def lookup_many(self, times):
        """Return the rows at each of `times` (an array), as `lookup` gives them one by one."""
        tau = np.clip(np.asarray(times, dtype=float) - self.start_time, 0.0, self.times[-1])
        i = np.minimum((tau * self.rate).astype(np.int64), self._last)
        return self.values[i] + (tau - self.times[i])[:, None] * self._slopes[i]


#: What the legs said of recent unrolled step geometries (_legs_limited), most recent last.
_LIMITS = OrderedDict()
_LIMITS_CACHE_SIZE = 64


def _legs_limited(step):
    """
    Return whether the legs cannot follow `step` (legs.step_limits), remembering the answer.

    The legs are solved in the path's unrolled coordinates from the step's support foot, so a
    step with the same gaits, shape (but its curvature), side and lateral feet gets the same
    answer: a steady per-side walk alternates two such steps, each checked once (3.5 ms).
    """
    key = step.grid_key(unrolled(step.shape))
    limited = _LIMITS.get(key)
    if limited is None:
        limited = _LIMITS[key] = bool(step_limits(step))
        if len(_LIMITS) > _LIMITS_CACHE_SIZE:
            _LIMITS.popitem(last=False)
    else:
        _LIMITS.move_to_end(key)
    return limited


def _steady_unrolled(step):
    """
    Return whether a step is steady but for its path's curvature.

    Its legs are a steady step's: they are solved in the path's unrolled coordinates, which the
    curvature does not change (turning.py), so feasibility has checked them.
    """
    return step.before == step.after and unrolled(step.shape) == STRAIGHT


def _local_rows(step, times, joints):
    """Rows of `step` at sorted `times`, step-local: x from its support foot, its path laid."""
    values, phase = evaluate_with_joints(step, times) if joints else step.evaluate(times)
    for column in _x_columns(joints):
        values[:, column] -= step.start.support_x
    if turning(step.shape):
        map_rows(values, step.shape, step.travel, joints)
    return values, phase


def _x_columns(joints):
    """Return the forward positions of a row (a step grid holds them from its support foot)."""
    return (COM_X, LEFT_X, RIGHT_X) + ((PELVIS_CENTRE.start,) if joints else ())


class Standing:
    """Standing still: constant channels until a speed command arrives."""

    def __init__(self, subject: SubjectParameters, time: float, feet_x: float,
                 left_y: float, right_y: float, joints: bool = False, pose=None):
        self.start_time, self.end_time = time, math.inf
        #: The path pose (x, y, heading) at the feet (arc length feet_x): where a walk stopped.
        self.pose = (feet_x, 0.0, 0.0) if pose is None else pose
        self.stance = GaitEnd.stand(subject, abs(left_y - right_y))
        row = np.zeros(ROW_WITH_JOINTS if joints else len(CHANNELS))
        row[COM_X:COM_X + 3] = feet_x, (left_y + right_y) / 2.0, self.stance.z_max
        row[LEFT_X], row[LEFT_Y], row[RIGHT_X], row[RIGHT_Y] = feet_x, left_y, feet_x, right_y
        row[SPEED], row[CYCLE] = 0.0, 0.0
        if joints:
            angles, _, centre = leg_angles(subject, row[None, :len(CHANNELS)], STANDING_EVENTS)
            row[JOINT_ANGLES], row[PELVIS_CENTRE] = angles[0], centre[0]
        if self.pose != (feet_x, 0.0, 0.0):     # after a turn: the same stance, turned
            rows = row[None, :]
            for column in _x_columns(joints):
                rows[:, column] -= feet_x
            place(rows, self.pose, joints)
        self.row = row
        self.feet_x, self.left_y, self.right_y = feet_x, left_y, right_y

    def lookup(self, t: float):
        """Return the standing pose (a copy) and phase STANDING."""
        return self.row.copy(), STANDING

    def lookup_many(self, times):
        """Return the standing pose once for each of `times`."""
        return np.tile(self.row, (len(times), 1))


class Resting:
    """
    At rest in double support after a step on demand, the feet apart: until the next trigger.

    `row`: the step's last row (its joint rates set to 0: every rate is 0 at rest), so the
    rest continues the step exactly; `front_side` (LEFT/RIGHT) the foot ahead at `front` (x, y),
    the other at `rear`; `pose` the path pose (x, y, heading) at the front foot.
    """

    def __init__(self, time, row, front_side, front, rear, joints, pose):
        self.start_time, self.end_time = time, math.inf
        self.pose = pose
        row = np.array(row, dtype=float)
        row[CYCLE] %= 1.0
        if joints:
            row[JOINT_VELOCITIES] = 0.0
        self.row = row
        self.front_side, self.front, self.rear = front_side, front, rear

    def lookup(self, t: float):
        """Return the resting pose (a copy) and phase DOUBLE_SUPPORT."""
        return self.row.copy(), DOUBLE_SUPPORT

    def lookup_many(self, times):
        """Return the resting pose once for each of `times`."""
        return np.tile(self.row, (len(times), 1))


@dataclass(frozen=True)
class Plan:
    """What a playhead plays: the segment under way and, planned ahead, the one after it."""

    current: object             # PlannedStep or Standing
    upcoming: object = None     # PlannedStep, Standing after a stop, or None (standing)


class Playhead:
    """
    The sampling side of the hand-over: plays segments of the latest plan, never plans.

    It moves into `plan.upcoming` once its start time has come, and only from the segment it is
    playing: a plan made before the playhead entered a segment (its `current` is an older one)
    is not followed, so a segment is never swapped while it plays. Past the end of the last
    planned segment it holds that segment's end and counts the tick in `starved`. A first step
    from standing that it reaches more than LATE_START after its start (the clock jumped, e.g.
    simulated time arriving) is not entered part-way: it keeps standing and asks for the start
    to be planned again from its time.
    """

    #: How late a playhead may still enter a first step from standing (s).
    LATE_START = 0.02

    def __init__(self):
        self.playing = None
        self.starved = 0

    def sample(self, plan, t):
        """
        Return (channels, phase code, event) at time `t`.

        event: None, the segment entered at this sample, or (a float) the time from which a
        late start from standing must be planned again.
        """
        playing, event = self.playing, None
        if playing is None:
            playing = self.playing = event = plan.current
        if plan.current is playing:
            following = plan.upcoming
            if following is not None and t >= following.start_time:
                if isinstance(playing, Standing) and t > following.start_time + self.LATE_START:
                    event = float(t)
                else:
                    playing = self.playing = event = following
        if t > playing.end_time:
            self.starved += 1
        row, phase = playing.lookup(t)
        return row, phase, event


class StepPlanner:
    """Plans steps as time passes; see module docstring."""

    def __init__(self, subject: SubjectParameters, options: PlannerOptions = PlannerOptions(),
                 start_time: float = 0.0, start_x: float = 0.0):
        self.subject, self.options = subject, options
        self.feasible = feasible_speed_range(subject, options.gait)
        self.min_speed, self.max_speed, self.limit_notes = self._speed_limits()
        width = subject.step_width(self.min_speed)
        self.current = Standing(subject, start_time, start_x, width / 2.0, -width / 2.0,
                                options.joints)
        self.upcoming = None
        #: The latest plan, replaced whole (never mutated) so another thread can read it.
        self.plan = Plan(self.current)
        self.target_speed = 0.0
        #: Target yaw rate (rad/s, + turns left): the next step's path curvature is it over
        #: the step's end speed, within the subject's turn limits (_curvature).
        self.target_yaw_rate = 0.0
        self.step_count = 0
        self._time = start_time             # the latest time the planner was told of
        self._playhead = Playhead()         # sample()'s own, for use on one thread
        #: Steps on demand: the lengths triggered and not yet entered (the next, then at most
        #: one queued), whether a stop is closing the feet, and the step a trigger takes.
        self._requests, self._stopping = [], False
        self.on_demand = (self.on_demand_step(options.on_demand_speed)
                          if options.mode == ON_DEMAND else None)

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

    def set_limits(self, min_speed=None, max_speed=None, max_speed_change_per_step=None,
                   now=None):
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
        if self.target_speed > 0.0:          # re-clamped, and the next step planned for it
            self.target_speed = self._clamp(self.target_speed)
            when = self._time if now is None else now
            self._time = max(self._time, when)
            self._replan(when, self.options.handover_margin)
        return self.limit_notes

    def set_symmetry(self, symmetry, now=None):
        """
        Blend the per-side gait toward symmetry (0: the subject's own, 1: symmetric).

        It takes effect at the next step planned, as a command does (`now`: the change's time;
        default the latest time the planner was told of). ValueError for a bad value.
        """
        problem = symmetry_problem(symmetry)
        if problem:
            raise ValueError(problem)
        if symmetry == self.options.symmetry:
            return
        self.options = replace(self.options, symmetry=symmetry)
        when = self._time if now is None else now
        self._time = max(self._time, when)
        if self.walking:
            self._replan(when, self.options.handover_margin)

    # ---- commands --------------------------------------------------------------------
    def command(self, speed, now=None) -> CommandResult:
        """
        Set the target speed (m/s, 0 = stop) and plan the next segment for it.

        It takes effect at the next step boundary, or, from standing, `handover_margin` after
        `now` (the command's time; default: the latest time the planner was told of). A next
        step that starts sooner than `handover_margin` after `now` is kept, and the command
        takes effect one step later.
        """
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
        if self.options.mode == ON_DEMAND:
            return self._command_on_demand(speed, now)
        applied = 0.0 if speed == 0.0 else self._clamp(speed)
        previous, self.target_speed = self.target_speed, applied
        when = self._time if now is None else now
        self._time = max(self._time, when)
        if applied != previous:             # the same speed again plans nothing
            self._replan(when, self.options.handover_margin)
        if speed == 0.0:
            return CommandResult(speed, 0.0, ACCEPTED)
        if applied == 0.0:
            return CommandResult(speed, 0.0, CLAMPED,
                                 f'speed: {speed!r} m/s is more than {SLOW_COMMAND_TOLERANCE} '
                                 f'm/s below the minimum {self.min_speed:.3f} m/s; standing '
                                 f'(walking faster than asked is never done)')
        if applied != speed:
            edge = 'below the minimum' if speed < applied else 'above the maximum'
            return CommandResult(speed, applied, CLAMPED,
                                 f'speed: {speed!r} m/s is {edge}; clamped to {applied:.3f} '
                                 f'(allowed {self.min_speed:.3f}-{self.max_speed:.3f} m/s)')
        return CommandResult(speed, applied, ACCEPTED)

    def command_yaw_rate(self, yaw_rate, now=None) -> CommandResult:
        """
        Set the target yaw rate (rad/s, + turns left; REP 103) and plan the next step for it.

        Like a speed, it takes effect at the next step boundary. It is clamped to what a walk
        at the target speed may turn at (yaw_rate_limit: the subject's tightest radius and
        largest heading change per step), or, with no speed target, at the fastest speed; each
        step's curvature is limited again when it is planned (_curvature). Standing, it waits
        for a walk: turning in place is not modelled.
        """
        if isinstance(yaw_rate, bool) or not isinstance(yaw_rate, (int, float)):
            return CommandResult(math.nan, self.target_yaw_rate, REJECTED,
                                 f'yaw_rate: {yaw_rate!r} is not a number')
        yaw_rate = float(yaw_rate)
        if self.options.mode == ON_DEMAND and yaw_rate != 0.0:
            return CommandResult(yaw_rate, 0.0, REJECTED,
                                 f'yaw_rate: {yaw_rate!r} rad/s: mode is on_demand, steps on '
                                 f'demand go straight (turning is for continuous walking)')
        speed = self.target_speed if self.target_speed > 0.0 else self.max_speed
        limit = self.yaw_rate_limit(speed)
        allowed = f'allowed: -{limit:.3f} to {limit:.3f} rad/s at {speed:.3f} m/s'
        if not math.isfinite(yaw_rate):
            return CommandResult(yaw_rate, self.target_yaw_rate, REJECTED,
                                 f'yaw_rate: {yaw_rate!r} rad/s is not finite; {allowed}')
        applied = min(max(yaw_rate, -limit), limit)
        previous, self.target_yaw_rate = self.target_yaw_rate, applied
        when = self._time if now is None else now
        self._time = max(self._time, when)
        if applied != previous and self.target_speed > 0.0:
            self._replan(when, self.options.handover_margin)
        if applied != yaw_rate:
            return CommandResult(yaw_rate, applied, CLAMPED,
                                 f'yaw_rate: {yaw_rate!r} rad/s is beyond the turn limit '
                                 f'(subject.min_turn_radius {self.subject.min_turn_radius} m, '
                                 f'subject.max_heading_change_per_step '
                                 f'{self.subject.max_heading_change_per_step} rad); clamped to '
                                 f'{applied:.3f} ({allowed})')
        if applied != 0.0 and self.target_speed == 0.0 and not self.walking:
            return CommandResult(yaw_rate, applied, ACCEPTED,
                                 'standing: the turn starts with the walk (no turning in '
                                 'place)')
        return CommandResult(yaw_rate, applied, ACCEPTED)

    # ---- steps on demand ---------------------------------------------------------------
    def trigger(self, length=0.0, now=None) -> TriggerResult:
        """
        Take one step on demand of `length` (m; 0: the subject's step at on_demand_speed).

        From rest the step starts `handover_margin` after `now` (the trigger's time; default:
        the latest time the planner was told of). While a step is under way (or planned) the
        trigger is refused, or kept for when it ends if `on_demand_queue` (at most one). A
        length beyond the legs' reach is clamped (CLAMPED, with the reason); a bad one, or
        any trigger in continuous mode or while a stop closes the feet, is REJECTED.
        """
        def refused(reason):
            return TriggerResult(requested, 0.0, REJECTED, reason)
        requested = float(length) if isinstance(length, (int, float)) and not isinstance(
            length, bool) else math.nan
        if self.options.mode != ON_DEMAND:
            return refused('mode is continuous: steps on demand need mode on_demand (in '
                           'continuous mode speed commands walk)')
        demand, d = self.on_demand, self.subject.foot_cor_distance
        allowed = (f"allowed: 0 (the subject's step, {demand.length:.3f} m at on_demand.speed "
                   f'{demand.speed:g} m/s) or {d:.3f}-{demand.longest:.3f} m')
        if math.isnan(requested) and not isinstance(length, float):
            return refused(f'length: {length!r} is not a number; {allowed}')
        if not math.isfinite(requested):
            return refused(f'length: {length!r} m is not finite; {allowed}')
        if requested < 0.0:
            return refused(f'length: {requested!r} m is negative (stepping backward is not '
                           f'modelled); {allowed}')
        if 0.0 < requested < d:
            return refused(f'length: {requested!r} m is shorter than half a foot '
                           f'(subject.foot_cor_distance); {allowed}')
        if self._stopping:
            return refused('a stop is closing the feet; trigger again once standing')
        wanted = requested or demand.length
        taken = min(wanted, demand.longest)
        status, reason = ACCEPTED, ''
        if taken < wanted:
            status, reason = CLAMPED, (f'length: {wanted:.3f} m is longer than the legs reach '
                                       f'from rest to rest; clamped to {taken:.3f} m ({allowed})')
        busy = isinstance(self.current, PlannedStep) + len(self._requests)
        if busy:
            ends = (self.upcoming if isinstance(self.upcoming, PlannedStep)
                    else self.current).end_time
            if not self.options.on_demand_queue:
                return refused(f'a step is under way (until t = {ends:.3f} s) and '
                               f'on_demand.queue is false')
            if busy > 1:
                return refused(f'a step is under way (until t = {ends:.3f} s) and one is '
                               f'queued already (at most one)')
            status, reason = QUEUED, (f'queued: starts when the step under way ends (t = '
                                      f'{ends:.3f} s)' + (f'; {reason}' if reason else ''))
        self._requests.append(taken)
        when = self._time if now is None else now
        self._time = max(self._time, when)
        if not isinstance(self.upcoming, PlannedStep):   # a planned step keeps its time
            self._replan(when, self.options.handover_margin)
        return TriggerResult(requested, taken, status, reason)

    def set_mode(self, mode, now=None, demand=None):
        """
        Switch between CONTINUOUS walking and steps ON_DEMAND: only standing, feet together.

        A walk, a step under way or planned, or a rest with the feet apart refuses the change
        (ValueError naming it: stop first). Switching to ON_DEMAND takes `demand`
        (on_demand_step, made outside a lock by the caller) or makes it; the yaw-rate target
        goes back to 0 either way (steps on demand go straight). `now` is unused but kept
        with the other run-time changes' signature, for `gait replan`.
        """
        if mode not in MODES:
            raise ValueError(f'mode: {mode!r}; allowed: {", ".join(MODES)}')
        if mode == self.options.mode:
            return
        if self.walking or self.target_speed > 0.0:
            raise ValueError(f'mode: {mode!r}: the mode changes only while standing with the '
                             f'feet together; now walking or resting with the feet apart: stop '
                             f'first (~/stop or a speed 0), then change it')
        if mode == ON_DEMAND:
            speed = self.options.on_demand_speed
            if demand is None or demand.speed != speed:
                demand = (self.on_demand if self.on_demand is not None and
                          self.on_demand.speed == speed else self.on_demand_step(speed))
            self.on_demand = demand
        self.options = replace(self.options, mode=mode)
        self.target_yaw_rate = 0.0
        self._requests.clear()
        self._stopping = False

    def warm_trigger(self, length=0.0):
        """
        Plan, and cache, the step a trigger of `length` from rest would take; change nothing.

        The node calls it before it reads the trigger's time, so that the trigger itself finds
        the step's grid cached and publishes its plan well inside the hand-over margin: a plan
        that appeared after its step's start would be entered part-way, which `gait replan`
        (planning at once) could not reproduce.
        """
        demand = self.on_demand
        if (self.options.mode != ON_DEMAND or demand is None or self._stopping
                or self._requests or isinstance(self.current, PlannedStep)
                or isinstance(self.upcoming, PlannedStep)):
            return
        wanted = length if isinstance(length, float) and math.isfinite(length) and \
            length > 0.0 else demand.length
        shadow = copy.copy(self)
        shadow._requests = [min(wanted, demand.longest)]
        shadow._on_demand_after(self.current, self._time + self.options.handover_margin)

    def _command_on_demand(self, speed, now):
        """Take a speed command in on-demand mode: 0 closes the feet, any other is refused."""
        if speed != 0.0:
            return CommandResult(speed, 0.0, REJECTED,
                                 f'speed: {speed!r} m/s: mode is on_demand, speed commands do '
                                 f'not walk; trigger steps (~/step, step_request), 0 or ~/stop '
                                 f'closes the feet')
        self._requests.clear()
        self._stopping = self.walking
        when = self._time if now is None else now
        self._time = max(self._time, when)
        self._replan(when, self.options.handover_margin)
        if isinstance(self.current, Standing) and not isinstance(self.upcoming, PlannedStep):
            self._stopping = False          # a start not yet under way was called off
        return CommandResult(speed, 0.0, ACCEPTED)

    def set_on_demand(self, speed=None, queue=None, demand=None):
        """
        Change on_demand_speed and/or on_demand_queue; the next trigger takes them.

        `demand`: on_demand_step(speed), if the caller made it already (outside a lock: it
        checks the legs over a few dozen steps, about 0.1 s).
        """
        options = self.options
        if speed is not None:
            if options.mode != ON_DEMAND:
                self._check_on_demand_speed(speed)
            elif demand is None or demand.speed != speed:
                same = self.on_demand is not None and self.on_demand.speed == speed
                demand = self.on_demand if same else self.on_demand_step(speed)
            options = replace(options, on_demand_speed=speed)
        if queue is not None:
            options = replace(options, on_demand_queue=queue)
        self.options = options
        if speed is not None and options.mode == ON_DEMAND:
            self.on_demand = demand

    def _check_on_demand_speed(self, speed):
        low, high = self.feasible.low, self.feasible.high
        if not (isinstance(speed, float) and low <= speed <= high):
            raise ValueError(f'on_demand.speed: {speed!r} m/s; allowed: the feasible range '
                             f'{low:.3f}-{high:.3f} m/s of subject {self.subject.name}')

    def on_demand_step(self, speed):
        """Return the OnDemandStep at `speed`: its gait's timing and the legs' longest step."""
        self._check_on_demand_speed(speed)
        gait = gait_parameters(self.subject, speed, self.options.gait)
        demand = OnDemandStep(speed, gait.step_length, 2.0 * gait.step_time, gait.swing_time,
                              gait.step_width, gait.toe_off_angle, 0.0)
        longest = self.subject.step_length(self.feasible.high)
        if self.options.gait.check_legs:
            width, d = demand.width / 2.0, self.subject.foot_cor_distance

            def reached(length):
                steps = (((0.0, width), (0.0, -width), (length, -width)),
                         ((0.0, width), (-length, -width), (length, -width)),
                         ((0.0, width), (-length, -width), (0.0, -width)))
                return not any(step_limits(self._rest_step(demand, 0.0, LEFT, *feet))
                               for feet in steps)
            if not reached(d):
                raise ValueError(f'on_demand.speed: {speed!r} m/s: the legs of subject '
                                 f'{self.subject.name} cannot take even a step of half a '
                                 f'foot ({d:.3f} m) from rest')
            if not reached(longest):
                low, high = d, longest
                for _ in range(LONGEST_STEP_ITERATIONS):
                    middle = (low + high) / 2.0
                    low, high = (middle, high) if reached(middle) else (low, middle)
                longest = low
        return replace(demand, longest=longest)

    def _rest_step(self, demand, time, side, support, swing_from, swing_to):
        return RestStep(self.subject, time, side, support, swing_from, swing_to,
                        demand.duration, demand.swing_time, demand.speed, demand.heel_rise)

    def _on_demand_after(self, current, now):
        """Plan what follows `current` in on-demand mode: a step, a rest, standing or None."""
        joints = self.options.joints
        if isinstance(current, PlannedStep):
            step, time = current.step, current.end_time
            front_side = -step.start.support_side
            front, rear = step.swing_to, step.support
            pose = current.end_pose
            if step.closes:
                feet = {front_side: front[1], -front_side: rear[1]}
                return Standing(self.subject, time, front[0], feet[LEFT], feet[-LEFT], joints,
                                pose)
        elif isinstance(current, Resting):
            time, front_side, front, rear = now, current.front_side, current.front, current.rear
            pose = current.pose
        else:
            pose = current.pose
            self._stopping = False          # standing: nothing to close
            if not self._requests:
                return None
            time, front_side = now, self.options.first_support
            feet = {LEFT: current.left_y, -LEFT: current.right_y}
            front, rear = ((current.feet_x, feet[front_side]),
                           (current.feet_x, feet[-front_side]))
        if self._stopping:
            swing_to = (front[0], rear[1])
        elif self._requests:
            swing_to = (front[0] + self._requests[0], -front_side * self.on_demand.width / 2.0)
        elif isinstance(current, PlannedStep):
            return Resting(time, current.values[-1], front_side, front, rear, joints, pose)
        else:
            return None
        step = self._rest_step(self.on_demand, time, front_side, front, rear, swing_to)
        return PlannedStep(step, self.options.sample_rate, joints, pose)

    def _clamp(self, speed):
        """Return the walking speed for a positive command: within the limits, or 0 (stand)."""
        if speed < self.min_speed - SLOW_COMMAND_TOLERANCE:
            return 0.0
        return min(max(speed, self.min_speed), self.max_speed)

    # ---- sampling and the hand-over ---------------------------------------------------
    @property
    def row_width(self) -> int:
        """Columns of a planner row: step.CHANNELS, then the joints (legs.py) if planned."""
        return ROW_WITH_JOINTS if self.options.joints else len(CHANNELS)

    def sample(self, t: float):
        """Row (step.CHANNELS, then the joints if planned) and phase code at time `t` (s)."""
        self._time = max(self._time, t)
        while True:         # settle fully, so that sampling twice at t changes nothing
            row, phase, event = self._playhead.sample(self.plan, t)
            if event is None or event is self.current:
                return row, phase
            self.handle(event)

    def handle(self, event):
        """Act on a Playhead's event: a segment it entered, or the time of a late start."""
        if isinstance(event, float):
            self.start_late(event)
        else:
            self.entered(event)

    def start_late(self, now):
        """Plan the first step from standing again, from `now` (the playhead came late)."""
        if isinstance(self.current, Standing) and self.upcoming is not None and \
                self.upcoming.start_time < now:
            self._time = max(self._time, now)
            self.upcoming = None            # the start it missed: plan a new one from now
            self._replan(now, self.options.handover_margin)

    def entered(self, segment):
        """Take note that a playhead has moved into `segment`; plan the one after it."""
        if segment is self.current:
            return
        self.current = segment
        if isinstance(segment, PlannedStep):
            self.step_count += 1
            if isinstance(segment.step, RestStep) and self._requests and not self._stopping:
                self._requests.pop(0)       # the trigger this step answers
        elif isinstance(segment, Standing):
            self._stopping = False
        self._time = max(self._time, segment.start_time)
        self.upcoming = None                # the one entered; plan the one after it
        self._replan(segment.start_time, self.options.handover_margin)

    def _replan(self, now, margin=0.0):
        """Plan the segment after the current one for the target speed; publish the plan."""
        current = self.current
        if self.upcoming is not None and self.upcoming.start_time < now + margin:
            # Too close to the boundary to change: one step later. From standing too: a start
            # once planned keeps its time, so that a stream of changing commands can never
            # postpone it (nor cancel it once the playhead may be entering it).
            return
        if self.options.mode == ON_DEMAND:
            following = self._on_demand_after(current, now + margin)
        elif isinstance(current, Standing):
            following = (self._next_after(current, self.target_speed, now + margin)
                         if self.target_speed > 0.0 else None)
        else:
            following = self._next_after(current, self.target_speed, current.end_time)
        self.upcoming = following
        self.plan = Plan(current, following)

    @property
    def walking(self) -> bool:
        """Whether the planner is in a step, has one planned, or rests with the feet apart."""
        return (isinstance(self.current, (PlannedStep, Resting))
                or isinstance(self.upcoming, PlannedStep))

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
            # The first swing is the other foot's: its own clearance (per side).
            clearance = -side * self.subject.side_differences(self.options.symmetry)[2] / 2.0
            start = StepStart(now, side, current.feet_x, support_y, other_y,
                              other_clearance=clearance)
            step = self._reachable(start, current.stance, 0.0, min(target, launch),
                                   self.feasible.low)
            return PlannedStep(step, self.options.sample_rate, self.options.joints,
                               current.pose)
        step = current.step
        start = step.next_start()
        pose = current.end_pose
        if step.kind == 'stop':
            left_y, right_y = ((start.support_y, start.other_y) if start.support_side == LEFT
                               else (start.other_y, start.support_y))
            return Standing(self.subject, start.time, start.support_x, left_y, right_y,
                            self.options.joints, pose)
        v0 = step.after.speed
        before = step.after
        if target <= 0.0 and v0 <= launch + 1e-9:
            step = self._step(start, before, GaitEnd.stand(self.subject, before.step_width))
        else:
            goal = target if target > 0.0 else self.min_speed
            v1 = min(max(goal, v0 - change), v0 + change, self.max_speed)
            # Below the minimum (after a start, or a raised limit) ramp up, never jump.
            v1 = max(v1, min(self.min_speed, v0 + change))
            step = self._reachable(start, before, v0, v1, v0)
        return PlannedStep(step, self.options.sample_rate, self.options.joints, pose)

    def _reachable(self, start, before, v0, v1, fallback):
        """
        Return the step from `before` to the gait at `v1`, or a smaller change the legs follow.

        Steady gaits are checked by feasibility, but a speed change places the landing foot
        for the new speed under a CoM that still moves at the old one: a large change of long
        steps can ask a leg to be longer than it is. The change is halved up to REACH_RETRIES
        times; the last resort is `fallback` (the steady speed, or from standing the slowest
        feasible one: a first step may start below `min_speed`, which the next steps ramp up
        to).
        """
        speed = v1
        for _ in range(REACH_RETRIES + 1):
            step = self._step(start, before, self._gait(speed))
            if (step.steady or _steady_unrolled(step) or not self.options.gait.check_legs
                    or not _legs_limited(step)):
                return step             # a steady gait's legs were checked by feasibility
            speed = v0 + (speed - v0) / 2.0
            if (speed - fallback) * (v1 - fallback) <= 0.0:
                break                   # halved down to the fallback, or past it
        return self._step(start, before, self._gait(fallback))

    def _step(self, start, before, after):
        """Build the step from `before` to `after` at `start`: the one place steps are made."""
        return Step(self.subject, start, before, after, self._shape(start, before, after))

    def _shape(self, start, before, after):
        """
        Return the step's own parameters beyond its gaits (step.StepShape).

        Per side (docs/model.md, section 8): the step landing side s is (1 + s a/2) times the
        symmetric one; the support foot's toe-off gives its side's stance share; the support
        foot lifts with its side's clearance; the landing foot strikes with its side's pitch.
        Turning: the path's curvature at the step's start (the step before's end) and end.
        """
        length, stance, clearance, pitch = self.subject.side_differences(self.options.symmetry)
        sides = {}
        if length or stance or clearance or pitch:
            support = start.support_side
            walking = before if after.standing else after
            shift = (_toe_off_shift(self.subject, walking, support, length, stance)
                     if length or stance else 0.0)
            sides = {'duration_scale': 1.0 - support * length / 2.0, 'toe_off_shift': shift,
                     'lifting_clearance': support * clearance / 2.0,
                     'heel_strike_offset': -support * pitch / 2.0}
        k0 = start.curvature
        k1 = self._curvature(start, before, after, sides.get('duration_scale', 1.0))
        if not sides and k0 == 0.0 and k1 == 0.0:
            return STRAIGHT
        return StepShape(curvature_start=k0, curvature_end=k1, **sides)

    def _curvature(self, start, before, after, duration_scale=1.0):
        """
        Return the path curvature (1/m) a step ends with: the target yaw rate over its end speed.

        Within the subject's turn limits: at most 1 / min_turn_radius, and a heading change
        over the step, (k0 + k1) L / 2 for CoM travel L (its duration scale included), of at
        most max_heading_change_per_step. A stop step ends straight (docs/model.md, section 8).
        """
        if after.standing or self.target_yaw_rate == 0.0:
            return 0.0
        subject = self.subject
        tightest = 1.0 / subject.min_turn_radius
        travel = duration_scale * (before.speed + after.speed) / (before.frequency +
                                                                  after.frequency)
        turn = 2.0 * subject.max_heading_change_per_step / travel
        k0 = start.curvature
        wanted = self.target_yaw_rate / after.speed
        return min(max(wanted, -tightest, -turn - k0), tightest, turn - k0)

    def yaw_rate_limit(self, speed):
        """Return the largest yaw rate (rad/s) a steady walk at `speed` may turn at."""
        gait = self._gait(speed)
        return min(speed / self.subject.min_turn_radius,
                   self.subject.max_heading_change_per_step * gait.frequency)

    def _gait(self, speed):
        return GaitEnd.walking(gait_parameters(self.subject, speed, self.options.gait))


@functools.lru_cache(maxsize=256)
def _toe_off_shift(subject, gait, support, length, stance):
    """
    Return the toe-off shift (share of the step) that gives the support foot its stance share.

    In the steady per-side gait at `gait` (a GaitEnd) the support foot landed at the heel
    strike of a step scaled 1 + support a/2 and stands until toe-off in this one, scaled
    1 - support a/2; its stride is the two steps. Its stance share is to be the symmetric
    gait's, (1 - u_HS + u_TO)/2, plus support * stance/2 (docs/model.md, section 8, per side).
    """
    origin = StepStart(0.0, support, 0.0, 0.0, 0.0)
    landed = Step(subject, replace(origin, support_side=-support), gait, gait,
                  StepShape(duration_scale=1.0 + support * length / 2.0))
    this = Step(subject, origin, gait, gait,
                StepShape(duration_scale=1.0 - support * length / 2.0))
    share = (1.0 - gait.heel_strike_phase + gait.toe_off_phase) / 2.0 + support * stance / 2.0
    toe_off = share * (landed.duration + this.duration) - landed.duration \
        + landed.heel_strike_time
    return (toe_off - this.toe_off_time) / this.duration


#: Steps the planner walks from standing before walked_steps keeps any: by then it is steady.
SETTLING_STEPS = 6


def walked_steps(subject, speed, count, options=PlannerOptions()):
    """
    Return `count` consecutive steps of the planner's own steady walk at `speed`.

    Unlike stride.steady_steps (one steady step repeated) these are planned as the node plans
    them, per side included (their StepShape): the planner walks from standing, and the steps
    are those after SETTLING_STEPS, all at `speed`.
    """
    planner = StepPlanner(subject, replace(options, joints=False))
    planner.command(speed, 0.0)
    walk, t = [], 0.0
    while len(walk) < SETTLING_STEPS + count:
        planner.sample(t)
        step = getattr(planner.current, 'step', None)
        if step is not None and (not walk or walk[-1] is not step):
            walk.append(step)
        t += 0.01
    return walk[SETTLING_STEPS:]
