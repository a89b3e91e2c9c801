"""
Marker trials from OpenSim TRC and C3D files, in metres, with short gaps filled.

A `MarkerTrial` holds time (s) and each marker's (n, 3) positions in the file's own axes; the
axes are found later from the data (events.py). Every problem is a `GaitLabError` naming the
file, the field and what is wrong.
"""

from dataclasses import dataclass, field
import math
from pathlib import Path
import re
import struct

import numpy as np

from ..model.errors import InputError

#: Longest marker gap filled by linear interpolation (s); longer is an error.
MAX_GAP = 0.1
UNITS = {'mm': 0.001, 'cm': 0.01, 'm': 1.0}
#: Spellings of the units read as the short ones (the field is free text in both formats).
UNIT_NAMES = {'millimeter': 'mm', 'millimetre': 'mm', 'millimeters': 'mm',
              'millimetres': 'mm', 'centimeter': 'cm', 'centimetre': 'cm',
              'centimeters': 'cm', 'centimetres': 'cm', 'meter': 'm', 'metre': 'm',
              'meters': 'm', 'metres': 'm'}
#: Largest trial read (bytes), and most marker coordinates (frames x markers x 3) in one:
#: 10 minutes at 200 Hz of 60 markers, about 170 MB of arrays.
MAX_TRIAL_BYTES = 400 * 1024 * 1024
MAX_VALUES = 60 * 200 * 600 * 3
#: Frame rates the gait events can use (Hz): below 25 Hz a heel strike is known only to 40 ms
#: or worse (several % of stance); above 2000 Hz no gait lab records: the time is not in s.
MIN_RATE = 25.0
MAX_RATE = 2000.0
#: Frames must be evenly spaced: a step this far from the median step (share) is a jump.
RATE_JITTER = 0.5
#: A DataRate this far (share) from the rate of the Time column disagrees with it.
RATE_TOLERANCE = 0.01
#: A coordinate this far (m) from the median of it and its two neighbours on each side is
#: a damaged cell (a walking foot moves 3-7 m/s; the bundled trials' largest is 0.03 m), and
#: at low frame rates farther than a marker at OUTLIER_SPEED could go in two frames.
OUTLIER_DISTANCE = 0.25
OUTLIER_SPEED = 10.0


class GaitLabError(InputError):
    """A trial file cannot be used; the message names the file and the problem."""


@dataclass(frozen=True)
class MarkerTrial:
    """
    One capture: time (s), markers name -> (n, 3) positions (m), gaps filled per marker.

    `outliers` names, per marker, its first damaged cell (an infinite or absurd coordinate):
    an error only if the marker is used (events.py), after the units are checked, because
    millimetres read as metres make every cell look absurd. `units` and `units_field` say what
    the file declared and where, for messages.
    """

    path: str
    time: np.ndarray
    markers: dict
    filled: dict
    outliers: dict = field(default_factory=dict)
    units: str = ''
    units_field: str = 'Units'

    @property
    def rate(self) -> float:
        """Frames per second."""
        return (len(self.time) - 1) / (self.time[-1] - self.time[0])


def read_markers(path) -> MarkerTrial:
    """Read a .trc or .c3d file (by extension)."""
    path = Path(path)
    suffix = path.suffix.lower()
    try:
        size = path.stat().st_size
    except OSError as error:
        raise GaitLabError(f'{path}: cannot read: {error.strerror}') from None
    if size > MAX_TRIAL_BYTES:
        raise GaitLabError(f'{path}: {size} bytes; allowed: a trial of at most '
                           f'{MAX_TRIAL_BYTES // 1024 ** 2} MiB')
    if suffix == '.trc':
        raw = _read_trc(path)
    elif suffix == '.c3d':
        raw = _read_c3d(path)
    else:
        raise GaitLabError(f'{path}: unknown trial type {suffix!r}; allowed: .trc, .c3d, .csv')
    return _checked(path, raw)


@dataclass
class _Raw:
    """What a reader found, before the checks common to both formats."""

    time: np.ndarray
    markers: dict               # name -> (n, 3) in metres, NaN for a gap
    units: str
    scale: float
    units_field: str
    where: object               # frame index -> 'line 12' or 'frame 3', for messages
    rate_field: str = ''        # the header field that declared the rate, if any
    rate: object = None         # its value (Hz)


