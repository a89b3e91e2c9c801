"""
A subject's parameters from per-trial gait measures: the subject's speed laws fitted to them.

`fit_subject` fits step length (slope v^exponent + intercept, the exponent chosen to keep the
height-scaled default's step at 0.2 m/s), step width, heel-strike pitch and the stance share
(two lines meeting at slow_walking_speed) against walking speed, one point per trial, starting
from the default subject scaled to the person's height
(`scale_to_height`, dynamic similarity). With trials at one speed only a slope cannot be
fitted: it stays the scaled default's and only the intercept moves (the step-length law is
scaled whole instead); step width and heel-strike pitch, which hardly depend on speed, get a
slope only from trials spread over 0.5 m/s. The stance share's slow
slope is fitted only from trials below slow_walking_speed (with trials on both sides); without
them it keeps the scaled default's bend, so fast trials never set how a person walks slowly,
and slow trials never bend the fast line.
"""

from dataclasses import dataclass, fields
import json
import math

import numpy as np

from .markers import GaitLabError
from ..model.subject import (PAPER_SPEEDS, SIDE_KEYS, SPEED_SPAN, SUBJECT_KEY_BY_NAME,
                             SubjectError, SubjectParameters)

#: The paper's subject's height (m); scaling starts from it.
REFERENCE_HEIGHT = SubjectParameters().body_height
#: Regressions fitted: subject prefix -> field of a Measurement.
REGRESSIONS = {'step_length': 'step_length', 'step_width': 'step_width',
               'heel_strike_angle': 'heel_strike_angle', 'stance_fraction': 'stance_fraction'}
#: Speeds must spread at least this much (m/s) for a slope to be fitted.
MIN_SPEED_SPREAD = 0.15
#: ... and this much for the slopes of step width and heel-strike pitch, which hardly depend on
#: speed (the paper's R^2: 0.04 and 0.02): fitted over a narrow span they extrapolate to slow
#: walking by noise alone.
WEAK_SLOPE_SPREAD = 0.5
WEAK_SLOPES = ('step_width', 'heel_strike_angle')
#: The step-length exponents tried (the default's own search grid, docs/model.md section 7,
#: extended to the subject's lower limit: 0.2 < exponent <= 1).
STEP_LENGTH_EXPONENTS = tuple(round(0.25 + 0.05 * i, 2) for i in range(16))
#: The slow anchor: the slowest speed the default's laws are fitted at (the norms' 0.2 m/s);
#: a fit keeps the height-scaled default's step length there as well as the trials allow.
SLOW_ANCHOR_SPEED = 0.2
#: The anchor may cost no trial more than this (m) over the default's exponent.
STEP_LENGTH_TOLERANCE = 0.01
#: The span over which SubjectParameters checks the laws (m/s); a weak slope fitted from the
#: trials that leaves a subject's limits in it is replaced by the height-scaled default's.
CHECKED_SPAN = (SPEED_SPAN[0], PAPER_SPEEDS[1])


@dataclass(frozen=True)
class Regression:
    """One fitted line y = slope v + intercept with its quality."""

    name: str
    slope: float
    intercept: float
    slope_fitted: bool
    points: int
    r_squared: object        # None where it is not defined (one speed, or two points)
    residual_sd: object      # None with fewer than three points


def scale_to_height(height, base=None) -> SubjectParameters:
    """
    Return the default subject (or `base`) scaled to `height` by dynamic similarity.

    Lengths scale with h and times with sqrt(h / g), so speeds scale with sqrt(g h) (Alexander &
    Jayes 1983, J Zool 201:135-152): with k = h / h0, a length law a v^e + b becomes
    a k^(1 - e/2) v^e + b k, a dimensionless one (angles, stance fraction) a v / sqrt(k) + b,
    the knee speed scales by sqrt(k) and the sway gain by sqrt(k) (A_y = gain d_SW / (2 pi v)
    then scales as a length). Ratios of body height are unchanged.
    """
    base = base or SubjectParameters()
    problem = SUBJECT_KEY_BY_NAME['body_height'].problem(height)
    if problem:
        raise SubjectError(f'body_height: {problem}')
    k = height / base.body_height
    root = math.sqrt(k)
    values = base.as_dict()
    values.update(
        body_height=height, foot_cor_distance=base.foot_cor_distance * k,
        swing_clearance=base.swing_clearance * k,
        step_length_slope=base.step_length_slope * k ** (1.0 - base.step_length_exponent / 2.0),
        step_length_intercept=base.step_length_intercept * k,
        step_width_slope=base.step_width_slope * root,
        step_width_intercept=base.step_width_intercept * k,
        slow_walking_speed=base.slow_walking_speed * root,
        lateral_sway_gain=base.lateral_sway_gain * root,
        stance_fraction_slow_slope=base.stance_fraction_slow_slope / root)
    for name in ('heel_strike_angle', 'stance_fraction', 'toe_off_pitch'):
        values[f'{name}_slope'] = values[f'{name}_slope'] / root
    return SubjectParameters(**values)


