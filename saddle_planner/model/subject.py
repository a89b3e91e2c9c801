"""
One subject's body geometry and gait regressions (the paper's eq. 1 and eq. 2 inputs).

Lengths are metres, angles radians (REP 103). Lengths that scale with the body are given as
fractions of the body height, as the paper does, so that a subject file only changes what was
measured. The defaults are a typical adult of h = 1.71 m: the paper's virtual subject's body
with speed laws fitted to published normative gait data (analysis/typical_adult.py,
docs/model.md section 7); the paper's own subject is PAPER_SUBJECT.

SUBJECT_KEYS is the one table of subject parameters: each key's name, default, meaning, unit
and range, and its reader (SubjectKey.problem). SubjectParameters' fields, the node's
`subject.*` parameters with their ROS descriptors, the check of a subject file and the README's
parameter table are all made from it (saddle_planner/settings.py).
"""

from dataclasses import dataclass, fields
import math

from .errors import InputError

#: The walking speeds over which the paper's regressions were fitted (m/s).
PAPER_SPEEDS = (0.6, 2.2)
#: The speeds the planner looks for a gait in (m/s): from exoskeleton walking (0.1 m/s) to
#: beyond the walk-run transition (about 2.0-2.2 m/s), so that the limit found is the model's.
SPEED_SPAN = (0.1, 2.5)
#: The least value of a key that must be positive (a length, a ratio of h, a gain): every range
#: is closed (out_of_range), so "above 0" is written as at least a millimetre, a thousandth of h.
POSITIVE = 0.001
#: A stance share of half the gait cycle or less leaves no double support: not a walk. A subject
#: whose law gives one at some speed is loaded, and that speed is infeasible (gait.py).
DOUBLE_SUPPORT_STANCE = 0.5
#: Stance shares a subject's law may give over the checked speeds (open): people walk with about
#: 0.56 to 0.75 (the bundled norms, 0.2 to 2.2 m/s); outside these the law is mistyped (a sign,
#: a unit), not a walk.
STANCE_FRACTION_BOUNDS = (0.3, 0.9)
#: Toe-off pitches (heel up, rad) a subject's law may give over the checked speeds (open): a
#: heel that rises, and below 1.4 rad (80 deg), above any walk's (the default's law gives 70 deg
#: at 2.2 m/s): a larger one is a mistyped law.
TOE_OFF_PITCH_BOUNDS = (0.0, 1.4)
#: Heel-strike pitches (toe up, rad) a law may give are below this in size: pi/4 (45 deg), above
#: any walk's (the default's law gives 25 deg at 2.2 m/s): a larger one is a mistyped law.
HEEL_STRIKE_ANGLE_LIMIT = math.pi / 4.0
#: The peak heel height in swing must clear the toe clearance plus a foot pitched heel up with
#: this sine (about 11.5 deg): heel = toe + 2 d sin(pitch) (docs/model.md section 5, swing).
SWING_PITCH_SINE = 0.2
#: The joints with a range of motion, each a `<joint>_min` and `<joint>_max` key (rad).
RANGE_OF_MOTION_JOINTS = ('hip_flexion', 'hip_abduction', 'knee_flexion', 'ankle_dorsiflexion')


class SubjectError(InputError):
    """A subject parameter is missing, unknown, of the wrong type or out of range."""


def shown(value, limit=60):
    """Return repr(value), shortened for an error message if it is long."""
    text = repr(value)
    if len(text) <= limit:
        return text
    return f'{text[:limit]}... ({len(value) if isinstance(value, str) else len(text)} characters)'


def out_of_range(value, low, high, unit=''):
    """
    Return why `value` is outside low to high, or None: the one range rule of every parameter.

    Closed at both ends, as the ROS FloatingPointRange and IntegerRange the node declares its
    parameters with are: a bound accepted here is accepted by ROS, and the reverse.
    """
    if low <= value <= high:
        return None
    return f'{value!r} is out of range; allowed: {low!r} to {high!r}' + (
        f' {unit}' if unit else '')


