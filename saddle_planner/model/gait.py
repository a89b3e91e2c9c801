"""
Steady-gait parameters at one walking speed: eq. 1, 2, 3, 6 and 8 with docs/model.md's readings.

Everything here is scalar and closed form except t_HS0, the root of eq. 6 line 1 (brentq). The
results are cached per (subject, speed, options): a planner at constant speed computes them once.
Which speeds are physical is feasibility.py's, above the legs.
"""

from dataclasses import dataclass
import functools
import math

import numpy as np
from scipy.optimize import brentq

from .errors import InputError
from .subject import DOUBLE_SUPPORT_STANCE, float_problem, SubjectParameters

#: Standard gravity (m/s^2, CGPM 1901): the acceleration margin's g.
GRAVITY = 9.80665
#: A_y laws (eq. 3): see GaitOptions.a_y_law.
A_Y_LAWS = ('paper', 'dimensional')
#: Shapes of eq. 8's branches: 'smooth' (C2 quintic, the default) or 'paper' (half cosines).
COM_HEIGHT_LAWS = ('smooth', 'paper')
#: 'human': where the paper is silent, follow people (docs/model.md, section 5 and "Slow
#: walking"); 'paper': the paper's model alone (mirror toe-off, half-cosine eq. 8, A_y as
#: printed), to reproduce its results.
READINGS = ('human', 'paper')
#: Reading 9b: the CoM sways at most this share of half the step width towards the support
#: foot, and follows the A_y law unchanged up to SWAY_KNEE of that bound.
SWAY_LIMIT = 0.9
SWAY_KNEE = 0.7
#: Reading 11b: the saddle line that places the swing foot is drawn through a CoM with the
#: paper's sway (without the subject's gain), bounded below LINE_LIMIT d_SW / pi and unchanged
#: up to LINE_KNEE d_SW / pi: at d_SW / pi the line stops running forward, and near it the
#: swinging foot all but stalls after lift-off and before landing.
LINE_KNEE = 0.6
LINE_LIMIT = 0.8
#: Shortest swing half (toe-off to mid-swing) as a share of the step, below which the trailing
#: foot could not be brought level with the support foot.
MIN_LIFT_PHASE = 0.05
#: GaitOptions.acceleration_margin's range (closed, subject.out_of_range): 0.9 leaves only gaits
#: whose CoM falls at under 0.1 g; at 1 none would be feasible.
ACCELERATION_MARGINS = (0.0, 0.9)
#: Heel strike t_HS0 is solved to this (s): far below any sample period (1 ms at 1 kHz).
HEEL_STRIKE_TOLERANCE = 1e-12
#: Steady gaits kept by gait_parameters' cache, by (subject, speed, options).
GAIT_CACHE_SIZE = 4096


class InfeasibleGait(InputError):
    """The model has no physical gait for this subject at this speed."""


@dataclass(frozen=True)
class GaitOptions:
    """Choices the paper leaves open (docs/model.md)."""

    #: 'human' (default) or 'paper': see READINGS.
    readings: str = 'human'
    #: 'paper': A_y = d_SW / (2 pi omega d_SL) as printed (= d_SW / (2 pi v), with 1 m/s implied);
    #: 'dimensional': A_y = d_SW / (2 pi).
    a_y_law: str = 'paper'
    #: Feasible only where the downward CoM acceleration stays below (1 - margin) g.
    acceleration_margin: float = 0.1
    #: 'smooth': eq. 8's extrema, timing and amplitude with C2 quintic branches (docs/model.md,
    #: reading 18b); 'paper': the half-cosine branches of eq. 8 as printed (corrected).
    #: None: 'paper' with the paper's readings, else 'smooth'.
    com_height_law: str = None
    #: Feasible only where the subject's legs reach every planned ankle within their ranges of
    #: motion (docs/model.md, section 6).
    check_legs: bool = True

    def __post_init__(self):
        if self.readings not in READINGS:
            raise ValueError(
                f'readings: {self.readings!r} is not known; allowed: {", ".join(READINGS)}')
        if self.com_height_law is None:
            object.__setattr__(self, 'com_height_law',
                               'paper' if self.readings == 'paper' else 'smooth')
        if self.a_y_law not in A_Y_LAWS:
            raise ValueError(
                f'a_y_law: {self.a_y_law!r} is not a known law; allowed: {", ".join(A_Y_LAWS)}')
        if self.com_height_law not in COM_HEIGHT_LAWS:
            raise ValueError(
                f'com_height_law: {self.com_height_law!r} is not a known law; allowed: '
                f'{", ".join(COM_HEIGHT_LAWS)}')
        problem = float_problem(self.acceleration_margin, *ACCELERATION_MARGINS)
        if problem:
            raise ValueError(f'acceleration_margin: {problem}')


