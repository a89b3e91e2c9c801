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
    t = np.array(series['com'][0]) - start
    com = np.array([[p.x, p.y, p.z] for p in series['com'][1]])
    figure, axes = plt.subplots(7, 1, figsize=(12, 17), sharex=True)
    # Planned speed as the CoM's advance over one second, centred: no edge effects, the curve
    # simply starts half a second in and ends half a second early.
    half = 0.5
    inside = (t >= t[0] + half) & (t <= t[-1] - half)
    if inside.any():
        centre = t[inside]
        advance = np.interp(centre + half, t, com[:, 0]) - np.interp(centre - half, t, com[:, 0])
        axes[0].plot(centre, advance / (2.0 * half), label='planned CoM speed (1 s average)')
    for name, label in (('applied', 'applied command'), ('target', 'target_speed received')):
        times, values = series[name]
        if times:
            axes[0].step(np.array(times) - start, values, where='post', label=label)
    name = os.path.basename(os.path.normpath(bag_path))
    subject = (bag.metadata.get('saddle_planner') or {}).get('subject', 'unknown subject')
    axes[0].set(ylabel='speed (m/s)',
                title=f'{name}: subject {subject}, {t[-1]:.1f} s of setpoints')
    axes[0].legend(fontsize=8)
    for axis, column, label in ((axes[1], 0, 'CoM x (m)'), (axes[2], 1, 'CoM y (m)'),
                                (axes[3], 2, 'CoM z (m)')):
        axis.plot(t, com[:, column])
        axis.set(ylabel=label)
    for name in ('left', 'right'):
        times, values = series[name]
        foot_t = np.array(times) - start
        x = np.array([p.x for p in values]) - np.interp(foot_t, t, com[:, 0])
        axes[4].plot(foot_t, x, label=f'{name} foot')
        axes[5].plot(foot_t, [p.z for p in values], label=f'{name} foot')
    axes[4].set(ylabel='foot x - CoM x (m)')
    axes[5].set(ylabel='foot z (m)')
    for axis in (axes[4], axes[5]):
        axis.legend(fontsize=8)
    times, values = series['phase']
    if times:
        axes[6].step(np.array(times) - start, values, where='post')
    axes[6].set(yticks=[0, 1, 2, 3], yticklabels=['standing', 'double', 'left', 'right'],
                xlabel='time since the first setpoint (s)', ylabel='phase')
    for axis in axes:
        axis.grid(True, alpha=0.3)
    return [_save(figure, out_dir, 'session.png')]