def _line(speeds, values, fixed_slope, exponent=1.0, spread=MIN_SPEED_SPREAD):
    """Fit values = slope speeds^exponent + intercept (the slope kept where it cannot be)."""
    speeds, values = np.asarray(speeds, float), np.asarray(values, float)
    n = len(speeds)
    x = speeds ** exponent
    if n >= 2 and np.ptp(speeds) >= spread:
        slope, intercept = np.polyfit(x, values, 1)
        fitted = True
    else:
        slope, fitted = fixed_slope, False
        intercept = float(np.mean(values - slope * x))
    residuals = values - (slope * x + intercept)
    total = float(np.sum((values - values.mean()) ** 2))
    r_squared = 1.0 - float(np.sum(residuals ** 2)) / total if fitted and n > 2 and total > 0 \
        else None
    sd = float(np.sqrt(np.sum(residuals ** 2) / (n - 2))) if n > 2 else None
    return float(slope), float(intercept), fitted, r_squared, sd


def _weak_line_walks(prefix, slope, intercept):
    """Whether a fitted width or heel-strike line keeps a subject's limits (CHECKED_SPAN)."""
    ends = [slope * v + intercept for v in CHECKED_SPAN]
    if prefix == 'step_width':
        return min(ends) > 0.0
    return max(abs(end) for end in ends) < math.pi / 4.0


def _fit_step_length(speeds, lengths, values, notes):
    """
    Fit slope v^exponent + intercept; set values['step_length_exponent'].

    With trials at two speeds or more (see _line), slope and intercept are always the trials'
    own least squares at the exponent, and the exponent (STEP_LENGTH_EXPONENTS) is the one whose
    law misses the trials plus the slow anchor (the height-scaled default's step length at
    SLOW_ANCHOR_SPEED, counted as one more point) least, among the exponents that fit no trial
    more than STEP_LENGTH_TOLERANCE worse than the default's exponent. With trials at two
    speeds every exponent goes through both, so the anchor alone chooses it; the anchor never
    moves the law at a trial. With trials at one speed the height-scaled default's whole law is
    scaled to them (a ratio keeps it positive at the slowest speeds, where moving the intercept
    alone would not).
    """
    default_exponent = values['step_length_exponent']
    speeds, lengths = np.asarray(speeds, float), np.asarray(lengths, float)
    if len(speeds) >= 2 and np.ptp(speeds) >= MIN_SPEED_SPREAD:
        anchor = values['step_length_slope'] * SLOW_ANCHOR_SPEED ** default_exponent \
            + values['step_length_intercept']
        worst = {}
        scores = {}
        for exponent in (default_exponent,) + STEP_LENGTH_EXPONENTS:
            slope, intercept, *_ = _line(speeds, lengths, 0.0, exponent)
            misses = lengths - (slope * speeds ** exponent + intercept)
            worst[exponent] = float(np.abs(misses).max())
            slow = slope * SLOW_ANCHOR_SPEED ** exponent + intercept
            scores[exponent] = float(np.sum(misses ** 2)) + (slow - anchor) ** 2
        allowed = [e for e in scores
                   if worst[e] <= worst[default_exponent] + STEP_LENGTH_TOLERANCE]
        exponent = min(allowed, key=lambda e: (scores[e], abs(e - default_exponent)))
        values['step_length_exponent'] = float(exponent)
        slope, intercept, fitted, r2, sd = _line(speeds, lengths, 0.0, exponent)
        slow = slope * SLOW_ANCHOR_SPEED ** exponent + intercept
        notes.append(f'step_length: exponent {exponent:g} (default {default_exponent:g}), '
                     f'chosen so that the law through the trials gives {slow:.3f} m at '
                     f"{SLOW_ANCHOR_SPEED:g} m/s, the height-scaled default's {anchor:.3f} m "
                     f'there; largest miss at a trial {worst[exponent] * 1000:.1f} mm')
        return slope, intercept, fitted, r2, sd
    exponent = default_exponent
    base = values['step_length_slope'] * speeds ** exponent + values['step_length_intercept']
    ratio = float(np.mean(lengths / base))
    slope, intercept = values['step_length_slope'] * ratio, values['step_length_intercept'] * ratio
    residuals = lengths - (slope * speeds ** exponent + intercept)
    sd = float(np.sqrt(np.sum(residuals ** 2) / (len(speeds) - 2))) if len(speeds) > 2 else None
    return slope, intercept, False, None, sd


