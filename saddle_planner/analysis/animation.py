"""
`gait animate`: the planned walk (or a logged session's setpoints) as a stick-figure animation.

So that a clinician can look rather than read: a sagittal view (from the left) and a frontal view
(from behind: the left leg on the left) of the pelvis (a segment between the two hip joint
centres, so its list shows from behind and its tilt and rotation from the side), thighs,
shanks, feet (heel to metatarsus) and the CoM, beside the
current hip, knee and ankle angles of both legs against the gait-lab bands over the gait cycle,
with a cursor moving along the cycle. Legs are drawn by the model's forward kinematics
(legs.leg_points) from the pelvis centre and the joint angles, so a session shows what its
pelvis_setpoint and joint_setpoints asked for.

GIF through matplotlib's Pillow writer; MP4 through matplotlib's ffmpeg writer with an ffmpeg on
PATH or the optional imageio-ffmpeg package. Work is bounded: at most MAX_FRAMES frames.
"""

from dataclasses import dataclass
import math
import os
import shutil

import numpy as np

from .plots import plt
from ..model.errors import InputError
from ..model.frames import quaternion_pelvis
from ..model.legs import (ANGLE_COUNT, ANKLE_DORSIFLEXION, HIP_FLEXION, JOINT_ANGLES, JOINTS,
                          KNEE_FLEXION, LEG_ANGLES, leg_points, LegGeometry, PELVIS_ANGLES,
                          PELVIS_CENTRE, PELVIS_ROTATION, pelvis_rotation)
from ..model.step import (COM_VX, COM_X, COM_Y, COM_Z, CYCLE, foot_contacts, PHASE_NAMES,
                          SPEED)

#: Most frames one animation renders (75 s at 20 fps: a GIF took 3.6 minutes and 1.1 GB at
#: its peak here, on 2 shared cores), and the fastest frame rate.
MAX_FRAMES, MAX_FPS = 1500, 60
#: Samples per second of a planned walk (frames take the nearest sample; traces use all).
DATA_RATE = 100.0
FORMATS = ('.gif', '.mp4')
#: Figure size (inches) and resolution: 960 x 336 pixels.
FIGURE_SIZE, DPI = (12.0, 4.2), 80
LEFT_COLOUR, RIGHT_COLOUR = '#1f77b4', '#d62728'
#: A logged pelvis pose as read here: its position, then frames.quaternion_pelvis's angles.
POSE_POSITION, POSE_ANGLES = slice(0, 3), slice(3, 6)
JOINT_PANELS = (('hip_curve', HIP_FLEXION, 'hip flexion'), ('knee_curve', KNEE_FLEXION,
                                                            'knee flexion'),
                ('ankle_curve', ANKLE_DORSIFLEXION, 'ankle dorsiflexion'))


class AnimationError(InputError):
    """An animation cannot be made as asked (format, size, writer)."""


@dataclass
class Walk:
    """What an animation shows: samples of the CoM, the joints and the phase over time."""

    times: np.ndarray       # s from the first sample
    values: np.ndarray      # rows in step.CHANNELS order (at least through CYCLE)
    angles: np.ndarray      # (n, 11) joint angles: legs.JOINTS left, right, PELVIS_JOINTS
    phase: np.ndarray       # (n,) phase codes
    subject: object
    title: str
    centre: np.ndarray      # (n, 3) pelvis centres


def frame_count(duration, fps):
    """Return the frames of `duration` s at `fps`, or AnimationError beyond MAX_FRAMES."""
    if not (math.isfinite(fps) and 0.0 < fps <= MAX_FPS):
        raise AnimationError(f'--fps: {fps!r}; allowed: 0 < fps <= {MAX_FPS}')
    frames = max(1, int(round(duration * fps)))
    if frames > MAX_FRAMES:
        raise AnimationError(f'{duration:g} s at {fps:g} fps is {frames} frames; allowed: at most '
                             f'{MAX_FRAMES} (e.g. {MAX_FRAMES / fps:g} s at this rate): a '
                             f'shorter --duration or a lower --fps')
    return frames