def _scale(path, units, field_name='Units'):
    key = units.strip().lower()
    key = UNIT_NAMES.get(key, key)
    if key not in UNITS:
        raise GaitLabError(f'{path}: marker units {units.strip()!r} are unknown ({field_name}); '
                           f'allowed: {", ".join(UNITS)}')
    return UNITS[key]


def _split(line):
    """Split a TRC line on tabs; a line without tabs (a space-separated TRC) on whitespace."""
    if '\t' in line:
        return [part.strip() for part in line.split('\t')]
    return line.split()


def _number(path, number, value, column):
    """Read one TRC cell: empty or NaN is a gap; anything else must be a number."""
    if not value:
        return math.nan
    try:
        return float(value)
    except ValueError:
        pass
    cause = ('a decimal comma? TRC numbers take a decimal point'
             if re.fullmatch(r'[+-]?\d*,\d+', value) else
             'leave the cells of a gap empty or write NaN')
    raise GaitLabError(f'{path}:{number}: {column} {value!r} is not a number ({cause})')


def _read_trc(path):
    try:           # utf-8-sig: a byte-order mark (spreadsheets write one) is not a header
        lines = path.read_text(encoding='utf-8-sig', errors='replace').splitlines()
    except OSError as error:
        raise GaitLabError(f'{path}: cannot read: {error.strerror}') from None
    if len(lines) < 6 or not lines[0].strip().lower().startswith('pathfiletype'):
        raise GaitLabError(f'{path}: not an OpenSim TRC file (no PathFileType header)')
    keys, values = _split(lines[1]), _split(lines[2])
    if '\t' not in lines[1] + lines[2] and len(keys) != len(values):
        raise GaitLabError(f'{path}:3: {len(values)} header values for the {len(keys)} fields '
                           f'of line 2 in a space-separated TRC: which is Units? separate '
                           f'the fields with tabs')
    header = {k.lower(): v for k, v in zip(keys, values)}
    if 'units' not in header:
        raise GaitLabError(f'{path}:2: the TRC header has no Units field (line 2 names '
                           f'{", ".join(k for k in keys if k) or "nothing"})')
    scale = _scale(path, header['units'])
    rate = None
    if header.get('datarate'):
        try:
            rate = float(header['datarate'])
        except ValueError:
            raise GaitLabError(f'{path}:3: DataRate {header["datarate"]!r} is not a number '
                               f'(frames per second)') from None
    names = [name for name in _split(lines[3])[2:] if name]
    if not names:
        raise GaitLabError(f'{path}: the TRC file names no markers')
    _check_size(path, len(lines) - 5, names)
    width = 2 + 3 * len(names)
    rows, numbers = [], []
    for number, line in enumerate(lines[5:], start=6):
        if not line.strip():
            continue
        fields = _split(line)
        if '\t' not in line and len(fields) != width:
            raise GaitLabError(
                f'{path}:{number}: {len(fields)} values for the {len(names)} markers of line 4 '
                f'(2 + 3 x {len(names)} = {width}) in a space-separated TRC: a gap left empty, '
                f'or a marker name with a space? write NaN in a gap, or separate with tabs')
        if any(fields[width:]):
            raise GaitLabError(
                f'{path}:{number}: values beyond the {len(names)} markers of line 4 (field '
                f'{width + 1} of {len(fields)}): a marker name missing from line 4?')
        fields = (fields + [''] * width)[:width]
        try:
            rows.append([float(v) if v else math.nan for v in fields])
        except ValueError:      # find the cell, to name it
            rows.append([_number(path, number, value, ('Frame#', 'Time')[i] if i < 2 else
                                 f'marker {names[(i - 2) // 3]} {"XYZ"[(i - 2) % 3]}')
                         for i, value in enumerate(fields)])
        numbers.append(number)
    if len(rows) < 2:
        raise GaitLabError(f'{path}: fewer than two frames')
    data = np.array(rows)
    markers = {name: data[:, 2 + 3 * i:5 + 3 * i] * scale for i, name in enumerate(names)}
    return _Raw(data[:, 1], markers, header['units'], scale, 'Units',
                lambda frame: f'line {numbers[frame]}', 'DataRate', rate)