def float_problem(value, low=None, high=None, unit=''):
    """Return what is wrong with `value` as a finite float in low to high (None: nothing)."""
    if isinstance(value, bool) or not isinstance(value, float):
        hint = f' (write {float(value)!r}, not {value!r})' if isinstance(value, int) and \
            not isinstance(value, bool) else ''
        return f'expected a float{hint}, got {type(value).__name__} {shown(value)}'
    if not math.isfinite(value):
        return f'expected a finite float, got {value!r}'
    return None if low is None else out_of_range(value, low, high, unit)


@dataclass(frozen=True)
class SubjectKey:
    """One subject parameter: the model's field and the node's `subject.<name>` come from it."""

    name: str
    #: A float, or a str (the subject's name).
    default: object
    #: What it is, for the ROS descriptor and the README (the unit is added).
    meaning: str
    #: SI unit of the value; '' for a ratio or a pure number.
    unit: str = ''
    #: The allowed range, closed at both ends (out_of_range); None for a string.
    low: float = None
    high: float = None
    #: Longest string accepted (characters).
    max_length: int = 128
    #: May be left out of a subject file (then its default): the per-side keys, whose default
    #: is the symmetric gait every subject file before them described.
    optional: bool = False

    @property
    def description(self):
        """Return the meaning with its unit: the descriptor's and the README's text."""
        return f'{self.meaning} ({self.unit})' if self.unit else self.meaning

    def problem(self, value):
        """Return what is wrong with `value` for this key, or None: the one reader of a value."""
        if not isinstance(self.default, str):
            return float_problem(value, self.low, self.high, self.unit)
        if not isinstance(value, str) or not value:
            return f'expected a non-empty string, got {type(value).__name__} {shown(value)}'
        if len(value) > self.max_length:
            return (f'{shown(value)} is too long; allowed: at most {self.max_length} '
                    f'characters')
        return None


def _range_of_motion(joint, lowest, highest):
    """Return the `<joint>_min` and `<joint>_max` keys (rad)."""
    words = joint.replace('_', ' ')
    return tuple(SubjectKey(f'{joint}_{end}', default, f'{word} {words} the legs may be asked for',
                            'rad', -math.pi, math.pi)
                 for end, word, default in (('min', 'lowest', lowest),
                                            ('max', 'highest', highest)))


