"""
A step on demand: one step from rest in double support to rest in double support (issue 21).

At rest the feet stand flat, one step apart (or together), the CoM at rest midway between
their CoRs. A step shifts the CoM over the support foot, swings the other foot flat from where
it stands to where it lands, and brings the CoM to rest midway between the new feet: every
channel is a C2 ease (smootherstep) with zero velocity and acceleration at both ends, so any
sequence of such steps and rests is continuous in position and velocity (docs/model.md,
section 8, "Steps on demand"). The same segment opens the feet from standing (the swing foot
starts beside the support foot) and closes them (it lands beside it).
"""

import math

import numpy as np

from .step import (CHANNELS, COM_VX, COM_VY, COM_VZ, COM_X, COM_Y, COM_Z, CYCLE,
                   DOUBLE_SUPPORT, LEFT, LEFT_SUPPORT, LEFT_X, RIGHT_SUPPORT, RIGHT_X,
                   smootherstep, smootherstep_rate, SPEED, StepStart, STRAIGHT)
from .subject import SubjectParameters

#: Share of the way from the feet's midline to the support foot's CoR that the CoM sways over
#: single support (ours: 0.9, the bound that reading 9b keeps walking sway inside; a step from
#: rest has no momentum to carry the CoM over, so it is held over the support foot).
REST_SWAY = 0.9


def rest_height(subject: SubjectParameters, width: float, gap: float) -> float:
    """
    Return the CoM height at rest on flat feet `width` apart across and `gap` apart along x.

    The CoM is midway between the CoRs; the pendulum leg of standing (gait.standing_height)
    reaches the farther ankle, gap / 2 + d_xA from the CoM along x. gap 0 is standing.
    """
    leg = math.sqrt(subject.pendulum_length ** 2 - (width / 2.0) ** 2
                    - subject.ankle_cor_distance ** 2) - subject.ankle_height
    reach = gap / 2.0 + subject.ankle_cor_distance
    return subject.ankle_height + math.sqrt(leg ** 2 - reach ** 2)


