"""
The planned gait measured the way the gait lab measures people, and set against the norms.

`measure_gait` samples a steady walk and reads each quantity off the trajectories (events from
the phase codes, heel and toe from the foot pose), so that the comparison checks what the
planner publishes, not the formulas it was built from. `compare` makes the rows of `gait
compare`, `comparison` its whole report (rows and curves). Pure: numpy and the model core.
"""

from dataclasses import dataclass
import math

import numpy as np

from ..model.feasibility import gait_feasibility
from ..model.gait import GaitOptions
from ..model.legs import (ANKLE_DORSIFLEXION, HIP_FLEXION, JOINT_ANGLES, KNEE_FLEXION,
                          PELVIS_CENTRE, PELVIS_LIST, sample_joints)
from ..model.legs import JOINTS
from ..model.planner import PlannerOptions, walked_steps
from ..model.step import (COM_VZ, COM_Y, COM_Z, foot_contacts, LEFT, LEFT_PITCH, LEFT_X, LEFT_Z,
                          RIGHT_PITCH, RIGHT_X, RIGHT_Z)
from ..model.stride import steady_steps
from ..model.subject import SIDE_KEYS
from ..norms import load_norms

#: Samples per second of the measuring walk.
RATE = 4000.0
CYCLE_POINTS = 51
SWING_POINTS = 26


@dataclass(frozen=True)
class MeasuredGait:
    """One steady gait as a gait lab would report it, with its curves."""

    speed: float
    scalars: dict
    curves: dict      # key -> (x in %, values)


def _rising(flags):
    return np.flatnonzero(~flags[:-1] & flags[1:]) + 1


def _falling(flags):
    return np.flatnonzero(flags[:-1] & ~flags[1:]) + 1


