"""
`gait`: the offline command line (also `python -m saddle_planner`).

Sub-commands: `table` (gait parameters per speed), `generate` (sample the step planner to CSV),
`plot` (figures like the paper's), `animate` (a stick-figure GIF/MP4), `urdf` (the leg model).
Errors are one clear line on stderr and exit status 2.
"""

import json
import math
import sys

from .. import session
from ..argparsing import DefaultsShown, OneLineParser
from ..model import (feasible_speed_range, gait_feasibility, gait_parameters, GaitOptions,
                     InfeasibleGait, PlannerOptions, SubjectError, SubjectParameters)
from ..model.gait import A_Y_LAWS, COM_HEIGHT_LAWS, READINGS
from ..model.legs import DEFAULT_JOINT_NAMES, JOINT_ANGLES, PELVIS_CENTRE
from ..model.profiles import ProfileError, read_profile, run_profile
from ..model.step import CHANNELS, PHASE_NAMES, SPEED
from ..model.subject import PAPER_SUBJECT, SUBJECT_KEY_BY_NAME

DEFAULT_SPEEDS = '0.6,1.0,1.4,1.8,2.2'
#: The pelvis centre (m) and the joint angles (rad) follow, named as the node's default joint
#: names (legs.py): both legs', then the pelvis's tilt, list and rotation.
PELVIS_COLUMNS = ('pelvis_x', 'pelvis_y', 'pelvis_z')
CSV_COLUMNS = (('t',) + CHANNELS[:SPEED] + ('phase', 'speed') + PELVIS_COLUMNS
               + DEFAULT_JOINT_NAMES)
#: Most samples `gait generate` writes in one run (about 140 MB of arrays, 230 MB of CSV).
MAX_SAMPLES = 1_000_000


#: Most speeds one command plans, and the fastest (m/s): far above any walk, still readable.
MAX_SPEEDS, MAX_SPEED = 100, 10.0


class UsageError(Exception):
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


def table_rows(subject, speeds, options):
    """One dict per speed with the keys of `gait table --json`."""
    rows = []
    for speed in speeds:
        row = {'speed': speed}
        try:
            gait = gait_parameters(subject, speed, options)
        except InfeasibleGait as error:
            row.update(dict.fromkeys(('t_step', 'cadence', 'step_length', 'step_width', 'a_y',
                                      'a_z', 't_hs0', 'z_max', 'double_support_pct',
                                      'stance_pct')))
            row.update(feasible=False, reason=str(error))
            rows.append(row)
            continue
        reason = gait_feasibility(subject, speed, options)
        row.update(t_step=gait.step_time, cadence=gait.cadence, step_length=gait.step_length,
                   step_width=gait.step_width, a_y=gait.a_y, a_z=gait.a_z, t_hs0=gait.t_hs0,
                   z_max=gait.z_max, double_support_pct=100.0 * gait.double_support_fraction,
                   stance_pct=100.0 * gait.stance_fraction, feasible=reason is None,
                   reason=reason or '')
        rows.append(row)
    return rows


def command_table(args):
    subject = load_subject(args.subject, args.readings)
    options = gait_options(args)
    rows = table_rows(subject, parse_speeds(args.speeds), options)
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    feasible = feasible_speed_range(subject, options)
    print(f'subject {subject.name} (h = {subject.body_height} m), {args.readings} readings, '
          f'A_y law {args.a_y_law}; feasible {feasible.low:.2f}-{feasible.high:.2f} m/s')
    header = ('v m/s', 't_Step s', 'cadence', 'd_SL m', 'd_SW m', 'A_y m', 'A_z m',
              't_HS0 s', 'z_MAX m', 'DS %', 'stance %', 'feasible')
    print(' '.join(f'{h:>9}' for h in header))
    keys = ('speed', 't_step', 'cadence', 'step_length', 'step_width', 'a_y', 'a_z', 't_hs0',
            'z_max', 'double_support_pct', 'stance_pct')
    digits = (2, 4, 1, 4, 4, 4, 4, 4, 4, 1, 1)
    for row in rows:
        cells = [f'{row[k]:9.{n}f}' if row[k] is not None else f'{"-":>9}'
                 for k, n in zip(keys, digits)]
        cells.append(f'{"yes" if row["feasible"] else "no":>9}')
        print(' '.join(cells))
    for row in rows:
        if not row['feasible']:
            print(f'  {row["speed"]} m/s: {row["reason"]}')
    return 0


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