@dataclass(frozen=True)
class GaitParameters:
    """One steady gait. Times in s from the step start (CoM over the support foot's CoR)."""

    speed: float            # v_W (m/s)
    step_length: float      # d_SL (m)
    step_width: float       # d_SW (m)
    heel_strike_angle: float  # theta_MaxHS (rad)
    step_time: float        # t_Step = d_SL / v (s)
    a_y: float              # mediolateral CoM amplitude (m)
    line_amplitude: float   # the sway the swing foot's saddle line is drawn through (m)
    t_hs0: float            # heel strike of the swinging foot (s)
    toe_off_time: float     # toe-off of the trailing foot: stance law, or mirror rule (s)
    ankle_lead_time: float  # d_xA / v: the CoM is over the support ankle this long before t0 (s)
    z_max: float            # highest CoM (m), eq. 8's z_MAX
    z_hs: float             # CoM height at heel strike (m), eq. 6 line 2
    a_z: float              # eq. 8 amplitude, half the drop (z_MAX - z_HS) / 2 (m)
    toe_off_angle: float    # foot pitch at toe-off: the subject's law, or more if the leg needs
    swing_speed_mid: float  # swinging foot's forward speed when it passes the support (m/s)
    max_downward_acceleration: float  # of the CoM, over the step (m/s^2)
    com_height_law: str     # GaitOptions.com_height_law this gait was made with
    readings: str = 'human'  # GaitOptions.readings this gait was made with

    @property
    def frequency(self) -> float:
        """omega_Step = 1 / t_Step (Hz)."""
        return 1.0 / self.step_time

    @property
    def cadence(self) -> float:
        """Return steps per minute."""
        return 60.0 / self.step_time

    @property
    def double_support_fraction(self) -> float:
        """Share of the gait cycle with both feet down: (t_TO - t_HS0) / t_Step."""
        return (self.toe_off_time - self.t_hs0) / self.step_time

    @property
    def stance_fraction(self) -> float:
        """Share of the gait cycle one foot is down: (t_Step - t_HS0 + t_TO) / (2 t_Step)."""
        return (self.step_time - self.t_hs0 + self.toe_off_time) / (2.0 * self.step_time)

    @property
    def swing_time(self) -> float:
        """One foot's time off the ground: t_Step + t_HS0 - t_TO (s)."""
        return self.step_time + self.t_hs0 - self.toe_off_time

    @property
    def heel_strike_phase(self) -> float:
        """u_HS = t_HS0 / t_Step."""
        return self.t_hs0 / self.step_time


def amplitude_y(step_width: float, speed: float, step_length: float, law: str) -> float:
    """Return A_y (eq. 3 text). 'paper' is d_SW / (2 pi omega d_SL) = d_SW / (2 pi v)."""
    if law == 'paper':
        frequency = speed / step_length
        return step_width / (2.0 * math.pi * frequency * step_length)
    return step_width / (2.0 * math.pi)


def soft_limit(value: float, knee: float, limit: float) -> float:
    """
    `value` up to `knee`, then an exponential approach to `limit` (never reached).

    Continuous with a continuous slope at the knee, and increasing: a law bounded this way is
    unchanged wherever it stayed below the knee.
    """
    if value <= knee:
        return value
    room = limit - knee
    return limit - room * math.exp(-(value - knee) / room)


def sway_amplitudes(subject, speed, width, length, options):
    """
    Return (A_y, the line's amplitude): the CoM's sway and the one the saddle line uses.

    'paper': both A_y as printed (times the subject's gain). 'human': A_y times the gain,
    bounded inside the support foot (reading 9b), and the line's sway the paper's A_y, bounded
    below d_SW / pi (reading 11b).
    """
    law = amplitude_y(width, speed, length, options.a_y_law)
    if options.readings == 'paper':
        return law * subject.lateral_sway_gain, law * subject.lateral_sway_gain
    bound = SWAY_LIMIT * width / 2.0
    a_y = soft_limit(law * subject.lateral_sway_gain, SWAY_KNEE * bound, bound)
    line_bound = width / math.pi
    return a_y, soft_limit(min(law, a_y), LINE_KNEE * line_bound, LINE_LIMIT * line_bound)


