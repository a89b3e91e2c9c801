"""
Normative human walking data, bundled with its sources (published.yaml, gait_lab.yaml).

`load_norms()` reads and validates both files; `Quantity.bands(speed, body_height)` gives each
source's human mean and band at a walking speed, scaled to the subject's height where the data
are fractions of height. Plain Python + PyYAML: no ROS.
"""

from dataclasses import dataclass
import functools
import math
from pathlib import Path

import numpy as np
import yaml

from ..model.errors import InputError

HERE = Path(__file__).resolve().parent
PUBLISHED = HERE / 'published.yaml'
GAIT_LAB = HERE / 'gait_lab.yaml'
SET_BY = ('model', 'subject', 'cadence')
SCALES = (None, 'height')
#: A series of one point holds this close to its speed (m/s).
SINGLE_POINT_REACH = 0.05


class NormsError(InputError):
    """A norms file is missing a field, holds a bad value or names an unknown source."""


@dataclass(frozen=True)
class Point:
    """Human mean and band at one walking speed."""

    speed: float
    mean: float
    low: float
    high: float


@dataclass(frozen=True)
class Series:
    """One source's points for one quantity."""

    source: str
    points: tuple
    any_speed: bool = False

    def at(self, speed):
        """Return the interpolated Point at `speed`, or None where this series says nothing."""
        points = self.points
        if self.any_speed:
            return Point(speed, points[0].mean, points[0].low, points[0].high)
        speeds = [p.speed for p in points]
        if len(points) == 1:
            if abs(speed - speeds[0]) > SINGLE_POINT_REACH:
                return None
            return Point(speed, points[0].mean, points[0].low, points[0].high)
        if not speeds[0] <= speed <= speeds[-1]:
            return None
        return Point(speed, *(float(np.interp(speed, speeds, [getattr(p, name) for p in points]))
                              for name in ('mean', 'low', 'high')))


@dataclass(frozen=True)
class Quantity:
    """A gait quantity with its human reference series."""

    key: str
    label: str
    unit: str
    set_by: str
    scale: object
    series: tuple

    def bands(self, speed, body_height):
        """Return [(source, Point)] of every series that covers `speed`, scaled to the subject."""
        factor = body_height if self.scale == 'height' else 1.0
        found = []
        for series in self.series:
            point = series.at(speed)
            if point is not None:
                found.append((series.source, Point(speed, point.mean * factor,
                                                   point.low * factor, point.high * factor)))
        return found


@dataclass(frozen=True)
class CurveGroup:
    """A mean curve and band from the gait-lab trials at one speed group."""

    name: str
    speed: float
    strides: int
    x: np.ndarray
    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray


@dataclass(frozen=True)
class Curve:
    """A curve over the gait cycle or the swing, with its groups."""

    key: str
    label: str
    x_label: str
    unit: str
    scale: object
    groups: tuple

    def scaled(self, group, body_height):
        """Return (x, mean, low, high) of `group` scaled to the subject's height."""
        factor = body_height if self.scale == 'height' else 1.0
        return group.x, group.mean * factor, group.low * factor, group.high * factor


@dataclass(frozen=True)
class Norms:
    """Everything the bundled files hold."""

    sources: dict
    quantities: dict
    curves: dict


def _require(mapping, key, where):
    if not isinstance(mapping, dict) or key not in mapping:
        raise NormsError(f'{where}: missing `{key}`')
    return mapping[key]


def _number(value, where):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise NormsError(f'{where}: {value!r} is not a finite number')
    return float(value)


def _point(raw, where):
    values = {name: _number(_require(raw, name, where), f'{where}.{name}')
              for name in ('speed', 'mean', 'low', 'high')}
    if not values['low'] <= values['mean'] <= values['high']:
        raise NormsError(f'{where}: band [{values["low"]}, {values["high"]}] does not hold the '
                         f'mean {values["mean"]}; allowed: low <= mean <= high')
    if values['speed'] <= 0.0:
        raise NormsError(f'{where}.speed: {values["speed"]} m/s; allowed: a speed > 0')
    return Point(**values)


def _read(path):
    try:
        with open(path, encoding='utf-8') as stream:
            document = yaml.safe_load(stream)
    except OSError as error:
        raise NormsError(f'{path}: cannot read: {error.strerror}') from None
    except yaml.YAMLError as error:
        raise NormsError(f'{path}: not valid YAML: {str(error).splitlines()[0]}') from None
    if not isinstance(document, dict):
        raise NormsError(f'{path}: expected a mapping at the top')
    return document