def command_generate(args):
    subject = load_subject(args.subject, args.readings)
    if args.rate <= 0.0 or not math.isfinite(args.rate) or args.rate > 10000.0:
        raise UsageError(f'--rate: {args.rate!r}; allowed: 0 < rate <= 10000 Hz')
    if args.profile is not None:
        if args.speed is not None or args.duration is not None:
            raise UsageError('--profile is instead of --speed/--duration; give one or the other')
        profile = read_profile(args.profile)
        duration = profile[-1][0]
    else:
        if args.speed is None or args.duration is None:
            raise UsageError('generate needs --speed V --duration S, or --profile FILE')
        if not (math.isfinite(args.duration) and args.duration > 0.0):
            raise UsageError(f'--duration: {args.duration!r}; allowed: a duration > 0 s')
        if not (math.isfinite(args.speed) and args.speed >= 0.0):
            raise UsageError(f'--speed: {args.speed!r}; allowed: a speed >= 0 m/s')
        profile, duration = [(0.0, args.speed)], args.duration
    samples = duration * args.rate
    if samples > MAX_SAMPLES:
        raise UsageError(f'{"the profile" if args.profile else "--duration"} ({duration:g} s) '
                         f'at --rate {args.rate:g} Hz is {samples:.3g} samples; allowed: at '
                         f'most {MAX_SAMPLES:,} (e.g. {MAX_SAMPLES / args.rate:g} s at this '
                         f'rate); generate shorter runs')
    options = PlannerOptions(gait=gait_options(args))
    times, values, phase, results, planner = run_profile(
        subject, profile, args.rate, duration, options, _progress_bar(sys.stderr))
    for t, result in results:
        if result.status != 'accepted':
            print(f'gait generate: at t = {t} s: {result.reason}', file=sys.stderr)
    write_csv(args.out, times, values, phase)
    print(f'wrote {len(times)} samples ({planner.step_count} steps) to {args.out}')
    return 0


def write_csv(path, times, values, phase):
    """Write the planner samples with CSV_COLUMNS (SI units)."""
    names = PHASE_NAMES
    try:
        with open(path, 'w', encoding='utf-8') as stream:
            stream.write(','.join(CSV_COLUMNS) + '\n')
            for t, row, code in zip(times.tolist(), values.tolist(), phase.tolist()):
                stream.write(f'{t:.6f},' + ','.join(f'{v:.6f}' for v in row[:SPEED])
                             + f',{names[code]},{row[SPEED]:.6f},'
                             + ','.join(f'{v:.6f}' for v in row[PELVIS_CENTRE]) + ','
                             + ','.join(f'{v:.6f}' for v in row[JOINT_ANGLES]) + '\n')
    except OSError as error:
        raise UsageError(f'--out: cannot write {path}: {error.strerror}') from None


def command_plot(args):
    if args.bag:
        from ..analysis.session_plot import plot_session
        for path in plot_session(args.bag, args.out):
            print(path)
        return 0
    from ..analysis.plots import plot_model
    subject = load_subject(args.subject, args.readings)
    written = plot_model(subject, parse_speeds(args.speeds), gait_options(args),
                         args.out)
    for path in written:
        print(path)
    return 0


