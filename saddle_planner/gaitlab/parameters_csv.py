"""Per-trial gait parameters from a CSV, for labs that export parameters rather than markers."""

import csv
import io
import math
import re

from .markers import GaitLabError
from .measurement import Measurement

REQUIRED = ('speed', 'step_length', 'step_width', 'heel_strike_angle')
OPTIONAL = ('stance_pct', 'trial', 'subject')
#: Allowed ranges: (low, high, unit) of each numeric column.
RANGES = {'speed': (0.1, 3.0, 'm/s'), 'step_length': (0.1, 1.5, 'm'),
          'step_width': (0.0, 0.5, 'm'), 'heel_strike_angle': (-10.0, 45.0, 'deg'),
          'stance_pct': (50.0, 80.0, '% of the gait cycle')}
#: Units a value out of range may have been written in instead: (name, factor to the column's).
OTHER_UNITS = {'speed': (('km/h', 1 / 3.6), ('cm/s', 0.01)),
               'step_length': (('cm', 0.01), ('mm', 0.001)),
               'step_width': (('cm', 0.01), ('mm', 0.001)),
               'heel_strike_angle': (),
               'stance_pct': (('a fraction', 100.0),)}
#: Where a person's values lie (in the column's unit): a value out of range that lands here in
#: another unit was likely written in that unit.
TYPICAL = {'speed': (0.2, 2.5), 'step_length': (0.2, 1.2), 'step_width': (0.02, 0.4),
           'heel_strike_angle': (0.0, 40.0), 'stance_pct': (50.0, 80.0)}
#: Field separators: the comma, and the semicolon and tab that spreadsheets write where the
#: comma is the decimal mark.
DELIMITERS = (',', ';', '\t')
#: Largest parameter file read: thousands of trials are a few hundred kB.
MAX_BYTES = 16 * 1024 * 1024


def _key(name):
    """Compare column names as people write them: `Step length`, `STEP_LENGTH`."""
    return re.sub(r'[\s-]+', '_', name.strip().lower())


def _text(path):
    try:
        with open(path, 'rb') as stream:
            data = stream.read(MAX_BYTES + 1)
    except OSError as error:
        raise GaitLabError(f'{path}: cannot read: {error.strerror}') from None
    if len(data) > MAX_BYTES:
        raise GaitLabError(f'{path}: over {MAX_BYTES // 1024 ** 2} MiB; allowed: a parameter '
                           f'file of at most {MAX_BYTES // 1024 ** 2} MiB')
    try:            # utf-8-sig: the byte-order mark spreadsheets write is not a column name
        return data.decode('utf-8-sig')
    except UnicodeDecodeError as error:
        raise GaitLabError(f'{path}: not UTF-8 text (byte {error.start}); save it as '
                           f'"CSV UTF-8"') from None


def _dialect(path, text):
    """Return (delimiter, rows): the separator whose header names the required columns."""
    lines = text.splitlines()
    first = lines[0].strip() if lines else ''
    if re.fullmatch(r'sep=.', first, flags=re.IGNORECASE):     # Excel's separator line
        return first[4], list(csv.reader(io.StringIO(text.split('\n', 1)[-1] if '\n' in text
                                                     else ''), delimiter=first[4]))
    best = None
    for delimiter in DELIMITERS:
        rows = list(csv.reader(io.StringIO(text), delimiter=delimiter))
        header = {_key(name) for name in (rows[0] if rows else [])}
        if all(name in header for name in REQUIRED):
            return delimiter, rows
        if best is None or len(rows[0] if rows else []) > len(best[1][0] if best[1] else []):
            best = delimiter, rows
    return best