def measure_gait(subject, speed, options=GaitOptions(), side=LEFT) -> MeasuredGait:
    """
    Measure the steady gait at `speed` over one gait cycle of the `side` leg (LEFT or -LEFT).

    A subject with per-side keys is measured on the planner's own walk (model.planner.
    walked_steps, each side its own); a symmetric one on repeated steady steps.
    """
    if any(getattr(subject, name) for name in SIDE_KEYS):
        steps = walked_steps(subject, speed, 6, PlannerOptions(gait=options))
    else:
        steps = steady_steps(subject, speed, 6, options)
    start, end = steps[0].start.time, steps[-1].start.time + steps[-1].duration
    times = start + np.arange(0.0, end - start, 1.0 / RATE)
    values, phase = sample_joints(steps, times)
    down, other_down = foot_contacts(phase)[::side]
    strikes = _rising(down)
    a, b = strikes[0], strikes[1]
    offs = _falling(down)
    off = offs[(offs > a) & (offs < b)][0]
    cycle = slice(a, b + 1)
    period = times[b] - times[a]
    d = subject.foot_cor_distance
    x_column, z_column, pitch_column = ((LEFT_X, LEFT_Z, LEFT_PITCH) if side == LEFT
                                        else (RIGHT_X, RIGHT_Z, RIGHT_PITCH))
    pitch = values[:, pitch_column]
    heel_z = values[:, z_column] + d * np.sin(pitch)
    toe_z = values[:, z_column] - d * np.sin(pitch)
    # The step that lands this foot: its travel is this side's step length.
    landing = next(step for step in steps if -step.start.support_side == side
                   and step.start.time + step.heel_strike_time >= times[a])
    swing = slice(off, b + 1)
    swing_pct = (times[swing] - times[off]) / (times[b] - times[off]) * 100.0
    middle = (swing_pct > 25.0) & (swing_pct < 75.0)
    acceleration = np.gradient(values[:, COM_VZ], times)
    com_z, com_y = values[cycle, COM_Z], values[cycle, COM_Y]
    step_time = period / 2.0
    z_ptp = float(np.ptp(com_z))
    acc = acceleration[cycle]
    scalars = {
        'stance_pct': (times[off] - times[a]) / period * 100.0,
        'double_support_pct': float(np.mean(down[a:b] & other_down[a:b]) * 100.0),
        'swing_time': times[b] - times[off],
        'cadence': 120.0 / period,
        'step_length': landing.travel,
        'com_z_ptp': z_ptp,
        'com_y_ptp': float(np.ptp(com_y)),
        'toe_off_pitch': math.degrees(pitch[off - 1]),
        'peak_pitch': math.degrees(float(pitch[swing].max())),
        'heel_strike_pitch': -math.degrees(pitch[b]),
        'heel_height': float(heel_z[swing].max()),
        'toe_clearance': float(toe_z[swing][middle].min()),
        'com_az_min': float(acc.min()),
        'com_az_max': float(acc.max()),
        'com_acc_shape': max(-float(acc.min()), float(acc.max())) * step_time ** 2 / z_ptp,
        # What a balance trainer at the pelvis is moved by: its surge (docs/model.md, 6).
        'pelvis_vx_ptp': float(np.ptp(np.gradient(values[cycle, PELVIS_CENTRE.start],
                                                  times[cycle]))),
    }
    cycle_x = np.linspace(0.0, 100.0, CYCLE_POINTS)
    swing_x = np.linspace(0.0, 100.0, SWING_POINTS)
    cycle_pct = (times[cycle] - times[a]) / period * 100.0
    forward = values[swing, x_column]
    travel = (forward - forward[0]) / (forward[-1] - forward[0]) * 100.0
    curves = {
        'pitch_curve': (cycle_x, np.degrees(np.interp(cycle_x, cycle_pct, pitch[cycle]))),
        'heel_curve': (swing_x, np.interp(swing_x, swing_pct, heel_z[swing])),
        'toe_curve': (swing_x, np.interp(swing_x, swing_pct, toe_z[swing])),
        'path_curve': (swing_x, np.interp(swing_x, travel, values[swing, z_column])),
        'com_acc_curve': (cycle_x, np.interp(cycle_x, cycle_pct, acc)),
        'com_z_curve': (cycle_x, np.interp(cycle_x, cycle_pct, com_z)),
    }
    # This leg's joints over the same cycle (docs/model.md, section 6).
    first = JOINT_ANGLES.start + (0 if side == LEFT else len(JOINTS))
    angles = np.degrees(values[cycle, first:first + len(JOINTS)])
    for key, joint in (('hip_curve', HIP_FLEXION), ('knee_curve', KNEE_FLEXION),
                       ('ankle_curve', ANKLE_DORSIFLEXION)):
        curves[key] = (cycle_x, np.interp(cycle_x, cycle_pct, angles[:, joint]))
    # The pelvic list, this leg's side up + about its mean, as the gait lab's (norms).
    pelvis_list = side * np.degrees(values[cycle, JOINT_ANGLES.start + PELVIS_LIST])
    curves['list_curve'] = (cycle_x, np.interp(cycle_x, cycle_pct,
                                               pelvis_list - pelvis_list.mean()))
    scalars.update(joint_features(cycle_pct, angles, scalars['stance_pct']))
    return MeasuredGait(speed, scalars, curves)


def joint_features(cycle_pct, angles, toe_off_pct):
    """
    Return the features of the left leg's joint curves that gait labs report (degrees).

    Knee flexion peak in swing, knee flexion peak of the loading response (first 25 % of the
    cycle), hip flexion minimum in late stance (its extension peak; 30-70 %), ankle
    dorsiflexion minimum about toe-off (its plantarflexion peak; toe-off +- 15 %).
    """
    knee, hip = angles[:, KNEE_FLEXION], angles[:, HIP_FLEXION]
    ankle = angles[:, ANKLE_DORSIFLEXION]
    swing = cycle_pct >= toe_off_pct
    loading = cycle_pct <= 25.0
    late = (cycle_pct >= 30.0) & (cycle_pct <= 70.0)
    push = np.abs(cycle_pct - toe_off_pct) <= 15.0
    return {'knee_swing_peak': float(knee[swing].max()),
            'knee_loading_peak': float(knee[loading].max()),
            'hip_extension_peak': float(hip[late].min()),
            'ankle_push_off_peak': float(ankle[push].min())}