@functools.lru_cache(maxsize=GAIT_CACHE_SIZE)
def gait_parameters(subject: SubjectParameters, speed: float,
                    options: GaitOptions = GaitOptions()) -> GaitParameters:
    """Return the steady gait at `speed` (m/s), or raise InfeasibleGait naming the reason."""
    if not math.isfinite(speed) or speed <= 0.0:
        raise InfeasibleGait(f'speed: {speed!r} m/s; a steady gait needs a finite speed > 0')
    d = subject.foot_cor_distance
    width = subject.step_width(speed)
    length = subject.step_length(speed)
    theta = subject.heel_strike_angle(speed)
    step_time = length / speed
    a_y, a_line = sway_amplitudes(subject, speed, width, length, options)
    half_width = width / 2.0
    if not a_line < width / math.pi:
        raise InfeasibleGait(
            f'speed {speed:.3f} m/s: A_y = {a_y:.4f} m is not below d_SW / pi = '
            f'{width / math.pi:.4f} m, so the saddle line would run backwards '
            f'(docs/model.md, reading 11; the human readings bound it, reading 11b)')

    # eq. 6 line 1, corrected sign (docs/model.md, reading 13): the saddle line reaches the
    # landing heel.
    reach = length - d * math.cos(theta)

    def heel_strike_residual(t):
        return width * speed * t - reach * (half_width
                                            - a_line * math.cos(math.pi * t / step_time))

    t_hs0 = brentq(heel_strike_residual, 0.0, step_time, xtol=HEEL_STRIKE_TOLERANCE)
    if not 0.0 < t_hs0 < step_time / 2.0:
        raise InfeasibleGait(
            f'speed {speed:.3f} m/s: heel strike at {t_hs0:.4f} s leaves no double support in '
            f'a step of {step_time:.4f} s')

    # eq. 2 and z_MAX (readings 2, 3, 6).
    lateral_and_ankle = subject.pendulum_length ** 2 - half_width ** 2 \
        - subject.ankle_cor_distance ** 2
    z_max = math.sqrt(lateral_and_ankle)
    leg = z_max - subject.ankle_height                     # L_leg
    leg_reach_sq = leg ** 2 + half_width ** 2              # L^2, ankle to CoM

    # eq. 6 line 2 (docs/model.md, reading 16): CoM height with the landing foot at theta about
    # its heel.
    radius, elevation = subject.ankle_heel_radius, subject.ankle_heel_angle
    ankle_x = length - d + radius * math.cos(theta + elevation)   # from the support CoR
    ankle_z = radius * math.sin(theta + elevation)
    dx = ankle_x - speed * t_hs0
    dy = half_width + a_y * math.cos(math.pi * t_hs0 / step_time)
    under = leg_reach_sq - dx ** 2 - dy ** 2
    if under <= 0.0:
        raise InfeasibleGait(
            f'speed {speed:.3f} m/s: the landing ankle is {math.hypot(dx, dy):.4f} m from the '
            f'CoM, beyond the leg ({math.sqrt(leg_reach_sq):.4f} m)')
    z_hs = ankle_z + math.sqrt(under)
    if not z_hs < z_max:
        raise InfeasibleGait(
            f'speed {speed:.3f} m/s: CoM height at heel strike {z_hs:.4f} m is not below '
            f'z_MAX {z_max:.4f} m')
    a_z = (z_max - z_hs) / 2.0
    ankle_lead_time = subject.ankle_cor_distance / speed

    rise = step_time - t_hs0 - ankle_lead_time
    if rise <= 0.0:
        raise InfeasibleGait(f'speed {speed:.3f} m/s: eq. 8 has no rising branch')
    # Both readings' accelerations are odd about each branch's middle: the largest downward
    # value equals the largest upward one.
    max_down = com_acceleration_peak(t_hs0 / step_time, ankle_lead_time / step_time, a_z,
                                     options.com_height_law) / step_time ** 2

    if options.readings == 'paper':
        # The mirror rule (reading 14): the saddle line from the new support foot reaches the
        # trailing toe as long after the step start as the heel strike came before its end.
        toe_off_time = step_time - t_hs0
    else:
        # Toe-off from the subject's stance fraction (docs/model.md, "Toe-off"): double
        # support per step is (2 stance - 1) t_Step after eq. 6's heel strike.
        stance = subject.stance_fraction(speed)
        if not stance > DOUBLE_SUPPORT_STANCE:
            raise InfeasibleGait(
                f"speed {speed:.3f} m/s: the subject's stance fraction {stance:.3f} leaves no "
                f'double support (walking needs more than {DOUBLE_SUPPORT_STANCE})')
        toe_off_time = t_hs0 + (2.0 * stance - 1.0) * step_time
    stance = (step_time - t_hs0 + toe_off_time) / (2.0 * step_time)
    if not toe_off_time <= step_time * (1.0 - MIN_LIFT_PHASE):
        raise InfeasibleGait(
            f'speed {speed:.3f} m/s: a stance fraction of {stance:.3f} puts toe-off at '
            f'{toe_off_time:.4f} s, too late in a step of {step_time:.4f} s (heel strike at '
            f'{t_hs0:.4f} s) for the foot to swing through')
    u_to = toe_off_time / step_time
    z_to = float(com_height_steady(t_hs0 / step_time, ankle_lead_time / step_time, z_max, a_z,
                                   u_to, options.com_height_law)[0])
    dy_to = half_width - a_y * math.cos(math.pi * u_to)
    needed = toe_rocker_angle(subject, speed * toe_off_time - d, z_to,
                              leg_reach_sq - dy_to ** 2)
    if needed is None:
        raise InfeasibleGait(
            f'speed {speed:.3f} m/s: at toe-off the CoM is out of reach of the trailing leg '
            f'even on its toes')
    toe_off_angle = max(subject.toe_off_pitch(speed), needed)

    # Swing speed where the feet pass (t0): the saddle line's rate scaled by the mean of the
    # affine maps of the two swing halves (docs/model.md, "Swing").
    line_rate = width * speed / (half_width - a_line)
    landing_map = (length - d + d * math.cos(theta)) / reach
    lifting_map = (length - d + d * math.cos(toe_off_angle)) / reach
    swing_speed_mid = line_rate * (landing_map + lifting_map) / 2.0

    return GaitParameters(
        speed=speed, step_length=length, step_width=width, heel_strike_angle=theta,
        step_time=step_time, a_y=a_y, line_amplitude=a_line, t_hs0=t_hs0,
        toe_off_time=toe_off_time,
        ankle_lead_time=ankle_lead_time, z_max=z_max, z_hs=z_hs, a_z=a_z,
        toe_off_angle=toe_off_angle, swing_speed_mid=swing_speed_mid,
        max_downward_acceleration=max_down,
        com_height_law=options.com_height_law, readings=options.readings)