#: Every subject parameter, in the order of a subject file.
SUBJECT_KEYS = (
    SubjectKey('name', 'typical_adult', 'subject name, for logs and diagnostics'),
    SubjectKey('body_height', 1.71, 'h: body height', 'm', 0.5, 2.5),
    # d: the foot's centre of rotation from the heel and from the metatarsus.
    SubjectKey('foot_cor_distance', 0.0921, 'd: foot CoR to the heel and to the metatarsus',
               'm', POSITIVE, 0.2),
    SubjectKey('pendulum_length_ratio', 0.5943,
               'L_P0 / h: maximum pendulum (CoR to CoM) length over h', '', POSITIVE, 1.0),
    SubjectKey('ankle_heel_distance_ratio', 0.0253, 'd_xAH / h: ankle ahead of the heel, over h',
               '', POSITIVE, 0.2),
    SubjectKey('ankle_height_ratio', 0.039, 'd_zA / h: ankle above the sole, over h', '',
               POSITIVE, 0.2),
    SubjectKey('step_width_slope', -0.009149, 'd_SW = slope v + intercept: slope', 's', -1.0,
               1.0),
    # The width itself must be positive over the checked speeds (_check_geometry).
    SubjectKey('step_width_intercept', 0.1072, 'd_SW = slope v + intercept: intercept', 'm',
               -0.5, 3.0),
    # Over the paper's law A_y (eq. 3; 1: the paper's).
    SubjectKey('lateral_sway_gain', 1.7, "mediolateral CoM amplitude over the paper's A_y law",
               '', POSITIVE, 5.0),
    # The paper's line 2 (0.09399 v + 0.1624) has exponent 1. People's step length grows as a
    # power of speed (about its square root) down to very slow walking; the default's 0.3 is
    # fitted (docs/model.md, section 7).
    SubjectKey('step_length_slope', 0.872, 'd_SL = slope v^exponent + intercept: slope',
               'm (s/m)^exponent', -2.0, 2.0),
    SubjectKey('step_length_intercept', -0.2592, 'd_SL = slope v^exponent + intercept: intercept',
               'm', -2.0, 2.0),
    SubjectKey('step_length_exponent', 0.3,
               "d_SL = slope v^exponent + intercept: exponent (1: the paper's line)", '', 0.2,
               1.0),
    # theta_MaxHS: the paper's -1.162 v + 9.198 degrees.
    SubjectKey('heel_strike_angle_slope', 0.1131, 'theta_MaxHS = slope v + intercept: slope',
               'rad s/m', -1.0, 1.0),
    SubjectKey('heel_strike_angle_intercept', 0.189,
               'theta_MaxHS = slope v + intercept: intercept', 'rad', -0.8, 0.8),
    # The stance share fixes toe-off (docs/model.md, "Toe-off"); the default is fitted to the
    # bundled norms (saddle_planner/norms).
    SubjectKey('stance_fraction_slope', -0.079,
               'stance share of the cycle = slope v + intercept: slope', 's/m', -0.5, 0.5),
    SubjectKey('stance_fraction_intercept', 0.6945,
               'stance share of the cycle = slope v + intercept: intercept', '', POSITIVE, 1.0),
    # Below slow_walking_speed the stance line continues with this slope (docs/model.md, "Slow
    # walking"): people's stance and double support bend upward there.
    SubjectKey('stance_fraction_slow_slope', -0.3644,
               'stance share: its slope below slow_walking_speed', 's/m', -1.0, 0.5),
    # The inflection of the temporal gait measures that Smith & Lemaire 2018 report at 0.5 m/s.
    SubjectKey('slow_walking_speed', 0.5, 'speed below which the slow stance slope applies',
               'm/s', 0.1, 1.5),
    # Heel up: the bundled norms' 48 / 53 / 62 deg at 0.9 / 1.3 / 1.7 m/s, fitted
    # (docs/model.md, "Foot pitch").
    SubjectKey('toe_off_pitch_slope', 0.305433,
               'foot pitch at toe-off = slope v + intercept: slope', 'rad s/m', -1.0, 1.0),
    SubjectKey('toe_off_pitch_intercept', 0.551189,
               'foot pitch at toe-off = slope v + intercept: intercept', 'rad', -1.5, 1.5),
    # The bundled norms: 0.120 h.
    SubjectKey('swing_heel_height_ratio', 0.120, 'peak heel height in swing over h', '',
               POSITIVE, 0.3),
    # 1.3 cm: the mean of the bundled gait-lab strides (2nd metatarsal head), inside both
    # bundled bands.
    SubjectKey('swing_clearance', 0.013,
               'toe (metatarsus) clearance at mid-swing, its lowest in swing', 'm', POSITIVE,
               0.2),
    # Turning (docs/model.md, section 8): Orendurff et al. 2006 (Gait & Posture 23:106) had
    # adults walk a circle of 1 m radius at a comfortable pace, the tightest curve here; 25 deg
    # per step is a design value (no single published per-step figure was found): on that 1 m
    # circle a 0.5 m step turns about 29 deg, so the two limits bind at about the same turn.
    SubjectKey('max_heading_change_per_step', 0.436332,
               'largest change of the walking heading in one step', 'rad', 0.01, 1.0,
               optional=True),
    SubjectKey('min_turn_radius', 1.0, 'tightest radius of the walking path', 'm', 0.3, 100.0,
               optional=True),
    # Legs (docs/model.md, section 6): Winter 2009, Table 4.1 (after Drillis & Contini 1966):
    # 0.245 h and 0.246 h.
    SubjectKey('thigh_length_ratio', 0.245, 'thigh (hip to knee joint) over h', '', POSITIVE,
               0.5),
    SubjectKey('shank_length_ratio', 0.246, 'shank (knee to ankle joint) over h', '', POSITIVE,
               0.5),
    # 0.1 h = 0.171 m at 1.71 m: Harrington et al. 2007's adult hip joint centre widths.
    SubjectKey('hip_width_ratio', 0.1, 'distance between the hip joint centres over h', '',
               POSITIVE, 0.3),
    # Nominal: the pelvis is solved for the legs and may move 0.035 h from here (docs/model.md,
    # section 6); Winter's hip height (0.530 h) under the model's CoM (0.593 h) would be
    # 0.063 h, inside that slack.
    SubjectKey('hip_drop_ratio', 0.076, 'hip joint centres below the CoM over h', '', -0.2, 0.3),
    # Ranges of motion, AAOS normal values (Greene & Heckman 1994): hip 30 deg extension to
    # 120 deg flexion, 30 deg adduction to 45 deg abduction, knee 5 deg hyperextension to
    # 135 deg flexion, ankle 50 deg plantarflexion; dorsiflexion 25 deg, between AAOS's 20
    # (passive, knee straight, unloaded) and the 35-45 deg adults reach loaded (weight-bearing
    # lunge, Bennell et al. 1998, Aust J Physiother 44:175): the default's steady walks ask at
    # most 20.1 deg and its speed changes 20.3 (docs/model.md section 6), and a fitted person's
    # laws a few degrees more.
    *_range_of_motion('hip_flexion', -0.523599, 2.094395),
    *_range_of_motion('hip_abduction', -0.523599, 0.785398),
    *_range_of_motion('knee_flexion', -0.087266, 2.356194),
    *_range_of_motion('ankle_dorsiflexion', -0.872665, 0.436332),
    # Per side (docs/model.md, section 8): each a left-minus-right difference about the
    # symmetric laws above, 0 = symmetric; optional in a subject file. Ranges: beyond the
    # asymmetries reported after stroke (step-length ratios up to about 1.4, stance-time ratios
    # up to about 1.2: Patterson et al. 2010, Gait Posture 31:241) and inside what keeps the
    # legs feasible (section 8; _check_geometry checks each side).
    # The left-landing step is (1 + a/2) times the symmetric one, the right (1 - a/2).
    SubjectKey('step_length_asymmetry', 0.0, 'a: left minus right step length, as a share of '
               'the symmetric step (left step (1 + a/2) d_SL, right (1 - a/2) d_SL)', '',
               -0.4, 0.4, optional=True),
    # The left stance share is stance + s/2, the right stance - s/2 (shares of the cycle).
    SubjectKey('stance_asymmetry', 0.0, 'left minus right stance share of the gait cycle', '',
               -0.1, 0.1, optional=True),
    # The left foot's toe clearance is swing_clearance + c/2, the right's swing_clearance - c/2.
    SubjectKey('swing_clearance_asymmetry', 0.0, 'left minus right toe clearance at mid-swing',
               'm', -0.02, 0.02, optional=True),
    # The left heel-strike pitch is theta_MaxHS + p/2, the right's theta_MaxHS - p/2.
    SubjectKey('heel_strike_angle_asymmetry', 0.0, 'left minus right heel-strike pitch '
               '(toe up)', 'rad', -0.25, 0.25, optional=True),
)
#: The per-side keys (left minus right), in the order of SUBJECT_KEYS.
SIDE_KEYS = ('step_length_asymmetry', 'stance_asymmetry', 'swing_clearance_asymmetry',
             'heel_strike_angle_asymmetry')