def _fit_stance(speeds, stances, values, notes):
    """
    Fit the two-slope stance law; set values['stance_fraction_slow_slope'].

    Returns what _line returns for the fast line. The slow slope is fitted only with trials on
    both sides of the knee (three or more, spread enough); otherwise the default's bend (slow
    slope minus slope) is kept and the line is fitted through the trials with that bend.
    """
    knee = values['slow_walking_speed']
    speeds, stances = np.asarray(speeds, float), np.asarray(stances, float)
    below = speeds < knee
    bend_column = np.minimum(speeds - knee, 0.0)
    if below.any() and (~below).any() and len(speeds) >= 3 \
            and np.ptp(speeds) >= MIN_SPEED_SPREAD:
        design = np.stack([speeds, np.ones_like(speeds), bend_column], axis=1)
        (slope, intercept, bend), *_ = np.linalg.lstsq(design, stances, rcond=None)
        values['stance_fraction_slow_slope'] = float(slope + bend)
        residuals = stances - design @ np.array([slope, intercept, bend])
        total = float(np.sum((stances - stances.mean()) ** 2))
        r2 = 1.0 - float(np.sum(residuals ** 2)) / total if len(speeds) > 3 and total > 0 \
            else None
        sd = float(np.sqrt(np.sum(residuals ** 2) / (len(speeds) - 3))) \
            if len(speeds) > 3 else None
        notes.append(f'stance_fraction: two slopes fitted, {slope:.4g} above and '
                     f'{slope + bend:.4g} below {knee:.3g} m/s')
        return float(slope), float(intercept), True, r2, sd
    bend = values['stance_fraction_slow_slope'] - values['stance_fraction_slope']
    slope, intercept, fitted, r2, sd = _line(speeds, stances - bend * bend_column,
                                             values['stance_fraction_slope'])
    checked = (CHECKED_SPAN[0], knee, CHECKED_SPAN[1])
    ends = [slope * v + intercept + bend * min(v - knee, 0.0) for v in checked]
    if fitted and not all(0.3 < end < 0.9 for end in ends) and not below.any():
        # The default's bend under a steep fitted line: keep the line through the trials and
        # bend it to the height-scaled default's stance at the slow anchor instead.
        at_knee = slope * knee + intercept
        anchor = values['stance_fraction_slope'] * SLOW_ANCHOR_SPEED \
            + values['stance_fraction_intercept'] + (values['stance_fraction_slow_slope']
                                                     - values['stance_fraction_slope']) \
            * min(SLOW_ANCHOR_SPEED - knee, 0.0)
        slow_slope = min((at_knee - anchor) / (knee - SLOW_ANCHOR_SPEED), 0.0)
        notes.append(f'stance_fraction: the line fitted through the trials ({slope:.4g} v + '
                     f"{intercept:.4g}) with the default's bend below {knee:.3g} m/s gives "
                     + ', '.join(f'{end:.3f} at {v:.3g}' for end, v in zip(ends, checked))
                     + f" m/s, outside a subject's 0.3-0.9: below {knee:.3g} m/s it bends to "
                     f"the height-scaled default's {anchor:.3f} at {SLOW_ANCHOR_SPEED:g} m/s "
                     f'(slow slope {slow_slope:.4g})')
        bend = slow_slope - slope
    values['stance_fraction_slow_slope'] = slope + bend
    return slope, intercept, fitted, r2, sd


