"""
Turning: a step's straight rows laid onto its piece of a curved walking path (docs/model.md 8).

A step is planned straight, in the path's unrolled coordinates: x is the arc length s along the
walking path (the line the CoM sways about) and y the lateral offset n from it, left +. Its
shape (step.StepShape) gives the path's curvature at the step's start and end, blended over
the step's CoM travel L by smootherstep; this module maps the rows onto that path, once per
planned grid (never per tick):

    kappa(s) = k0 + (k1 - k0) w(s / L),   theta(s) = k0 s + (k1 - k0) L W(s / L),
    P(s) = integral_0^s (cos theta, sin theta) ds,
    (s, n) -> P(s) + n N(s),   (s_dot, n_dot) -> (1 - kappa n) s_dot T(s) + n_dot N(s),

with w the smootherstep, W its integral, T = (cos theta, sin theta), N = (-sin theta,
cos theta), constant curvature outside [0, L]. The rows here are step-local (path start at the
origin, heading 0); `place` moves them rigidly to where the step's path piece begins.
"""

from dataclasses import replace
import math

import numpy as np

from .legs import PELVIS_CENTRE
from .step import (COM_VX, COM_VY, COM_X, COM_Y, COM_YAW, LEFT_X, LEFT_YAW, RIGHT_X,
                   RIGHT_YAW, smootherstep, smootherstep_integral)

#: Gauss-Legendre nodes and weights on [-1, 1] for the path integral over a step's blend:
#: theta is a degree-6 polynomial in s and turns by at most about 1 rad a step, so 12 nodes
#: integrate (cos theta, sin theta) to about 1e-13 m (test_turning).
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(12)
#: Each row's positions (x column; y follows) mapped with the path, and their headings.
FEET = ((LEFT_X, LEFT_YAW), (RIGHT_X, RIGHT_YAW))


def turning(shape) -> bool:
    """Return whether a step shape's path curves anywhere (a straight one maps to itself)."""
    return shape.curvature_start != 0.0 or shape.curvature_end != 0.0


def unrolled(shape):
    """Return `shape` without its curvature: the step its legs see (they are solved unrolled)."""
    return replace(shape, curvature_start=0.0, curvature_end=0.0)


def curvature(shape, length, s):
    """Return kappa (1/m) at step-local arc lengths `s` of a step whose CoM travels `length`."""
    k0, k1 = shape.curvature_start, shape.curvature_end
    return k0 + (k1 - k0) * smootherstep(np.asarray(s, dtype=float) / length)


def heading(shape, length, s):
    """Path heading theta (rad, 0 at the step's start) at step-local arc lengths `s`."""
    k0, k1 = shape.curvature_start, shape.curvature_end
    s = np.asarray(s, dtype=float)
    inside = np.clip(s, 0.0, length)
    beyond = s - inside
    return (k0 * inside + (k1 - k0) * length * smootherstep_integral(inside / length)
            + np.where(beyond < 0.0, k0, k1) * beyond)


def _arc(theta, kappa, run):
    """Displacement (dx, dy) along an arc of curvature `kappa` from heading `theta`, `run` long."""
    half = 0.5 * kappa * run
    chord = run * np.sinc(half / math.pi)       # sin(half) / half, 1 at half = 0
    return chord * np.cos(theta + half), chord * np.sin(theta + half)


def path(shape, length, s):
    """Return the path point (x, y) and heading at step-local arc lengths `s` (arrays)."""
    k0, k1 = shape.curvature_start, shape.curvature_end
    s = np.asarray(s, dtype=float)
    if k0 == k1:                                # one arc (or a line): closed form
        x, y = _arc(0.0, k0, s)
        return x, y, k0 * s
    inside = np.clip(s, 0.0, length)
    half = 0.5 * inside[..., None]
    theta = heading(shape, length, half * (_NODES + 1.0))
    x = half[..., 0] * (np.cos(theta) @ _WEIGHTS)
    y = half[..., 0] * (np.sin(theta) @ _WEIGHTS)
    theta_in = heading(shape, length, inside)
    beyond = s - inside
    dx, dy = _arc(theta_in, np.where(beyond < 0.0, k0, k1), beyond)
    return x + dx, y + dy, theta_in + np.where(beyond < 0.0, k0, k1) * beyond


def path_end(shape, length):
    """Return the path pose (x, y, heading) at the end of a step's piece, step-local."""
    x, y, theta = path(shape, length, np.array([length]))
    return float(x[0]), float(y[0]), float(theta[0])


def _map_points(values, column, shape, length):
    """Map the (s, n) positions of `column`, `column + 1` onto the path; return their heading."""
    x, y, theta = path(shape, length, values[:, column])
    n = values[:, column + 1]
    values[:, column] = x - n * np.sin(theta)
    values[:, column + 1] = y + n * np.cos(theta)
    return theta


def map_rows(values, shape, length, joints):
    """
    Lay step-local unrolled rows (CoM x from 0) onto the step's path piece, in place.

    CoM, feet and (with joints) pelvis positions move to P(s) + n N(s), the CoM velocity to
    (1 - kappa n) s_dot T + n_dot N, and the yaw channels take the heading at each one's own s.
    Heights, pitches, joint angles and rates stay the unrolled gait's.
    """
    s = values[:, COM_X].copy()
    along = (1.0 - curvature(shape, length, s) * values[:, COM_Y]) * values[:, COM_VX]
    across = values[:, COM_VY].copy()
    theta = _map_points(values, COM_X, shape, length)
    cos, sin = np.cos(theta), np.sin(theta)
    values[:, COM_VX] = along * cos - across * sin
    values[:, COM_VY] = along * sin + across * cos
    values[:, COM_YAW] = theta
    for column, yaw in FEET:
        values[:, yaw] = _map_points(values, column, shape, length)
    if joints:
        _map_points(values, PELVIS_CENTRE.start, shape, length)


def _position_columns(joints):
    return (COM_X, LEFT_X, RIGHT_X) + ((PELVIS_CENTRE.start,) if joints else ())


def place(values, pose, joints):
    """
    Move step-local rows (n, width) rigidly to path pose (x, y, heading), in place.

    At heading 0 this only adds x and y, so that straight walking keeps its numbers exactly.
    """
    x0, y0, theta = pose
    columns = _position_columns(joints)
    if theta == 0.0:
        for column in columns:
            values[:, column] += x0
            if y0 != 0.0:
                values[:, column + 1] += y0
        return
    cos, sin = math.cos(theta), math.sin(theta)
    for column in columns + (COM_VX,):
        x, y = values[:, column].copy(), values[:, column + 1].copy()
        offset = (0.0, 0.0) if column == COM_VX else (x0, y0)
        values[:, column] = cos * x - sin * y + offset[0]
        values[:, column + 1] = sin * x + cos * y + offset[1]
    for column in (COM_YAW, LEFT_YAW, RIGHT_YAW):
        values[:, column] += theta


def compose(pose, local):
    """Return the world pose of step-local pose `local` on a piece that starts at `pose`."""
    x0, y0, theta = pose
    x, y, heading_ = local
    cos, sin = math.cos(theta), math.sin(theta)
    return (x0 + cos * x - sin * y, y0 + sin * x + cos * y, theta + heading_)