class RestStep:
    """
    One step from rest to rest: the swing foot from `swing_from` to `swing_to` (x, y).

    `support_side` (LEFT/RIGHT) names the foot that stays at `support` (x, y); `duration` and
    `swing_time` (s) come from the subject's gait at the on-demand speed (planner.py), `speed`
    is that speed (the SPEED channel while the step plays). The interface is Step's where the
    planner and the legs use it: start, duration, kind ('rest'), subject, evaluate(tau), and
    a shape (STRAIGHT: a step on demand walks along the path's +x, it never turns).
    """

    kind = 'rest'
    shape = STRAIGHT

    def __init__(self, subject, time, support_side, support, swing_from, swing_to, duration,
                 swing_time, speed, heel_rise=0.0):
        if not 0.0 < swing_time < duration:
            raise ValueError(f'swing_time: {swing_time!r} s; allowed: between 0 and the '
                             f'duration {duration!r} s')
        self.subject, self.duration, self.speed = subject, float(duration), float(speed)
        #: Pitch (rad, toe down) the swing foot's heel rises to about its metatarsus by lift-off.
        self.heel_rise = float(heel_rise)
        self.support, self.swing_from, self.swing_to = support, swing_from, swing_to
        self.start = StepStart(float(time), support_side, support[0], support[1], swing_from[1])
        self.lift_time = (duration - swing_time) / 2.0
        self.land_time = self.lift_time + swing_time
        #: Length of the step: how far ahead of the support foot the swing foot lands (m).
        self.length = swing_to[0] - support[0]
        self.closes = self.length == 0.0
        #: How far along the path the next step's support foot (the one landing here) is from
        #: this step's (PlannedStep.end_pose: where the next step's path piece starts).
        self.travel = self.length
        (x0, y0), (x1, y1) = self._rest(swing_from), self._rest(swing_to)
        self._com = ((x0, x1), (y0, y1), (
            rest_height(subject, abs(support[1] - swing_from[1]), abs(support[0] - swing_from[0])),
            rest_height(subject, abs(support[1] - swing_to[1]), abs(support[0] - swing_to[0]))))
        self._sway = REST_SWAY * (support[1] - (y0 + y1) / 2.0)
        # In single support the CoM rises onto the support leg: to the height of standing
        # over that foot (the pendulum reaching its ankle alone, d_xA behind the CoR).
        z0, z1 = self._com[2]
        across = 2.0 * (1.0 - REST_SWAY) * abs(support[1] - (y0 + y1) / 2.0)
        self._rise = rest_height(subject, across, 0.0) - (z0 + z1) / 2.0

    def _rest(self, other):
        """Return the CoM (x, y) at rest on the support foot and a foot at `other`."""
        return (self.support[0] + other[0]) / 2.0, (self.support[1] + other[1]) / 2.0

    def grid_key(self):
        """Return what this step's grid, relative to its support foot, depends on."""
        x = self.support[0]
        return ('rest', self.subject, self.start.support_side, self.support[1],
                self.swing_from[0] - x, self.swing_from[1], self.swing_to[0] - x,
                self.swing_to[1], self.duration, self.lift_time, self.speed, self.heel_rise)

    def evaluate(self, tau):
        """All channels at sorted times `tau` (held at the ends outside [0, T]), and phase."""
        tau = np.clip(np.atleast_1d(np.asarray(tau, dtype=float)), 0.0, self.duration)
        T, t_lift, t_land = self.duration, self.lift_time, self.land_time
        w, w_rate = smootherstep(tau / T), smootherstep_rate(tau / T) / T
        values = np.zeros((tau.size, len(CHANNELS)))
        for position, rate, (a, b) in zip((COM_X, COM_Y, COM_Z), (COM_VX, COM_VY, COM_VZ),
                                          self._com):
            values[:, position] = a + (b - a) * w
            values[:, rate] = (b - a) * w_rate
        # The weight shift onto the support foot before lift-off and back after landing.
        up, down = tau / t_lift, (tau - t_land) / (T - t_land)
        shift = smootherstep(up) - smootherstep(down)
        shift_rate = smootherstep_rate(up) / t_lift - smootherstep_rate(down) / (T - t_land)
        values[:, COM_Y] += self._sway * shift
        values[:, COM_VY] += self._sway * shift_rate
        values[:, COM_Z] += self._rise * shift
        values[:, COM_VZ] += self._rise * shift_rate
        side = self.start.support_side
        support_column, swing_column = (LEFT_X, RIGHT_X) if side == LEFT else (RIGHT_X, LEFT_X)
        values[:, support_column:support_column + 2] = self.support
        # The swing foot's heel rises about the metatarsus until lift-off (a toe rocker, at rest
        # at both ends), then the foot swings from there and lands flat: its CoR eases to the
        # landing point, its pitch to 0, and its lowest point (the toe while pitched) rises to
        # the subject's swing clearance at mid-swing and back (zero rates at both ends).
        d = self.subject.foot_cor_distance
        ease = smootherstep((tau - t_lift) / (t_land - t_lift))
        rise = self.heel_rise * smootherstep(tau / t_lift)
        pitch = np.where(tau < t_lift, rise, self.heel_rise * (1.0 - ease))
        lift_x = self.swing_from[0] + d - d * math.cos(self.heel_rise)
        rocker_x = self.swing_from[0] + d - d * np.cos(pitch)
        values[:, swing_column] = np.where(tau < t_lift, rocker_x,
                                           lift_x + (self.swing_to[0] - lift_x) * ease)
        a, b = self.swing_from[1], self.swing_to[1]
        values[:, swing_column + 1] = a + (b - a) * ease
        lift = 16.0 * (ease * (1.0 - ease)) ** 2
        values[:, swing_column + 2] = self.subject.swing_clearance * lift + d * np.sin(pitch)
        values[:, swing_column + 3] = pitch
        values[:, SPEED] = np.where((tau > 0.0) & (tau < T), self.speed, 0.0)
        values[:, CYCLE] = (0.0 if side == LEFT else 0.5) + w / 2.0
        phase = np.full(tau.size, DOUBLE_SUPPORT, dtype=np.int8)
        phase[(tau >= t_lift) & (tau < t_land)] = LEFT_SUPPORT if side == LEFT else RIGHT_SUPPORT
        return values, phase

    def solve_weights(self, tau, swing_weight):
        """
        Return the pelvis solve's weight factors (left, right) at `tau` (legs.pelvis_pose).

        1 for the support leg; for the swinging one 1 at rest, easing (C2) to `swing_weight`
        by lift-off as the weight shifts off it, and back to 1 over the second half of the swing,
        so that the pelvis is not pulled after a leg that carries no weight.
        """
        tau = np.asarray(tau, dtype=float)
        middle = (self.lift_time + self.land_time) / 2.0
        air = (smootherstep(tau / self.lift_time)
               - smootherstep((tau - middle) / (self.land_time - middle)))
        swinging = 1.0 - (1.0 - swing_weight) * air
        support = np.ones_like(swinging)
        return (support, swinging) if self.start.support_side == LEFT else (swinging, support)