def _read_c3d(path):
    try:
        import c3d
    except ImportError:
        raise GaitLabError(f'{path}: reading C3D needs the Python package c3d '
                           f'(pip install c3d==0.6.0)') from None
    import warnings
    try:
        with open(path, 'rb') as stream, warnings.catch_warnings():
            warnings.simplefilter('ignore')
            reader = c3d.Reader(stream)
            units = reader.get('POINT:UNITS')
            units = units.string_value if units is not None else ''
            scale = _scale(path, units, 'POINT:UNITS')
            names = [str(label).strip() for label in reader.point_labels]
            _check_size(path, reader.last_frame - reader.first_frame + 1, names)
            rate = float(reader.point_rate)
            if not (math.isfinite(rate) and MIN_RATE * (1.0 - RATE_TOLERANCE) <= rate
                    <= MAX_RATE * (1.0 + RATE_TOLERANCE)):
                raise GaitLabError(f'{path}: POINT:RATE {rate:g} Hz; allowed: {MIN_RATE:g} to '
                                   f'{MAX_RATE:g} Hz ({_RATE_WHY})')
            first = reader.first_frame
            frames = [points.copy() for _, points, _ in reader.read_frames()]
    except OSError as error:
        raise GaitLabError(f'{path}: cannot read: {error.strerror}') from None
    except (ValueError, KeyError, IndexError, AssertionError, EOFError, TypeError,
            struct.error) as error:     # a truncated or empty file: struct's 'unpack requires'
        if isinstance(error, GaitLabError):
            raise
        raise GaitLabError(f'{path}: not a readable C3D file (truncated or damaged: '
                           f'{error})') from None
    if len(frames) < 2 or not names:
        raise GaitLabError(f'{path}: fewer than two frames or no markers')
    stack = np.array(frames)                    # (n, markers, 5): x, y, z, residual, cameras
    positions = stack[:, :, :3].astype(float) * scale
    positions[stack[:, :, 3] < 0.0] = math.nan  # a negative residual marks a missing point
    markers = {name: positions[:, i, :] for i, name in enumerate(names)}
    return _Raw(np.arange(len(frames)) / rate, markers, units, scale, 'POINT:UNITS',
                lambda frame: f'frame {first + frame}')


_RATE_WHY = 'gait events need frames at most 40 ms apart'


def _check_size(path, frames, names):
    """Refuse repeated marker names and a trial too large to hold (MAX_VALUES)."""
    seen = set()
    for name in names:
        if name in seen:
            raise GaitLabError(f'{path}: marker {name!r} is named twice; allowed: distinct '
                               f'marker names (which column is the marker?)')
        seen.add(name)
    if frames * len(names) * 3 > MAX_VALUES:
        raise GaitLabError(f'{path}: {frames} frames of {len(names)} markers; allowed: at most '
                           f'{MAX_VALUES} coordinates (e.g. {MAX_VALUES // (3 * 60)} frames '
                           f'of 60 markers)')


def _check_time(path, raw):
    """Time must be finite, increasing, evenly spaced, in seconds and agree with DataRate."""
    time, where = raw.time, raw.where
    if not np.all(np.isfinite(time)):
        at = int(np.argmax(~np.isfinite(time)))
        raise GaitLabError(f'{path}: {where(at)}: the Time value is missing or not finite')
    steps = np.diff(time)
    if np.any(steps <= 0.0):
        at = int(np.argmax(steps <= 0.0)) + 1
        raise GaitLabError(f'{path}: time is not increasing at frame {at + 1} '
                           f'({time[at - 1]} s then {time[at]} s)')
    step = float(np.median(steps))
    rate = 1.0 / step
    if raw.rate is not None:
        declared = raw.rate
        if not (math.isfinite(declared) and declared > 0.0):
            raise GaitLabError(f'{path}: {raw.rate_field} {declared:g}; allowed: the frame '
                               f'rate in Hz, above 0')
        if abs(rate / declared - 1.0) > RATE_TOLERANCE:
            if abs(step * declared / 1000.0 - 1.0) <= RATE_TOLERANCE:
                cause = 'the Time column is in ms? TRC time is in seconds: divide it by 1000'
            elif abs(step - 1.0) <= RATE_TOLERANCE:
                cause = 'the Time column counts frames? TRC time is in seconds'
            else:
                cause = 'fix the one that is wrong'
            raise GaitLabError(f'{path}: {raw.rate_field} says {declared:g} Hz but the Time '
                               f'column steps {step:.6g} s a frame ({rate:.6g} Hz): {cause}')
    if not MIN_RATE * (1.0 - RATE_TOLERANCE) <= rate <= MAX_RATE * (1.0 + RATE_TOLERANCE):
        field_name = (f'{raw.rate_field} and the Time column: ' if raw.rate is not None
                      else 'the Time column steps ')
        hint = ('; time in ms? TRC time is in seconds'
                if raw.rate is None and MIN_RATE <= rate * 1000.0 <= MAX_RATE else '')
        raise GaitLabError(f'{path}: {field_name}{step:.6g} s a frame ({rate:.6g} Hz); '
                           f'allowed: {MIN_RATE:g} to {MAX_RATE:g} Hz ({_RATE_WHY}){hint}')
    jumps = np.abs(steps / step - 1.0) > RATE_JITTER
    if jumps.any():
        at = int(np.argmax(jumps)) + 1
        raise GaitLabError(f'{path}: {where(at)}: Time jumps {steps[at - 1]:.6g} s from '
                           f'{time[at - 1]:.6g} s, where frames are {step:.6g} s apart: a row '
                           f'missing or two captures joined? allowed: evenly spaced frames')