COMPARE_SPEEDS = '0.7,1.0,1.3,1.6'
#: Printed units: (factor from SI, unit, digits) per norms unit.
DISPLAY = {'m': (100.0, 'cm', 1), 's': (1.0, 's', 3), 'm/s^2': (1.0, 'm/s^2', 2)}


def command_compare(args):
    from ..analysis.human_likeness import compare, curve_agreement, measure_gait
    from ..norms import load_norms
    subject = load_subject(args.subject, args.readings)
    options = gait_options(args)
    speeds = parse_speeds(args.speeds)
    norms = load_norms()
    rows = compare(subject, speeds, options, norms)
    curves = []
    for speed in speeds:
        if gait_feasibility(subject, speed, options) is None:
            curves.extend(curve_agreement(measure_gait(subject, speed, options), norms,
                                          subject.body_height))
    if args.plot:
        from ..analysis.plots import plot_comparison
        for path in plot_comparison(subject, speeds, options, norms, args.plot):
            print(path, file=sys.stderr if args.json else sys.stdout)
    if args.json:
        print(json.dumps({'subject': subject.name, 'body_height': subject.body_height,
                          'rows': rows, 'curves': curves,
                          'sources': norms.sources}, indent=2))
        return 0
    print(f'subject {subject.name} (h = {subject.body_height} m) against the bundled norms; '
          "band = human spread (saddle_planner/norms); set by: model = the planner's readings, "
          f'subject = its regressions, cadence = both')
    header = f'{"quantity":<44} {"v m/s":>5} {"human":>8} {"band":>17} {"planner":>8} ' \
             f'{"in band":>7}  {"set by":<8} source'
    print(header)
    for row in rows:
        factor, unit, digits = DISPLAY.get(row['unit'], (1.0, row['unit'], 1))
        name = f'{row["label"]} ({unit})'

        def shown(value):
            return '-' if value is None else f'{value * factor:.{digits}f}'
        band = '-' if row['low'] is None else f'{shown(row["low"])} .. {shown(row["high"])}'
        verdict = {True: 'yes', False: 'no', None: '-'}[row['in_band']]
        if row['planner'] is None:
            verdict = 'no gait'
        print(f'{name[:44]:<44} {row["speed"]:5.2f} {shown(row["mean"]):>8} {band:>17} '
              f'{shown(row["planner"]):>8} {verdict:>7}  {row["set_by"]:<8} '
              f'{row["source"] or "no reference at this speed"}')
    print('curves (share of the gait-lab band the planned curve stays inside):')
    for entry in curves:
        print(f'  {entry["curve"]:<14} at {entry["speed"]:.2f} m/s vs {entry["group"]} '
              f'({entry["group_speed"]:.2f} m/s): {entry["inside_pct"]:5.1f} % inside, '
              f'largest miss {entry["worst_miss"]:.3g} {entry["unit"]}')
    return 0


