"""PNG figures of the model, like the paper's figures 2-4 (matplotlib, no display needed)."""

import os

import matplotlib
matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..model import gait_feasibility, gait_parameters  # noqa: E402
from ..model.offline import sample_steps, steady_steps  # noqa: E402
from ..model.step import (  # noqa: E402
    COM_X, COM_Y, COM_Z, DOUBLE_SUPPORT, LEFT_PITCH, LEFT_SUPPORT, LEFT_X, LEFT_Z, STANDING)


def gait_cycle(subject, speed, options, samples=600):
    """One gait cycle from the left heel strike: cycle %, values, phase (steady `speed`)."""
    steps = steady_steps(subject, speed, 4, options)
    start = steps[1].start.time + steps[1].heel_strike_time   # the left foot lands in step 2
    period = steps[0].duration * 2.0
    times = start + np.linspace(0.0, period, samples)
    values, phase = sample_steps(steps, times)
    return np.linspace(0.0, 100.0, samples), values, phase


def _label(subject, speed, options):
    feasible = gait_feasibility(subject, speed, options) is None
    return f'{speed:.1f} m/s' + ('' if feasible else ' (infeasible)'), ('-' if feasible else '--')


def plot_model(subject, speeds, options, out_dir):
    """Write the figures for `speeds` into `out_dir`; return their paths."""
    os.makedirs(out_dir, exist_ok=True)
    colours = plt.cm.viridis(np.linspace(0.0, 0.9, len(speeds)))
    cycles = {}
    for speed in speeds:
        gait_parameters(subject, speed, options)    # raises a clear InfeasibleGait if none
        cycles[speed] = gait_cycle(subject, speed, options)
    written = []

    figure, (top, side, front) = plt.subplots(1, 3, figsize=(15, 4.5))
    for colour, speed in zip(colours, speeds):
        _, values, _ = cycles[speed]
        label, style = _label(subject, speed, options)
        x = values[:, COM_X] - values[0, COM_X]
        top.plot(x, values[:, COM_Y], style, color=colour, label=label)
        side.plot(x, values[:, COM_Z], style, color=colour, label=label)
        front.plot(values[:, COM_Y], values[:, COM_Z], style, color=colour, label=label)
    top.set(title='CoM, transverse plane', xlabel='x (m)', ylabel='y (m)')
    side.set(title='CoM, sagittal plane', xlabel='x (m)', ylabel='z (m)')
    front.set(title='CoM, frontal plane (the butterfly)', xlabel='y (m)', ylabel='z (m)')
    front.legend(fontsize=8)
    written.append(_save(figure, out_dir, 'com_planes.png'))

    figure, (ap, pitch) = plt.subplots(1, 2, figsize=(12, 4.5))
    for colour, speed in zip(colours, speeds):
        cycle, values, _ = cycles[speed]
        label, style = _label(subject, speed, options)
        ap.plot(cycle, values[:, LEFT_X] - values[0, LEFT_X], style, color=colour, label=label)
        pitch.plot(cycle, np.degrees(values[:, LEFT_PITCH]), style, color=colour, label=label)
    ap.set(title='Left foot CoR, anteroposterior', xlabel='gait cycle from heel strike (%)',
           ylabel='x from heel strike (m)')
    pitch.set(title='Left foot pitch (+ = toe down)', xlabel='gait cycle from heel strike (%)',
              ylabel='pitch (deg)')
    ap.legend(fontsize=8)
    written.append(_save(figure, out_dir, 'foot_trajectories.png'))

    figure, (height, bars) = plt.subplots(1, 2, figsize=(12, 4.5))
    for colour, speed in zip(colours, speeds):
        cycle, values, _ = cycles[speed]
        label, style = _label(subject, speed, options)
        height.plot(cycle, values[:, LEFT_Z], style, color=colour, label=label)
    height.set(title='Left foot CoR height', xlabel='gait cycle from heel strike (%)',
               ylabel='z (m)')
    height.legend(fontsize=8)
    for row, speed in enumerate(speeds):
        cycle, _, phase = cycles[speed]
        left_down = np.isin(phase, (DOUBLE_SUPPORT, LEFT_SUPPORT, STANDING))
        _bars(bars, row, cycle, left_down, 'tab:blue')
        _bars(bars, row + 0.3, cycle, phase == DOUBLE_SUPPORT, 'tab:orange')
    bars.set_yticks(np.arange(len(speeds)) + 0.15)
    bars.set_yticklabels([f'{v:.1f} m/s' for v in speeds])
    bars.set(title='Phases: left stance (blue), double support (orange)',
             xlabel='gait cycle from heel strike (%)')
    written.append(_save(figure, out_dir, 'gait_phases.png'))
    return written