#: Each per-side key from a trial's two SideMeasures (left, right): the left-minus-right
#: difference the planner walks (docs/model.md, section 8), the step length's as a share of
#: the mean step, so that the symmetric law (the mean) times 1 +- a/2 gives each side's.
SIDE_DIFFERENCES = {
    'step_length_asymmetry': lambda left, right: 2.0 * (left.step_length - right.step_length)
    / (left.step_length + right.step_length),
    'stance_asymmetry': lambda left, right: left.stance_fraction - right.stance_fraction,
    'swing_clearance_asymmetry': lambda left, right: left.toe_clearance - right.toe_clearance,
    'heel_strike_angle_asymmetry': lambda left, right: (left.heel_strike_angle
                                                        - right.heel_strike_angle),
}


def _side_differences(sided):
    """Return {per-side key: mean left-minus-right difference} of trials' SideMeasures."""
    return {name: float(np.mean([SIDE_DIFFERENCES[name](s['left'], s['right']) for s in sided]))
            for name in SIDE_KEYS}


def _within(name, value, notes):
    """Return `value` clamped into its key's range (saying so in `notes` if it was not)."""
    key = SUBJECT_KEY_BY_NAME[name]
    clamped = min(max(value, key.low), key.high)
    if clamped != value:
        notes.append(f'{name}: the trials give {value:.4g}, clamped to {clamped:g} '
                     f'(allowed {key.low:g} to {key.high:g})')
    return clamped


def _symmetric(trial, measure):
    """
    Return a trial's measure for the symmetric laws: its two sides' mean, or its own mean.

    A trial of 4 left and 3 right steps would lean to the left's: where it has sides, the
    symmetric law is fitted to their mean.
    """
    if trial.sides and measure in ('step_length', 'stance_fraction', 'heel_strike_angle'):
        return (getattr(trial.sides['left'], measure)
                + getattr(trial.sides['right'], measure)) / 2.0
    return getattr(trial, measure)


def _fit_sides(trials, values, notes):
    """
    Set the per-side keys in `values` to the mean difference over the trials that give sides.

    The symmetric laws are fitted to the means of both sides (every step and stride), so each
    side is the law plus or minus half its difference. A difference beyond its key's range is
    clamped to it, with a note. Trials without sides (a parameter CSV) leave the keys at 0.
    """
    sided = [trial.sides for trial in trials if trial.sides]
    if not sided:
        notes.append('per side: no trial gives each side (marker trials do): symmetric')
        return
    for name, value in _side_differences(sided).items():
        values[name] = _within(name, value, notes)


#: Rounds of the per-side correction by synthesis (_corrected_sides): the detector's bias on
#: the model changes little with the keys, so two rounds settle it (measured: the second
#: moves the stance difference by under 0.001).
SIDE_ROUNDS = 2


def _corrected_sides(subject, trials, notes):
    """
    Return `subject` with each per-side key corrected for what the event detector adds to it.

    The events of a trial are found by markers (Zeni et al. 2008 and a speed refinement), and
    how late they come depends on how each foot moves: in the model a foot that stands longer
    lifts off faster, so the detector sees about 60 % of a stance difference. So the fitted
    subject's own walk at each trial's speed is made a marker trial (synthetic.py) and analysed
    the same way; what the detector measures there beyond the subject's keys is its bias, and
    it is taken off the trials' differences. A subject whose walk cannot be made or measured
    at a trial's speed keeps the uncorrected keys, with a note.
    """
    from dataclasses import replace

    from .events import analyse
    from .synthetic import walked_trial
    from ..model.gait import InfeasibleGait
    sided = [trial for trial in trials if trial.sides]
    if not sided:
        return subject
    measured = _side_differences([trial.sides for trial in sided])
    for _ in range(SIDE_ROUNDS):
        try:
            model = _side_differences([analyse(walked_trial(subject, trial.speed)).sides
                                       for trial in sided])
        except (GaitLabError, InfeasibleGait, ValueError, TypeError) as error:
            notes.append(f'per side: the differences are not corrected for the event '
                         f"detector's bias (the fitted subject's own walk: {error})")
            return subject
        corrected = {name: measured[name] - (model[name] - getattr(subject, name))
                     for name in SIDE_KEYS}
        subject = replace(subject, **{name: _within(name, value, [])
                                      for name, value in corrected.items()})
    notes.append('per side: ' + ', '.join(
        f'{name} {getattr(subject, name):.4g} (the trials give {measured[name]:.4g})'
        for name in SIDE_KEYS) + "; corrected for the event detector's bias on the model's "
        'own walk (docs/model.md, section 8)')
    return subject


