#!/usr/bin/env python3
"""
Derive the gait-lab part of the bundled norms from OpenSim TRC trials (Schreiber & Moissenet 2019).

Usage: scripts/gait_lab_norms.py FOLDER > saddle_planner/norms/gait_lab.yaml

FOLDER holds <subject>/<trial>.trc (the four trials of ../shared/fixtures/gait_lab/). Per foot and
stride (heel strike to heel strike): events from foot marker speeds (heel strike: the heel's
forward speed falls below 0.8 m/s; toe-off: the 2nd metatarsal head's forward speed rises above
0.8 m/s), foot pitch from the heel (FCC) to 2nd metatarsal (FM2) line minus its flat-foot value,
heel and toe heights above their flat-foot heights (heel heights and step length as fractions
of body height), the pelvis centroid (IAS, IPS) standing in for
the CoM, and its forward speed's peak-to-peak over each stride for the pelvis's; the pelvic list
(the stride's side up +, about its mean) from the line between the two sides' IAS-IPS
midpoints. Markers are
low-pass filtered (2nd order Butterworth, 6 Hz, both directions; pelvis 5 Hz).
Trials are grouped as comfortable (condition C4) and fast (C5). This script is for maintainers:
the package reads only its output.
"""

import math
import pathlib
import sys

import numpy as np
from saddle_planner.gaitlab.markers import read_markers
from scipy.signal import butter, filtfilt

HEIGHTS = {'2014004': 1.77, '2014019': 1.76}    # from the dataset's participant table
THRESHOLD = 0.8                                  # m/s, foot marker forward speed at events
CYCLE = np.linspace(0.0, 100.0, 51)             # % of the gait cycle
SWING = np.linspace(0.0, 100.0, 26)             # % of swing


def low_pass(x, rate, cutoff):
    b, a = butter(2, cutoff / (rate / 2.0))
    return filtfilt(b, a, x, axis=0)


def crossings(signal, up):
    if up:
        return [i for i in range(1, len(signal)) if signal[i - 1] < THRESHOLD <= signal[i]]
    return [i for i in range(1, len(signal)) if signal[i - 1] >= THRESHOLD > signal[i]]