def _number(path, number, name, text):
    """Read one cell: a decimal point, or a decimal comma (one comma, no point)."""
    value = text.strip()
    if name == 'stance_pct':
        value = value.rstrip('%').strip()
    if re.fullmatch(r'[+-]?\d*,\d+', value):
        value = value.replace(',', '.')
    try:
        return float(value)
    except ValueError:
        pass
    if re.search(r'\d[.,]\d{3}[.,]', value):
        cause = ' (thousands separators? write the number plain)'
    elif re.match(r'[+-]?\.?\d', value):
        cause = f' (a unit in the cell? the column is in {RANGES[name][2]}, numbers only)'
    else:
        cause = ''
    raise GaitLabError(f'{path}:{number}: {name} {text!r} is not a number{cause}')


def _checked_number(path, number, name, value):
    """Refuse a value out of range, naming the unit it was likely written in."""
    low, high, unit = RANGES[name]
    if math.isfinite(value) and low <= value <= high:
        return value
    hint = ''
    for other, factor in OTHER_UNITS[name]:
        typical_low, typical_high = TYPICAL[name]
        if math.isfinite(value) and typical_low <= value * factor <= typical_high:
            hint = f' ({other}? the column is in {unit})'
            break
    raise GaitLabError(f'{path}:{number}: {name} {value!r}; allowed: {low} to {high} '
                       f'{unit}{hint}')


def read_parameters(path):
    """
    Read `speed, step_length, step_width, heel_strike_angle[, stance_pct, trial, subject]`.

    Units: m/s, m, m, degrees (toe up at heel strike), % of the gait cycle. One row per trial.
    Separated by commas, semicolons or tabs (whichever makes the header name the required
    columns), decimal points or decimal commas, quoted or not, with or without a byte-order mark.
    """
    text = _text(path)
    try:
        delimiter, rows = _dialect(path, text)
    except csv.Error as error:
        raise GaitLabError(f'{path}: not a readable CSV file ({error})') from None
    shown = {',': 'commas', ';': 'semicolons', '\t': 'tabs'}[delimiter]
    header = [_key(name) for name in (rows[0] if rows else [])]
    missing = [name for name in REQUIRED if name not in header]
    if missing:
        named = ', '.join(repr(name[:40]) for name in rows[0][:8]) if rows else 'nothing'
        raise GaitLabError(f'{path}: missing column {missing[0]}; required: '
                           f'{", ".join(REQUIRED)}; optional: {", ".join(OPTIONAL)} (line 1, '
                           f'read as separated by {shown}, names {named})')
    for i, name in enumerate(header):
        if name and name in header[:i]:
            raise GaitLabError(f'{path}: column {name} is named twice (columns '
                               f'{header.index(name) + 1} and {i + 1}); allowed: each column '
                               f"once (which one is the trial's?)")
    out = []
    number = 1
    for raw in rows[1:]:
        number += 1
        if not any(cell.strip() for cell in raw):
            continue                                # a blank row, or one of empty cells
        if any(cell.strip() for cell in raw[len(header):]):
            cause = (': decimal commas in a file separated by commas? write decimal points, '
                     'or separate the fields with semicolons' if delimiter == ',' else
                     f': a value with {shown[:-1]} in it? quote it')
            raise GaitLabError(f'{path}:{number}: {len(raw)} fields under a header of '
                               f'{len(header)}{cause}')
        cells = dict(zip(header, (cell.strip() for cell in raw)))
        numbers = {}
        for name in RANGES:
            if name not in header or (name == 'stance_pct' and not cells.get(name)):
                continue
            if not cells.get(name):
                raise GaitLabError(f'{path}:{number}: {name} is empty ({len(raw)} fields '
                                   f'under a header of {len(header)}); required: '
                                   f'{", ".join(REQUIRED)}')
            numbers[name] = _checked_number(
                path, number, name, _number(path, number, name, cells[name]))
        out.append(Measurement(
            str(path), numbers['speed'], numbers['step_length'], numbers['step_width'],
            math.radians(numbers['heel_strike_angle']),
            numbers['stance_pct'] / 100.0 if 'stance_pct' in numbers else None,
            trial=cells.get('trial', '') or f'row {number}'))
    if not out:
        raise GaitLabError(f'{path}: no rows under the header')
    return out
