"""
Gait events and per-trial gait parameters from foot and pelvis markers.

Axes are found from the data: vertical is the axis along which the pelvis sits highest above
the heels, walking the horizontal axis along which the pelvis (overground) or the heels
(treadmill) move most, mediolateral the other. Events follow Zeni et al. (2008, Gait Posture
27:710-714, coordinate-based): heel strike where the heel is furthest ahead of the pelvis, toe-off
where the toe is furthest behind it. Per trial: every stride and step found is used.
"""

import math

import numpy as np
from scipy.signal import butter, filtfilt, find_peaks

from .markers import GaitLabError, UNIT_NAMES, UNITS
from .measurement import Measurement, SideMeasures

#: Marker names recognised out of the box: ISB (as in Schreiber & Moissenet 2019) and Vicon
#: Plug-in Gait. Each role lists candidates in order of preference.
MARKER_SETS = {
    'left_heel': ('L_FCC', 'LHEE', 'LHeel', 'L.Heel', 'LCAL'),
    'right_heel': ('R_FCC', 'RHEE', 'RHeel', 'R.Heel', 'RCAL'),
    'left_toe': ('L_FM2', 'LTOE', 'L_FM1', 'LToe', 'L.Toe', 'LMT2'),
    'right_toe': ('R_FM2', 'RTOE', 'R_FM1', 'RToe', 'R.Toe', 'RMT2'),
    'pelvis': (('L_IAS', 'R_IAS', 'L_IPS', 'R_IPS'), ('LASI', 'RASI', 'LPSI', 'RPSI'),
               ('LASI', 'RASI', 'SACR')),
}
ROLES = tuple(MARKER_SETS)
#: Low-pass cut-off for markers (Hz), 2nd-order Butterworth run both ways.
CUTOFF = 6.0
#: Shortest plausible time between two heel strikes of one foot (s).
MIN_STRIDE = 0.6
#: Pelvis travel below which a trial is taken for treadmill walking (m).
TREADMILL_TRAVEL = 0.3
#: Velocity refinement of the coordinate events: the heel is down once its forward speed (over
#: ground) is below this share of the walking speed, the toe until its speed passes the second.
#: Searched from the Zeni event; the toe's share is higher because the metatarsal marker rolls
#: forward before the toe tip leaves the ground.
HEEL_CONTACT_SPEED = 0.6
TOE_CONTACT_SPEED = 0.6
#: How far from the Zeni event the refinement may move it (s).
REFINE_WINDOW = 0.12
#: Window before and after heel strike in which the heel-strike pitch is the largest (s).
HEEL_STRIKE_WINDOW = (0.1, 0.1)
#: The share of each swing (toe-off to heel strike) in which the toe marker's lowest point is
#: its clearance: about mid-swing, where people's minimum toe clearance falls (and the model's,
#: docs/model.md section 5), away from lift-off and landing.
CLEARANCE_SPAN = (0.25, 0.75)
SIDES = ('left', 'right')
#: A person's pelvis markers sit above the heel markers by this share of the body height, and
#: the heel and toe markers of a foot are this far apart (the bundled trials: 0.49-0.53 h and
#: 0.10-0.12 h). Wide, to take crouched gait and other marker sets, yet a tenth of any unit
#: confused for another (mm for m, cm for mm) falls outside. Without --height: 0.5 to 2.5 m.
PELVIS_ABOVE_HEELS = (0.3, 0.75)
FOOT_LENGTH = (0.03, 0.3)
HEIGHTS = (0.5, 2.5)


def parse_marker_option(text):
    """Parse `--markers left_heel=LHEE,pelvis=LASI+RASI+SACR` into {role: names}."""
    chosen = {}
    if not text:
        return chosen
    for item in text.split(','):
        role, _, names = item.partition('=')
        role = role.strip()
        if role not in ROLES or not names.strip():
            raise GaitLabError(f'--markers: {item!r}; expected ROLE=NAME with ROLE one of '
                               f'{", ".join(ROLES)} (pelvis takes NAME+NAME+...)')
        chosen[role] = tuple(n.strip() for n in names.split('+')) if role == 'pelvis' \
            else names.strip()
    return chosen