def _check_fit_outputs(args):
    """Refuse, before reading any trial, a name or an output the fit could not honour."""
    import os
    from ..settings import check_value, SPEC_BY_NAME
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
    from ..gaitlab.events import analyse, parse_marker_option
    from ..gaitlab.fit import fit_subject, scale_to_height, subject_yaml
    from ..gaitlab.markers import read_markers
    from ..gaitlab.parameters_csv import read_parameters
    height = SUBJECT_KEY_BY_NAME['body_height']
    if height.problem(args.height):
        raise UsageError(f'--height: {args.height!r}; allowed: {height.meaning}, '
                         f'{height.low} to {height.high} {height.unit}')
    if args.belt_speed is not None and not (math.isfinite(args.belt_speed)
                                            and 0.1 <= args.belt_speed <= 3.0):
        raise UsageError(f'--belt-speed: {args.belt_speed!r}; allowed: 0.1 to 3.0 m/s')
    _check_fit_outputs(args)
    chosen = parse_marker_option(args.markers)
    measured = []
    for path in args.trials:
        if path.lower().endswith('.csv'):
            measured.extend(read_parameters(path))
        else:
            measured.append(analyse(read_markers(path), chosen, args.belt_speed, args.height))
    name = args.name or ('height_scaled_subject' if not measured else 'fitted_subject')
    if measured:
        subject, regressions, notes = fit_subject(measured, args.height, name)
    else:
        subject = SubjectParameters(**dict(scale_to_height(args.height).as_dict(), name=name))
        regressions, notes = {}, [f'no trials: the default subject scaled to h = '
                                  f'{args.height} m by dynamic similarity']
    try:
        feasible = feasible_speed_range(subject, gait_options(args))
    except InfeasibleGait as error:
        raise UsageError(f'the fitted subject has no feasible speed: {error}') from None
    for trial in measured:          # say which limit of the model stops a measured speed
        if not feasible.low <= trial.speed <= feasible.high:
            notes.append(f'{trial.path}: the person walked {trial.speed:.2f} m/s, outside the '
                         f'feasible {feasible.low:.2f}-{feasible.high:.2f} m/s: '
                         f'{gait_feasibility(subject, trial.speed, gait_options(args))}')
    text = subject_yaml(subject, regressions, notes, args.trials)
    try:
        with open(args.out, 'w', encoding='utf-8') as stream:
            stream.write(text)
    except OSError as error:
        raise UsageError(f'--out: cannot write {args.out}: {error.strerror}') from None
    trials = [{'path': m.path, 'speed': m.speed, 'step_length': m.step_length,
               'step_width': m.step_width, 'heel_strike_angle': m.heel_strike_angle,
               'stance_fraction': m.stance_fraction,
               'cadence': getattr(m, 'cadence', None), 'strides': getattr(m, 'strides', None),
               'events': getattr(m, 'events', None),
               'filled_frames': getattr(m, 'filled', None)} for m in measured]
    report = {'out': args.out, 'subject': subject.as_dict(),
              'regressions': {k: vars(r) for k, r in regressions.items()},
              'trials': trials, 'notes': notes,
              'feasible_speed_range': [feasible.low, feasible.high]}
    if args.plot:
        from ..analysis.plots import plot_fit
        report['plots'] = plot_fit(subject, measured, regressions, args.plot)
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    for trial in trials:
        filled = sum((trial['filled_frames'] or {}).values())
        cadence = f', {trial["cadence"]:.1f} steps/min' if trial['cadence'] else ''
        print(f'{trial["path"]}: {trial["speed"]:.2f} m/s, step {trial["step_length"]:.3f} m, '
              f'width {trial["step_width"]:.3f} m, heel strike '
              f'{math.degrees(trial["heel_strike_angle"]):.1f} deg'
              + (f', stance {100 * trial["stance_fraction"]:.1f} %'
                 if trial['stance_fraction'] is not None else '') + cadence
              + (f', {trial["strides"]} strides' if trial['strides'] else '')
              + (f', {filled} gap frames filled' if filled else ''))
    for fit in regressions.values():
        quality = ', '.join(f'{k} {v:.3g}' for k, v in (('R^2', fit.r_squared),
                                                        ('residual SD', fit.residual_sd))
                            if v is not None)
        power = (f'^{subject.step_length_exponent:g}'
                 if fit.name == 'step_length' and subject.step_length_exponent != 1.0 else '')
        print(f'{fit.name} = {fit.slope:.5g} v{power} + {fit.intercept:.5g}'
              f'{" (slope kept)" if not fit.slope_fitted else ""}'
              + (f'; {quality}' if quality else ''))
    for note in notes:
        print(f'note: {note}')
    print(f'wrote {args.out} ({subject.name}, h = {subject.body_height} m); feasible '
          f'{feasible.low:.2f}-{feasible.high:.2f} m/s')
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
    worst = replan(args.bag)
    for name, entry in worst.items():
        if 'angles_rad' in entry:                       # the pelvis
            pitch = f', tilt/list/rotation {entry["angles_rad"]:.3g} rad'
        else:
            pitch = (f', pitch {entry["pitch_rad"]:.3g} rad'
                     if name != session.COM_SETPOINT.last_name else '')
        print(f'{name}: {entry["count"]} setpoints, largest deviation '
              f'{entry["position_m"]:.3g} m{pitch}')
    return 0


