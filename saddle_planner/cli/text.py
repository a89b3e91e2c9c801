"""The `gait` commands' text output: the lines that show what the library returned."""

import math

from .. import session

#: `gait table`'s columns: header, row key and digits.
TABLE = (('v m/s', 'speed', 2), ('t_Step s', 't_step', 4), ('cadence', 'cadence', 1),
         ('d_SL m', 'step_length', 4), ('d_SW m', 'step_width', 4), ('A_y m', 'a_y', 4),
         ('A_z m', 'a_z', 4), ('t_HS0 s', 't_hs0', 4), ('z_MAX m', 'z_max', 4),
         ('DS %', 'double_support_pct', 1), ('stance %', 'stance_pct', 1))
#: `gait compare`'s units: (factor from SI, unit, digits) per norms unit.
DISPLAY = {'m': (100.0, 'cm', 1), 's': (1.0, 's', 3), 'm/s^2': (1.0, 'm/s^2', 2),
           'm/s': (1.0, 'm/s', 2)}


def table_lines(table, subject, readings, a_y_law):
    """Yield `gait table`'s lines: the subject, one row per speed, why a speed is infeasible."""
    feasible = table.feasible
    yield (f'subject {subject.name} (h = {subject.body_height} m), {readings} readings, '
           f'A_y law {a_y_law}; feasible {feasible.low:.2f}-{feasible.high:.2f} m/s')
    yield ' '.join(f'{header:>9}' for header, _, _ in TABLE + (('feasible', None, None),))
    for row in table.rows:
        cells = [f'{row[key]:9.{digits}f}' if row[key] is not None else f'{"-":>9}'
                 for _, key, digits in TABLE]
        cells.append(f'{"yes" if row["feasible"] else "no":>9}')
        yield ' '.join(cells)
    for row in table.rows:
        if not row['feasible']:
            yield f'  {row["speed"]} m/s: {row["reason"]}'


def comparison_lines(report):
    """
    Yield `gait compare`'s lines: one per row of the report, then one per curve.

    `planner` is the left leg's; a subject with per-side keys gets the right's beside it.
    """
    yield (f'subject {report["subject"]} (h = {report["body_height"]} m) against the bundled '
           "norms; band = human spread (saddle_planner/norms); set by: model = the planner's "
           f'readings, subject = its regressions, cadence = both')
    sided = any(row['planner_right'] != row['planner'] for row in report['rows'])
    yield (f'{"quantity":<44} {"v m/s":>5} {"human":>8} {"band":>17} {"planner":>8} '
           + (f'{"right":>8} ' if sided else '') + f'{"in band":>7}  {"set by":<8} source')
    for row in report['rows']:
        factor, unit, digits = DISPLAY.get(row['unit'], (1.0, row['unit'], 1))
        name = f'{row["label"]} ({unit})'

        def shown(value):
            return '-' if value is None else f'{value * factor:.{digits}f}'
        band = '-' if row['low'] is None else f'{shown(row["low"])} .. {shown(row["high"])}'
        verdict = {True: 'yes', False: 'no', None: '-'}[row['in_band']]
        if row['planner'] is None:
            verdict = 'no gait'
        yield (f'{name[:44]:<44} {row["speed"]:5.2f} {shown(row["mean"]):>8} {band:>17} '
               f'{shown(row["planner"]):>8} '
               + (f'{shown(row["planner_right"]):>8} ' if sided else '')
               + f'{verdict:>7}  {row["set_by"]:<8} '
               f'{row["source"] or "no reference at this speed"}')
    yield 'curves (share of the gait-lab band the planned curve stays inside):'
    for entry in report['curves']:
        yield (f'  {entry["curve"]:<14} at {entry["speed"]:.2f} m/s vs {entry["group"]} '
               f'({entry["group_speed"]:.2f} m/s): {entry["inside_pct"]:5.1f} % inside, '
               f'largest miss {entry["worst_miss"]:.3g} {entry["unit"]}')


def fit_lines(fit, out):
    """Yield `gait fit`'s lines: each trial's measures, each regression, the notes, the file."""
    for trial in fit.trials:
        filled = sum((trial.filled or {}).values())
        yield (f'{trial.path}: {trial.speed:.2f} m/s, step {trial.step_length:.3f} m, '
               f'width {trial.step_width:.3f} m, heel strike '
               f'{math.degrees(trial.heel_strike_angle):.1f} deg'
               + (f', stance {100 * trial.stance_fraction:.1f} %'
                  if trial.stance_fraction is not None else '')
               + (f', {trial.cadence:.1f} steps/min' if trial.cadence else '')
               + (f', {trial.strides} strides' if trial.strides else '')
               + (f', {filled} gap frames filled' if filled else ''))
    subject = fit.subject
    for regression in fit.regressions.values():
        quality = ', '.join(f'{k} {v:.3g}' for k, v in (('R^2', regression.r_squared),
                                                        ('residual SD', regression.residual_sd))
                            if v is not None)
        power = (f'^{subject.step_length_exponent:g}' if regression.name == 'step_length'
                 and subject.step_length_exponent != 1.0 else '')
        yield (f'{regression.name} = {regression.slope:.5g} v{power} + '
               f'{regression.intercept:.5g}'
               f'{" (slope kept)" if not regression.slope_fitted else ""}'
               + (f'; {quality}' if quality else ''))
    symmetry = fit.as_dict()['symmetry']
    if symmetry:
        for side in ('left', 'right'):
            means = symmetry['measured'][side]
            yield (f'{side}: step {means["step_length"]:.3f} m, stance '
                   f'{100 * means["stance_fraction"]:.1f} % ({means["stance_time"]:.3f} s), heel '
                   f'strike {math.degrees(means["heel_strike_angle"]):.1f} deg, toe clearance '
                   f'{1000 * means["toe_clearance"]:.1f} mm')
        for name, label in (('step_length_ratio', 'step-length'),
                            ('stance_time_ratio', 'stance-time')):
            yield (f'{label} symmetry ratio ({symmetry["convention"]}): measured '
                   f'{symmetry["measured"][name]:.3f}, planned {symmetry["planned"][name]:.3f}')
    for note in fit.notes:
        yield f'note: {note}'
    yield (f'wrote {out} ({subject.name}, h = {subject.body_height} m); feasible '
           f'{fit.feasible.low:.2f}-{fit.feasible.high:.2f} m/s')


def replan_lines(worst):
    """Yield `gait replan`'s lines: each setpoint's count and largest deviation."""
    for name, entry in worst.items():
        if 'angles_rad' in entry:                       # the pelvis
            pitch = f', tilt/list/rotation {entry["angles_rad"]:.3g} rad'
        else:
            pitch = (f', pitch {entry["pitch_rad"]:.3g} rad'
                     if name != session.COM_SETPOINT.last_name else '')
            pitch += f', yaw {entry["yaw_rad"]:.3g} rad'
        yield (f'{name}: {entry["count"]} setpoints, largest deviation '
               f'{entry["position_m"]:.3g} m{pitch}')