def com_height_steady(u_hs, u_ankle, z_max, a_z, u, law='smooth'):
    """
    Eq. 8 in step phase u = t / t_Step, with readings 4, 17, 18 (and 18b): (z, dz/du), arrays.

    Falls from z_MAX (CoM over the support ankle, u = -u_ankle) to z_HS at heel strike, rises
    to z_MAX over the next support ankle (u = 1 - u_ankle), then falls again. 'paper': each
    branch a half cosine; 'smooth': each branch the quintic with zero end velocity and the
    end accelerations of _smooth_end_acceleration, so that z is C2 over the whole walk.
    """
    u = np.asarray(u, dtype=float)
    fall = u_hs + u_ankle
    rise = 1.0 - fall
    # Branch 0: the fall from the previous z_MAX, 1: the rise, 2: the fall after z_MAX.
    branch = (u > u_hs).astype(np.intp) + (u > 1.0 - u_ankle)
    starts = np.array((-u_ankle, u_hs, 1.0 - u_ankle))
    lengths = np.array((fall, rise, fall))
    length = lengths[branch]
    s = (u - starts[branch]) / length
    if law == 'paper':
        centre = z_max - a_z
        sign = np.array((1.0, -1.0, 1.0))[branch]
        angle = np.pi * s
        return centre + sign * a_z * np.cos(angle), -sign * a_z * np.pi * np.sin(angle) / length
    # z = z0 + sign (drop P(s) + D^2 A (E0 - E1)(s)) as a quintic in s per branch, with
    # P = 10 s^3 - 15 s^4 + 6 s^5 and E0 - E1 = s^2/2 - 2 s^3 + 5 s^4/2 - s^5.
    drop = 2.0 * a_z
    top = _smooth_end_acceleration(drop, fall, rise)
    table = np.empty((3, 5))
    for index, (sign, span) in enumerate(((-1.0, fall), (1.0, rise), (-1.0, fall))):
        k = span * span * top
        table[index] = (z_max - drop if sign > 0.0 else z_max, sign * 0.5 * k,
                        sign * (10.0 * drop - 2.0 * k), sign * (-15.0 * drop + 2.5 * k),
                        sign * (6.0 * drop - k))
    c0, c2, c3, c4, c5 = table[branch].T
    z = c0 + s * s * (c2 + s * (c3 + s * (c4 + s * c5)))
    rate = s * (2.0 * c2 + s * (3.0 * c3 + s * (4.0 * c4 + s * 5.0 * c5))) / length
    return z, rate


