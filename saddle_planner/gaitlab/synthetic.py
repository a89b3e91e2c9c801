"""
The planner's own walk as a marker trial: what `gait fit` measures its event detector on.

The markers sit on the model's feet and pelvis as a gait lab puts them: heel and toe
(metatarsus) markers at the foot's ends, raised along the sole's normal, and four pelvis
markers about the CoM. `gait fit` analyses such a trial of the subject it fitted, with the
same events.analyse as a person's, to measure what the detector itself adds to each per-side
difference (fit.py, docs/model.md section 8, per side); the tests make their synthetic trials
with it.
"""

import numpy as np

from .markers import MarkerTrial
from ..model import PlannerOptions
from ..model.planner import walked_steps
from ..model.step import (COM_X, COM_Y, COM_Z, LEFT_PITCH, LEFT_X, LEFT_Y, LEFT_Z, RIGHT_PITCH,
                          RIGHT_X, RIGHT_Y, RIGHT_Z)
from ..model.stride import sample_steps

#: Marker names by set: ISB (Schreiber & Moissenet 2019's) and Vicon Plug-in Gait.
MARKER_NAMES = {
    'isb': {'left_heel': 'L_FCC', 'right_heel': 'R_FCC', 'left_toe': 'L_FM2',
            'right_toe': 'R_FM2', 'pelvis': ('L_IAS', 'R_IAS', 'L_IPS', 'R_IPS')},
    'pig': {'left_heel': 'LHEE', 'right_heel': 'RHEE', 'left_toe': 'LTOE', 'right_toe': 'RTOE',
            'pelvis': ('LASI', 'RASI', 'LPSI', 'RPSI')},
}
#: Heel and toe markers above the sole, along its normal (m): about a marker's radius and
#: its base on a shoe.
HEEL_MARKER_HEIGHT, TOE_MARKER_HEIGHT = 0.025, 0.015
#: The pelvis markers about the CoM (m): anterior and posterior superior iliac spines.
PELVIS_OFFSETS = ((0.1, 0.12, 0.0), (0.1, -0.12, 0.0), (-0.08, 0.05, 0.02), (-0.08, -0.05, 0.02))


def markers_of(subject, values, names='isb'):
    """Return {name: (n, 3) positions (m)} of the markers on planner rows `values`."""
    d = subject.foot_cor_distance
    roles = MARKER_NAMES[names]
    markers = {}
    for side, (x, y, z, pitch) in (('left', (LEFT_X, LEFT_Y, LEFT_Z, LEFT_PITCH)),
                                   ('right', (RIGHT_X, RIGHT_Y, RIGHT_Z, RIGHT_PITCH))):
        p = values[:, pitch]
        normal = np.stack([np.sin(p), np.zeros_like(p), np.cos(p)], axis=1)
        cor = values[:, [x, y, z]]
        along = np.stack([np.cos(p), np.zeros_like(p), -np.sin(p)], axis=1)
        markers[roles[f'{side}_heel']] = cor - d * along + HEEL_MARKER_HEIGHT * normal
        markers[roles[f'{side}_toe']] = cor + d * along + TOE_MARKER_HEIGHT * normal
    com = values[:, [COM_X, COM_Y, COM_Z]]
    for name, offset in zip(roles['pelvis'], PELVIS_OFFSETS):
        markers[name] = com + np.array(offset)
    return markers


def walked_rows(subject, speed, steps=8, rate=100.0, symmetry=0.0):
    """
    Return (time from 0, planner rows) of `steps` steady steps of the planner's own walk.

    The planner walks from standing at `speed` (its per-side gait at `symmetry`); the trial
    begins once it walks steadily (model.planner.walked_steps).
    """
    plan = walked_steps(subject, speed, steps, PlannerOptions(symmetry=symmetry))
    start, end = plan[0].start.time, plan[-1].start.time + plan[-1].duration
    time = np.arange(start, end, 1.0 / rate)
    values, _ = sample_steps(plan, time)
    return time - start, values


def walked_trial(subject, speed, steps=8, rate=1000.0):
    """Return the planner's own walk at `speed` as a MarkerTrial (metres, no noise)."""
    time, values = walked_rows(subject, speed, steps, rate)
    return MarkerTrial(f'(the model at {speed:.2f} m/s)', time, markers_of(subject, values), {},
                       units='m')
