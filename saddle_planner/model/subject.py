"""
One subject's body geometry and gait regressions (the paper's eq. 1 and eq. 2 inputs).

Lengths are metres, angles radians (REP 103). Lengths that scale with the body are given as
fractions of the body height, as the paper does, so that a subject file only changes what was
measured. The defaults are a typical adult of h = 1.71 m: the paper's virtual subject's body
with speed laws fitted to published normative gait data (analysis/typical_adult.py,
docs/model.md section 7); the paper's own subject is PAPER_SUBJECT.
"""

from dataclasses import dataclass, fields
import math

#: The walking speeds over which the paper's regressions were fitted (m/s).
PAPER_SPEEDS = (0.6, 2.2)
#: The speeds the planner looks for a gait in (m/s): from exoskeleton walking (0.1 m/s) to
#: beyond the walk-run transition (about 2.0-2.2 m/s), so that the limit found is the model's.
SPEED_SPAN = (0.1, 2.5)


class SubjectError(ValueError):
    """A subject parameter is missing, unknown, of the wrong type or out of range."""


@dataclass(frozen=True)
class SubjectParameters:
    """Body geometry and gait regressions of one subject (see docs/model.md, eq. 1 and 2)."""

    name: str = 'typical_adult'
    #: h: body height (m).
    body_height: float = 1.71
    #: d: distance of the foot's centre of rotation from the heel and from the metatarsus (m).
    foot_cor_distance: float = 0.0921
    #: L_P0 / h: maximum pendulum (CoR to CoM) length over body height.
    pendulum_length_ratio: float = 0.5943
    #: d_xAH / h: ankle joint ahead of the heel, over body height.
    ankle_heel_distance_ratio: float = 0.0253
    #: d_zA / h: ankle joint above the sole, over body height.
    ankle_height_ratio: float = 0.039
    #: d_SW = slope * v + intercept (m): step width.
    step_width_slope: float = -0.009149
    step_width_intercept: float = 0.1072
    #: Mediolateral CoM amplitude over the paper's law A_y (eq. 3; 1: the paper's).
    lateral_sway_gain: float = 1.7
    #: d_SL = slope * v^exponent + intercept (m); the paper's line 2 (0.09399 v + 0.1624) has
    #: exponent 1. People's step length grows as a power of speed (about its square root) down
    #: to very slow walking; the default's 0.3 is fitted (docs/model.md, section 7).
    step_length_slope: float = 0.872
    step_length_intercept: float = -0.2592
    step_length_exponent: float = 0.3
    #: theta_MaxHS = slope * v + intercept (rad): the paper's -1.162 v + 9.198 degrees.
    heel_strike_angle_slope: float = 0.1131
    heel_strike_angle_intercept: float = 0.189
    #: Stance share of the gait cycle = slope * v + intercept; fixes toe-off (docs/model.md,
    #: "Toe-off"). Default fitted to the bundled norms (saddle_planner/norms).
    stance_fraction_slope: float = -0.079
    stance_fraction_intercept: float = 0.6945
    #: Below slow_walking_speed the stance line continues with this slope (docs/model.md,
    #: "Slow walking"): people's stance and double support bend upward there.
    stance_fraction_slow_slope: float = -0.3644
    #: The speed below which the slow stance slope applies (m/s): the inflection of the
    #: temporal gait measures that Smith & Lemaire 2018 report at 0.5 m/s.
    slow_walking_speed: float = 0.5
    #: Foot pitch at toe-off, heel up (rad) = slope * v + intercept: the bundled norms'
    #: 48 / 53 / 62 deg at 0.9 / 1.3 / 1.7 m/s, fitted (docs/model.md, "Foot pitch").
    toe_off_pitch_slope: float = 0.305433
    toe_off_pitch_intercept: float = 0.551189
    #: Peak heel height in swing over body height (the bundled norms: 0.120 h).
    swing_heel_height_ratio: float = 0.120
    #: Toe (metatarsus) clearance at mid-swing, the swing's lowest toe height (m): 1.3 cm, the
    #: mean of the bundled gait-lab strides (2nd metatarsal head), inside both bundled bands.
    swing_clearance: float = 0.013
    #: Legs (docs/model.md, section 6): thigh (hip to knee) and shank (knee to ankle) over h,
    #: Winter 2009, Table 4.1 (after Drillis & Contini 1966): 0.245 h and 0.246 h.
    thigh_length_ratio: float = 0.245
    shank_length_ratio: float = 0.246
    #: Distance between the hip joint centres over h (0.1 h = 0.171 m at 1.71 m; Harrington et
    #: al. 2007's adult hip joint centre widths).
    hip_width_ratio: float = 0.1
    #: Hip joint centres below the CoM over h, nominal: the pelvis is solved for the legs and may
    #: move 0.035 h from here (docs/model.md, section 6); Winter's hip height (0.530 h) under
    #: the model's CoM (0.593 h) would be 0.063 h, inside that slack.
    hip_drop_ratio: float = 0.076
    #: Ranges of motion (rad), AAOS normal values (Greene & Heckman 1994): hip 30 deg extension
    #: to 120 deg flexion, 30 deg adduction to 45 deg abduction, knee 5 deg hyperextension to
    #: 135 deg flexion, ankle 50 deg plantarflexion; dorsiflexion 25 deg, between AAOS's 20
    #: (passive, knee straight, unloaded) and the 35-45 deg adults reach loaded (weight-bearing
    #: lunge, Bennell et al. 1998, Aust J Physiother 44:175): the default's steady walks ask at
    #: most 20.1 deg and its speed changes 20.3 (docs/model.md section 6), and a fitted
    #: person's laws a few degrees more.
    hip_flexion_min: float = -0.523599
    hip_flexion_max: float = 2.094395
    hip_abduction_min: float = -0.523599
    hip_abduction_max: float = 0.785398
    knee_flexion_min: float = -0.087266
    knee_flexion_max: float = 2.356194
    ankle_dorsiflexion_min: float = -0.872665
    ankle_dorsiflexion_max: float = 0.436332

    def __post_init__(self):
        _check_types(self)
        _check_ranges(self)
        _check_geometry(self)

    # Derived body constants (eq. 2 block, with the readings of docs/model.md).
    @property
    def pendulum_length(self) -> float:
        """L_P0 (m)."""
        return self.pendulum_length_ratio * self.body_height

    @property
    def ankle_heel_distance(self) -> float:
        """d_xAH (m)."""
        return self.ankle_heel_distance_ratio * self.body_height

    @property
    def ankle_height(self) -> float:
        """d_zA (m)."""
        return self.ankle_height_ratio * self.body_height

    @property
    def ankle_cor_distance(self) -> float:
        """d_xA = d - d_xAH (m): the ankle lies this far behind the foot's CoR."""
        return self.foot_cor_distance - self.ankle_heel_distance

    @property
    def ankle_metatarsus_distance(self) -> float:
        """d_xAMT = 2 d - d_xAH (m)."""
        return 2.0 * self.foot_cor_distance - self.ankle_heel_distance

    @property
    def ankle_heel_radius(self) -> float:
        """D_AH (m): heel to ankle."""
        return math.hypot(self.ankle_height, self.ankle_heel_distance)

    @property
    def ankle_heel_angle(self) -> float:
        """theta_DAH (rad): elevation of the ankle seen from the heel."""
        return math.atan2(self.ankle_height, self.ankle_heel_distance)

    @property
    def ankle_metatarsus_radius(self) -> float:
        """D_AMT (m): metatarsus to ankle."""
        return math.hypot(self.ankle_height, self.ankle_metatarsus_distance)

    @property
    def ankle_metatarsus_angle(self) -> float:
        """theta_DMT (rad): elevation of the ankle seen from the metatarsus."""
        return math.atan2(self.ankle_height, self.ankle_metatarsus_distance)

    def step_width(self, speed: float) -> float:
        """d_SW(v) of eq. 1 (m)."""
        return self.step_width_slope * speed + self.step_width_intercept

    def step_length(self, speed: float) -> float:
        """d_SL(v) of eq. 1 (m): slope v^exponent + intercept."""
        return self.step_length_slope * speed ** self.step_length_exponent \
            + self.step_length_intercept

    def heel_strike_angle(self, speed: float) -> float:
        """theta_MaxHS(v) of eq. 1 (rad)."""
        return self.heel_strike_angle_slope * speed + self.heel_strike_angle_intercept

    def stance_fraction(self, speed: float) -> float:
        """Share of the gait cycle one foot is on the ground at `speed` (two slopes)."""
        return (self.stance_fraction_slope * speed + self.stance_fraction_intercept
                + (self.stance_fraction_slow_slope - self.stance_fraction_slope)
                * min(speed - self.slow_walking_speed, 0.0))

    def toe_off_pitch(self, speed: float) -> float:
        """Foot pitch (heel up, rad) at toe-off at `speed`."""
        return self.toe_off_pitch_slope * speed + self.toe_off_pitch_intercept

    @property
    def swing_heel_height(self) -> float:
        """Peak heel height in swing (m)."""
        return self.swing_heel_height_ratio * self.body_height

    def as_dict(self) -> dict:
        """Return the parameters as a plain mapping (the form of a subject file)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_mapping(cls, values: dict, where: str = 'subject') -> 'SubjectParameters':
        """Build from a complete mapping; every key is required and no other is allowed."""
        if not isinstance(values, dict):
            raise SubjectError(
                f'{where}: expected a mapping of subject parameters, got '
                f'{type(values).__name__} {values!r}')
        allowed = [f.name for f in fields(cls)]
        unknown = sorted(set(values) - set(allowed))
        if unknown:
            raise SubjectError(
                f'{where}.{unknown[0]}: unknown subject parameter (value {values[unknown[0]]!r}); '
                f'allowed: {", ".join(allowed)}')
        missing = [name for name in allowed if name not in values]
        if missing:
            raise SubjectError(
                f'{where}.{missing[0]}: missing; a subject file must set every one of: '
                f'{", ".join(allowed)}')
        try:
            return cls(**values)
        except SubjectError as error:
            raise SubjectError(f'{where}.{error}') from None


# Allowed open/closed ranges of each numeric parameter: (low, high, what is allowed).
RANGES = {
    'body_height': (0.5, 2.5, 'a body height in metres, 0.5 < h <= 2.5'),
    'foot_cor_distance': (0.0, 0.2, 'a length in metres, 0 < d <= 0.2'),
    'pendulum_length_ratio': (0.0, 1.0, 'a fraction of body height, 0 < ratio < 1'),
    'ankle_heel_distance_ratio': (0.0, 0.2, 'a fraction of body height, 0 < ratio <= 0.2'),
    'ankle_height_ratio': (0.0, 0.2, 'a fraction of body height, 0 < ratio <= 0.2'),
    'step_width_slope': (-1.0, 1.0, 'a slope in s, -1 < slope < 1'),
    'step_width_intercept': (-0.5, 3.0, 'a width in metres at v = 0, -0.5 < width <= 3 (the '
                             'width itself must be positive over the validated speeds)'),
    'lateral_sway_gain': (0.0, 5.0, "a factor on the paper's A_y, 0 < gain <= 5"),
    'step_length_slope': (-2.0, 2.0, 'a slope in s, -2 < slope < 2'),
    'step_length_intercept': (-2.0, 2.0, 'a length in metres, -2 < length < 2'),
    'step_length_exponent': (0.2, 1.0, 'an exponent of speed, 0.2 < exponent <= 1 (1: the '
                             "paper's straight line)"),
    'heel_strike_angle_slope': (-1.0, 1.0, 'a slope in rad s/m, -1 < slope < 1'),
    'heel_strike_angle_intercept': (-0.8, 0.8, 'an angle in radians, -0.8 < angle < 0.8'),
    'stance_fraction_slope': (-0.5, 0.5, 'a slope in s/m, -0.5 < slope <= 0.5'),
    'stance_fraction_intercept': (0.0, 1.0, 'a fraction of the gait cycle, 0 < stance <= 1'),
    'stance_fraction_slow_slope': (-1.0, 0.5, 'a slope in s/m, -1 < slope <= 0.5'),
    'slow_walking_speed': (0.1, 1.5, 'a speed in m/s, 0.1 < speed <= 1.5'),
    'toe_off_pitch_slope': (-1.0, 1.0, 'a slope in rad s/m, -1 < slope <= 1'),
    'toe_off_pitch_intercept': (-1.5, 1.5, 'an angle in radians, -1.5 < angle <= 1.5'),
    'swing_heel_height_ratio': (0.0, 0.3, 'a fraction of body height, 0 < ratio <= 0.3'),
    'swing_clearance': (0.0, 0.2, 'a height in metres, 0 < clearance <= 0.2'),
    'thigh_length_ratio': (0.0, 0.5, 'a fraction of body height, 0 < ratio <= 0.5'),
    'shank_length_ratio': (0.0, 0.5, 'a fraction of body height, 0 < ratio <= 0.5'),
    'hip_width_ratio': (0.0, 0.3, 'a fraction of body height, 0 < ratio <= 0.3'),
    'hip_drop_ratio': (-0.2, 0.3, 'a fraction of body height, -0.2 < ratio <= 0.3'),
    'hip_flexion_min': (-math.pi, math.pi, 'an angle in radians, -pi < angle <= pi'),
    'hip_flexion_max': (-math.pi, math.pi, 'an angle in radians, -pi < angle <= pi'),
    'hip_abduction_min': (-math.pi, math.pi, 'an angle in radians, -pi < angle <= pi'),
    'hip_abduction_max': (-math.pi, math.pi, 'an angle in radians, -pi < angle <= pi'),
    'knee_flexion_min': (-math.pi, math.pi, 'an angle in radians, -pi < angle <= pi'),
    'knee_flexion_max': (-math.pi, math.pi, 'an angle in radians, -pi < angle <= pi'),
    'ankle_dorsiflexion_min': (-math.pi, math.pi, 'an angle in radians, -pi < angle <= pi'),
    'ankle_dorsiflexion_max': (-math.pi, math.pi, 'an angle in radians, -pi < angle <= pi'),
}


def _check_types(subject: SubjectParameters) -> None:
    for f in fields(subject):
        value = getattr(subject, f.name)
        if f.type is str or f.type == 'str':
            if not isinstance(value, str) or not value:
                raise SubjectError(
                    f'{f.name}: expected a non-empty string, got {type(value).__name__} '
                    f'{value!r}')
            continue
        if isinstance(value, bool) or not isinstance(value, float):
            hint = f' (write {float(value)!r}, not {value!r})' if (
                isinstance(value, int) and not isinstance(value, bool)) else ''
            raise SubjectError(
                f'{f.name}: expected a float{hint}, got {type(value).__name__} {value!r}')
        if not math.isfinite(value):
            raise SubjectError(f'{f.name}: expected a finite float, got {value!r}')


def _check_ranges(subject: SubjectParameters) -> None:
    for name, (low, high, allowed) in RANGES.items():
        value = getattr(subject, name)
        if not low < value <= high:
            raise SubjectError(f'{name}: {value!r} is out of range; allowed: {allowed}')


def _check_geometry(subject: SubjectParameters) -> None:
    """Reject geometry that cannot close anywhere in the validated speed range."""
    for joint in ('hip_flexion', 'hip_abduction', 'knee_flexion', 'ankle_dorsiflexion'):
        low, high = getattr(subject, f'{joint}_min'), getattr(subject, f'{joint}_max')
        if not low < high:
            raise SubjectError(
                f'{joint}_min: {low!r} rad is not below {joint}_max {high!r} rad; allowed: '
                f'min < max (the limits are the wrong way round)')
    if subject.ankle_cor_distance <= 0.0:
        raise SubjectError(
            f'ankle_heel_distance_ratio: {subject.ankle_heel_distance_ratio!r} puts the ankle '
            f'{subject.ankle_heel_distance:.4f} m ahead of the heel, at or beyond the foot CoR '
            f'(foot_cor_distance {subject.foot_cor_distance!r} m); allowed: d_xAH < d')
    reach = subject.pendulum_length
    checked = (SPEED_SPAN[0], subject.slow_walking_speed, PAPER_SPEEDS[1])
    for speed in checked:
        width = subject.step_width(speed)
        length = subject.step_length(speed)
        if width <= 0.0:
            raise SubjectError(
                f'step_width_slope: the step width at {speed} m/s is {width:.4f} m; '
                f'allowed: a positive step width over {checked} m/s')
        if length <= subject.foot_cor_distance:
            raise SubjectError(
                f'step_length_slope: the step length at {speed} m/s is {length:.4f} m; '
                f'allowed: longer than half a foot (d = {subject.foot_cor_distance:.4f} m), '
                f"so that the landing heel lands ahead of the support foot's centre")
        closing = reach ** 2 - (width / 2.0) ** 2 - subject.ankle_cor_distance ** 2
        if closing <= subject.ankle_height ** 2:
            raise SubjectError(
                f'step_width_intercept: half the step width at {speed} m/s '
                f'({width / 2.0:.4f} m) with the ankle offset leaves no leg under a '
                f'pendulum of {reach:.4f} m; allowed: (d_SW/2)^2 + d_xA^2 + d_zA^2 < L_P0^2')
        stance = subject.stance_fraction(speed)
        if not 0.3 < stance < 0.9:
            raise SubjectError(
                f'stance_fraction_slope: the stance fraction at {speed} m/s is {stance:.4f}; '
                f'allowed: between 0.3 and 0.9 over {checked} m/s (speeds where it is '
                f'0.5 or less, with no double support, are infeasible)')
        pitch = subject.toe_off_pitch(speed)
        if not 0.0 < pitch < 1.4:
            raise SubjectError(
                f'toe_off_pitch_slope: the toe-off pitch at {speed} m/s is {pitch:.4f} rad; '
                f'allowed: between 0 and 1.4 rad (80 deg) over {checked} m/s')
        if abs(subject.heel_strike_angle(speed)) >= math.pi / 4.0:
            raise SubjectError(
                f'heel_strike_angle_slope: the heel-strike angle at {speed} m/s is '
                f'{subject.heel_strike_angle(speed):.4f} rad; allowed: below pi/4')
    heel_lift = subject.swing_heel_height
    if heel_lift <= subject.swing_clearance + 2.0 * subject.foot_cor_distance * 0.2:
        raise SubjectError(
            f'swing_heel_height_ratio: a peak heel height of {heel_lift:.4f} m does not clear the '
            f'toe clearance {subject.swing_clearance!r} m plus a pitched foot; allowed: '
            f'ratio * h > swing_clearance + 0.4 d')


#: The paper's virtual subject (the mean of its 12 adults, h = 1.71 m): the regressions of its
#: eq. 1, the paper's sway, a straight step-length line and one stance slope; the readings the
#: paper is silent on (stance share, toe-off pitch, swing) as the human defaults. With
#: `readings: paper` (gait.GaitOptions) it reproduces the paper; config/subjects/paper.yaml.
PAPER_SUBJECT = SubjectParameters(
    name='virtual_subject', step_width_slope=-0.009149, step_width_intercept=0.1072,
    lateral_sway_gain=1.0, step_length_slope=0.18798, step_length_intercept=0.3248,
    step_length_exponent=1.0, heel_strike_angle_slope=-0.020280628,
    heel_strike_angle_intercept=0.160535778, stance_fraction_slope=-0.0611,
    stance_fraction_intercept=0.6723, stance_fraction_slow_slope=-0.0611,
    slow_walking_speed=0.5)