def symmetry_indices(trials, subject):
    """
    Return the symmetry ratios, left over right, of the trials and of `subject`; None: no sides.

    The symmetry ratio of Patterson et al. 2010 (Gait Posture 31:241-246, "Evaluation of gait
    symmetry after stroke"): one side's value over the other's, here always left / right
    (1 = symmetric; above 1 the left's is larger; with a known paretic side, paretic /
    non-paretic is this ratio or its inverse). Step length: the mean length of the steps that
    land each foot; stance time: each foot's mean heel strike to toe-off (s).

    `measured`: the trials' (each side's means too); `planned`: what the fitted subject walks
    at the trials' speeds, (1 + a/2) / (1 - a/2) and the mean of (stance(v) + s/2) /
    (stance(v) - s/2) (both sides' strides are the same, so the stance times' ratio is the
    stance shares').
    """
    sided = [trial for trial in trials if trial.sides]
    if not sided:
        return None
    means = {side: {name: float(np.mean([getattr(t.sides[side], name) for t in sided]))
                    for name in ('step_length', 'stance_fraction', 'stance_time',
                                 'heel_strike_angle', 'toe_clearance')}
             for side in ('left', 'right')}
    left, right = means['left'], means['right']
    a, s = subject.step_length_asymmetry, subject.stance_asymmetry
    stances = [subject.stance_fraction(trial.speed) for trial in sided]
    return {'convention': 'left / right (symmetry ratio, Patterson et al. 2010)',
            'measured': {'step_length_ratio': left['step_length'] / right['step_length'],
                         'stance_time_ratio': left['stance_time'] / right['stance_time'],
                         'trials': len(sided), **means},
            'planned': {'step_length_ratio': (1.0 + a / 2.0) / (1.0 - a / 2.0),
                        'stance_time_ratio': float(np.mean(
                            [(v + s / 2.0) / (v - s / 2.0) for v in stances]))}}