def resolve(trial, chosen=None):
    """Return {role: marker name or tuple of names} for this trial, or say what was looked for."""
    chosen = chosen or {}
    found = {}
    for role, candidates in MARKER_SETS.items():
        options = [chosen[role]] if role in chosen else list(candidates)
        for option in options:
            names = option if isinstance(option, tuple) else (option,)
            if all(name in trial.markers and trial.filled.get(name, 0) >= 0 for name in names):
                found[role] = option
                break
        else:
            looked = ', '.join('+'.join(o) if isinstance(o, tuple) else o for o in options)
            raise GaitLabError(f'{trial.path}: no {role.replace("_", " ")} marker; looked for '
                               f'{looked} (name it with --markers {role}=NAME)')
    return found


def _names(option):
    return option if isinstance(option, tuple) else (option,)


def _check_body(trial, names, raw, height):
    """
    Refuse markers that are not a person of `height` in the declared units; name the likely unit.

    Medians, so that one damaged cell cannot hide a wrong Units field, and before the damaged
    cells are judged (in millimetres read as metres every cell looks damaged).
    """
    low, high = (height, height) if height else HEIGHTS
    pelvis = np.nanmedian(raw['pelvis'], axis=0)
    heels = np.nanmedian((raw['left_heel'] + raw['right_heel']) / 2.0, axis=0)
    above = float(np.max(np.abs(pelvis - heels)))
    feet = {side: float(np.nanmedian(np.linalg.norm(raw[f'{side}_toe'] - raw[f'{side}_heel'],
                                                    axis=1)))
            for side in ('left', 'right')}
    ranges = {'pelvis': (PELVIS_ABOVE_HEELS[0] * low, PELVIS_ABOVE_HEELS[1] * high),
              'foot': (FOOT_LENGTH[0] * low, FOOT_LENGTH[1] * high)}

    def fits(value, what, factor=1.0):
        return ranges[what][0] <= value * factor <= ranges[what][1]

    person = f'a person of --height {height:g} m' if height else 'a person'
    shown = trial.units or '(none)'
    declared = UNIT_NAMES.get(trial.units.lower(), trial.units.lower())
    pelvis_ok = fits(above, 'pelvis')
    feet_ok = all(fits(length, 'foot') for length in feet.values())
    if pelvis_ok and feet_ok:
        return
    where = f'{trial.path}: {trial.units_field} says {shown} but'
    if not pelvis_ok:
        said = (f'the pelvis ({"+".join(_names(names["pelvis"]))}) is {above:.4g} m above '
                f'the heels ({person}: {ranges["pelvis"][0]:.2f}-{ranges["pelvis"][1]:.2f} m)')
    else:
        side = min(feet, key=lambda s: fits(feet[s], 'foot'))
        said = (f'the {side} heel ({names[f"{side}_heel"]}) and toe ({names[f"{side}_toe"]}) '
                f'markers are {feet[side]:.4g} m apart ({person}: '
                f'{ranges["foot"][0]:.2f}-{ranges["foot"][1]:.2f} m)')
    if declared in UNITS:
        for unit, scale in UNITS.items():
            factor = scale / UNITS[declared]
            if unit != declared and fits(above, 'pelvis', factor) and all(
                    fits(length, 'foot', factor) for length in feet.values()):
                raise GaitLabError(f'{where} {said}: the data look like {unit}; fix the '
                                   f'{trial.units_field} field')
    if not pelvis_ok and feet_ok:
        cause = 'are these the pelvis markers? name them with --markers pelvis=A+B+...'
    elif pelvis_ok:
        cause = "are these that foot's heel and toe markers? name them with --markers"
    else:
        cause = (f'in no unit ({", ".join(UNITS)}) is this {person}: check --height, the '
                 f'{trial.units_field} field and --markers')
    raise GaitLabError(f'{where} {said}: {cause}')


def _check_outliers(trial, names):
    """Refuse a damaged cell (infinite or absurd coordinate) in a marker the events use."""
    for role in ROLES:
        for name in _names(names[role]):
            if name in trial.outliers:
                raise GaitLabError(f'{trial.path}: {trial.outliers[name]}')


def _smooth(x, rate):
    if rate < 4.0 * CUTOFF or len(x) < 16:
        return x
    b, a = butter(2, CUTOFF / (rate / 2.0))
    return filtfilt(b, a, x, axis=0)


