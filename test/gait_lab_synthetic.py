"""Synthetic gait-lab trials written from the planner's own trajectories (TRC and C3D)."""

from conftest import TALL_SUBJECT
import numpy as np
from saddle_planner.gaitlab.synthetic import markers_of, walked_rows
from saddle_planner.model.stride import sample_steps, steady_steps
from saddle_planner.parameter_file import load_subject_file

#: The subject and the speeds (m/s) of synthetic_trials.
TALL = load_subject_file(TALL_SUBJECT)
SYNTHETIC_SPEEDS = (0.9, 1.3, 1.7)


def planned_markers(subject, speed, steps=8, rate=100.0, noise=0.001, seed=0, names='isb'):
    """Markers (m, x forward, y left, z up) of a steady walk: heel, toe, four pelvis markers."""
    plan = steady_steps(subject, speed, steps)
    end = plan[-1].start.time + plan[-1].duration
    time = np.arange(0.0, end, 1.0 / rate)
    values, _ = sample_steps(plan, time)
    return time, noisy(markers_of(subject, values, names), noise, seed)


def walked_markers(subject, speed, steps=8, rate=100.0, noise=0.001, seed=0, symmetry=0.0):
    """Markers of the planner's own steady walk at `speed` (its per-side gait, at `symmetry`)."""
    time, values = walked_rows(subject, speed, steps, rate, symmetry)
    return time, noisy(markers_of(subject, values), noise, seed)


def noisy(markers, noise, seed):
    """Return the markers with Gaussian noise of SD `noise` (m)."""
    rng = np.random.default_rng(seed)
    return {k: v + rng.normal(0.0, noise, v.shape) for k, v in markers.items()}


def write_trc(path, time, markers, direction=1.0, units='mm'):
    """Write markers as an OpenSim TRC with the fixtures' axes: X walkway, Y up, Z lateral."""
    scale = {'mm': 1000.0, 'm': 1.0}.get(units, 1000.0)
    names = list(markers)
    lines = [f'PathFileType\t4\t(X/Y/Z)\t{path.name}',
             'DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\t'
             'OrigDataStartFrame\tOrigNumFrames',
             f'100.0\t100.0\t{len(time)}\t{len(names)}\t{units}\t100.0\t1\t{len(time)}',
             'Frame#\tTime\t' + '\t\t\t'.join(names) + '\t\t',
             '\t\t' + '\t'.join(f'X{i + 1}\tY{i + 1}\tZ{i + 1}' for i in range(len(names))),
             '']
    for frame, t in enumerate(time):
        fields = [str(frame + 1), f'{t:.5f}']
        for name in names:
            x, y, z = markers[name][frame]
            values = (direction * x * scale, z * scale, -direction * y * scale)
            fields += ['' if not np.isfinite(v) else f'{v:.5f}' for v in values]
        lines.append('\t'.join(fields))
    path.write_text('\n'.join(lines) + '\n')


def write_c3d(path, time, markers, rate=100.0, units='mm', scale=1000.0, damage=None):
    """
    Write markers (m) as a C3D (Z up), missing points flagged with a negative residual.

    `units` is what POINT:UNITS says and `scale` what the metres are multiplied by; `damage`
    (frame, marker, axis, value) replaces one cell as it is written. Returns `path`.
    """
    import warnings

    import c3d
    names = list(markers)
    writer = c3d.Writer(point_rate=rate, analog_rate=0.0, point_units=units.ljust(4))
    writer.set_point_labels(names)
    frames = []
    for frame in range(len(time)):
        points = np.zeros((len(names), 5), dtype=np.float32)
        for i, name in enumerate(names):
            xyz = markers[name][frame]
            if np.all(np.isfinite(xyz)):
                points[i, :3] = xyz * scale
            else:
                points[i, 3] = -1.0
        if damage and frame == damage[0]:
            points[names.index(damage[1]), damage[2]] = damage[3]
        frames.append((points, np.zeros((0, 0), dtype=np.float32)))
    writer.add_frames(frames)
    with open(path, 'wb') as stream, warnings.catch_warnings():
        warnings.simplefilter('ignore')
        writer.write(stream)
    return path


def synthetic_trials(folder):
    """Write TRC trials (walking +x and -x) and C3D trials of TALL at SYNTHETIC_SPEEDS."""
    paths = {}
    for i, speed in enumerate(SYNTHETIC_SPEEDS):
        time, markers = planned_markers(TALL, speed, seed=i)
        trc = folder / f'walk_{speed}.trc'
        write_trc(trc, time, markers, direction=1.0 if i % 2 == 0 else -1.0)
        c3d = folder / f'walk_{speed}.c3d'
        time, markers = planned_markers(TALL, speed, seed=10 + i, names='pig')
        write_c3d(c3d, time, markers)
        paths[speed] = (trc, c3d)
    return paths
