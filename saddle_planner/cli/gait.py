"""
`gait`: the offline command line (also `python -m saddle_planner`).

Sub-commands: `table` (gait parameters per speed), `generate` (sample the step planner to CSV),
`plot` (figures like the paper's, or of a logged session), `compare` (the planned gait beside
normative human data), `fit` (a subject file from gait-lab trials or a height), `bag info` and
`bag recover` (inspect and salvage a bag), `replan` (re-run the planner on a session's
commands), `animate` (a stick-figure GIF/MP4), `urdf` (the leg model).

Each command checks its arguments, calls the library (analysis/, gaitlab/, model/, bag/) and
prints. Exit status 2: input that cannot be used (an InputError: an argument, a file or a field
of it; or a file the system refuses), one line on stderr. Exit status 1: a fault of this
package (any other exception): its traceback, then one line asking for a report.
"""

import contextlib
import json
import math
import os
import sys
import traceback

from .text import comparison_lines, fit_lines, replan_lines, table_lines
from ..argparsing import DefaultsShown, OneLineParser
from ..model import GaitOptions, InputError, PlannerOptions, SubjectParameters
from ..model.gait import A_Y_LAWS, COM_HEIGHT_LAWS, READINGS
from ..model.legs import DEFAULT_JOINT_NAMES
from ..model.profiles import read_profile
from ..model.subject import PAPER_SUBJECT, SUBJECT_KEY_BY_NAME

DEFAULT_SPEEDS = '0.6,1.0,1.4,1.8,2.2'
#: Most speeds one command plans, and the fastest (m/s): far above any walk, still readable.
MAX_SPEEDS, MAX_SPEED = 100, 10.0


class UsageError(InputError):
    """A command-line argument cannot be honoured."""


def parse_speeds(text):
    """Parse `0.6,1.0,...` into floats, naming the bad item."""
    speeds = []
    for item in text.split(','):
        try:
            value = float(item)
        except ValueError:
            raise UsageError(f'--speeds: {item!r} is not a number; expected e.g. '
                             f'{DEFAULT_SPEEDS}') from None
        if not (math.isfinite(value) and 0.0 < value <= MAX_SPEED):
            raise UsageError(f'--speeds: {item[:30]!r}; allowed: speeds above 0 and up to '
                             f'{MAX_SPEED:g} m/s')
        speeds.append(value)
        if len(speeds) > MAX_SPEEDS:
            raise UsageError(f'--speeds: more than {MAX_SPEEDS} speeds; allowed: at most '
                             f'{MAX_SPEEDS} (each is a whole gait to plan)')
    return speeds


def gait_options(args):
    """Return the model options the common arguments choose."""
    return GaitOptions(readings=args.readings, a_y_law=args.a_y_law,
                       com_height_law=args.com_height_law)


def load_subject(path, readings='human'):
    """
    Load the subject from a parameter file, else the default of the readings chosen.

    The file is resolved as the node resolves it (parameter_file), and stderr names the file
    and the sections the subject came from, so that what is judged is what will walk.
    """
    if path is None:
        return PAPER_SUBJECT if readings == 'paper' else SubjectParameters()
    from ..parameter_file import load_subject as resolve_subject
    subject, where = resolve_subject(path)
    print(f'gait: subject {subject.name!r} (h = {subject.body_height:g} m) from {where}, '
          f'resolved as the node does', file=sys.stderr)
    return subject


def _positive_duration(duration):
    if not (math.isfinite(duration) and duration > 0.0):
        raise UsageError(f'--duration: {duration!r}; allowed: a duration > 0 s')


def _walk_profile(args, needs):
    """Return (profile, duration) of --speed/--duration or --profile; `needs`: neither given."""
    if args.profile is not None:
        if args.speed is not None or args.duration is not None:
            raise UsageError('--profile is instead of --speed/--duration; give one or the other')
        profile = read_profile(args.profile)
        return profile, profile[-1][0]
    if args.speed is None or args.duration is None:
        raise UsageError(needs)
    _positive_duration(args.duration)
    if not (math.isfinite(args.speed) and args.speed >= 0.0):
        raise UsageError(f'--speed: {args.speed!r}; allowed: a speed >= 0 m/s')
    return [(0.0, args.speed)], args.duration