def _outlier(raw, name, xyz):
    """Describe the first infinite or absurd cell of one marker, or return None."""
    seen = np.flatnonzero(~np.isnan(xyz).any(axis=1))
    values = xyz[seen]
    away = np.where(np.isinf(values), np.inf, 0.0)
    if len(seen) >= 5 and not np.isinf(away).any():
        # Distance from the median of the cell and two neighbours each side (gaps skipped):
        # zero on any monotonic path, large only where one cell leaves its neighbours.
        padded = np.pad(values, ((2, 2), (0, 0)), mode='reflect')
        median = np.median(np.lib.stride_tricks.sliding_window_view(padded, 5, axis=0),
                           axis=-1)
        times = np.pad(raw.time[seen], 2, mode='reflect')
        span = np.maximum(np.abs(times[4:] - times[2:-2]), np.abs(times[2:-2] - times[:-4]))
        away = np.abs(values - median)
        away[away.max(axis=1) <= np.maximum(OUTLIER_DISTANCE, OUTLIER_SPEED * span)] = 0.0
    bad = away.max(axis=1) > 0.0
    if not bad.any():
        return None
    first = int(np.argmax(bad))
    at, axis = int(seen[first]), int(np.argmax(away[first]))
    value = xyz[at, axis] / raw.scale
    return (f'marker {name}, {raw.where(at)} ({raw.time[at]:.3f} s): {"XYZ"[axis]} = '
            f'{value:.6g} {raw.units.strip()}, '
            + ('not a finite number' if not math.isfinite(value) else
               'far from the frames around it (a marker moves at most a few m/s)')
            + ': a damaged cell or a missing-value code? leave the cells of a gap empty')


def _checked(path, raw):
    _check_time(path, raw)
    filled, out, outliers = {}, {}, {}
    for name, xyz in raw.markers.items():
        with np.errstate(over='ignore', invalid='ignore'):
            problem = _outlier(raw, name, xyz)
        if problem:
            outliers[name] = problem
        out[name], filled[name] = _fill(path, name, raw.time, xyz)
    return MarkerTrial(str(path), raw.time.astype(float), out, filled, outliers,
                       raw.units.strip(), raw.units_field)


def _fill(path, name, time, xyz):
    """Interpolate gaps (NaN) up to MAX_GAP; return (positions, frames filled)."""
    missing = np.isnan(xyz).any(axis=1)
    if not missing.any():
        return xyz, 0
    if missing.all():
        return xyz, -1                          # never seen: an error only if it is needed
    edges = np.flatnonzero(np.diff(np.concatenate(([0], missing.astype(int), [0]))))
    for start, stop in zip(edges[::2], edges[1::2]):
        low = time[start - 1] if start > 0 else time[start]
        high = time[stop] if stop < len(time) else time[stop - 1]
        if high - low > MAX_GAP:
            raise GaitLabError(
                f'{path}: marker {name} is missing for {high - low:.3f} s from '
                f'{time[start]:.3f} s; allowed: gaps up to {MAX_GAP} s (filled by '
                f'interpolation)')
    good = ~missing
    filled = xyz.copy()
    for axis in range(3):
        filled[missing, axis] = np.interp(time[missing], time[good], xyz[good, axis])
    return filled, int(missing.sum())