def _gait_lab_groups(document, path):
    groups = _require(document, 'groups', str(path))
    if not isinstance(groups, dict) or not groups:
        raise NormsError(f'{path}.groups: expected a mapping of speed groups')
    for name, group in groups.items():
        where = f'{path}.groups.{name}'
        _number(_require(group, 'speed', where), f'{where}.speed')
        _require(group, 'scalars', where)
        _require(group, 'curves', where)
    return sorted(groups.items(), key=lambda item: item[1]['speed'])


def load_gait_lab_groups(path=GAIT_LAB):
    """Return the gait-lab groups of `path` by name (checked as load_norms does)."""
    return dict(_gait_lab_groups(_read(path), path))


def parse_norms(published, gait_lab, published_path='published.yaml',
                gait_lab_path='gait_lab.yaml'):
    """Validate the two documents and build Norms (NormsError names the field on failure)."""
    sources = _require(published, 'sources', published_path)
    if not isinstance(sources, dict) or not all(isinstance(v, str) for v in sources.values()):
        raise NormsError(f'{published_path}.sources: expected a mapping of key: citation')
    lab_source = _require(gait_lab, 'source', gait_lab_path)
    if lab_source not in sources:
        raise NormsError(f'{gait_lab_path}.source: {lab_source!r} is not in '
                         f'{published_path}.sources')
    groups = _gait_lab_groups(gait_lab, gait_lab_path)
    quantities = {}
    for key, raw in _require(published, 'quantities', published_path).items():
        where = f'{published_path}.quantities.{key}'
        set_by = _require(raw, 'set_by', where)
        if set_by not in SET_BY:
            raise NormsError(f'{where}.set_by: {set_by!r}; allowed: {", ".join(SET_BY)}')
        scale = raw.get('scale')
        if scale not in SCALES:
            raise NormsError(f'{where}.scale: {scale!r}; allowed: height or none')
        series = []
        for index, entry in enumerate(_require(raw, 'series', where)):
            here = f'{where}.series[{index}]'
            if entry.get('from') == 'gait_lab':
                points = []
                for name, group in groups:
                    value = _require(group['scalars'], key,
                                     f'{gait_lab_path}.groups.{name}.scalars')
                    points.append(_point(dict(value, speed=group['speed']),
                                         f'{gait_lab_path}.groups.{name}.scalars.{key}'))
                series.append(Series(lab_source, tuple(points)))
                continue
            source = _require(entry, 'source', here)
            if source not in sources:
                raise NormsError(f'{here}.source: {source!r} is not in {published_path}.sources')
            points = tuple(_point(p, f'{here}.points[{i}]')
                           for i, p in enumerate(_require(entry, 'points', here)))
            if not points:
                raise NormsError(f'{here}.points: empty')
            speeds = [p.speed for p in points]
            if speeds != sorted(set(speeds)):
                raise NormsError(f'{here}.points: speeds {speeds} must rise strictly')
            series.append(Series(source, points, bool(entry.get('any_speed', False))))
        quantities[key] = Quantity(key, _require(raw, 'label', where),
                                   _require(raw, 'unit', where), set_by, scale, tuple(series))
    curves = {}
    for key, raw in _require(published, 'curves', published_path).items():
        where = f'{published_path}.curves.{key}'
        built = []
        for name, group in groups:
            data = _require(group['curves'], key, f'{gait_lab_path}.groups.{name}.curves')
            here = f'{gait_lab_path}.groups.{name}.curves.{key}'
            arrays = [np.array([_number(v, f'{here}.{part}') for v in _require(data, part, here)])
                      for part in ('mean', 'low', 'high')]
            if len({a.size for a in arrays}) != 1 or arrays[0].size < 2:
                raise NormsError(f'{here}: mean, low and high must have one equal length >= 2')
            if np.any(arrays[1] > arrays[0] + 1e-9) or np.any(arrays[2] < arrays[0] - 1e-9):
                raise NormsError(f'{here}: the band does not hold the mean everywhere')
            built.append(CurveGroup(name, float(group['speed']), int(data.get('n', 0)),
                                    np.linspace(0.0, 100.0, arrays[0].size), *arrays))
        scale = raw.get('scale')
        if scale not in SCALES:
            raise NormsError(f'{where}.scale: {scale!r}; allowed: height or none')
        curves[key] = Curve(key, _require(raw, 'label', where), _require(raw, 'x', where),
                            _require(raw, 'unit', where), scale, tuple(built))
    return Norms(dict(sources), quantities, curves)


@functools.lru_cache(maxsize=4)
def load_norms(published=PUBLISHED, gait_lab=GAIT_LAB) -> Norms:
    """Read and validate the norms files (the bundled ones by default)."""
    return parse_norms(_read(published), _read(gait_lab), str(published), str(gait_lab))