@contextlib.contextmanager
def output(path):
    """Open `path` (an --out) to write text; the system refusing it is a UsageError."""
    try:
        with open(path, 'w', encoding='utf-8') as stream:
            yield stream
    except OSError as error:
        raise UsageError(f'--out: cannot write {path}: {error.strerror}') from None


def print_lines(lines):
    """Print each line."""
    for line in lines:
        print(line)


def _progress_bar(stream):
    if not stream.isatty():
        return None

    def show(done, total):
        width = 40
        filled = int(width * done / max(total, 1))
        stream.write(f'\r[{"#" * filled}{"." * (width - filled)}] {100 * done // total:3d}%')
        if done >= total:
            stream.write('\n')
        stream.flush()
    return show


def command_table(args):
    from ..analysis.gait_table import gait_table
    subject = load_subject(args.subject, args.readings)
    table = gait_table(subject, parse_speeds(args.speeds), gait_options(args),
                       with_range=not args.json)
    if args.json:
        print(json.dumps(table.rows, indent=2))
        return 0
    print_lines(table_lines(table, subject, args.readings, args.a_y_law))
    return 0


def command_generate(args):
    from ..analysis.samples_csv import generate_csv, MAX_SAMPLES
    subject = load_subject(args.subject, args.readings)
    if args.rate <= 0.0 or not math.isfinite(args.rate) or args.rate > 10000.0:
        raise UsageError(f'--rate: {args.rate!r}; allowed: 0 < rate <= 10000 Hz')
    profile, duration = _walk_profile(
        args, 'generate needs --speed V --duration S, or --profile FILE')
    samples = duration * args.rate
    if samples > MAX_SAMPLES:
        raise UsageError(f'{"the profile" if args.profile else "--duration"} ({duration:g} s) '
                         f'at --rate {args.rate:g} Hz is {samples:.3g} samples; allowed: at '
                         f'most {MAX_SAMPLES:,} (e.g. {MAX_SAMPLES / args.rate:g} s at this '
                         f'rate); generate shorter runs')
    with output(args.out) as stream:
        run = generate_csv(stream, subject, profile, args.rate, duration,
                           PlannerOptions(gait=gait_options(args)), _progress_bar(sys.stderr))
    for t, reason in run.refused:
        print(f'gait generate: at t = {t} s: {reason}', file=sys.stderr)
    print(f'wrote {run.samples} samples ({run.steps} steps) to {args.out}')
    return 0


def command_plot(args):
    if args.bag and args.profile:
        raise UsageError('--bag and --profile are two sources; give one')
    if args.profile:
        from ..analysis.plots import plot_walk
        profile = read_profile(args.profile)
        print(plot_walk(load_subject(args.subject, args.readings), profile, profile[-1][0],
                        PlannerOptions(gait=gait_options(args)), args.out))
        return 0
    if args.bag:
        from ..analysis.session_plot import plot_session
        for path in plot_session(args.bag, args.out):
            print(path)
        return 0
    from ..analysis.plots import plot_model
    subject = load_subject(args.subject, args.readings)
    for path in plot_model(subject, parse_speeds(args.speeds), gait_options(args), args.out):
        print(path)
    return 0


COMPARE_SPEEDS = '0.7,1.0,1.3,1.6'


def command_compare(args):
    from ..analysis.human_likeness import comparison
    subject = load_subject(args.subject, args.readings)
    options = gait_options(args)
    speeds = parse_speeds(args.speeds)
    report = comparison(subject, speeds, options)
    if args.plot:
        from ..analysis.plots import plot_comparison
        from ..norms import load_norms
        for path in plot_comparison(subject, speeds, options, load_norms(), args.plot):
            print(path, file=sys.stderr if args.json else sys.stdout)
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print_lines(comparison_lines(report))
    return 0


