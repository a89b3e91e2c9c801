#!/usr/bin/env python3
"""
Fit the foot-pitch shape constants and the pelvis solve's weights to the gait-lab joint curves.

Usage: scripts/fit_joint_curves.py [--iterations N] [--seed S]

The constants of model/step.py (HEEL_OFF, PUSH_OFF_RATE, MID_SWING_PITCH, MID_SWING_PITCH_RATE,
FOOT_FLAT, LANDING_TOE_UP, LANDING_TOE_UP_POWER) and of model/legs.py (LEAD_TIME,
LEAD_DOUBLE_SUPPORT, LEAD_WEIGHT, SWING_WEIGHT, LANDING_SPAN, LIST_WEIGHT) search the trade-off
between the joints and the pelvis (docs/model.md, section 6, "Against people"). It measures the
default subject at 0.7, 1.3 and 1.6 m/s the way `gait compare` does and scores each candidate by
- how far each joint's share of the cycle inside the band of the nearest bundled gait-lab group
  (saddle_planner/norms/gait_lab.yaml, Schreiber & Moissenet 2019) falls below 84 %, and 30
  times more below 80.5 % (the tests' 80 %);
- 30 times each degree by which a joint feature leaves the range the tests assert, less half a
  degree (test/unit/analysis/test_human_like.py);
- 30 times each degree of pelvic list beyond 6 deg (people about 4-5);
- 300 times each m/s by which the pelvis's forward speed peak-to-peak comes within 0.02 m/s of
  its gait-lab band's edges or leaves it (a balance trainer at the pelvis is moved by it).
The constants in the tree were chosen with the first two terms alone (weighted 1 and 10). With
all four, no set this search found keeps every tested joint feature, every joint curve and the
pelvis's list and surge at once (docs/model.md, section 6, "What stays outside"), so the tree
keeps them. The pitch constants stay within what the same trials' foot markers show
(MID_SWING_PITCH 0.28-0.49 of the toe-off pitch; its rate about 290-480 deg/s); SWING_LEAD is not
searched: it is set from the same trials' foot travel (model/step.py). The search is random,
then local around the best so far, from the constants as they stand; it prints each
improvement. This script is for maintainers: the package reads only the constants.
"""

import argparse
import json
import os
import random
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))

from saddle_planner.analysis.human_likeness import (  # noqa: E402
    measure_gait, nearest_band_share)
from saddle_planner.model import legs, step, SubjectParameters  # noqa: E402
from saddle_planner.model.legs import JOINT_ANGLES, PELVIS_LIST, sample_joints  # noqa: E402
from saddle_planner.model.stride import steady_steps  # noqa: E402
from saddle_planner.norms import load_norms  # noqa: E402

#: Each constant's module and search range (low, high, and 'log' for a log-uniform one).
SPACE = {
    'HEEL_OFF': (step, 0.0, 0.4), 'PUSH_OFF_RATE': (step, 1.0, 2.5),
    'MID_SWING_PITCH': (step, 0.28, 0.49), 'MID_SWING_PITCH_RATE': (step, 1.5, 2.4),
    'FOOT_FLAT': (step, 0.08, 0.16), 'LANDING_TOE_UP': (step, 0.0, 1.0),
    'LANDING_TOE_UP_POWER': (step, 2.0, 6.0),    # below 2 its acceleration is unbounded at 0
    'LEAD_TIME': (legs, 0.0, 0.06), 'LEAD_DOUBLE_SUPPORT': (legs, 0.0, 1.0),
    'LEAD_WEIGHT': (legs, 0.01, 10.0, 'log'), 'SWING_WEIGHT': (legs, 0.005, 0.5, 'log'),
    'LANDING_SPAN': (legs, 20.0, 40.0), 'LIST_WEIGHT': (legs, 0.2, 3.0, 'log'),
}
SPEEDS = (0.7, 1.3, 1.6)
JOINT_CURVES = ('knee_curve', 'hip_curve', 'ankle_curve')
TARGET_SHARE = 84.0
TESTED_SHARE = 80.5


