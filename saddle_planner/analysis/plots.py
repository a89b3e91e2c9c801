"""PNG figures of the model (like the paper's figures 2-4), fits and comparisons (no display)."""

import os

import matplotlib
matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .human_likeness import measure_gait  # noqa: E402
from ..model import gait_feasibility, gait_parameters  # noqa: E402
from ..model.legs import (  # noqa: E402
    JOINT_ANGLES, PELVIS_CENTRE, PELVIS_LIST, PELVIS_ROTATION, PELVIS_TILT, sample_joints)
from ..model.planner import PlannerOptions, walked_steps  # noqa: E402
from ..model.profiles import run_profile  # noqa: E402
from ..model.step import (  # noqa: E402
    COM_X, COM_Y, COM_Z, DOUBLE_SUPPORT, foot_contacts, LEFT, LEFT_PITCH, LEFT_SUPPORT, LEFT_X,
    LEFT_Y, LEFT_YAW, LEFT_Z, RIGHT_PITCH, RIGHT_X, RIGHT_Y, RIGHT_YAW, RIGHT_Z, STANDING)
from ..model.stride import sample_steps, steady_steps  # noqa: E402
from ..model.subject import SIDE_KEYS  # noqa: E402


def gait_cycle(subject, speed, options, samples=600):
    """One gait cycle from the left heel strike: cycle %, values, phase (steady `speed`)."""
    steps = steady_steps(subject, speed, 4, options)
    start = steps[1].start.time + steps[1].heel_strike_time   # the left foot lands in step 2
    period = steps[0].duration * 2.0
    times = start + np.linspace(0.0, period, samples)
    values, phase = sample_joints(steps, times)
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
    written.append(save_figure(figure, out_dir, 'com_planes.png'))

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
    written.append(save_figure(figure, out_dir, 'foot_trajectories.png'))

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
    written.append(save_figure(figure, out_dir, 'gait_phases.png'))

    figure, axes = plt.subplots(1, 4, figsize=(17, 4.2))
    titles = ('hip flexion', 'hip abduction', 'knee flexion', 'ankle dorsiflexion')
    for colour, speed in zip(colours, speeds):
        cycle, values, _ = cycles[speed]
        label, style = _label(subject, speed, options)
        angles = np.degrees(values[:, JOINT_ANGLES])
        for joint, axis in enumerate(axes):
            axis.plot(cycle, angles[:, joint], style, color=colour, label=label)
    for axis, title in zip(axes, titles):
        axis.set(title=f'Left {title} (+ as docs/model.md)',
                 xlabel='gait cycle from heel strike (%)', ylabel='deg')
    axes[0].legend(fontsize=8)
    written.append(save_figure(figure, out_dir, 'joint_angles.png'))
    written.append(plot_pelvis(subject, speeds, options, cycles, colours, out_dir))
    if any(getattr(subject, name) for name in SIDE_KEYS):
        written.append(plot_sides(subject, speeds[len(speeds) // 2], options, out_dir))
    return written


#: Each side's columns (x, y, z, pitch), name and colour in the per-side figure.
SIDES = ((LEFT, (LEFT_X, LEFT_Y, LEFT_Z, LEFT_PITCH), 'left', 'tab:blue'),
         (-LEFT, (RIGHT_X, RIGHT_Y, RIGHT_Z, RIGHT_PITCH), 'right', 'tab:red'))


def plot_sides(subject, speed, options, out_dir):
    """
    Write per_side.png: a per-side subject's own walk at `speed`, each side beside the other.

    Footprints and the CoM from above with each step's length; each foot's height and pitch
    over its own gait cycle (from its heel strike), with its stance share.
    """
    steps = walked_steps(subject, speed, 8, PlannerOptions(gait=options))
    start, end = steps[0].start.time, steps[-1].start.time + steps[-1].duration
    times = np.arange(start, end, 0.001)
    values, phase = sample_steps(steps, times)
    figure, (top, height, pitch) = plt.subplots(1, 3, figsize=(17, 4.5))
    top.plot(values[:, COM_X], values[:, COM_Y], color='goldenrod', label='CoM')
    d = subject.foot_cor_distance
    for step in steps:
        side = -step.start.support_side
        x, y = step.landing_x, step.landing_y
        colour = SIDES[0][3] if side == LEFT else SIDES[1][3]
        top.add_patch(plt.Rectangle((x - d, y - 0.03), 2.0 * d, 0.06, color=colour, alpha=0.5))
        top.annotate(f'{100.0 * step.travel:.1f} cm', (x, y + side * 0.045), ha='center',
                     va='center', fontsize=7, color=colour)
    for (side, (x, _, z, p), name, colour), down in zip(SIDES, foot_contacts(phase)):
        strikes = np.flatnonzero(~down[:-1] & down[1:]) + 1
        offs = np.flatnonzero(down[:-1] & ~down[1:]) + 1
        a, b = strikes[0], strikes[1]
        off = offs[(offs > a) & (offs < b)][0]
        cycle = np.linspace(0.0, 100.0, b - a + 1)
        stance = 100.0 * (times[off] - times[a]) / (times[b] - times[a])
        label = f'{name}: stance {stance:.1f} %'
        toe = values[a:b + 1, z] - d * np.sin(values[a:b + 1, p])
        height.plot(cycle, 100.0 * toe, color=colour, label=label)
        height.axvline(stance, color=colour, linestyle=':')
        pitch.plot(cycle, np.degrees(values[a:b + 1, p]), color=colour, label=name)
        top.plot([], [], 's', color=colour, alpha=0.5, label=f'{name} foot')
    top.set(title=f'Footprints and CoM from above, {speed:.1f} m/s', xlabel='x (m)',
            ylabel='y (m)')
    top.set_ylim(-0.25, 0.25)
    top.legend(fontsize=8)
    height.set(title='Toe (metatarsus) height; dotted: toe-off',
               xlabel='own gait cycle from heel strike (%)', ylabel='cm')
    height.legend(fontsize=8)
    pitch.set(title='Foot pitch (+ = toe down)', xlabel='own gait cycle from heel strike (%)',
              ylabel='deg')
    pitch.legend(fontsize=8)
    figure.suptitle(f'{subject.name}: per side ' + ', '.join(
        f'{name} {getattr(subject, name):g}' for name in SIDE_KEYS), fontsize=9)
    return save_figure(figure, out_dir, 'per_side.png')


#: The pelvis figure's panels: angle index (legs.JOINT_ANGLES order) and title.
PELVIS_PANELS = ((PELVIS_TILT, 'Pelvis tilt (+ = anterior, about y)'),
                 (PELVIS_LIST, 'Pelvis list (+ = left side up, about x)'),
                 (PELVIS_ROTATION, 'Pelvis rotation (+ = right hip forward, about z)'))


def plot_pelvis(subject, speeds, options, cycles, colours, out_dir):
    """Draw the pelvis over the gait cycle per speed: its three angles, its height to the CoM."""
    figure, axes = plt.subplots(1, 4, figsize=(17, 4.2))
    for colour, speed in zip(colours, speeds):
        cycle, values, _ = cycles[speed]
        label, style = _label(subject, speed, options)
        angles = np.degrees(values[:, JOINT_ANGLES])
        for (index, _), axis in zip(PELVIS_PANELS, axes):
            axis.plot(cycle, angles[:, index], style, color=colour, label=label)
        axes[3].plot(cycle, values[:, PELVIS_CENTRE][:, 2] - values[:, COM_Z], style,
                     color=colour, label=label)
    for (_, title), axis in zip(PELVIS_PANELS, axes):
        axis.set(title=title, xlabel='gait cycle from left heel strike (%)', ylabel='deg')
    axes[3].set(title='Pelvis centre height minus CoM height',
                xlabel='gait cycle from left heel strike (%)', ylabel='m')
    axes[0].legend(fontsize=8)
    return save_figure(figure, out_dir, 'pelvis.png')


def _bars(axes, row, cycle, mask, colour):
    edges = np.flatnonzero(np.diff(np.concatenate(([0], mask.astype(int), [0]))))
    step = cycle[1] - cycle[0]
    spans = [(cycle[a], (b - a) * step) for a, b in zip(edges[::2], edges[1::2])]
    axes.broken_barh(spans, (row, 0.25), color=colour)


def save_figure(figure, out_dir, name):
    """Write `figure` as `out_dir/name` and close it; return the path."""
    path = os.path.join(out_dir, name)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path


def plot_comparison(subject, speeds, options, norms, out_dir):
    """
    Draw the planned curves over the gait-lab mean and band (`gait compare --plot`).

    One figure per curve of the norms (foot pitch over the cycle, heel and toe height through
    swing, foot path, vertical CoM acceleration), each planned speed a line, each gait-lab group
    its mean (dashed) and band (shaded). Returns the paths written.
    """
    os.makedirs(out_dir, exist_ok=True)
    feasible = [v for v in speeds if gait_feasibility(subject, v, options) is None]
    measured = [measure_gait(subject, v, options) for v in feasible]
    colours = plt.cm.viridis(np.linspace(0.0, 0.9, max(len(measured), 1)))
    shades = ('tab:grey', 'tab:orange')
    names = {'pitch_curve': 'compare_foot_pitch.png', 'heel_curve': 'compare_heel_height.png',
             'toe_curve': 'compare_toe_clearance.png', 'path_curve': 'compare_foot_path.png',
             'com_acc_curve': 'compare_com_vertical_acceleration.png',
             'hip_curve': 'compare_hip.png', 'knee_curve': 'compare_knee.png',
             'ankle_curve': 'compare_ankle.png', 'list_curve': 'compare_pelvic_list.png'}
    written = []
    for key, curve in norms.curves.items():
        figure, axes = plt.subplots(figsize=(7.5, 4.5))
        for shade, group in zip(shades, curve.groups):
            x, mean, low, high = curve.scaled(group, subject.body_height)
            axes.fill_between(x, low, high, color=shade, alpha=0.25,
                              label=f'humans, {group.name} {group.speed:.2f} m/s (band)')
            axes.plot(x, mean, '--', color=shade)
        for colour, gait in zip(colours, measured):
            x, values = gait.curves[key]
            axes.plot(x, values, color=colour, label=f'planner {gait.speed:.2f} m/s')
        axes.set(title=f'{curve.label} ({subject.name})', xlabel=curve.x_label,
                 ylabel=curve.unit)
        axes.legend(fontsize=7)
        written.append(save_figure(figure, out_dir, names.get(key, f'compare_{key}.png')))
    return written


def plot_fit(subject, measured, regressions, out_dir):
    """Draw each fitted regression with its trials (`gait fit --plot`); return the paths."""
    os.makedirs(out_dir, exist_ok=True)
    shown = {'step_length': ('step length', 'm', 1.0), 'step_width': ('step width', 'm', 1.0),
             'heel_strike_angle': ('heel-strike pitch (toe up)', 'deg', 180.0 / np.pi),
             'stance_fraction': ('stance', '% of cycle', 100.0)}
    figure, axes = plt.subplots(1, len(regressions), figsize=(4.2 * len(regressions), 4.0),
                                squeeze=False)
    speeds = np.linspace(0.6, 2.2, 50)
    for axis, (name, fit) in zip(axes[0], regressions.items()):
        label, unit, factor = shown[name]
        points = [(m.speed, getattr(m, name)) for m in measured if getattr(m, name) is not None]
        axis.plot([p[0] for p in points], [p[1] * factor for p in points], 'o', label='trials')
        axis.plot(speeds, (fit.slope * speeds + fit.intercept) * factor, '-',
                  label='fit' + ('' if fit.slope_fitted else ' (slope kept)'))
        axis.set(title=label, xlabel='speed (m/s)', ylabel=unit)
        axis.legend(fontsize=7)
    figure.suptitle(f'{subject.name}: regressions')
    return [save_figure(figure, out_dir, 'fit_regressions.png')]


def plot_walk(subject, profile, duration, options, out_dir, rate=100.0):
    """
    Draw a profile's planned walk from above (`gait plot --profile`); return the PNG's path.

    The CoM path, and each footprint where the foot stands flat: a foot-long bar along its
    heading (left blue, right orange), so that a turn shows the feet placed and turned along
    it, the inside foot's steps shorter.
    """
    os.makedirs(out_dir, exist_ok=True)
    _, values, _, _, _ = run_profile(subject, profile, rate, duration, options)
    figure, axes = plt.subplots(figsize=(7.5, 7.5))
    axes.plot(values[:, COM_X], values[:, COM_Y], color='0.3', linewidth=1.0, label='CoM')
    half = subject.foot_cor_distance
    for (x, z, yaw), colour, label in (((LEFT_X, LEFT_Z, LEFT_YAW), 'tab:blue', 'left foot'),
                                       ((RIGHT_X, RIGHT_Z, RIGHT_YAW), 'tab:orange',
                                        'right foot')):
        flat = values[:, z] == 0.0
        landings = np.flatnonzero(flat & ~np.concatenate(([False], flat[:-1])))
        for i, row in enumerate(values[landings]):
            dx, dy = half * np.cos(row[yaw]), half * np.sin(row[yaw])
            axes.plot([row[x] - dx, row[x] + dx], [row[x + 1] - dy, row[x + 1] + dy],
                      color=colour, linewidth=3.0, solid_capstyle='butt',
                      label=label if i == 0 else None)
    axes.set_aspect('equal', adjustable='datalim')
    rows = ', '.join(f'{row[0]:g} s: {row[1]:g} m/s' + (f' {row[2]:+g} rad/s' if len(row) > 2
                                                        else '') for row in profile[:3])
    axes.set(title=f'planned walk from above: {subject.name}\n{rows}'
             f'{" ..." if len(profile) > 3 else ""}', xlabel='x (m)', ylabel='y (m)')
    axes.legend(fontsize=8)
    return save_figure(figure, out_dir, 'walk_transverse.png')
