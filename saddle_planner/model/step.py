"""
One step of the planner: from the CoM over one foot's CoR to the CoM over the other's.

A step blends from the gait it starts in (`before`) to the gait it ends in (`after`) with a C2
smootherstep w(tau / T), and its phase is the integral of the blended step frequency, so that
position and velocity of the CoM, and position of both feet, are continuous at both ends
whatever the two gaits are (docs/model.md, "Speed changes"). A start step blends from standing,
a stop step to standing. Every channel is a vectorised function of the time since step start.
"""

from dataclasses import dataclass
import math

import numpy as np

from .gait import com_height_steady, GaitParameters, standing_height
from .subject import SubjectParameters

# Columns of a sampled step.
COM_X, COM_Y, COM_Z, COM_VX, COM_VY, COM_VZ = range(6)
LEFT_X, LEFT_Y, LEFT_Z, LEFT_PITCH = range(6, 10)
RIGHT_X, RIGHT_Y, RIGHT_Z, RIGHT_PITCH = range(10, 14)
SPEED, CYCLE = 14, 15
#: Headings (yaw about +z, rad, + turns left; REP 103) of the walking path at the CoM and at
#: each foot: 0 in a step's own unrolled rows, set by turning.py where the path turns.
COM_YAW, LEFT_YAW, RIGHT_YAW = 16, 17, 18
#: Extra rows of Step.com: the lateral CoM the saddle line is drawn through, and its rate.
LINE_Y, LINE_VY = 6, 7
CHANNELS = ('com_x', 'com_y', 'com_z', 'com_vx', 'com_vy', 'com_vz',
            'left_x', 'left_y', 'left_z', 'left_pitch',
            'right_x', 'right_y', 'right_z', 'right_pitch', 'speed', 'cycle',
            'com_yaw', 'left_yaw', 'right_yaw')

# Foot pitch and swing path where the paper is silent (docs/model.md, "Foot pitch" and "Swing
# path"): shape constants fitted to the bundled gait-lab joint curves (saddle_planner/norms,
# source schreiber2019; scripts/fit_joint_curves.py, docs/model.md section 6) within the ranges
# the same trials' foot marker curves show (section 5: pitch where the feet pass 0.28-0.49 of
# the toe-off pitch, its rate 290-480 deg/s).
#: Share of the support window (step start to toe-off) before the heel leaves the ground.
HEEL_OFF = 0.056
#: Pitch rate at toe-off, in toe-off pitches per support window.
PUSH_OFF_RATE = 1.883
#: Pitch when the feet pass (mid-swing), as a share of the toe-off pitch.
MID_SWING_PITCH = 0.381
#: Pitch rate when the feet pass, in (toe-off + heel-strike pitch) per swing time (downward).
MID_SWING_PITCH_RATE = 1.5
#: Share of a stride from heel strike to foot flat, at least (the bundled gait-lab pitch
#: curves are within 2 deg of flat at 12 %, comfortable and fast alike; 0.08 fitted, the
#: search's lower bound: the landing foot's roll ends when the other foot lifts, if later).
FOOT_FLAT = 0.08
#: The landing foot turns toe-up sooner than the Hermite piece alone would (toe_up_pull): the
#: bundled gait-lab pitch curves are 6-23 deg toe-up at 88-92 % of the cycle, where that piece
#: gives 5-14 (1.3 and 1.6 m/s). People even pass the heel-strike pitch (by 14 % comfortable,
#: 29 % fast, at 94-96 %) and rotate back; the planner does not, because its heel-strike pitch
#: is also the most toe-up one (subject.heel_strike_angle_*, and `gait fit` reads it so).
#: Fitted, like the constants above, to the gait-lab joint curves (scripts/fit_joint_curves.py).
LANDING_TOE_UP = 1.0
LANDING_TOE_UP_POWER = 2.0
#: The lifting foot's lead over the saddle line, as a share of the first swing half's travel:
#: a bump 16 s^2 (1 - s)^2 (value and rate 0 at lift-off and where the feet pass), so the
#: foot moves off sooner, as people's does. At 10-40 % of swing the saddle line alone leaves
#: it 1-3 points of its travel behind the gait lab's fourteen adults at 1.0-1.9 m/s (they have
#: moved it 14 % of the way at 20 % of swing, at both speeds). Set from that travel, not
#: fitted: 0.055-0.076 match people's at 20 % of swing from 1.0 to 1.9 m/s (docs/model.md,
#: section 3, "Swing lead"). 0 with the paper's readings (GaitEnd.swing_lead).
SWING_LEAD = 0.06
#: Share of the first swing half at which the heel-height target is checked (9 points).
_HEEL_CHECK = np.linspace(0.1, 0.5, 9)
#: Share of the landing swing half at which heel and toe are checked above the ground: to
#: 0.999, since a cubic heel path that undershoots does so at its end, as (1 - s)^2 does.
_LANDING_CHECK = np.concatenate((np.linspace(0.05, 0.95, 19), 1.0 - np.geomspace(0.04, 0.001, 8)))
#: A shifted toe-off stays this share of the step after heel strike and before the step's end
#: (the latter as feasibility asks of every gait: 5 % of the step to swing the foot level).
TOE_OFF_MARGINS = (0.02, 0.05)