def analyse(trial, chosen=None, belt_speed=None, height=None) -> Measurement:
    """
    Find events and average the gait parameters of one marker trial.

    `height` (m), when given, tightens the check that the markers are a person in the units
    the file declares.
    """
    names = resolve(trial, chosen)
    rate, t = trial.rate, trial.time
    with np.errstate(over='ignore', invalid='ignore'):     # damaged cells: judged below
        raw = {role: np.mean([trial.markers[n] for n in _names(names[role])], axis=0)
               for role in ROLES}
        _check_body(trial, names, raw, height)
    _check_outliers(trial, names)
    get = {role: _smooth(xyz, rate) for role, xyz in raw.items()}
    pelvis = get['pelvis']
    heels = (get['left_heel'] + get['right_heel']) / 2.0
    height = pelvis.mean(axis=0) - heels.mean(axis=0)
    up = int(np.argmax(np.abs(height)))
    up_sign = math.copysign(1.0, height[up])
    horizontal = [a for a in range(3) if a != up]
    travel = np.array([pelvis[-1, a] - pelvis[0, a] for a in range(3)])
    treadmill = max(abs(travel[a]) for a in horizontal) < TREADMILL_TRAVEL
    if treadmill and belt_speed is None:
        raise GaitLabError(f'{trial.path}: the pelvis moves only {np.abs(travel).max():.2f} m: '
                           f'a treadmill trial? give its belt speed with --belt-speed M/S')
    if treadmill:
        spread = [np.ptp(get['left_heel'][:, a]) for a in horizontal]
        forward = horizontal[int(np.argmax(spread))]
        velocity = np.gradient(get['left_heel'][:, forward], t)
        direction = math.copysign(1.0, velocity[np.argmax(np.abs(velocity))])
        speed = float(belt_speed)
        shift = direction * speed * (t - t[0])
        for role in ROLES:
            get[role] = get[role].copy()
            get[role][:, forward] += shift
        pelvis = get['pelvis']
    else:
        forward = horizontal[int(np.argmax([abs(travel[a]) for a in horizontal]))]
        direction = math.copysign(1.0, travel[forward])
        speed = abs(travel[forward]) / (t[-1] - t[0])
        if belt_speed is not None:      # it would replace the measured speed without a word
            raise GaitLabError(
                f'{trial.path}: --belt-speed {belt_speed!r} given, but the pelvis travels '
                f'{abs(travel[forward]):.2f} m ({speed:.2f} m/s over ground): an overground '
                f'trial; allowed: --belt-speed only for treadmill trials (pelvis travel under '
                f'{TREADMILL_TRAVEL} m)')
    side_axis = [a for a in horizontal if a != forward][0]
    ahead = {role: (get[role][:, forward] - pelvis[:, forward]) * direction
             for role in ('left_heel', 'right_heel', 'left_toe', 'right_toe')}
    distance = int(MIN_STRIDE * rate * 0.8)
    events, pitch, foot_lengths, toe_height = {}, {}, [], {}
    for side in SIDES:
        heel, toe = get[f'{side}_heel'], get[f'{side}_toe']
        strikes, _ = find_peaks(ahead[f'{side}_heel'], distance=distance)
        offs, _ = find_peaks(-ahead[f'{side}_toe'], distance=distance)
        heel_speed = np.gradient(heel[:, forward], t) * direction
        toe_speed = np.gradient(toe[:, forward], t) * direction
        window = int(REFINE_WINDOW * rate)
        # Zeni's heel peak comes as the heel slows, just before contact: move on to the first
        # frame it is slow; the toe's trough just after lift-off: back to the last slow frame.
        landed, lifted = HEEL_CONTACT_SPEED * speed, TOE_CONTACT_SPEED * speed
        strikes = [next((j for j in range(i, min(i + window, len(t))) if heel_speed[j] < landed),
                        i) for i in strikes]
        offs = [next((j for j in range(i, max(i - window, 0), -1) if toe_speed[j] < lifted), i)
                for i in offs]
        events[f'{side}_strike'] = t[np.array(strikes, dtype=int)]
        events[f'{side}_off'] = t[np.array(offs, dtype=int)]
        # Pitch from the unfiltered markers: the toe-up peak at heel strike is too brief for
        # the events' low-pass filter (docs/fitting.md).
        foot = raw[f'{side}_toe'] - raw[f'{side}_heel']
        along = foot[:, forward] * direction
        rise = foot[:, up] * up_sign
        angle = np.arctan2(rise, along)         # toe up: positive
        still = (np.abs(np.gradient(heel[:, forward], t)) < 0.1 + (speed if treadmill else 0.0)) \
            & (np.abs(np.gradient(toe[:, forward], t)) < 0.1 + (speed if treadmill else 0.0))
        if treadmill:
            still = (np.abs(np.gradient(heel[:, up], t)) < 0.05) & \
                (np.abs(np.gradient(toe[:, up], t)) < 0.05)
        if not still.any():
            raise GaitLabError(f'{trial.path}: the {side} foot is never flat on the ground')
        pitch[side] = angle - np.median(angle[still])
        foot_lengths.append(float(np.median(np.hypot(along[still], rise[still]))))
        toe_height[side] = (toe[:, up] - np.median(toe[still, up])) * up_sign
    strides, stance, angles = [], [], []
    per_side = {side: {'stance': [], 'stance_time': [], 'angles': [], 'clearance': [],
                       'lengths': []} for side in SIDES}
    for side in SIDES:
        strikes, offs = events[f'{side}_strike'], events[f'{side}_off']
        mine = per_side[side]
        for a, b in zip(strikes, strikes[1:]):
            inside = offs[(offs > a) & (offs < b)]
            if len(inside):
                strides.append(b - a)
                stance.append((inside[0] - a) / (b - a))
                mine['stance'].append(stance[-1])
                mine['stance_time'].append(inside[0] - a)
        for when in strikes:
            # theta_MaxHS: the most toe-up pitch about the heel strike (people reach it just
            # before contact, the planner at contact).
            near = (t >= when - HEEL_STRIKE_WINDOW[0]) & (t <= when + HEEL_STRIKE_WINDOW[1])
            angles.append(float(pitch[side][near].max()))
            mine['angles'].append(angles[-1])
        for off in offs:
            later = strikes[strikes > off]
            if len(later):
                span = later[0] - off
                middle = (t >= off + CLEARANCE_SPAN[0] * span) & \
                    (t <= off + CLEARANCE_SPAN[1] * span)
                if middle.any():
                    mine['clearance'].append(float(toe_height[side][middle].min()))
    sequence = sorted([(when, 'left') for when in events['left_strike']]
                      + [(when, 'right') for when in events['right_strike']])
    lengths, widths, step_times = [], [], []
    for (t0, side0), (t1, side1) in zip(sequence, sequence[1:]):
        if side0 == side1:
            continue
        # Footfall to footfall: each heel where it landed (the trailing heel has already left
        # the ground by the time the leading one lands).
        i, j = (int(round((when - t[0]) * rate)) for when in (t1, t0))
        lead, trail = get[f'{side1}_heel'][i], get[f'{side0}_heel'][j]
        lengths.append(float((lead[forward] - trail[forward]) * direction))
        per_side[side1]['lengths'].append(lengths[-1])
        widths.append(float(abs(lead[side_axis] - trail[side_axis])))
        step_times.append(t1 - t0)
    if lengths and not treadmill and belt_speed is None:
        # The pelvis's progression over the steps measured, so that speed, step length and
        # cadence describe the same walking (the capture's ends may speed up or slow down).
        first, last = (int(round((sequence[0][0] - t[0]) * rate)),
                       int(round((sequence[-1][0] - t[0]) * rate)))
        if last > first:
            speed = abs(pelvis[last, forward] - pelvis[first, forward]) / (t[last] - t[first])
    if not strides or not lengths:
        raise GaitLabError(
            f'{trial.path}: too few strides: found {len(events["left_strike"])} left and '
            f'{len(events["right_strike"])} right heel strikes, {len(strides)} complete strides '
            f'with a toe-off and {len(lengths)} steps; need at least one of each')
    return Measurement(
        path=trial.path, speed=float(speed), step_length=float(np.mean(lengths)),
        step_width=float(np.mean(widths)), heel_strike_angle=float(np.mean(angles)),
        stance_fraction=float(np.mean(stance)), cadence=float(60.0 / np.mean(step_times)),
        foot_length=float(np.mean(foot_lengths)), strides=len(strides), steps=len(lengths),
        events={k: [float(x) for x in v] for k, v in events.items()},
        filled={k: v for k, v in trial.filled.items() if v > 0},
        sides=_side_means(per_side))


def _side_means(per_side):
    """
    Return {side: SideMeasures} of the per-side lists; None if a side lacks a measure.

    A side's step is the one that lands its foot (its heel ahead of the other's), its stance
    from its heel strike to its toe-off, its clearance the toe marker's lowest point in the
    middle of its swing above where it stands flat.
    """
    if not all(all(values.values()) for values in per_side.values()):
        return None
    return {side: SideMeasures(
        step_length=float(np.mean(v['lengths'])), stance_fraction=float(np.mean(v['stance'])),
        stance_time=float(np.mean(v['stance_time'])),
        heel_strike_angle=float(np.mean(v['angles'])),
        toe_clearance=float(np.mean(v['clearance']))) for side, v in per_side.items()}