def _check_fit_arguments(args):
    """Refuse, before reading any trial, an argument or an output the fit could not honour."""
    from ..settings import check_value, SPEC_BY_NAME
    height = SUBJECT_KEY_BY_NAME['body_height']
    if height.problem(args.height):
        raise UsageError(f'--height: {args.height!r}; allowed: {height.meaning}, '
                         f'{height.low} to {height.high} {height.unit}')
    if args.belt_speed is not None and not (math.isfinite(args.belt_speed)
                                            and 0.1 <= args.belt_speed <= 3.0):
        raise UsageError(f'--belt-speed: {args.belt_speed!r}; allowed: 0.1 to 3.0 m/s')
    if args.name is not None:
        problem = check_value(SPEC_BY_NAME['subject.name'], args.name)
        if problem is None and (not args.name.strip() or
                                any(not c.isprintable() for c in args.name)):
            problem = (f'{args.name!r}; allowed: printable characters (no tabs or newlines), '
                       f'not blank')
        if problem:
            raise UsageError(f'--name: {problem}')
    out = os.path.realpath(args.out)
    for trial in args.trials:
        if os.path.realpath(trial) == out:
            raise UsageError(f'--out {args.out}: it is the trial {trial}; allowed: a file that '
                             f'is not one of the trials (it would be overwritten)')
    if os.path.isdir(args.out):
        raise UsageError(f'--out {args.out}: a directory; allowed: a subject YAML file path')
    if args.plot:
        try:
            os.makedirs(args.plot, exist_ok=True)
        except OSError as error:
            raise UsageError(f'--plot {args.plot}: cannot create the folder: '
                             f'{error.strerror}') from None
        if not os.access(args.plot, os.W_OK | os.X_OK):
            raise UsageError(f'--plot {args.plot}: the folder is not writable')


def command_fit(args):
    from ..gaitlab.person import fit_person
    _check_fit_arguments(args)
    fit = fit_person(args.trials, args.height, args.name, gait_options(args), args.markers,
                     args.belt_speed)
    with output(args.out) as stream:
        stream.write(fit.subject_file())
    report = dict(out=args.out, **fit.as_dict())
    if args.plot:
        from ..analysis.plots import plot_fit
        report['plots'] = plot_fit(fit.subject, fit.trials, fit.regressions, args.plot)
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print_lines(fit_lines(fit, args.out))
    return 0


def command_bag_info(args):
    from ..bag.reader import Bag
    from ..bag.tools import format_info
    bag = Bag(args.path)
    info = bag.info()
    if not info['message_count']:
        print(format_info(info) if not args.json else json.dumps(info, indent=2))
        raise UsageError(f'{args.path}: the bag holds no messages')
    print(json.dumps(info, indent=2) if args.json else format_info(info))
    if info['damage']:
        print(f'gait bag info: {args.path} is damaged ({len(info["damage"])} problems above); '
              f'`gait bag recover` copies every intact part', file=sys.stderr)
        return 1
    return 0


def command_bag_recover(args):
    from ..bag.tools import lost_text, recover
    written, readable, damage, lost, start = recover(args.path, args.out)
    print(f'recovered {written} of {readable} readable messages into {args.out}')
    for line in damage:
        print(f'skipped: {line}')
    for after, before in lost:
        print(f'lost: {lost_text(after, before, start)}')
    return 0


def command_replan(args):
    from ..analysis.replan import replan
    print_lines(replan_lines(replan(args.bag)))
    return 0


def command_animate(args):
    from ..analysis.animation import (animate, check_output, frame_count, planned_walk,
                                      session_walk)
    check_output(args.out)
    if args.bag is not None:
        if args.speed is not None or args.profile is not None:
            raise UsageError('--bag is instead of --speed or --profile; give one source')
        if args.duration is not None:
            _positive_duration(args.duration)
        walk = session_walk(args.bag, load_subject(args.subject) if args.subject else None,
                            args.duration)
    else:
        profile, duration = _walk_profile(
            args, 'animate needs --speed V --duration S, --profile FILE or --bag BAG')
        frame_count(duration, args.fps)         # refuse before planning
        walk = planned_walk(load_subject(args.subject, args.readings), profile, duration,
                            PlannerOptions(gait=gait_options(args)))
    frames = animate(walk, args.out, args.fps, frame_png=args.frame_png,
                     progress=_progress_bar(sys.stderr))
    print(f'wrote {frames} frames ({walk.times[-1] - walk.times[0]:.2f} s at {args.fps:g} fps) '
          f'to {args.out}' + (f'; a frame to {args.frame_png}' if args.frame_png else ''))
    return 0