def feature_misses(measured):
    """Degrees by which each joint feature leaves the range the tests assert (summed)."""
    x, knee = measured.curves['knee_curve']
    _, hip = measured.curves['hip_curve']
    _, ankle = measured.curves['ankle_curve']
    stance = measured.scalars['stance_pct']
    loading = knee[x <= 25.0].max()
    extension = -10.5 if measured.speed >= 1.3 else -5.2
    dorsiflexion, push = ankle[x <= stance].max(), measured.scalars['ankle_push_off_peak']
    return sum(max(0.0, miss) for miss in (
        knee[0] - 5.5, 10.5 - loading, loading - 19.5,
        knee[(x >= 25.0) & (x <= 50.0)].min() - 10.5, 56.0 - knee[x >= stance].max(),
        hip[(x >= 30.0) & (x <= 70.0)].min() - extension, 18.5 - hip.max(), hip.max() - 31.5,
        8.5 - dorsiflexion, dorsiflexion - 14.5, push + 4.5, -21.0 - push))


def _walked(subject, speed, rate=500.0):
    """Sample six steady steps of `subject` at `speed` with joints: the rows."""
    steps = steady_steps(subject, speed, 6)
    start, end = steps[0].start.time, steps[-1].start.time + steps[-1].duration
    times = start + np.arange(0.0, end - start, 1.0 / rate)
    return sample_joints(steps, times)[0]


def list_peak(values):
    """Return the largest pelvic list (deg) over the walked rows."""
    return float(np.degrees(np.abs(values[:, JOINT_ANGLES.start + PELVIS_LIST]).max()))


def score(norms, subject, constants):
    """Set `constants` and return (score, the nine shares): lower is better."""
    for name, value in constants.items():
        setattr(SPACE[name][0], name, value)
    total, shares = 0.0, []
    for speed in SPEEDS:
        measured = measure_gait(subject, speed)
        for key in JOINT_CURVES:
            share = nearest_band_share(norms, measured, key)
            shares.append(round(share))
            total += max(0.0, TARGET_SHARE - share) + 30.0 * max(0.0, TESTED_SHARE - share)
        values = _walked(subject, speed)
        total += 30.0 * feature_misses(measured) + 30.0 * max(0.0, list_peak(values) - 6.0)
        surge = measured.scalars['pelvis_vx_ptp']
        for _, band in norms.quantities['pelvis_vx_ptp'].bands(speed, subject.body_height):
            total += 300.0 * max(0.0, surge - band.high + 0.02, band.low + 0.02 - surge)
    return total, shares


def candidate(rng, centre=None):
    """Draw constants: uniformly in SPACE, or around `centre` (0.15 of each range, clipped)."""
    out = {}
    for name, (_, low, high, *log) in SPACE.items():
        if centre is None:
            u = rng.random()
        else:
            c = centre[name]
            u0 = np.log(c / low) / np.log(high / low) if log else (c - low) / (high - low)
            u = min(1.0, max(0.0, u0 + rng.gauss(0.0, 0.15)))
        out[name] = float(low * (high / low) ** u) if log else low + (high - low) * u
    return out


def main(argv=None):
    """Run the search and print each improvement as JSON."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--iterations', type=int, default=1000)
    parser.add_argument('--seed', type=int, default=1)
    args = parser.parse_args(argv)
    norms, subject, rng = load_norms(), SubjectParameters(), random.Random(args.seed)
    best = {name: getattr(module, name) for name, (module, *_) in SPACE.items()}
    best_score, shares = score(norms, subject, best)
    print(json.dumps({'score': round(best_score, 2), 'shares': shares, 'constants': best}))
    for i in range(args.iterations):
        trial = candidate(rng, None if rng.random() < 0.2 else best)
        trial_score, shares = score(norms, subject, trial)
        if trial_score < best_score:
            best, best_score = trial, trial_score
            print(json.dumps({'iteration': i, 'score': round(best_score, 2), 'shares': shares,
                              'constants': {k: round(v, 4) for k, v in best.items()}}),
                  flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