SUBJECT_KEY_BY_NAME = {key.name: key for key in SUBJECT_KEYS}


def _fields_from_the_table(cls):
    """Make `cls` a frozen dataclass with one field per SUBJECT_KEYS entry, in its order."""
    cls.__annotations__ = {key.name: type(key.default) for key in SUBJECT_KEYS}
    for key in SUBJECT_KEYS:
        setattr(cls, key.name, key.default)
    return dataclass(frozen=True)(cls)


@_fields_from_the_table
class SubjectParameters:
    """
    Body geometry and gait regressions of one subject (see docs/model.md, eq. 1 and 2).

    One field per SUBJECT_KEYS entry, named, defaulted and checked as the table says.
    """

    def __post_init__(self):
        for key in SUBJECT_KEYS:
            problem = key.problem(getattr(self, key.name))
            if problem:
                raise SubjectError(f'{key.name}: {problem}')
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

    def side_differences(self, symmetry: float = 0.0) -> tuple:
        """
        Return the per-side differences (left minus right, SIDE_KEYS' order) at `symmetry`.

        symmetry 0: the subject's own; 1: none (its symmetric mean); between, (1 - symmetry)
        times the subject's (docs/model.md, section 8).
        """
        return tuple((1.0 - symmetry) * getattr(self, name) for name in SIDE_KEYS)

    def as_dict(self) -> dict:
        """Return the parameters as a plain mapping (the form of a subject file)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_mapping(cls, values: dict, where: str = 'subject') -> 'SubjectParameters':
        """Build from a mapping: every key but the optional (per side, turning) is required."""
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
        missing = [name for name in allowed if name not in values
                   and not SUBJECT_KEY_BY_NAME[name].optional]
        if missing:
            raise SubjectError(
                f'{where}.{missing[0]}: missing; a subject file must set every one of: '
                f'{", ".join(n for n in allowed if not SUBJECT_KEY_BY_NAME[n].optional)} (the '
                f'per-side keys may be left out: symmetric; the turn limits: their defaults)')
        try:
            return cls(**{**{name: SUBJECT_KEY_BY_NAME[name].default for name in allowed},
                          **values})
        except SubjectError as error:
            raise SubjectError(f'{where}.{error}') from None


def _check_geometry(subject: SubjectParameters) -> None:
    """Reject geometry that cannot close anywhere in the validated speed range."""
    for joint in RANGE_OF_MOTION_JOINTS:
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
        # Each side's: the shorter step, the larger heel-strike pitch, both stance shares.
        length = subject.step_length(speed) * (1.0 - abs(subject.step_length_asymmetry) / 2.0)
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
        low, high = STANCE_FRACTION_BOUNDS
        if not low < stance < high:
            raise SubjectError(
                f'stance_fraction_slope: the stance fraction at {speed} m/s is {stance:.4f}; '
                f'allowed: between {low} and {high} over {checked} m/s (speeds where it is '
                f'{DOUBLE_SUPPORT_STANCE} or less, with no double support, are infeasible)')
        for side_stance in (stance + subject.stance_asymmetry / 2.0,
                            stance - subject.stance_asymmetry / 2.0):
            if not low < side_stance < high:
                raise SubjectError(
                    f'stance_asymmetry: {subject.stance_asymmetry!r} gives a stance share of '
                    f'{side_stance:.4f} on one side at {speed} m/s; allowed: between {low} and '
                    f'{high} on each side over {checked} m/s')
        pitch = subject.toe_off_pitch(speed)
        low, high = TOE_OFF_PITCH_BOUNDS
        if not low < pitch < high:
            raise SubjectError(
                f'toe_off_pitch_slope: the toe-off pitch at {speed} m/s is {pitch:.4f} rad; '
                f'allowed: between {low:g} and {high:g} rad ({math.degrees(high):.0f} deg) '
                f'over {checked} m/s')
        if abs(subject.heel_strike_angle(speed)) + abs(
                subject.heel_strike_angle_asymmetry) / 2.0 >= HEEL_STRIKE_ANGLE_LIMIT:
            raise SubjectError(
                f'heel_strike_angle_slope: the heel-strike angle at {speed} m/s is '
                f'{subject.heel_strike_angle(speed):.4f} rad; allowed: below pi/4')
    lowest = subject.swing_clearance - abs(subject.swing_clearance_asymmetry) / 2.0
    if lowest < POSITIVE:
        raise SubjectError(
            f'swing_clearance_asymmetry: {subject.swing_clearance_asymmetry!r} m leaves one '
            f'side a toe clearance of {lowest:.4f} m; allowed: at least {POSITIVE} m on each '
            f'side (|asymmetry| <= 2 (swing_clearance - {POSITIVE}))')
    heel_lift = subject.swing_heel_height
    highest = subject.swing_clearance + abs(subject.swing_clearance_asymmetry) / 2.0
    if heel_lift <= highest + 2.0 * subject.foot_cor_distance * SWING_PITCH_SINE:
        raise SubjectError(
            f'swing_heel_height_ratio: a peak heel height of {heel_lift:.4f} m does not clear the '
            f'toe clearance {highest!r} m (the higher side) plus a pitched foot; allowed: '
            f'ratio * h > swing_clearance + {2.0 * SWING_PITCH_SINE:g} d')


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