def check_output(path):
    """Refuse, before any work, an output that is neither .gif nor .mp4, or MP4 without ffmpeg."""
    extension = os.path.splitext(str(path))[1].lower()
    if extension not in FORMATS:
        raise AnimationError(f'--out {path}: allowed: a file name ending in .gif or .mp4')
    if os.path.isdir(path):
        raise AnimationError(f'--out {path}: a directory; allowed: a .gif or .mp4 file path')
    return ffmpeg_path() if extension == '.mp4' else None


def ffmpeg_path():
    """Return an ffmpeg executable: one on PATH, else imageio-ffmpeg's; AnimationError if none."""
    found = shutil.which('ffmpeg')
    if found:
        return found
    try:
        import imageio_ffmpeg
    except ImportError:
        raise AnimationError('--out .mp4 needs ffmpeg: the Python package imageio-ffmpeg '
                             '(pip install imageio_ffmpeg==0.8.1) or an ffmpeg on PATH; '
                             '.gif needs neither') from None
    return imageio_ffmpeg.get_ffmpeg_exe()


def planned_walk(subject, profile, duration, options, title=None):
    """
    Plan a walk from standing with the (t, speed[, yaw_rate]) profile, as `gait generate` does.

    `title` defaults to the subject's name and the profile's first speeds.
    """
    from ..model.profiles import run_profile
    if title is None:
        speeds = ', '.join(f'{row[1]:g}' for row in profile[:4])
        title = f'planned: {subject.name}, {speeds}{" ..." if len(profile) > 4 else ""} m/s'
    times, values, phase, _, _ = run_profile(subject, profile, DATA_RATE, duration, options)
    return Walk(times, values, values[:, JOINT_ANGLES], phase, subject, title,
                values[:, PELVIS_CENTRE])


def heel_strikes(down):
    """Return the sample indices at which a foot lands (its contact rises)."""
    return np.flatnonzero(~down[:-1] & down[1:]) + 1


def cycle_percent(cycle, strikes, count):
    """
    Percent of each sample's gait cycle from that leg's last heel strike (NaN before the first).

    The planner's cycle runs continuously; measured from the cycle at the leg's own last heel
    strike, it is the gait lab's cycle (0 % at heel strike) for each leg.
    """
    percent = np.full(count, np.nan)
    stride = np.full(count, -1)
    for k, start in enumerate(strikes):
        end = strikes[k + 1] if k + 1 < len(strikes) else count
        percent[start:end] = np.mod(cycle[start:end] - cycle[start], 1.0) * 100.0
        stride[start:end] = k
    return percent, stride


def _nearest_group(curve, speed):
    return min(range(len(curve.groups)), key=lambda k: abs(curve.groups[k].speed - speed))


def _foot_line(points, side, d):
    foot, pitch = points[f'{side}_foot'], points[f'{side}_pitch']
    c, s = np.cos(pitch), np.sin(pitch)
    heel = foot + np.stack([-d * c, np.zeros_like(c), d * s], axis=1)
    toe = foot + np.stack([d * c, np.zeros_like(c), -d * s], axis=1)
    return heel, toe


def _writer(path, fps, ffmpeg):
    from matplotlib import animation

    class PaletteGifWriter(animation.PillowWriter):
        """
        Matplotlib's Pillow GIF writer, holding each frame in 8-bit palette, not RGBA.

        The writer keeps every frame until it saves the GIF: 1.3 MB a frame as RGBA, 0.32 MB
        as the adaptive palette Pillow would convert it to on saving anyway.
        """

        def grab_frame(self, **savefig_kwargs):
            super().grab_frame(**savefig_kwargs)
            self._frames[-1] = self._frames[-1].convert('RGB').convert('P', palette=1)

    if ffmpeg is None:
        return PaletteGifWriter(fps=fps)
    plt.rcParams['animation.ffmpeg_path'] = ffmpeg
    return animation.FFMpegWriter(fps=fps, codec='libx264',
                                  extra_args=['-pix_fmt', 'yuv420p', '-preset', 'veryfast'])