def command_urdf(args):
    from ..analysis.urdf import parse_names, write_urdf
    names = parse_names(args.names)
    subject = load_subject(args.subject, args.readings)
    write_urdf(subject, args.out, names)
    print(f'wrote {args.out}: the legs of {subject.name} (h = {subject.body_height:g} m), '
          f'joints {", ".join(names)}')
    return 0


def build_parser():
    parser = OneLineParser(
        prog='gait', description='Offline tools of saddle_planner: the saddle-space gait model.')
    commands = parser.add_subparsers(dest='command', required=True, metavar='COMMAND')

    def common(sub):
        sub.add_argument('--subject', metavar='FILE',
                         help='subject parameter YAML (default: the embedded typical adult; '
                              "with --readings paper, the paper's subject)")
        sub.add_argument('--readings', choices=READINGS, default=GaitOptions.readings,
                         help='human (default: follow people where the paper is silent) or '
                              "paper (the paper's model alone, to reproduce its results)")
        sub.add_argument('--a-y-law', choices=A_Y_LAWS, default=GaitOptions.a_y_law,
                         help=f'mediolateral amplitude law (default: {GaitOptions.a_y_law})')
        sub.add_argument('--com-height-law', choices=COM_HEIGHT_LAWS,
                         default=GaitOptions.com_height_law,
                         help='vertical CoM shape, eq. 8 (default: smooth; paper with '
                              '--readings paper)')

    table = commands.add_parser('table', help='gait parameters per speed')
    table.add_argument('--speeds', default=DEFAULT_SPEEDS, help='comma-separated m/s')
    table.add_argument('--json', action='store_true', help='print a JSON list')
    common(table)
    table.set_defaults(run=command_table)

    generate = commands.add_parser(
        'generate', help='sample the step planner into a CSV',
        usage='gait generate (--speed M/S --duration S | --profile FILE) --out FILE.csv '
              '[--rate HZ] [--subject FILE] [--a-y-law LAW]',
        description='Run the step planner offline, as the node would, from standing, and write '
                    'its setpoints to a CSV: t, CoM position and velocity, both feet (x, y, z, '
                    'pitch), phase and step speed, the pelvis and joints, and the headings of '
                    'the path at the CoM and feet, in SI units (m, m/s, rad). Give either a '
                    'constant speed and a duration, or a speed profile.',
        epilog='examples: gait generate --speed 1.2 --duration 10 --out walk.csv; '
               'gait generate --profile ramp.csv --rate 500 --out ramp.csv',
        formatter_class=DefaultsShown)
    constant = generate.add_argument_group('a constant speed (instead of --profile)')
    constant.add_argument('--speed', type=float, metavar='M/S',
                          help='commanded speed (m/s; 0 = stand)')
    constant.add_argument('--duration', type=float, metavar='S',
                          help='seconds to sample at --speed')
    varying = generate.add_argument_group('a speed profile (instead of --speed/--duration)')
    varying.add_argument('--profile', metavar='FILE',
                         help='CSV of `t,speed` or `t,speed,yaw_rate` rows (s, m/s, rad/s; 0 '
                              '= stand; + turns left); runs to its last t')
    generate.add_argument('--rate', type=float, default=100.0, metavar='HZ',
                          help='samples per second, 0-10000')
    generate.add_argument('--out', required=True, metavar='FILE.csv', help='the CSV to write')
    common(generate)
    generate.set_defaults(run=command_generate)

    plot = commands.add_parser('plot', help="PNG figures like the paper's, or of a session")
    plot.add_argument('--speeds', default=DEFAULT_SPEEDS, help='comma-separated m/s')
    plot.add_argument('--bag', metavar='BAG', help='plot a logged session instead')
    plot.add_argument('--profile', metavar='FILE',
                      help='plot the walk of a `t,speed[,yaw_rate]` profile from above instead '
                           '(the CoM path and the footprints, turning or straight)')
    plot.add_argument('--out', required=True, metavar='DIR')
    common(plot)
    plot.set_defaults(run=command_plot)

    versus = commands.add_parser(
        'compare', help='the planned gait beside normative human gait data',
        description='Set the planned steady gait of a subject against the bundled normative '
                    'human data (saddle_planner/norms, each value with its source): one row per '
                    'quantity, speed and source with the human mean, band, the planner and '
                    'whether it is inside. Exit 0 whatever the verdicts.',
        formatter_class=DefaultsShown)
    versus.add_argument('--speeds', default=COMPARE_SPEEDS, help='comma-separated m/s')
    versus.add_argument('--json', action='store_true', help='print JSON (rows, curves, sources)')
    versus.add_argument('--plot', metavar='DIR', help='also draw the curves against the norms')
    common(versus)
    versus.set_defaults(run=command_compare)

    fit = commands.add_parser(
        'fit', help="a subject file from a person's gait-lab trials (or height)",
        usage='gait fit [TRIAL ...] --height M --out FILE [--name NAME] [--markers ROLE=NAME,...] '
              '[--belt-speed M/S] [--json] [--plot DIR]',
        description='Fit the subject regressions (step length, width, heel-strike pitch, '
                    "stance fraction against speed) to a person's trials: OpenSim .trc or "
                    '.c3d marker files (events by Zeni et al. 2008 with a velocity refinement), '
                    'or a .csv of per-trial parameters (speed, step_length, step_width, '
                    'heel_strike_angle in degrees, optional stance_pct, trial). With no trials '
                    'the default subject is scaled to --height. Writes a subject file in the '
                    'layout of config/subjects/*.yaml (docs/fitting.md).',
        formatter_class=DefaultsShown)
    fit.add_argument('trials', nargs='*', metavar='TRIAL', help='.trc, .c3d or .csv files')
    fit.add_argument('--height', type=float, required=True, metavar='M',
                     help="the person's body height (m)")
    fit.add_argument('--out', required=True, metavar='FILE', help='subject YAML to write')
    fit.add_argument('--name', help='subject name in the file')
    fit.add_argument('--markers', metavar='ROLE=NAME,...',
                     help='marker names: left_heel, right_heel, left_toe, right_toe, '
                          'pelvis=A+B+C (default: ISB and Plug-in Gait names)')
    fit.add_argument('--belt-speed', type=float, metavar='M/S',
                     help='treadmill belt speed (m/s) for marker trials on a treadmill')
    fit.add_argument('--json', action='store_true', help='print the fit as JSON')
    fit.add_argument('--plot', metavar='DIR', help='draw each regression with its trials')
    common(fit)
    fit.set_defaults(run=command_fit)

    bag = commands.add_parser('bag', help='bag tools: info, recover')
    bag_commands = bag.add_subparsers(dest='bag_command', required=True, metavar='COMMAND')
    info = bag_commands.add_parser('info', help='like ros2 bag info; also torn bags')
    info.add_argument('path', metavar='PATH', help='bag directory or .mcap file')
    info.add_argument('--json', action='store_true')
    info.set_defaults(run=command_bag_info)
    fix = bag_commands.add_parser('recover', help='write a valid, indexed bag from a torn one')
    fix.add_argument('path', metavar='PATH')
    fix.add_argument('out', metavar='OUT', help='new bag directory (must not exist)')
    fix.set_defaults(run=command_bag_recover)

    again = commands.add_parser('replan', help="re-run the planner on a session's commands")
    again.add_argument('bag', metavar='BAG')
    again.set_defaults(run=command_replan)

    show = commands.add_parser(
        'animate', help='the walk as a stick figure (GIF or MP4) beside the gait-lab bands',
        usage='gait animate (--speed M/S --duration S | --profile FILE | --bag BAG) '
              '--out FILE.gif|FILE.mp4 [--fps N] [--subject FILE] [--frame-png FILE.png]',
        description='Draw the legs (pelvis, thighs, shanks, feet heel to metatarsus) and the '
                    'CoM in a sagittal and a frontal view, following a planned walk from '
                    'standing or a logged session (its com_setpoint, joint_setpoints, '
                    'gait_cycle and gait_phase), beside the hip, knee and ankle angles of both '
                    'legs against the gait-lab bands over the gait cycle. One frame per 1/fps s '
                    'of the walk, at most 1500 frames. MP4 needs an ffmpeg (imageio-ffmpeg).',
        epilog='examples: gait animate --speed 1.2 --duration 10 --out walk.gif; '
               'gait animate --bag saddle_planner_2025_01_01-10_00_00 --out session.mp4',
        formatter_class=DefaultsShown)
    walked = show.add_argument_group('a planned walk (instead of --bag)')
    walked.add_argument('--speed', type=float, metavar='M/S',
                        help='commanded speed (m/s; 0 = stand)')
    walked.add_argument('--duration', type=float, metavar='S',
                        help='seconds to show (with --bag: the first S seconds)')
    walked.add_argument('--profile', metavar='FILE',
                        help='CSV of `t,speed` rows (s, m/s); runs to its last t')
    show.add_argument('--bag', metavar='BAG', help='animate a logged session instead')
    show.add_argument('--out', required=True, metavar='FILE.gif|FILE.mp4',
                      help='the animation to write')
    show.add_argument('--fps', type=float, default=20.0, metavar='N',
                      help='frames per second of the walk (real time), up to 60')
    show.add_argument('--frame-png', metavar='FILE.png',
                      help='also save the middle frame as a PNG')
    common(show)
    show.set_defaults(run=command_animate)

    robot = commands.add_parser(
        'urdf', help="a URDF of the subject's legs, joints named as joint_setpoints",
        description="Write a URDF of the subject's leg model (docs/model.md section 6): base "
                    'link pelvis (at the pelvis centre, heading-aligned), revolute '
                    'pelvis_rotation, pelvis_tilt and pelvis_list joints (R_z R_y R_x), revolute '
                    'hip abduction, hip flexion, knee flexion and ankle dorsiflexion per leg '
                    'with the signs and the range-of-motion limits of the subject, and passive '
                    'mimic joints that hang the legs in the heading frame and keep the foot '
                    'level in roll as the model does, so that joint_setpoints pose it as the '
                    'planner does.',
        formatter_class=DefaultsShown)
    robot.add_argument('--names', metavar='NAME,...',
                       help='the 11 joint names, as joints.names (default: '
                            + ','.join(DEFAULT_JOINT_NAMES[:2]) + ',...)')
    robot.add_argument('--out', required=True, metavar='FILE.urdf', help='the URDF to write')
    common(robot)
    robot.set_defaults(run=command_urdf)
    return parser


def is_input_error(error):
    """Tell the input's fault from this package's: an InputError, or a file the system refuses."""
    return isinstance(error, (InputError, OSError))


def main(argv=None):
    """Entry point of the `gait` console script: exit 0, 2 (input) or 1 (a fault of ours)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except BrokenPipeError:         # e.g. `gait table | head` (an OSError: caught first)
        sys.stderr.close()
        return 0
    except MemoryError:
        print(f'gait {args.command}: error: out of memory', file=sys.stderr)
        return 2
    except Exception as error:
        if is_input_error(error):
            print(f'gait {args.command}: error: {error}', file=sys.stderr)
            return 2
        traceback.print_exc()
        print(f'gait {args.command}: internal error (a fault of saddle_planner, not of the '
              f'input): {type(error).__name__}: {error}; please report it with the traceback '
              f'above', file=sys.stderr)
        return 1


if __name__ == '__main__':
    sys.exit(main())