def strides(path):
    """Per-stride measurements of one trial: a list of dicts."""
    trial = read_markers(path)                   # the package's TRC reader (gaps filled)
    t, m, rate = trial.time, trial.markers, trial.rate
    height = HEIGHTS[path.parent.name]
    pelvis = low_pass((m['L_IAS'] + m['R_IAS'] + m['L_IPS'] + m['R_IPS']) / 4.0, rate, 5.0)
    forward = math.copysign(1.0, pelvis[-1, 0] - pelvis[0, 0])
    speed = abs(pelvis[-1, 0] - pelvis[0, 0]) / (t[-1] - t[0])
    com_z = pelvis[:, 1]
    pelvis_vx = np.gradient(pelvis[:, 0] * forward, t)
    # Pelvic list (left side up +): the line between each side's IAS-IPS midpoint, frontal plane.
    across = (low_pass((m['L_IAS'] + m['L_IPS']) / 2.0, rate, 5.0)
              - low_pass((m['R_IAS'] + m['R_IPS']) / 2.0, rate, 5.0))
    pelvis_list = np.degrees(np.arctan2(across[:, 1], np.hypot(across[:, 0], across[:, 2])))
    com_az = np.gradient(np.gradient(com_z, t), t)
    inner = slice(15, -15)                       # filter edges left out
    out = []
    for side in 'LR':
        heel = low_pass(m[side + '_FCC'], rate, 6.0)
        toe = low_pass(m[side + '_FM2'], rate, 6.0)
        hx, tx = heel[:, 0] * forward, toe[:, 0] * forward
        heel_speed, toe_speed = np.gradient(hx, t), np.gradient(tx, t)
        pitch = np.degrees(np.arctan2(toe[:, 1] - heel[:, 1], tx - hx)) * -1.0
        flat = (np.abs(heel_speed) < 0.05) & (np.abs(toe_speed) < 0.05)
        pitch = pitch - np.median(pitch[flat])
        heel_z = heel[:, 1] - np.median(heel[flat, 1])
        toe_z = toe[:, 1] - np.median(toe[flat, 1])
        cor_x, cor_z = (hx + tx) / 2.0, (heel_z + toe_z) / 2.0
        # Sagittal joint angles against the vertical, as the planner's level pelvis gives them:
        # greater trochanter for the hip, epicondyles' and malleoli's midpoints for knee and
        # ankle (docs/model.md, section 6).
        hip_m = low_pass(m[side + '_FTC'], rate, 6.0)
        knee_m = low_pass((m[side + '_FLE'] + m[side + '_FME']) / 2.0, rate, 6.0)
        ankle_m = low_pass((m[side + '_FAL'] + m[side + '_TAM']) / 2.0, rate, 6.0)

        def lead(lower, upper):
            return np.degrees(np.arctan2((lower[:, 0] - upper[:, 0]) * forward,
                                         upper[:, 1] - lower[:, 1]))
        thigh_angle, shank_angle = lead(knee_m, hip_m), lead(ankle_m, knee_m)
        joint_curves = {'hip_curve': thigh_angle, 'knee_curve': thigh_angle - shank_angle,
                        'ankle_curve': -pitch - shank_angle}
        strikes, offs = crossings(heel_speed, False), crossings(toe_speed, True)
        for a, b in zip(strikes, strikes[1:]):
            inside = [i for i in offs if a < i < b]
            if not inside:
                continue
            off = inside[0]
            period = t[b] - t[a]
            cycle = (t[a:b + 1] - t[a]) / period * 100.0
            swing = slice(off, b + 1)
            swing_pct = (t[swing] - t[off]) / (t[b] - t[off]) * 100.0
            early = int(np.argmax(toe_z[swing][:len(swing_pct) // 2]))
            clearance = early + int(np.argmin(toe_z[swing][early:]))
            path_x = (cor_x[swing] - cor_x[off]) / (cor_x[b] - cor_x[off]) * 100.0
            record = fields(
                trial=path.stem, side=side, speed=speed, height=height,
                group='comfortable' if '_C4_' in path.name else 'fast',
                stance_pct=(t[off] - t[a]) / period * 100.0, swing_time=t[b] - t[off],
                double_support_pct=2.0 * (t[off] - t[a]) / period * 100.0 - 100.0,
                cadence=120.0 / period, step_length=(hx[b] - hx[a]) / 2.0 / height,
                toe_off_pitch=pitch[off], peak_pitch=pitch[swing].max(),
                heel_strike_pitch=-pitch[b],
                heel_height=heel_z[swing].max() / height, toe_clearance=toe_z[swing][clearance],
                pitch_curve=np.interp(CYCLE, cycle, pitch[a:b + 1]),
                heel_curve=np.interp(SWING, swing_pct, heel_z[swing]) / height,
                toe_curve=np.interp(SWING, swing_pct, toe_z[swing]),
                path_curve=np.interp(SWING, path_x, cor_z[swing]) / height,
                com_acc_curve=np.interp(CYCLE, cycle, com_az[a:b + 1]),
                pelvis_vx_ptp=float(np.ptp(pelvis_vx[a:b + 1])),
                # This leg's side up +, about its stride's mean.
                list_curve=np.interp(CYCLE, cycle, (1.0 if side == 'L' else -1.0)
                                     * (pelvis_list[a:b + 1] - pelvis_list[a:b + 1].mean())),
                **{key: np.interp(CYCLE, cycle, curve[a:b + 1])
                   for key, curve in joint_curves.items()})
            pct = np.linspace(0.0, 100.0, len(CYCLE))
            stance_pct = record['stance_pct']
            record.update(
                knee_swing_peak=float(record['knee_curve'][pct >= stance_pct].max()),
                knee_loading_peak=float(record['knee_curve'][pct <= 25.0].max()),
                hip_extension_peak=float(record['hip_curve'][(pct >= 30.0) & (pct <= 70.0)].min()),
                ankle_push_off_peak=float(record['ankle_curve'][
                    np.abs(pct - stance_pct) <= 15.0].min()))
            out.append(record)
    z = com_z[inner]
    for record in out:
        if record['trial'] == path.stem:
            record['com_z_ptp'] = float(np.ptp(z))
            record['com_y_ptp'] = float(np.ptp(pelvis[inner, 2]))
            record['com_az_min'] = float(com_az[inner].min())
            record['com_az_max'] = float(com_az[inner].max())
            # Peak acceleration over drop / step time^2: the shape, free of cadence and amplitude.
            step_time = 60.0 / record['cadence']
            record['com_acc_shape'] = max(-record['com_az_min'], record['com_az_max']) \
                * step_time ** 2 / record['com_z_ptp']
    return out


def fields(**values):
    return values


def number(value):
    return f'{value:.4g}'


def band(values):
    values = np.asarray(values, dtype=float)
    mean, spread = float(np.mean(values)), 2.0 * float(np.std(values, ddof=1))
    return mean, mean - spread, mean + spread


def main(argv):
    folder = pathlib.Path(argv[1])
    records = [r for path in sorted(folder.glob('*/*.trc')) for r in strides(path)]
    print('# Generated by scripts/gait_lab_norms.py from the four Schreiber & Moissenet (2019)')
    print('# trials; do not edit by hand. Band: mean +- 2 SD over the strides of each group.')
    print('source: schreiber2019')
    print('groups:')
    for group in ('comfortable', 'fast'):
        chosen = [r for r in records if r['group'] == group]
        print(f'  {group}:')
        print(f'    strides: {len(chosen)}')
        print(f'    trials: [{", ".join(sorted({r["trial"] for r in chosen}))}]')
        print(f'    speed: {number(np.mean([r["speed"] for r in chosen]))}')
        print('    scalars:')
        for key in ('stance_pct', 'double_support_pct', 'swing_time', 'cadence', 'step_length',
                    'toe_off_pitch',
                    'peak_pitch', 'heel_strike_pitch', 'heel_height', 'toe_clearance',
                    'com_z_ptp', 'com_y_ptp', 'com_az_min', 'com_az_max', 'com_acc_shape',
                    'knee_swing_peak', 'knee_loading_peak', 'hip_extension_peak',
                    'ankle_push_off_peak', 'pelvis_vx_ptp'):
            mean, low, high = band([r[key] for r in chosen])
            print(f'      {key}: {{mean: {number(mean)}, low: {number(low)}, '
                  f'high: {number(high)}}}')
        print('    curves:')
        for key in ('pitch_curve', 'heel_curve', 'toe_curve', 'path_curve', 'com_acc_curve',
                    'hip_curve', 'knee_curve', 'ankle_curve', 'list_curve'):
            rows = np.array([r[key] for r in chosen])
            mean = rows.mean(axis=0)
            spread = 2.0 * rows.std(axis=0, ddof=1)
            print(f'      {key}:')
            print(f'        n: {len(rows)}')
            for name, values in (('mean', mean), ('low', mean - spread), ('high', mean + spread)):
                print(f'        {name}: [{", ".join(number(v) for v in values)}]')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