def _smooth_end_acceleration(drop, fall, rise):
    """
    Acceleration (per unit phase^2) at both extrema of the smooth reading.

    4 drop / D^2 over the shorter branch D: the value that minimises the peak acceleration of
    the quintic (measured over the speeds in docs/model.md, reading 18b); shared by both
    branches so that the acceleration is continuous at z_MAX and z_HS.
    """
    return 4.0 * drop / min(fall, rise) ** 2


def com_acceleration_peak(u_hs, u_ankle, a_z, law='smooth'):
    """Return the largest CoM acceleration magnitude per unit phase^2 (down and up alike)."""
    fall = u_hs + u_ankle
    rise = 1.0 - u_hs - u_ankle
    drop = 2.0 * a_z
    if law == 'paper':
        # Half cosines: the extremes sit at the branch ends of the shorter branch.
        return a_z * math.pi ** 2 / min(fall, rise) ** 2
    top = _smooth_end_acceleration(drop, fall, rise)
    peak = top
    for length in (fall, rise):
        # A branch's acceleration is a cubic in s, odd about s = 1/2 (so its largest downward
        # and upward values are equal): a(s) = -(drop P''(s) / D^2 + top (E0'' - E1'')(s)).
        k = drop / (length * length)
        c3, c2, c1, c0 = 20.0 * top - 120.0 * k, 180.0 * k - 30.0 * top, \
            12.0 * top - 60.0 * k, -top
        roots = _quadratic_roots(3.0 * c3, 2.0 * c2, c1)
        for s in [r for r in roots if 0.0 < r < 1.0]:
            peak = max(peak, abs(((c3 * s + c2) * s + c1) * s + c0))
    return peak


def _quadratic_roots(a, b, c):
    if a == 0.0:
        return [-c / b] if b != 0.0 else []
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return []
    root = math.sqrt(disc)
    return [(-b - root) / (2.0 * a), (-b + root) / (2.0 * a)]


def toe_rocker_angle(subject: SubjectParameters, com_x, com_z, reach_sq):
    """
    Heel-up angle of a foot pivoting on its metatarsus that puts the ankle at leg length.

    `com_x`, `com_z`: CoM relative to the metatarsus (m); `reach_sq`: squared leg length left
    after the lateral offset. Closed form (two circles meet); 0 if the flat foot reaches; None if
    no angle does.
    """
    return _rocker_angle(subject.ankle_metatarsus_radius, subject.ankle_metatarsus_angle,
                         -com_x, com_z, reach_sq)


def heel_rocker_angle(subject: SubjectParameters, com_x, com_z, reach_sq):
    """
    Toe-up angle of a foot pivoting on its heel that puts the ankle at leg length.

    `com_x` is the CoM ahead of the heel (negative when behind it). See toe_rocker_angle.
    """
    return _rocker_angle(subject.ankle_heel_radius, subject.ankle_heel_angle,
                         com_x, com_z, reach_sq)


def _rocker_angle(radius, elevation, forward, up, reach_sq):
    # In the pivot's frame, mirrored so that the ankle sits at angle `elevation + phi` and the
    # CoM at (forward, up): |C - A|^2 = reach_sq  <=>  C . A = (|C|^2 + radius^2 - reach_sq) / 2.
    distance = math.hypot(forward, up)
    flat = (forward - radius * math.cos(elevation)) ** 2 + (up - radius * math.sin(elevation)) ** 2
    if flat <= reach_sq:
        return 0.0
    ratio = (distance ** 2 + radius ** 2 - reach_sq) / (2.0 * radius * distance)
    if not -1.0 <= ratio <= 1.0:
        return None
    # forward cos(a) + up sin(a) = distance cos(a - beta), beta = atan2(up, forward).
    beta = math.atan2(up, forward)
    alpha = beta - math.acos(ratio)
    phi = alpha - elevation
    return phi if 0.0 <= phi < math.pi / 2.0 else None


def standing_height(subject: SubjectParameters, stance_width: float) -> float:
    """Return the CoM height standing on flat feet width apart, CoM over the CoRs."""
    half_width = stance_width / 2.0
    leg = math.sqrt(subject.pendulum_length ** 2 - half_width ** 2
                    - subject.ankle_cor_distance ** 2) - subject.ankle_height
    return subject.ankle_height + math.sqrt(leg ** 2 - subject.ankle_cor_distance ** 2)