def _bars(axes, row, cycle, mask, colour):
    edges = np.flatnonzero(np.diff(np.concatenate(([0], mask.astype(int), [0]))))
    step = cycle[1] - cycle[0]
    spans = [(cycle[a], (b - a) * step) for a, b in zip(edges[::2], edges[1::2])]
    axes.broken_barh(spans, (row, 0.25), color=colour)


def _save(figure, out_dir, name):
    path = os.path.join(out_dir, name)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path


def plot_session(bag_path, out_dir):
    """Write figures of a logged session: speeds, CoM, feet and phase over time."""
    from geometry_msgs.msg import PoseStamped
    from std_msgs.msg import Float64, UInt8

    from ..bag.reader import Bag, BagReadError, refuse_damaged
    from ..bag.tools import decode, typed_topics

    bag = Bag(bag_path)
    refuse_damaged(bag, 'plot --bag')
    series = {name: ([], []) for name in ('com', 'left', 'right', 'applied', 'phase', 'target')}
    wanted = typed_topics(bag, {
        'com_setpoint': ('com', PoseStamped), 'left_foot_setpoint': ('left', PoseStamped),
        'right_foot_setpoint': ('right', PoseStamped), 'applied_command': ('applied', Float64),
        'gait_phase': ('phase', UInt8), 'target_speed': ('target', Float64)})
    for topic, _, data, log_time, _ in bag.messages(set(wanted)):
        name, kind = wanted[topic]
        message = decode(data, kind, topic, log_time)
        times, values = series[name]
        times.append(log_time * 1e-9)
        values.append(message.pose.position if kind is PoseStamped else message.data)
    if not series['com'][0]:
        raise BagReadError(f'{bag_path}: no com_setpoint messages to plot')
    start = series['com'][0][0]
    os.makedirs(out_dir, exist_ok=True)
    figure, axes = plt.subplots(4, 1, figsize=(12, 12), sharex=True)
    t = np.array(series['com'][0]) - start
    com = np.array([[p.x, p.y, p.z] for p in series['com'][1]])
    window = max(1, len(t) // max(int(t[-1]) * 2, 1))
    planned = np.gradient(com[:, 0], t) if len(t) > 2 else np.zeros(len(t))
    smooth = np.convolve(planned, np.ones(window) / window, mode='same')
    axes[0].plot(t, smooth, label='planned CoM speed (smoothed)')
    for name, label in (('applied', 'applied command'), ('target', 'target_speed received')):
        times, values = series[name]
        if times:
            axes[0].step(np.array(times) - start, values, where='post', label=label)
    axes[0].set(ylabel='speed (m/s)', title=f'Session {os.path.basename(bag_path.rstrip("/"))}')
    axes[0].legend(fontsize=8)
    for column, label in ((1, 'y'), (2, 'z')):
        axes[1].plot(t, com[:, column], label=f'CoM {label}')
    axes[1].set(ylabel='m')
    axes[1].legend(fontsize=8)
    for name in ('left', 'right'):
        times, values = series[name]
        feet = np.array([[p.x - c, p.z] for p, c in zip(values, com[:len(values), 0])])
        axes[2].plot(np.array(times) - start, feet[:, 0], label=f'{name} foot x - CoM x')
        axes[2].plot(np.array(times) - start, feet[:, 1], '--', label=f'{name} foot z')
    axes[2].set(ylabel='m')
    axes[2].legend(fontsize=8)
    times, values = series['phase']
    if times:
        axes[3].step(np.array(times) - start, values, where='post')
    axes[3].set(yticks=[0, 1, 2, 3], yticklabels=['standing', 'double', 'left', 'right'],
                xlabel='time (s)', ylabel='phase')
    return [_save(figure, out_dir, 'session.png')]