# Gait phase codes (published as they are; see README).
STANDING, DOUBLE_SUPPORT, LEFT_SUPPORT, RIGHT_SUPPORT = 0, 1, 2, 3
PHASE_NAMES = ('standing', 'double_support', 'left_support', 'right_support')
LEFT, RIGHT = 1, -1


def foot_contacts(phase):
    """Return (left on the ground, right on the ground) for phase codes (arrays or scalars)."""
    phase = np.asarray(phase)
    both = (phase == STANDING) | (phase == DOUBLE_SUPPORT)
    return both | (phase == LEFT_SUPPORT), both | (phase == RIGHT_SUPPORT)


def smootherstep(s):
    """C2 ease 0 -> 1 on [0, 1]: w = 10 s^3 - 15 s^4 + 6 s^5 (clipped outside)."""
    s = np.minimum(np.maximum(s, 0.0), 1.0)
    return s * s * s * (10.0 + s * (-15.0 + 6.0 * s))


def _smootherstep_scalar(s: float) -> float:
    s = min(max(s, 0.0), 1.0)
    return s * s * s * (10.0 + s * (-15.0 + 6.0 * s))


def smootherstep_rate(s):
    """dw/ds of smootherstep."""
    s = np.minimum(np.maximum(s, 0.0), 1.0)
    return 30.0 * s * s * (1.0 - s) ** 2


def heel_rise(s):
    """
    Heel-up share of the toe-off pitch over the support window s in [0, 1] (docs/model.md).

    Flat until HEEL_OFF, then a cubic that reaches 1 at toe-off still rising at PUSH_OFF_RATE
    (the foot keeps plantarflexing into early swing), with zero slope where the heel leaves.
    """
    s = np.minimum(np.maximum(s, 0.0), 1.0)
    late = np.maximum(s - HEEL_OFF, 0.0) / (1.0 - HEEL_OFF)
    slope = PUSH_OFF_RATE * (1.0 - HEEL_OFF)
    return late * late * ((3.0 - slope) + (slope - 2.0) * late)


def toe_up_pull(s):
    """
    Return the share by which the landing foot's pitch is pulled to its heel-strike pitch.

    LANDING_TOE_UP s^LANDING_TOE_UP_POWER over the swing's second half (s from the feet passing
    to heel strike): zero with zero rate at s = 0, and where it is LANDING_TOE_UP, at heel
    strike, the pitch is already the heel-strike pitch at rest, so pitch and its rate stay
    continuous and the foot is never more toe-up than it lands.
    """
    return LANDING_TOE_UP * s ** LANDING_TOE_UP_POWER


def hermite(s, p0, m0, p1, m1):
    """Cubic Hermite from p0 (slope m0 per unit s) at s = 0 to p1 (slope m1) at s = 1."""
    c2 = 3.0 * (p1 - p0) - 2.0 * m0 - m1
    c3 = 2.0 * (p0 - p1) + m0 + m1
    return p0 + s * (m0 + s * (c2 + s * c3))