def animate(walk, out, fps=20.0, norms=None, frame_png=None, progress=None):
    """
    Render `walk` to `out` (.gif or .mp4) at `fps`; return the number of frames written.

    One frame per 1/fps s of the walk (real time), each showing the nearest sample. With
    `frame_png`, the frame nearest the middle of the walk is also saved as a PNG.
    """
    from ..norms import load_norms
    ffmpeg = check_output(out)
    duration = float(walk.times[-1] - walk.times[0])
    frames = frame_count(duration, fps)
    norms = norms or load_norms()
    subject = walk.subject
    points = leg_points(subject, walk.centre, walk.angles)
    d = subject.foot_cor_distance
    feet = {side: _foot_line(points, side, d) for side in ('left', 'right')}
    com = walk.values[:, [COM_X, COM_Y, COM_Z]]
    left_down, right_down = foot_contacts(walk.phase)
    count = len(walk.times)
    percent, stride = {}, {}
    for side, down in (('left', left_down), ('right', right_down)):
        percent[side], stride[side] = cycle_percent(walk.values[:, CYCLE], heel_strikes(down),
                                                    count)
    degrees = np.degrees(walk.angles)
    speed = walk.values[:, SPEED]

    figure = plt.figure(figsize=FIGURE_SIZE, dpi=DPI)
    grid = figure.add_gridspec(3, 3, width_ratios=(1.55, 0.75, 1.2), left=0.05, right=0.99,
                               bottom=0.12, top=0.88, wspace=0.22, hspace=0.15)
    side_view = figure.add_subplot(grid[:, 0])
    back_view = figure.add_subplot(grid[:, 1])
    joint_axes = [figure.add_subplot(grid[row, 2]) for row in range(3)]
    h = subject.body_height
    top = 0.7 * h
    artists = {}
    # The sagittal view follows the CoM: x is drawn from the CoM's, and marks on the ground
    # every 0.25 m pass by; fixed limits let the axes be drawn once (blitting, below).
    side_view.set(xlim=(-0.5 * h, 0.5 * h), ylim=(-0.04 * h, top), aspect='equal',
                  xlabel='forward of the CoM (m); ground marks every 0.25 m', ylabel='z (m)',
                  title='sagittal, seen from the left')
    side_view.axhline(0.0, color='0.4', linewidth=1.0)
    marks = np.arange(math.floor(com[:, 0].min()) - 1.0, com[:, 0].max() + 1.5, 0.25)
    artists['ground'], = side_view.plot([], [], '|', color='0.4', markersize=8)
    centre_y = float(np.mean(com[:, 1]))
    back_view.set(xlim=(centre_y + 0.3 * h, centre_y - 0.3 * h), ylim=(-0.04 * h, top),
                  aspect='equal', xlabel='y: left (m)', title='frontal, from behind')
    back_view.axhline(0.0, color='0.4', linewidth=1.0)
    for axis in (side_view, back_view):
        axis.grid(True, alpha=0.25)
    for side, colour in (('left', LEFT_COLOUR), ('right', RIGHT_COLOUR)):
        for view, name in ((side_view, 'side'), (back_view, 'back')):
            near = side == 'left' or name == 'back'
            artists[f'{name}_{side}_leg'], = view.plot([], [], '-o', color=colour, linewidth=3.0,
                                                       markersize=4, alpha=1.0 if near else 0.55,
                                                       zorder=3 if near else 2,
                                                       label=f'{side} leg')
            artists[f'{name}_{side}_foot'], = view.plot([], [], '-', color=colour, linewidth=2.5,
                                                        alpha=1.0 if near else 0.55)
    for view, name in ((side_view, 'side'), (back_view, 'back')):
        artists[f'{name}_pelvis'], = view.plot([], [], '-', color='0.2', linewidth=4.0, zorder=4)
        artists[f'{name}_trunk'], = view.plot([], [], ':', color='0.3', linewidth=1.5)
        artists[f'{name}_com'], = view.plot([], [], 'o', color='black', markersize=9,
                                            markerfacecolor='gold', zorder=5, label='CoM')
    side_view.legend(loc='upper left', fontsize=7, ncol=3)
    bands = []
    for axis, (key, joint, label) in zip(joint_axes, JOINT_PANELS):
        curve = norms.curves[key]
        shown = []
        for group in curve.groups:
            gx, mean, low, high = curve.scaled(group, h)
            fill = axis.fill_between(gx, low, high, color='0.8', linewidth=0.0)
            line, = axis.plot(gx, mean, '--', color='0.45', linewidth=1.0)
            shown.append((fill, line))
        bands.append(shown)
        for side, colour in (('left', LEFT_COLOUR), ('right', RIGHT_COLOUR)):
            artists[f'{key}_{side}_trace'], = axis.plot([], [], '-', color=colour, linewidth=1.8)
            artists[f'{key}_{side}_now'], = axis.plot([], [], 'o', color=colour, markersize=6)
        artists[f'{key}_cursor'] = axis.axvline(0.0, color=LEFT_COLOUR, linewidth=1.0,
                                                alpha=0.6)
        values = np.concatenate([degrees[:, joint], degrees[:, len(JOINTS) + joint]]
                                + [curve.scaled(g, h)[2] for g in curve.groups]
                                + [curve.scaled(g, h)[3] for g in curve.groups])
        values = values[np.isfinite(values)]
        axis.set(xlim=(0.0, 100.0), ylim=(values.min() - 5.0, values.max() + 5.0))
        axis.set_ylabel(f'{label.split()[0]} (deg)', fontsize=8)
        axis.tick_params(labelsize=7)
        axis.grid(True, alpha=0.25)
        if axis is not joint_axes[-1]:
            axis.tick_params(labelbottom=False)
    joint_axes[-1].set_xlabel('% of gait cycle from heel strike (each leg its own)', fontsize=8)
    band_label = joint_axes[0].set_title('', fontsize=8)
    heading = figure.suptitle('', fontsize=10)

    def show(i):
        """Move every artist to sample i."""
        camera = np.array([com[i, 0], 0.0, 0.0])
        artists['ground'].set_data(marks - camera[0], np.zeros_like(marks))
        for side in ('left', 'right'):
            chain = np.stack([points[f'{side}_{p}'][i] for p in ('hip', 'knee', 'ankle')])
            heel, toe = feet[side][0][i], feet[side][1][i]
            foot = np.stack([chain[-1], heel, toe, chain[-1]])
            artists[f'side_{side}_leg'].set_data(chain[:, 0] - camera[0], chain[:, 2])
            artists[f'side_{side}_foot'].set_data(foot[:, 0] - camera[0], foot[:, 2])
            artists[f'back_{side}_leg'].set_data(chain[:, 1], chain[:, 2])
            artists[f'back_{side}_foot'].set_data(foot[:, 1], foot[:, 2])
        hips = np.stack([points['left_hip'][i], points['right_hip'][i]])
        middle = hips.mean(axis=0)
        for name, (a, b), shift in (('side', (0, 2), camera[0]), ('back', (1, 2), 0.0)):
            artists[f'{name}_pelvis'].set_data(hips[:, a] - shift, hips[:, b])
            artists[f'{name}_trunk'].set_data([middle[a] - shift, com[i, a] - shift],
                                              [middle[b], com[i, b]])
            artists[f'{name}_com'].set_data([com[i, a] - shift], [com[i, b]])
        group = _nearest_group(norms.curves['hip_curve'], speed[i])
        for shown in bands:
            for k, (fill, line) in enumerate(shown):
                fill.set_visible(k == group)
                line.set_visible(k == group)
        chosen = norms.curves['hip_curve'].groups[group]
        band_label.set_text(f'joints vs gait-lab mean and band: {chosen.name} walking, '
                            f'{chosen.speed:.2f} m/s')
        for key, joint, _ in JOINT_PANELS:
            for leg, side in enumerate(('left', 'right')):
                column = degrees[:, len(JOINTS) * leg + joint]
                now = percent[side][i]
                trace = artists[f'{key}_{side}_trace']
                mark = artists[f'{key}_{side}_now']
                if stride[side][i] < 0:
                    trace.set_data([], [])
                    mark.set_data([], [])
                    continue
                first = np.searchsorted(stride[side], stride[side][i])   # strides are sorted
                trace.set_data(percent[side][first:i + 1], column[first:i + 1])
                mark.set_data([now], [column[i]])
            cursor = percent['left'][i]
            artists[f'{key}_cursor'].set_xdata([cursor, cursor] if np.isfinite(cursor) else
                                               [np.nan, np.nan])
        heading.set_text(f'{walk.title}   t = {walk.times[i] - walk.times[0]:5.2f} s   '
                         f'{speed[i]:.2f} m/s   {PHASE_NAMES[walk.phase[i]].replace("_", " ")}')

    # Blitting: the axes, ticks and labels are drawn once; each frame restores them and draws
    # only the moving artists (a full redraw costs about 0.25 s a frame here, mostly text).
    moving = [item for shown in bands for pair in shown for item in pair] + \
        list(artists.values()) + [band_label, heading]
    moving.sort(key=lambda artist: artist.get_zorder())     # stable: bands under the traces
    for artist in moving:
        artist.set_animated(True)
    canvas = figure.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(figure.bbox)

    def render(i):
        show(i)
        canvas.restore_region(background)
        for artist in moving:
            if artist.get_visible():
                figure.draw_artist(artist)
        return np.asarray(canvas.buffer_rgba())

    # The writers save a figure: this one holds only the rendered frame, as an image.
    output = plt.figure(figsize=FIGURE_SIZE, dpi=DPI)
    image = output.figimage(render(0), origin='upper')
    frame_times = walk.times[0] + np.arange(frames) / fps
    indices = np.clip(np.searchsorted(walk.times, frame_times - 0.5 / DATA_RATE), 0, count - 1)
    writer = _writer(out, fps, ffmpeg)
    try:
        with writer.saving(output, str(out), DPI):
            for n, i in enumerate(indices):
                image.set_data(render(i))
                writer.grab_frame()
                if progress is not None:
                    progress(n + 1, frames)
        if frame_png is not None:
            image.set_data(render(indices[len(indices) // 2]))
            output.savefig(frame_png, dpi=DPI)
    except OSError as error:
        raise AnimationError(f'--out: cannot write {out}: {error.strerror or error}') from None
    finally:
        plt.close(figure)
        plt.close(output)
    return frames


def session_walk(bag_path, subject=None, duration=None):
    """
    Read a logged session's setpoints as a Walk: com_setpoint, joint_setpoints, cycle, phase.

    The subject is the one the session recorded (its parameters in the bag), unless given;
    with `duration`, the walk is its first `duration` s (clip_walk).
    Legs are drawn from the logged pelvis_setpoint (its centre, and its quaternion as tilt, list
    and rotation) and the legs' logged joint angles. A session logged before the pelvis had
    its own pose (no pelvis_setpoint, 8 joints) is drawn as that model was: the pelvis level,
    hip_drop below the CoM, turned by legs.pelvis_rotation of the CoM's differenced speed.
    """
    import json
    from .. import session
    from ..bag.reader import Bag, BagReadError, refuse_damaged
    from ..bag.tools import decode, typed_topics
    bag = Bag(bag_path)
    refuse_damaged(bag, 'animate --bag')
    wanted = (session.COM_SETPOINT, session.JOINT_SETPOINTS, session.GAIT_CYCLE,
              session.GAIT_PHASE)
    topics = typed_topics(bag, wanted + (session.PELVIS_SETPOINT,))
    present = {spec for spec, _ in topics.values()}
    missing = [spec.last_name for spec in wanted if spec not in present]
    if missing:
        raise BagReadError(f'{bag_path}: no {", ".join(missing)} topic'
                           f'{"s" if len(missing) > 1 else ""}: not a saddle_planner session '
                           f'with joints (joints.enabled)')
    if subject is None:
        record = bag.metadata.get('saddle_planner') or {}
        try:
            from ..settings import settings_from
            subject = settings_from(json.loads(record['parameters'])).subject
        except (KeyError, ValueError, TypeError):
            from ..model import SubjectParameters
            subject = SubjectParameters()
    series = {spec: ([], []) for spec in wanted + (session.PELVIS_SETPOINT,)}
    for topic, _, data, log_time, _ in bag.messages(set(topics)):
        spec, kind = topics[topic]
        message = decode(data, kind, topic, log_time)
        times, values = series[spec]
        if spec is session.COM_SETPOINT:
            p = message.pose.position
            values.append((p.x, p.y, p.z))
        elif spec is session.PELVIS_SETPOINT:
            p, q = message.pose.position, message.pose.orientation
            values.append((p.x, p.y, p.z) + quaternion_pelvis(q.x, q.y, q.z, q.w))
        elif spec is session.JOINT_SETPOINTS:
            if len(message.position) < LEG_ANGLES.stop:
                raise BagReadError(f'{topic} at log time {log_time} ns: '
                                   f'{len(message.position)} joint positions; expected '
                                   f'{LEG_ANGLES.stop}')
            values.append(tuple(message.position[LEG_ANGLES]))
        else:
            values.append(message.data)
        times.append(log_time)
    for spec in (session.COM_SETPOINT, session.JOINT_SETPOINTS, session.GAIT_CYCLE):
        if not series[spec][0]:
            raise BagReadError(f'{bag_path}: no {spec.last_name} messages to animate')
    start = series[session.COM_SETPOINT][0][0]
    t = (np.array(series[session.COM_SETPOINT][0]) - start) * 1e-9
    com = np.array(series[session.COM_SETPOINT][1])
    keep = np.concatenate([[True], np.diff(t) > 0.0])      # one sample per stamp
    t, com = t[keep], com[keep]
    values = np.zeros((t.size, CYCLE + 1))
    values[:, COM_X:COM_Z + 1] = com
    if t.size > 1:
        values[:, COM_VX] = np.gradient(values[:, COM_X], t)
    joint_t = (np.array(series[session.JOINT_SETPOINTS][0]) - start) * 1e-9
    joints = np.array(series[session.JOINT_SETPOINTS][1])
    angles = np.zeros((t.size, ANGLE_COUNT))
    angles[:, LEG_ANGLES] = np.column_stack([np.interp(t, joint_t, joints[:, k])
                                             for k in range(LEG_ANGLES.stop)])
    cycle_t = (np.array(series[session.GAIT_CYCLE][0]) - start) * 1e-9
    cycle = np.unwrap(np.array(series[session.GAIT_CYCLE][1]), period=1.0)
    values[:, CYCLE] = np.mod(np.interp(t, cycle_t, cycle), 1.0)
    pelvis_t, pelvis = series[session.PELVIS_SETPOINT]
    if pelvis_t:
        pelvis_t, pelvis = (np.array(pelvis_t) - start) * 1e-9, np.array(pelvis)
        # Unwrapped, so that interpolation makes no jump at +-pi.
        pelvis[:, POSE_ANGLES] = np.unwrap(pelvis[:, POSE_ANGLES], axis=0)
        pose = np.column_stack([np.interp(t, pelvis_t, pelvis[:, k])
                                for k in range(POSE_ANGLES.stop)])
        centre, angles[:, PELVIS_ANGLES] = pose[:, POSE_POSITION], pose[:, POSE_ANGLES]
    else:                                   # logged before the pelvis had its own pose
        centre = com - [0.0, 0.0, LegGeometry.of(subject).hip_drop]
        angles[:, PELVIS_ROTATION] = pelvis_rotation(values)
    phase = np.zeros(t.size, dtype=np.int8)
    phase_t, codes = series[session.GAIT_PHASE]
    if phase_t:
        where = np.searchsorted((np.array(phase_t) - start) * 1e-9, t, side='right') - 1
        phase = np.where(where >= 0, np.array(codes, dtype=np.int8)[np.maximum(where, 0)], 0)
    # The speed shown (and the band chosen): the CoM's forward speed over one second.
    window = max(1, int(round(1.0 / max(np.median(np.diff(t)) if t.size > 1 else 1.0, 1e-6))))
    kernel = np.ones(window) / window
    values[:, SPEED] = np.convolve(values[:, COM_VX], kernel, mode='same')
    name = os.path.basename(os.path.normpath(str(bag_path)))
    walk = Walk(t, values, angles, phase.astype(np.int8), subject,
                f'{name}: subject {subject.name}', centre)
    return walk if duration is None else clip_walk(walk, duration)


def clip_walk(walk, duration):
    """Return the first `duration` s of a walk."""
    keep = walk.times - walk.times[0] <= duration + 1e-9
    return Walk(walk.times[keep], walk.values[keep], walk.angles[keep], walk.phase[keep],
                walk.subject, walk.title, walk.centre[keep])