def _walk_profile(args, command):
    """Return (profile, duration) of --speed/--duration or --profile, checked as generate does."""
    if args.profile is not None:
        if args.speed is not None or args.duration is not None:
            raise UsageError('--profile is instead of --speed/--duration; give one or the other')
        profile = read_profile(args.profile)
        return profile, profile[-1][0]
    if args.speed is None or args.duration is None:
        raise UsageError(f'{command} needs --speed V --duration S, --profile FILE or --bag BAG')
    if not (math.isfinite(args.duration) and args.duration > 0.0):
        raise UsageError(f'--duration: {args.duration!r}; allowed: a duration > 0 s')
    if not (math.isfinite(args.speed) and args.speed >= 0.0):
        raise UsageError(f'--speed: {args.speed!r}; allowed: a speed >= 0 m/s')
    return [(0.0, args.speed)], args.duration


def command_animate(args):
    from ..analysis.animation import (animate, check_output, clip_walk, frame_count,
                                      planned_walk, session_walk)
    check_output(args.out)
    if args.bag is not None:
        if args.speed is not None or args.profile is not None:
            raise UsageError('--bag is instead of --speed or --profile; give one source')
        if args.duration is not None and not (math.isfinite(args.duration)
                                              and args.duration > 0.0):
            raise UsageError(f'--duration: {args.duration!r}; allowed: a duration > 0 s')
        subject = load_subject(args.subject) if args.subject else None
        walk = session_walk(args.bag, subject)
        if args.duration is not None:
            walk = clip_walk(walk, args.duration)
    else:
        profile, duration = _walk_profile(args, 'animate')
        frame_count(duration, args.fps)         # refuse before planning
        subject = load_subject(args.subject, args.readings)
        speeds = ', '.join(f'{speed:g}' for _, speed in profile[:4])
        more = ' ...' if len(profile) > 4 else ''
        walk = planned_walk(subject, profile, duration, PlannerOptions(gait=gait_options(args)),
                            f'planned: {subject.name}, {speeds}{more} m/s')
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
                    'pitch), phase and step speed, in SI units (m, m/s, rad). Give either a '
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
                         help='CSV of `t,speed` rows (s, m/s; 0 = stand); runs to its last t')
    generate.add_argument('--rate', type=float, default=100.0, metavar='HZ',
                          help='samples per second, 0-10000')
    generate.add_argument('--out', required=True, metavar='FILE.csv', help='the CSV to write')
    common(generate)
    generate.set_defaults(run=command_generate)

    plot = commands.add_parser('plot', help="PNG figures like the paper's, or of a session")
    plot.add_argument('--speeds', default=DEFAULT_SPEEDS, help='comma-separated m/s')
    plot.add_argument('--bag', metavar='BAG', help='plot a logged session instead')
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


def main(argv=None):
    """Entry point of the `gait` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except BrokenPipeError:         # e.g. `gait table | head` (an OSError: caught first)
        sys.stderr.close()
        return 0
    except (UsageError, SubjectError, ProfileError, InfeasibleGait, ValueError,
            OSError) as error:      # GaitLabError and NormsError are ValueErrors
        print(f'gait {args.command}: error: {error}', file=sys.stderr)
        return 2
    except MemoryError:
        print(f'gait {args.command}: error: out of memory', file=sys.stderr)
        return 2
    except Exception as error:      # a fault of this package: still one line, and say so
        print(f'gait {args.command}: internal error: {error!r} (please report it)',
              file=sys.stderr)
        return 3


if __name__ == '__main__':
    sys.exit(main())