def smootherstep_integral(s):
    """Integral of smootherstep from 0 to s (s in [0, 1]); 1/2 at s = 1."""
    return s ** 4 * (2.5 + s * (-3.0 + s))


@dataclass(frozen=True)
class GaitEnd:
    """What a step blends from or to: a steady gait, or standing (speed 0)."""

    speed: float
    frequency: float
    a_y: float
    step_width: float
    heel_strike_angle: float
    toe_off_angle: float
    heel_strike_phase: float
    ankle_phase: float
    z_max: float
    a_z: float
    swing_speed_mid: float
    swing_time: float
    standing: bool
    toe_off_phase: float = 0.0
    #: Swinging foot's pitch (rad) and pitch rate (rad/s) when it passes the support foot.
    mid_swing_pitch: float = 0.0
    mid_swing_pitch_rate: float = 0.0
    com_height_law: str = 'smooth'
    #: The sway the swing foot's saddle line is drawn through (gait.py, reading 11b).
    line_amplitude: float = 0.0
    #: The lifting foot's lead over the saddle line (SWING_LEAD; 0: the paper's eq. 5 alone).
    swing_lead: float = 0.0

    @classmethod
    def walking(cls, gait: GaitParameters) -> 'GaitEnd':
        """Wrap a steady gait."""
        rate = -MID_SWING_PITCH_RATE * (gait.toe_off_angle + gait.heel_strike_angle) \
            / gait.swing_time
        return cls(gait.speed, gait.frequency, gait.a_y, gait.step_width,
                   gait.heel_strike_angle, gait.toe_off_angle, gait.heel_strike_phase,
                   gait.ankle_lead_time / gait.step_time, gait.z_max, gait.a_z,
                   gait.swing_speed_mid, gait.swing_time, False,
                   gait.toe_off_time / gait.step_time, MID_SWING_PITCH * gait.toe_off_angle,
                   rate, gait.com_height_law, gait.line_amplitude,
                   SWING_LEAD if gait.readings == 'human' else 0.0)

    @classmethod
    def stand(cls, subject: SubjectParameters, stance_width: float) -> 'GaitEnd':
        """Standing on flat feet `stance_width` apart, CoM centred over them."""
        return cls(0.0, 0.0, 0.0, stance_width, 0.0, 0.0, 0.0, 0.0,
                   standing_height(subject, stance_width), 0.0, 0.0, 0.0, True)

    def height(self, u):
        """Return the CoM height and its rate per unit phase in this gait, at step phase u."""
        if self.standing:
            return np.full_like(u, self.z_max), np.zeros_like(u)
        return com_height_steady(self.heel_strike_phase, self.ankle_phase, self.z_max,
                                 self.a_z, u, self.com_height_law)


@dataclass(frozen=True)
class StepShape:
    """
    What makes one step its own beyond the two gaits it blends (issue 21).

    The planner's unit is a step planned from its own parameters: the gaits at its ends give
    its speed, frequency, width and timing; its shape adds what belongs to this step alone
    (its side's asymmetry, its turn). The default is the steady symmetric straight step, so a
    Step built without a shape is the one the model always planned.
    """

    #: This step's duration over the one its gaits give (2 / (f0 + f1)): at the same speeds
    #: its travel, the step length, scales with it (docs/model.md, section 8, per side).
    duration_scale: float = 1.0
    #: The support foot's toe-off, moved later by this share of the step's duration (its
    #: stance share; clamped between heel strike and the step's end, TOE_OFF_MARGINS).
    toe_off_shift: float = 0.0
    #: The support foot's toe clearance in the swing it starts here, minus the subject's (m);
    #: the next step carries it for that foot's landing half (StepStart.other_clearance).
    lifting_clearance: float = 0.0
    #: The landing foot's heel-strike pitch (toe up) minus the gaits' (rad).
    heel_strike_offset: float = 0.0
    #: Curvature (1/m, + turns left) of the walking path where the step starts and where it
    #: ends, blended over the step's CoM travel by smootherstep (turning.py, docs/model.md
    #: section 8): the step itself is planned straight, in the path's unrolled coordinates.
    curvature_start: float = 0.0
    curvature_end: float = 0.0