def compare(subject, speeds, options=GaitOptions(), norms=None):
    """
    Rows of the comparison: one per quantity, speed and reference source.

    Each row: quantity, label, unit, set_by, speed, planner (the left leg's), planner_right
    (the right's: the same but for a subject with per-side keys), source, mean, low, high,
    in_band (the left's; None where the planner has no gait at that speed; source None where
    no norm covers it).
    """
    return _rows(subject, norms or load_norms(), _measured(subject, speeds, options))


def comparison(subject, speeds, options=GaitOptions(), norms=None):
    """
    Return `gait compare`'s report: subject, body_height, rows, curves and sources.

    `rows` as compare's, `curves` the curve_agreement of each speed that has a gait: each
    speed's gait is measured once for both.
    """
    norms = norms or load_norms()
    measured = _measured(subject, speeds, options)
    curves = [entry for _, gait, _ in measured if gait is not None
              for entry in curve_agreement(gait, norms, subject.body_height)]
    return {'subject': subject.name, 'body_height': subject.body_height,
            'rows': _rows(subject, norms, measured), 'curves': curves,
            'sources': norms.sources}


def _measured(subject, speeds, options):
    """
    Return (speed, the left leg's MeasuredGait, the right's) per speed (None: no gait there).

    A symmetric subject's right leg is its left's, half a cycle later: measured once.
    """
    sided = any(getattr(subject, name) for name in SIDE_KEYS)
    measured = []
    for speed in speeds:
        if gait_feasibility(subject, speed, options) is not None:
            measured.append((speed, None, None))
            continue
        left = measure_gait(subject, speed, options)
        measured.append((speed, left, measure_gait(subject, speed, options, -LEFT) if sided
                         else left))
    return measured


def _rows(subject, norms, measured):
    rows = []
    for speed, gait, right in measured:
        for key, quantity in norms.quantities.items():
            planner = None if gait is None else gait.scalars[key]
            base = {'quantity': key, 'label': quantity.label, 'unit': quantity.unit,
                    'set_by': quantity.set_by, 'speed': speed, 'planner': planner,
                    'planner_right': None if right is None else right.scalars[key]}
            bands = quantity.bands(speed, subject.body_height)
            if not bands:
                rows.append(dict(base, source=None, mean=None, low=None, high=None,
                                 in_band=None))
            for source, point in bands:
                inside = None if planner is None else bool(point.low <= planner <= point.high)
                rows.append(dict(base, source=source, mean=point.mean, low=point.low,
                                 high=point.high, in_band=inside))
    return rows


def nearest_band_share(norms, measured, key, body_height=1.71):
    """Share (%) of a planned curve inside the band of the gait-lab group nearest in speed."""
    curve = norms.curves[key]
    group = min(curve.groups, key=lambda g: abs(g.speed - measured.speed))
    gx, _, low, high = curve.scaled(group, body_height)
    x, planned = measured.curves[key]
    inside = (planned >= np.interp(x, gx, low)) & (planned <= np.interp(x, gx, high))
    return float(np.mean(inside) * 100.0)


#: A gait-lab curve group is compared with planned gaits this close to its speed (m/s).
CURVE_REACH = 0.25


def curve_agreement(measured, norms, body_height):
    """
    Per curve and nearby gait-lab group: share of points inside the band, largest miss.

    Only groups within CURVE_REACH of the measured speed are used (curves change with speed).
    """
    out = []
    for key, curve in norms.curves.items():
        x, planned = measured.curves[key]
        for group in curve.groups:
            if abs(group.speed - measured.speed) > CURVE_REACH:
                continue
            gx, _, low, high = curve.scaled(group, body_height)
            low_i, high_i = np.interp(x, gx, low), np.interp(x, gx, high)
            miss = np.maximum(low_i - planned, planned - high_i)
            out.append({'curve': key, 'group': group.name, 'group_speed': group.speed,
                        'speed': measured.speed,
                        'inside_pct': float(np.mean(miss <= 0.0) * 100.0),
                        'worst_miss': float(max(miss.max(), 0.0)), 'unit': curve.unit})
    return out