def fit_subject(trials, height, name='fitted_subject', foot_from_markers=True):
    """
    Fit a subject to per-trial Measurements (their speed and the measures they hold).

    Returns (SubjectParameters, {name: Regression}, notes). Raises GaitLabError when the fitted
    subject is not a valid walker, naming why.
    """
    if not trials:
        raise GaitLabError('no trials to fit')
    start = scale_to_height(height)
    values = start.as_dict()
    values['name'] = name
    notes = []
    regressions = {}
    speeds = [trial.speed for trial in trials]
    for prefix, measure in REGRESSIONS.items():
        pairs = [(trial.speed, _symmetric(trial, measure)) for trial in trials
                 if getattr(trial, measure) is not None]
        if not pairs:
            notes.append(f"{prefix}: no trial measures it; kept the height-scaled default's line")
            continue
        speeds_of, measured = [p[0] for p in pairs], [p[1] for p in pairs]
        if prefix == 'stance_fraction':
            slope, intercept, fitted, r2, sd = _fit_stance(speeds_of, measured, values, notes)
        elif prefix == 'step_length':
            slope, intercept, fitted, r2, sd = _fit_step_length(speeds_of, measured,
                                                                values, notes)
        else:
            spread = WEAK_SLOPE_SPREAD if prefix in WEAK_SLOPES else MIN_SPEED_SPREAD
            slope, intercept, fitted, r2, sd = _line(speeds_of, measured,
                                                     values[f'{prefix}_slope'], spread=spread)
            if fitted and prefix in WEAK_SLOPES and not _weak_line_walks(prefix, slope,
                                                                         intercept):
                ends = [slope * v + intercept for v in CHECKED_SPAN]
                notes.append(f'{prefix}: the line fitted through the trials ({slope:.5g} v + '
                             f'{intercept:.5g}) gives {ends[0]:.4g} at {CHECKED_SPAN[0]:g} and '
                             f'{ends[1]:.4g} at {CHECKED_SPAN[1]:g} m/s, outside what a subject '
                             f"allows: slope kept at the height-scaled default's "
                             f"{values[f'{prefix}_slope']:.5g}, intercept fitted")
                slope, intercept, fitted, r2, sd = _line(speeds_of, measured,
                                                         values[f'{prefix}_slope'],
                                                         spread=math.inf)
        values[f'{prefix}_slope'], values[f'{prefix}_intercept'] = slope, intercept
        regressions[prefix] = Regression(prefix, slope, intercept, fitted, len(pairs), r2, sd)
        if not fitted and prefix == 'step_length':
            notes.append(f'step_length: trials at one speed only ({min(speeds_of):.2f}-'
                         f"{max(speeds_of):.2f} m/s): the height-scaled default's law, scaled "
                         f'to the measured step lengths')
        elif not fitted and prefix in WEAK_SLOPES and np.ptp(speeds_of) < WEAK_SLOPE_SPREAD:
            notes.append(f'{prefix}: trials span less than {WEAK_SLOPE_SPREAD} m/s: slope kept '
                         f"at the height-scaled default's {slope:.5g}, intercept fitted")
        elif not fitted and np.ptp(speeds_of) < MIN_SPEED_SPREAD:
            notes.append(f'{prefix}: trials at one speed only ({min(p[0] for p in pairs):.2f}-'
                         f'{max(p[0] for p in pairs):.2f} m/s): slope kept at the height-scaled '
                         f"default's {slope:.5g}, intercept fitted")
    _fit_sides(trials, values, notes)
    lengths = [trial.foot_length for trial in trials if trial.foot_length]
    if foot_from_markers and lengths:
        # Heel to 2nd metatarsal head is the model's 2 d (docs/fitting.md).
        values['foot_cor_distance'] = float(np.mean(lengths)) / 2.0
        notes.append(f'foot_cor_distance: half the heel-to-toe marker distance, '
                     f'{values["foot_cor_distance"]:.4f} m')
    try:
        subject = SubjectParameters(**values)
    except SubjectError as error:
        raise GaitLabError(f'the fit makes a subject that cannot walk: {error} (speeds '
                           f'{min(speeds):.2f}-{max(speeds):.2f} m/s)') from None
    return _corrected_sides(subject, trials, notes), regressions, notes


def _comment(text):
    """Return `text` fit for one comment line (a path may hold a newline)."""
    text = str(text)
    return repr(text) if any(not c.isprintable() for c in text) else text


def subject_yaml(subject, regressions=None, notes=(), sources=()):
    """Render a subject file in the layout of config/subjects/*.yaml, fit quality as comments."""
    regressions = regressions or {}
    lines = ['# Fitted by `gait fit` (saddle_planner) from:']
    lines += [f'#   {_comment(source)}' for source in sources] or [
        '#   (no trials: scaled from height)']
    lines += [f'# {_comment(note)}' for note in notes]
    lines += ['# SI units: metres, seconds, radians. Every key is required.',
              'saddle_planner:', '  ros__parameters:', '    subject:']
    for f in fields(subject):
        value = getattr(subject, f.name)
        # JSON's quoting is YAML's: a `"` or `\\` in a name stays inside the string.
        text = (json.dumps(value, ensure_ascii=False) if isinstance(value, str)
                else repr(float(value)))
        line = f'      {f.name}: {text}'
        prefix = f.name.rsplit('_', 1)[0]
        if f.name.endswith('_slope') and prefix in regressions:
            fit = regressions[prefix]
            quality = []
            quality.append('fitted' if fit.slope_fitted else 'slope not fitted (one speed)')
            quality.append(f'n = {fit.points}')
            if fit.r_squared is not None:
                quality.append(f'R^2 = {fit.r_squared:.3f}')
            if fit.residual_sd is not None:
                quality.append(f'residual SD = {fit.residual_sd:.4g}')
            line = f'{line:<50} # {", ".join(quality)}'
        lines.append(line)
    return '\n'.join(lines) + '\n'