STRAIGHT = StepShape()


@dataclass(frozen=True)
class StepStart:
    """Where a step begins: the support foot and where the other foot is."""

    time: float
    support_side: int       # LEFT (+1) or RIGHT (-1)
    support_x: float        # support foot CoR
    support_y: float
    other_y: float          # lateral position of the other foot at step start (its x = support_x)
    #: The other foot's toe clearance in the swing it is in, minus the subject's (m): what it
    #: lifted with (the step before's StepShape.lifting_clearance), so both halves agree.
    other_clearance: float = 0.0
    #: Curvature of the walking path where the step starts (1/m): the step before's end one.
    curvature: float = 0.0


class Step:
    """A planned step: scalars fixed at construction, channels evaluated on demand."""

    def __init__(self, subject: SubjectParameters, start: StepStart, before: GaitEnd,
                 after: GaitEnd, shape: StepShape = STRAIGHT):
        if before.standing and after.standing:
            raise ValueError('a step must start or end walking')
        self.subject, self.start, self.before, self.after = subject, start, before, after
        self.shape = shape
        self.kind = 'start' if before.standing else 'stop' if after.standing else 'walk'
        #: A steady step repeats the one before it: the same gait at both ends, no shape.
        self.steady = before == after and shape == STRAIGHT
        walking = after if before.standing else before if after.standing else None
        f0, f1 = before.frequency, after.frequency
        self.duration = 2.0 / (f0 + f1) * shape.duration_scale
        #: The frequency added over the step as c smootherstep_rate(s), so that the phase
        #: reaches 1 at the step's own duration (Hz; 0 unless the shape scales the duration).
        self.extra_frequency = (1.0 / self.duration - (f0 + f1) / 2.0
                                if shape.duration_scale != 1.0 else 0.0)
        self.travel = self.duration * (before.speed + after.speed) / 2.0
        self.landing_x = start.support_x + self.travel

        if walking is None:
            u_hs = (before.heel_strike_phase + after.heel_strike_phase) / 2.0
            u_to = (before.toe_off_phase + after.toe_off_phase) / 2.0
        else:
            u_hs, u_to = walking.heel_strike_phase, walking.toe_off_phase
        #: Step phases of heel strike and toe-off (the legs' reference timing, legs.py).
        self.heel_strike_phase, self.toe_off_phase = u_hs, u_to
        self.heel_strike_time = self._time_at_phase(u_hs)
        self.toe_off_time = self._time_at_phase(u_to)
        if shape.toe_off_shift:
            low, high = TOE_OFF_MARGINS
            self.toe_off_time = min(max(
                self.toe_off_time + shape.toe_off_shift * self.duration,
                self.heel_strike_time + low * self.duration), (1.0 - high) * self.duration)
            self.toe_off_phase = float(self._phase(self.toe_off_time)[0])
        w_hs = _smootherstep_scalar(self.heel_strike_time / self.duration)
        w_to = _smootherstep_scalar(self.toe_off_time / self.duration)

        def blend(name, weight):
            if walking is not None:
                return getattr(walking, name)
            return getattr(before, name) + (getattr(after, name) - getattr(before, name)) * weight

        self.heel_strike_angle = blend('heel_strike_angle', w_hs) + shape.heel_strike_offset
        #: Toe clearances (m) of the landing foot's swing half and the support foot's.
        self.landing_clearance = subject.swing_clearance + start.other_clearance
        self.lifting_clearance = subject.swing_clearance + shape.lifting_clearance
        self.toe_off_angle = blend('toe_off_angle', w_to)
        landing_width = before.step_width + (after.step_width - before.step_width) * w_hs
        self.landing_y = -start.support_side * landing_width / 2.0
        d = subject.foot_cor_distance
        self.heel_strike_x = self.landing_x - d + d * math.cos(self.heel_strike_angle)
        self.toe_off_x = start.support_x + d - d * math.cos(self.toe_off_angle)
        # Swing durations for the steps that swing a foot from or to flat ground.
        swing = walking.swing_time if walking is not None else before.swing_time
        self.lift_time = max(0.0, self.heel_strike_time - swing) if self.kind == 'start' else 0.0
        self.settle_time = (min(self.toe_off_time + swing,
                                self.duration - 0.1 * (self.duration - self.toe_off_time))
                            if self.kind == 'stop' else self.duration)
        # The landing foot rolls flat by toe-off, or FOOT_FLAT of a stride after its heel
        # strike if that is later (people: about 12 % at any speed; the bundled norms).
        self.foot_flat_time = min(self.duration, max(
            self.toe_off_time, self.heel_strike_time + FOOT_FLAT * 2.0 * self.duration))
        self._landing_swing = self._lifting_swing = None
        self._landing_pitch = self._landing_heel = self._lifting_pitch = None
        self._lifting_lift = self._landing_lift = 0.0
        self._event_times = np.array([0.0, self.heel_strike_time, self.toe_off_time,
                                      self.duration])

    # ---- time and the CoM --------------------------------------------------------------
    def _phase(self, tau):
        """Step phase u(tau) in [0, 1] and du/dtau: the integrated blended frequency."""
        f0, f1, T = self.before.frequency, self.after.frequency, self.duration
        s = tau / T
        u = f0 * tau + (f1 - f0) * T * smootherstep_integral(s)
        rate = f0 + (f1 - f0) * smootherstep(s)
        if self.extra_frequency:
            u = u + self.extra_frequency * T * smootherstep(s)
            rate = rate + self.extra_frequency * smootherstep_rate(s)
        return u, rate

    def _time_at_phase(self, u_target):
        """Invert u(tau): closed form at constant frequency, else safeguarded Newton."""
        if self.before.frequency == self.after.frequency and not self.extra_frequency:
            return u_target * self.duration
        low, high = 0.0, self.duration
        tau = u_target * self.duration
        for _ in range(60):
            u, rate = self._phase(tau)
            error = u - u_target
            if abs(error) < 1e-13:
                break
            if error > 0.0:
                high = tau
            else:
                low = tau
            step = tau - error / rate if rate > 0.0 else -1.0
            tau = step if low < step < high else (low + high) / 2.0
        return float(tau)

    def com(self, tau):
        """
        Return CoM rows (x, y, z, vx, vy, vz) at times `tau` (s from step start), and u.

        Two more rows follow: the lateral position and rate of the CoM that the saddle line is
        drawn through (reading 11b; the CoM's own where the paper's reading holds).
        """
        tau = np.asarray(tau, dtype=float)
        before, after, T = self.before, self.after, self.duration
        side = self.start.support_side
        com = np.empty((8, tau.size))
        if self.steady:     # steady gait: no blend terms
            u, u_rate = before.frequency * tau, before.frequency
            com[COM_X] = self.start.support_x + before.speed * tau
            com[COM_VX] = before.speed
            amplitude, amplitude_rate = before.a_y, 0.0
            line, line_rate = before.line_amplitude, 0.0
        else:
            s = tau / T
            w, w_rate = smootherstep(s), smootherstep_rate(s) / T
            w_int = smootherstep_integral(s)
            u, u_rate = self._phase(tau)
            com[COM_X] = (self.start.support_x + before.speed * tau
                          + (after.speed - before.speed) * T * w_int)
            com[COM_VX] = before.speed + (after.speed - before.speed) * w
            amplitude = before.a_y + (after.a_y - before.a_y) * w
            amplitude_rate = (after.a_y - before.a_y) * w_rate
            line = before.line_amplitude + (after.line_amplitude - before.line_amplitude) * w
            line_rate = (after.line_amplitude - before.line_amplitude) * w_rate
        angle = np.pi * u
        cos_u, sin_u = np.cos(angle), np.sin(angle)
        com[COM_Y] = side * amplitude * cos_u
        com[COM_VY] = side * (amplitude_rate * cos_u - (amplitude * np.pi) * sin_u * u_rate)
        com[LINE_Y] = side * line * cos_u
        com[LINE_VY] = side * (line_rate * cos_u - (line * np.pi) * sin_u * u_rate)
        z0, dz0 = before.height(u)
        if self.steady:
            com[COM_Z], com[COM_VZ] = z0, dz0 * u_rate
        else:
            z1, dz1 = after.height(u)
            com[COM_Z] = z0 + w * (z1 - z0)
            com[COM_VZ] = (dz0 + w * (dz1 - dz0)) * u_rate + w_rate * (z1 - z0)
        return com, u

    # ---- feet ---------------------------------------------------------------------------
    @staticmethod
    def _saddle_line(com, pivot_x, pivot_y, target_y):
        """
        Where the line from a support CoR through the CoM meets the other foot's lateral line.

        Note 11: x_int = x_S + (x_CoM - x_S) (y_O - y_S) / (y_CoM - y_S), and its rate, with
        the line's own lateral CoM (reading 11b).
        """
        x, y, vx, vy = com[COM_X], com[LINE_Y], com[COM_VX], com[LINE_VY]
        gap = target_y - pivot_y
        k = gap / (y - pivot_y)
        k_rate = -k * vy / (y - pivot_y)
        return pivot_x + (x - pivot_x) * k, vx * k + (x - pivot_x) * k_rate

    def _prepare_swings(self, ends):
        """
        Fit the two swing halves, which meet at mid-swing (docs/model.md, "Swing path").

        x: the saddle line (affine map plus Hermite end fixes); pitch and height: cubic
        Hermite pieces.

        `ends`: the CoM rows at step start, heel strike, toe-off and step end.
        """
        start, d = self.start, self.subject.foot_cor_distance
        if self.kind != 'start':
            span = self.heel_strike_time
            (_, line), (rate0, rate1) = self._saddle_line(
                ends[:, :2], start.support_x, start.support_y, self.landing_y)
            scale = (self.heel_strike_x - start.support_x) / (line - start.support_x)
            self._landing_swing = (scale, (self.before.swing_speed_mid - scale * rate0) * span,
                                   -scale * rate1 * span)
            pitch, rate = self.before.mid_swing_pitch, self.before.mid_swing_pitch_rate
            self._landing_pitch = (pitch, rate * span, -self.heel_strike_angle, 0.0)
            self._landing_heel = (self.landing_clearance + 2.0 * d * math.sin(pitch),
                                  2.0 * d * math.cos(pitch) * rate * span, 0.0, 0.0)
            # A cubic heel path that starts steeply (a long or low swing) would dip below the
            # ground before heel strike: a lift 16 s^2 (1 - s)^2 (zero value and rate at both
            # ends) keeps heel and toe above it (docs/model.md, section 8, per side). Mostly 0.
            check = _LANDING_CHECK
            heel = hermite(check, *self._landing_heel)
            toe = heel - 2.0 * d * np.sin(hermite(check, *self._landing_pitch))
            lowest = np.minimum(heel, toe)
            if lowest.min() < 0.0:
                self._landing_lift = float(np.max(-lowest / (16.0 * (check * (1.0 - check)) ** 2)))
        if self.kind != 'stop':
            span = self.duration - self.toe_off_time
            push = self.toe_off_angle * PUSH_OFF_RATE / self.toe_off_time   # rad/s at toe-off
            (line, _), (rate0, rate1) = self._saddle_line(
                ends[:, 2:], self.landing_x, self.landing_y, start.support_y)
            scale = (self.toe_off_x - self.landing_x) / (line - self.landing_x)
            lift_off_speed = d * math.sin(self.toe_off_angle) * push
            self._lifting_swing = (scale, (lift_off_speed - scale * rate0) * span,
                                   (self.after.swing_speed_mid - scale * rate1) * span)
            self._lifting_pitch = (self.toe_off_angle, push * span, self.after.mid_swing_pitch,
                                   self.after.mid_swing_pitch_rate * span)
            # Toe height c (3 s^2 - 2 s^3) + lift 16 s^2 (1 - s)^2: the lift that brings the
            # heel (toe + 2 d sin pitch) up to the subject's peak heel height.
            check = _HEEL_CHECK
            pitch = hermite(check, *self._lifting_pitch)
            heel = self.lifting_clearance * check * check * (3.0 - 2.0 * check) \
                + 2.0 * d * np.sin(pitch)
            bump = 16.0 * (check * (1.0 - check)) ** 2
            self._lifting_lift = max(0.0, float(np.min(
                (self.subject.swing_heel_height - heel) / bump)))

    @staticmethod
    def _saddle_swing(com, s, pivot_x, pivot_y, target_y, fixes):
        """Swing half: the saddle line mapped affinely, plus cubic Hermite end corrections."""
        scale, fix_start, fix_end = fixes
        line, _ = Step._saddle_line(com, pivot_x, pivot_y, target_y)
        return (pivot_x + scale * (line - pivot_x) + fix_start * s * (1.0 - s) ** 2
                + fix_end * s * s * (s - 1.0))

    def _swing_from_ground(self, tau, t0, t1, start, end, clearance):
        """
        Swing fully between two ground poses (start and stop steps): eases and a lift.

        `start` and `end` are (x, y, z, pitch) with one end flat; the foot's lowest point (heel
        or toe, whichever the pitch puts lower) rises to the swing clearance and back, so that
        neither goes below the ground; `clearance` is this foot's (m). Returns four rows.
        """
        e = smootherstep((tau - t0) / (t1 - t0))
        rows = np.empty((4, tau.size))
        for row, (a, b) in enumerate(zip(start[:2] + start[3:], end[:2] + end[3:])):
            rows[(0, 1, 3)[row]] = a + (b - a) * e
        if self.kind == 'start':
            # The first foot reaches forward late (e^4: zero rate at both ends), so that the
            # leg, under a CoM that has barely moved, is never asked to be longer than it is.
            rows[0] = start[0] + (end[0] - start[0]) * e ** 4
        lowest = clearance * 16.0 * (e * (1.0 - e)) ** 2
        rows[2] = lowest + self.subject.foot_cor_distance * np.abs(np.sin(rows[3]))
        return rows

    def feet(self, tau, com):
        """
        Support-foot and other-foot rows (x, y, z, pitch) and the phase codes.

        `tau` must be sorted; `com` is what com(tau) returned for it.
        """
        start, d = self.start, self.subject.foot_cor_distance
        t_hs, t_to, t_lift, t_settle, T = (self.heel_strike_time, self.toe_off_time,
                                           self.lift_time, self.settle_time, self.duration)
        i_lift, i_hs, i_to, i_settle = np.searchsorted(tau, [t_lift, t_hs, t_to, t_settle])
        support = np.empty((4, tau.size))
        other = np.empty((4, tau.size))

        # The support foot: toe rocker (heel up about the metatarsus) until toe-off, then swing.
        if self.kind == 'stop':
            heel_up = self.toe_off_angle * smootherstep(tau[:i_to] / t_to)
        else:
            heel_up = self.toe_off_angle * heel_rise(tau[:i_to] / t_to)
        support[0, :i_to] = start.support_x + d - d * np.cos(heel_up)
        support[1] = start.support_y
        support[2, :i_to] = d * np.sin(heel_up)
        support[3, :i_to] = heel_up
        late = slice(i_to, None)
        if self.kind == 'stop':
            support[:, late] = self._swing_from_ground(
                tau[late], t_to, t_settle, (self.toe_off_x, start.support_y,
                                            d * math.sin(self.toe_off_angle),
                                            self.toe_off_angle),
                (self.landing_x, -self.landing_y, 0.0, 0.0), self.lifting_clearance)
        else:
            s = (tau[late] - t_to) / (T - t_to)
            support[0, late] = self._saddle_swing(com[:, late], s, self.landing_x,
                                                  self.landing_y, start.support_y,
                                                  self._lifting_swing)
            support[0, late] += (self.after.swing_lead * (self.landing_x - self.toe_off_x)
                                 * 16.0 * (s * (1.0 - s)) ** 2)
            pitch = hermite(s, *self._lifting_pitch)
            toe = (self.lifting_clearance * s * s * (3.0 - 2.0 * s)
                   + self._lifting_lift * 16.0 * (s * (1.0 - s)) ** 2)
            support[2, late] = toe + d * np.sin(pitch)
            support[3, late] = pitch

        # The other foot: swings in, lands on its heel, rolls flat about the heel, stays flat.
        swing = slice(None, i_hs)
        if self.kind == 'start':
            other[:, swing] = self._swing_from_ground(
                tau[swing], t_lift, t_hs, (start.support_x, start.other_y, 0.0, 0.0),
                (self.heel_strike_x, self.landing_y, d * math.sin(self.heel_strike_angle),
                 -self.heel_strike_angle), self.landing_clearance)
        else:
            s = tau[swing] / t_hs
            other[0, swing] = self._saddle_swing(com[:, swing], s, start.support_x,
                                                 start.support_y, self.landing_y,
                                                 self._landing_swing)
            other[1, swing] = start.other_y + (self.landing_y - start.other_y) * smootherstep(s)
            pitch = hermite(s, *self._landing_pitch)
            pitch = pitch + toe_up_pull(s) * (-self.heel_strike_angle - pitch)
            other[2, swing] = hermite(s, *self._landing_heel) - d * np.sin(pitch)
            if self._landing_lift:
                other[2, swing] += self._landing_lift * 16.0 * (s * (1.0 - s)) ** 2
            other[3, swing] = pitch
        i_flat = np.searchsorted(tau, self.foot_flat_time)
        rock = slice(i_hs, i_flat)
        toe_up = self.heel_strike_angle * (1.0 - smootherstep(
            (tau[rock] - t_hs) / (self.foot_flat_time - t_hs)))
        other[0, rock] = self.landing_x - d + d * np.cos(toe_up)
        other[2, rock] = d * np.sin(toe_up)
        other[3, rock] = -toe_up
        other[0, i_flat:] = self.landing_x
        other[2:, i_flat:] = 0.0
        other[1, i_hs:] = self.landing_y

        side = start.support_side
        phase = np.full(tau.size, DOUBLE_SUPPORT, dtype=np.int8)
        phase[i_lift:i_hs] = LEFT_SUPPORT if side == LEFT else RIGHT_SUPPORT
        phase[i_to:i_settle if self.kind == 'stop' else None] = (
            RIGHT_SUPPORT if side == LEFT else LEFT_SUPPORT)
        return support, other, phase

    def evaluate(self, tau):
        """All channels at sorted times `tau` (s since step start): (n, 19) values, (n,) phase."""
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        count = tau.size
        # One CoM pass for the samples and the four event times the swings are fitted at.
        com, u = self.com(np.concatenate((tau, self._event_times)))
        if self._landing_swing is None and self._lifting_swing is None:
            self._prepare_swings(com[:, count:])
        com, u = com[:, :count], u[:count]
        support, other, phase = self.feet(tau, com)
        values = np.empty((tau.size, len(CHANNELS)))
        values[:, :6] = com[:6].T
        left, right = (support, other) if self.start.support_side == LEFT else (other, support)
        values[:, LEFT_X:LEFT_PITCH + 1] = left.T
        values[:, RIGHT_X:RIGHT_PITCH + 1] = right.T
        values[:, SPEED] = self.after.speed
        values[:, CYCLE] = (0.0 if self.start.support_side == LEFT else 0.5) + u / 2.0
        values[:, COM_YAW:] = 0.0       # unrolled: the path runs along +x (turning.py maps it)
        return values, phase

    def grid_key(self, shape=None):
        """Return what this step's rows, from its support foot, depend on (`shape`: instead)."""
        start = self.start
        return (self.subject, self.before, self.after, self.shape if shape is None else shape,
                start.support_side, start.support_y, start.other_y, start.other_clearance)

    def next_start(self) -> StepStart:
        """Where the following step begins: the foot that landed here supports it."""
        support_y = self.landing_y
        other_y = -self.landing_y if self.kind == 'stop' else self.start.support_y
        return StepStart(self.start.time + self.duration, -self.start.support_side,
                         self.landing_x, support_y, other_y,
                         other_clearance=self.shape.lifting_clearance,
                         curvature=self.shape.curvature_end)
