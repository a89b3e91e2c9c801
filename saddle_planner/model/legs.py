"""
The legs and pelvis under the planned CoM and feet: the pelvis pose and the joint angles.

Pure numpy, vectorised over samples. The paper has no legs. The pelvis is solved per sample so
that the knees follow the gait lab's (pelvis_pose); its hip joint centres are `hip_width / 2`
either side of its centre; thigh and shank are straight segments; the ankle joint is the
subject's (d_xA behind the foot CoR, d_zA above the sole). docs/model.md, section 6, gives the
equations and the sign of every angle.
"""

from dataclasses import dataclass
import math

import numpy as np

from .reference_gait import (REFERENCE_DOUBLE_SUPPORT_PCT, REFERENCE_KNEE, REFERENCE_LIST,
                             REFERENCE_SPEEDS, REFERENCE_STANCE_PCT, REFERENCE_TILT)
from .step import (CHANNELS, COM_VX, COM_X, COM_Y, COM_Z, CYCLE, hermite, LEFT_PITCH, LEFT_X,
                   LEFT_Y, LEFT_Z, RIGHT_PITCH, RIGHT_X, RIGHT_Y, RIGHT_Z, smootherstep)
from .stride import sample_steps

#: Joint order of every joint array here and of the node's messages (names: a parameter).
JOINTS = ('hip_flexion', 'hip_abduction', 'knee_flexion', 'ankle_dorsiflexion')
#: The pelvis's orientation, published after the legs' joints: tilt (anterior +, about y),
#: list (left side up +, about x) and rotation (right hip forward +, about z), in the heading
#: frame (docs/model.md, section 6).
PELVIS_JOINTS = ('pelvis_tilt', 'pelvis_list', 'pelvis_rotation')
DEFAULT_JOINT_NAMES = tuple(f'{side}_{joint}' for side in ('left', 'right')
                            for joint in JOINTS) + PELVIS_JOINTS
HIP_FLEXION, HIP_ABDUCTION, KNEE_FLEXION, ANKLE_DORSIFLEXION = range(4)
#: Angles per row: both legs' JOINTS (left, then right), then PELVIS_JOINTS.
ANGLE_COUNT = len(DEFAULT_JOINT_NAMES)
LEG_ANGLES = slice(0, 2 * len(JOINTS))
PELVIS_ANGLES = slice(LEG_ANGLES.stop, ANGLE_COUNT)
PELVIS_TILT, PELVIS_LIST, PELVIS_ROTATION = range(PELVIS_ANGLES.start, ANGLE_COUNT)
#: Subject limits of each joint: (name of the min key, name of the max key).
LIMIT_KEYS = tuple((f'{joint}_min', f'{joint}_max') for joint in JOINTS)


@dataclass(frozen=True)
class LegGeometry:
    """Lengths (m) of one subject's legs."""

    hip_drop: float
    hip_half_width: float
    thigh: float
    shank: float
    ankle_behind: float     # d_xA: ankle joint behind the foot CoR
    ankle_height: float     # d_zA: ankle joint above the sole

    @classmethod
    def of(cls, subject):
        """Build from a subject's ratios."""
        h = subject.body_height
        return cls(subject.hip_drop_ratio * h, subject.hip_width_ratio * h / 2.0,
                   subject.thigh_length_ratio * h, subject.shank_length_ratio * h,
                   subject.ankle_cor_distance, subject.ankle_height)

    @property
    def reach(self) -> float:
        """Hip to ankle with the knee straight (m)."""
        return self.thigh + self.shank


def _side_columns(side):
    return (LEFT_X, LEFT_Y, LEFT_Z, LEFT_PITCH) if side > 0 else \
        (RIGHT_X, RIGHT_Y, RIGHT_Z, RIGHT_PITCH)


def ankle_positions(geometry, x, y, z, pitch):
    """Ankle joint centres of feet whose CoR is at (x, y, z) with `pitch` (toe down +)."""
    c, s = np.cos(pitch), np.sin(pitch)
    # The ankle is at (-d_xA, 0, +d_zA) in the foot frame; R_y(pitch) maps it to the world.
    back, up = -geometry.ankle_behind, geometry.ankle_height
    return x + back * c + up * s, y, z - back * s + up * c


#: Pelvic rotation about the vertical: its amplitude per m/s of forward CoM speed (rad s/m),
#: 5.5 deg at 1.3 m/s (people turn the pelvis about +-4-6 deg at comfortable speed and more
#: when faster: Saunders, Inman & Eberhart 1953; Kerrigan et al. 2001), and the share of the
#: stride after a left-support step start at which the right hip leads most (right heel
#: strike, about u_HS / 2).
PELVIS_ROTATION_RATE = math.radians(5.5) / 1.3
PELVIS_ROTATION_PEAK = 0.175
#: The pelvis solve's weights (docs/model.md, section 6): a loaded leg counts 1, a swinging
#: leg SWING_WEIGHT (_solve_weight), rising back to 1 over the last LANDING_SPAN % of the cycle
#: before heel strike, the list's pull to its reference (the gait lab's list curve) LIST_WEIGHT.
#: Fitted with the lead below and the foot-pitch shape (step.py) to the bundled gait-lab joint
#: curves at 0.7, 1.3 and 1.6 m/s, with the list and the pelvis's surge scored too
#: (schreiber2019; scripts/fit_joint_curves.py).
SWING_WEIGHT = 0.082
LANDING_SPAN = 20.0
LIST_WEIGHT = 0.654
#: Least knee flexion (rad) the solve leaves a leg: it never asks for a locked knee; and the
#: softness (m) of the smooth minimum that keeps a hip within that reach.
KNEE_MIN_SOLVED = math.radians(3.0)
REACH_SOFTNESS = 0.003
#: Reference % per unit step phase at a step's ends (a step is half a cycle).
STEP_RATE = 50.0
#: Knee flexion (rad) the pelvis is solved for when standing: nearly straight, as people stand.
STANDING_KNEE = math.radians(5.0)
#: How far (over body height) the solved hips may move against the CoM from hip_drop.
PELVIS_SLACK_RATIO = 0.035
#: The pull of the pelvis's lead over the CoM (along x) to its target, per m^2.
LEAD_WEIGHT = 0.349
#: The lead's target: where the CoM will be LEAD_TIME (s) later, in single support; in double
#: support LEAD_DOUBLE_SUPPORT of that. The gait lab's hips pass over the stance ankle earlier
#: in the cycle than the saddle model's CoM does (its thighs and shanks lean less forward in
#: early stance); fitted as the weights above (scripts/fit_joint_curves.py).
LEAD_TIME = 0.0368
LEAD_DOUBLE_SUPPORT = 0.824


def pelvis_rotation(values):
    """
    Pelvis yaw (rad, + turns the right hip forward) of planner rows, from their cycle and vx.

    It follows the stride (cycle is continuous and wraps with the period of cos) with an
    amplitude proportional to the CoM's forward speed (0 standing; continuous as the CoM's
    velocity is, so the legs' angles and rates stay continuous), leading the hip of each leg
    forward as that leg lands (docs/model.md, section 6).
    """
    amplitude = PELVIS_ROTATION_RATE * values[:, COM_VX]
    return amplitude * np.cos(2.0 * math.pi * (values[:, CYCLE] - PELVIS_ROTATION_PEAK))


def reference_percent(values, heel_strike_phase, toe_off_phase):
    """
    Where in the reference gait cycle each leg is: (left %, right %) of planner rows.

    A step's three parts (support to heel strike, double support, support to step end) map onto
    the reference's events (heel strike 0 %, opposite toe-off, opposite heel strike 50 %,
    toe-off) by cubic Hermite pieces, C1 at the events; a step's ends map to fixed points of
    single stance at 50 % per step phase, so the reference time and its rate run on
    continuously across steps whatever their timing (docs/model.md, section 6).
    """
    cycle, vx = values[:, CYCLE], values[:, COM_VX]
    blend = _speed_blend(vx)
    stance = np.interp(blend, (0.0, 1.0), REFERENCE_STANCE_PCT)
    loading = np.interp(blend, (0.0, 1.0), REFERENCE_DOUBLE_SUPPORT_PCT) / 2.0
    middle = (loading + 50.0) / 2.0            # single stance's middle: where a step starts
    left_support = cycle < 0.5
    u = np.where(left_support, 2.0 * cycle, 2.0 * cycle - 1.0)
    knots_u = (np.zeros_like(u), np.broadcast_to(heel_strike_phase, u.shape),
               np.broadcast_to(toe_off_phase, u.shape), np.ones_like(u))
    support = _warp(u, knots_u, (middle, np.full_like(u, 50.0), stance, middle + 50.0))
    other = _warp(u, knots_u, (middle + 50.0, np.full_like(u, 100.0), loading + 100.0,
                               middle + 100.0)) % 100.0
    return np.where(left_support, support, other), np.where(left_support, other, support)


def _warp(u, knots_u, knots_p):
    """Monotone C1 cubic Hermite through (knots_u, knots_p), slope 50 at both step ends."""
    secants = [(knots_p[i + 1] - knots_p[i]) / (knots_u[i + 1] - knots_u[i]) for i in range(3)]
    slopes = [np.full_like(u, STEP_RATE)]
    for left, right in zip(secants, secants[1:]):
        slopes.append(np.minimum((left + right) / 2.0, 3.0 * np.minimum(left, right)))
    slopes.append(np.full_like(u, STEP_RATE))
    part = np.where(u < knots_u[1], 0, np.where(u < knots_u[2], 1, 2))
    out = np.empty_like(u)
    for i in range(3):
        chosen = part == i
        span = (knots_u[i + 1] - knots_u[i])[chosen]
        t = (u[chosen] - knots_u[i][chosen]) / span
        out[chosen] = hermite(t, knots_p[i][chosen], slopes[i][chosen] * span,
                              knots_p[i + 1][chosen], slopes[i + 1][chosen] * span)
    return out


def _speed_blend(vx):
    """0 at and below the comfortable reference group's speed, 1 at and above the fast one's."""
    low, high = REFERENCE_SPEEDS
    return smootherstep((vx - low) / (high - low))


def _catmull_rom(curves):
    """Return the samples and central-difference slopes (deg per sample) of periodic curves."""
    samples = np.asarray(curves, dtype=float)[:, :-1]   # the last sample repeats the first
    return samples, (np.roll(samples, -1, axis=1) - np.roll(samples, 1, axis=1)) / 2.0


_KNEE, _TILT, _LIST = (_catmull_rom(c) for c in (REFERENCE_KNEE, REFERENCE_TILT,
                                                 REFERENCE_LIST))


def _reference_curve(curve, blend, percent):
    """
    Return a reference curve (deg -> rad) at `percent`, blended between groups by speed.

    Catmull-Rom between the 2 % samples (periodic central-difference slopes, cubic Hermite
    pieces): C1, so that the joints' rates are continuous.
    """
    samples, slopes = curve
    count = samples.shape[1]
    position = np.mod(percent, 100.0) * (count / 100.0)
    index = np.minimum(position.astype(int), count - 1)
    following = index + 1
    following[following == count] = 0
    t = position - index
    both = hermite(t, samples[:, index], slopes[:, index], samples[:, following],
                   slopes[:, following])
    return np.radians(both[0] + (both[1] - both[0]) * blend)


def _solve_weight(percent, stance):
    """
    Return the pelvis solve's weight of a leg at reference `percent` (see SWING_WEIGHT).

    1 from heel strike to the opposite heel strike (50 %), easing to SWING_WEIGHT at toe-off as
    the leg unloads, rising back to 1 over the last LANDING_SPAN % before heel strike.
    """
    unloading = 1.0 - smootherstep((percent - 50.0) / (stance - 50.0))
    landing = smootherstep((percent - (100.0 - LANDING_SPAN)) / LANDING_SPAN)
    return SWING_WEIGHT + (1.0 - SWING_WEIGHT) * np.maximum(unloading, landing)


def _hip_offsets(geometry, yaw, tilt, roll, side):
    """Hip joint centre from the pelvis centre: R_z(yaw) R_y(tilt) R_x(roll) (0, side w/2, 0)."""
    half = side * geometry.hip_half_width
    across, up = half * np.cos(roll), half * np.sin(roll)
    forward, up = up * np.sin(tilt), up * np.cos(tilt)
    return (forward * np.cos(yaw) - across * np.sin(yaw),
            forward * np.sin(yaw) + across * np.cos(yaw), up)


def _leg_length(geometry, knee):
    """Hip to ankle (m) with the knee flexed by `knee` (rad)."""
    t, s = geometry.thigh, geometry.shank
    return np.sqrt(t * t + s * s + 2.0 * t * s * np.cos(knee))


def pelvis_pose(subject, values, events, geometry=None):
    """
    Solve the pelvis of planner rows: centre (n, 3) and (tilt, list, rotation) (n, 3), rad.

    Solved per sample (docs/model.md, section 6): the hip heights and the pelvis's lead over
    the CoM that bring each leg's knee nearest the reference gait's (weighted by
    _solve_weight), the list nearest its reference (LIST_WEIGHT) and the lead nearest its
    target (LEAD_WEIGHT, LEAD_TIME), linearised and solved twice; a hip beyond its leg's reach
    stays at the reach. Tilt follows its reference, rotation the law above. `events`: the steps'
    (heel-strike phase, toe-off phase, walking share), scalars or one per row (step_events);
    the walking share blends the targets from standing (0: both knees STANDING_KNEE, equal
    weights, level) to the gait's (1), so the pelvis is solved the same way standing too. A
    fourth element, if given, scales each leg's weight: (left, right), scalars or one per row
    (a step on demand lightens its swinging leg: on_demand.RestStep.solve_weights).
    """
    geometry = geometry or LegGeometry.of(subject)
    values = np.atleast_2d(values)
    vx = values[:, COM_VX]
    walking = np.broadcast_to(events[2], vx.shape)
    blend = _speed_blend(vx)
    stance = np.interp(blend, (0.0, 1.0), REFERENCE_STANCE_PCT)
    percents = reference_percent(values, events[0], events[1])
    yaw = pelvis_rotation(values)
    tilt = walking * _reference_curve(_TILT, blend, percents[0])
    list_reference = walking * _reference_curve(_LIST, blend, percents[0])
    ankles, offsets, lengths, weights = [], [], [], []
    for side, percent in ((1, percents[0]), (-1, percents[1])):
        ankles.append(ankle_positions(geometry, *(values[:, c] for c in _side_columns(side))))
        offsets.append(_hip_offsets(geometry, yaw, tilt, list_reference, side))
        knee = _reference_curve(_KNEE, blend, percent)
        lengths.append(_leg_length(geometry, STANDING_KNEE + walking * (knee - STANDING_KNEE)))
        weights.append((1.0 + walking * (_solve_weight(percent, stance) - 1.0))
                       * (events[3][len(weights)] if len(events) > 3 else 1.0))
    shortest = _leg_length(geometry, KNEE_MIN_SOLVED)
    d = 2.0 * geometry.hip_half_width * np.sin(list_reference) * np.cos(tilt)
    lead = np.zeros(len(values))
    # Single support: one leg's weight is always 1, so 1 - c_L c_R is the other's unloading
    # (0 in double support, 1 in mid-swing), smooth as the weights are.
    single = (1.0 - weights[0] * weights[1]) / (1.0 - SWING_WEIGHT)
    lead_target = walking * LEAD_TIME * vx * (
        LEAD_DOUBLE_SUPPORT + (1.0 - LEAD_DOUBLE_SUPPORT) * single)

    def heights(lead, length):
        """Hip height that gives each leg `length`, and its rate per unit of lead."""
        out = []
        for (ax, ay, az), (dx, dy, _) in zip(ankles, offsets):
            ahead = ax - values[:, COM_X] - lead - dx
            across = ahead ** 2 + (ay - values[:, COM_Y] - dy) ** 2
            vertical = np.sqrt(np.maximum(length[len(out)] ** 2 - across, 1e-6))
            out.append((az + vertical, ahead / vertical))
        return out
    for _ in range(2):
        (n_l, g_l), (n_r, g_r) = heights(lead, lengths)
        # Normal equations of c_L (z_L - n_L - g_L e)^2 + c_R (z_R - n_R - g_R e)^2
        # + LIST_WEIGHT (z_L - z_R - d)^2 + LEAD_WEIGHT (lead + e - target)^2 in (z_L, z_R, e).
        c_l, c_r, lam = weights[0], weights[1], LIST_WEIGHT
        # Eliminate the hips (a 2x2 solve in closed form), then solve for the lead's step.
        det = c_l * c_r + lam * (c_l + c_r)
        b_l, b_r = c_l * n_l + lam * d, c_r * n_r - lam * d
        k_l, k_r = c_l * g_l, c_r * g_r
        z_l0 = ((c_r + lam) * b_l + lam * b_r) / det
        z_r0 = (lam * b_l + (c_l + lam) * b_r) / det
        w_l = ((c_r + lam) * k_l + lam * k_r) / det
        w_r = (lam * k_l + (c_l + lam) * k_r) / det
        step = ((-k_l * n_l - k_r * n_r - LEAD_WEIGHT * (lead - lead_target)
                 + k_l * z_l0 + k_r * z_r0)
                / (k_l * g_l + k_r * g_r + LEAD_WEIGHT - k_l * w_l - k_r * w_r))
        z_l, z_r = z_l0 + w_l * step, z_r0 + w_r * step
        lead = lead + step
    # A hip above its leg's reach stays below the reach: a smooth minimum (C-infinity, at most
    # REACH_SOFTNESS ln 2 below the plain one), so the joints' rates stay continuous.
    (high_l, _), (high_r, _) = heights(lead, (shortest, shortest))
    z_l = high_l - REACH_SOFTNESS * np.logaddexp(0.0, (high_l - z_l) / REACH_SOFTNESS)
    z_r = high_r - REACH_SOFTNESS * np.logaddexp(0.0, (high_r - z_r) / REACH_SOFTNESS)
    roll = np.arcsin(np.clip((z_l - z_r) / (2.0 * geometry.hip_half_width * np.cos(tilt)),
                             -1.0, 1.0))
    centre = np.stack([values[:, COM_X] + lead, values[:, COM_Y],
                       (z_l + z_r) / 2.0], axis=1)
    return centre, np.stack([tilt, roll, yaw], axis=1)


def hip_positions(geometry, centre, pelvis_angles, side):
    """Hip joint centre of the leg on `side` (+1 left, -1 right) of a pelvis pose."""
    tilt, roll, yaw = pelvis_angles.T
    dx, dy, dz = _hip_offsets(geometry, yaw, tilt, roll, side)
    return centre[:, 0] + dx, centre[:, 1] + dy, centre[:, 2] + dz


def leg_angles(subject, values, events, geometry=None):
    """
    Joint angles (n, 11), each leg's excess (n, 2) and the pelvis centre (n, 3).

    `values`: planner rows (n, >= 16, see step.CHANNELS); `events` as pelvis_pose. Angles:
    JOINTS for the left leg, then the right, then PELVIS_JOINTS. Hip flexion and abduction are
    the thigh's relative to the pelvis, as gait labs give them (docs/model.md, section 6). The
    excess is how much further the ankle is from the hip than thigh + shank (m; <= 0 where the
    leg reaches); where it is positive the knee is reported straight and the leg pointed at the
    ankle.
    """
    geometry = geometry or LegGeometry.of(subject)
    values = np.atleast_2d(values)
    centre, pelvis = pelvis_pose(subject, values, events, geometry)
    angles = np.empty((values.shape[0], ANGLE_COUNT))
    excess = np.empty((values.shape[0], 2))
    thigh, shank = geometry.thigh, geometry.shank
    for leg, side in enumerate((1, -1)):
        x, y, z, pitch = (values[:, c] for c in _side_columns(side))
        ax, ay, az = ankle_positions(geometry, x, y, z, pitch)
        hx, hy, hz = hip_positions(geometry, centre, pelvis, side)
        rx, ry, rz = ax - hx, ay - hy, az - hz
        # Abduction: the leg's plane turned about x away from the midline (+ for both legs).
        abduction = np.arctan2(side * ry, -rz)
        down = np.hypot(ry, rz)                 # in the leg's plane, pointing down
        length = np.hypot(rx, down)
        excess[:, leg] = length - geometry.reach
        reach = np.minimum(length, geometry.reach)
        cos_knee = (thigh * thigh + shank * shank - reach * reach) / (2.0 * thigh * shank)
        knee = math.pi - np.arccos(np.clip(cos_knee, -1.0, 1.0))
        cos_lead = (thigh * thigh + reach * reach - shank * shank) / (2.0 * thigh * reach)
        hip = np.arctan2(rx, down) + np.arccos(np.clip(cos_lead, -1.0, 1.0))
        shank_angle = hip - knee                # the ankle's lead over the knee, in the plane
        base = 4 * leg
        angles[:, base + HIP_FLEXION] = hip + pelvis[:, 0]
        angles[:, base + HIP_ABDUCTION] = abduction - side * pelvis[:, 1]
        angles[:, base + KNEE_FLEXION] = knee
        angles[:, base + ANKLE_DORSIFLEXION] = -pitch - shank_angle
    angles[:, PELVIS_ANGLES] = pelvis
    return angles, excess, centre


def leg_points(subject, centre, angles, geometry=None):
    """
    Forward kinematics: hip, knee, ankle and foot CoR of each leg from the pelvis and joints.

    `centre`: pelvis centres (n, 3); `angles`: (n, 11) as leg_angles. Returns {'left_hip':
    (n, 3), 'left_knee', 'left_ankle', 'left_foot', 'left_pitch', 'right_...'}; the foot's
    pitch is the shank's in-plane angle less the dorsiflexion (the foot kept level in roll,
    docs/model.md section 6).
    """
    geometry = geometry or LegGeometry.of(subject)
    centre, angles = np.atleast_2d(centre), np.atleast_2d(angles)
    pelvis = angles[:, PELVIS_ANGLES]
    points = {}
    for leg, (side, name) in enumerate(((1, 'left'), (-1, 'right'))):
        base = 4 * leg
        hip, abduction, knee, ankle = (angles[:, base + j] for j in range(4))
        hip = hip - pelvis[:, 0]                    # the thigh's lead against the vertical
        abduction = abduction + side * pelvis[:, 1]  # the leg plane's turn in the world
        origin = np.stack(hip_positions(geometry, centre, pelvis, side), axis=1)

        def in_plane(angle, length):
            # (sin a, 0, -cos a) turned by the abduction about x, away from the midline.
            forward, down = length * np.sin(angle), length * np.cos(angle)
            return np.stack([forward, side * down * np.sin(abduction),
                             -down * np.cos(abduction)], axis=1)
        knee_point = origin + in_plane(hip, geometry.thigh)
        shank_angle = hip - knee
        ankle_point = knee_point + in_plane(shank_angle, geometry.shank)
        pitch = -ankle - shank_angle
        zero = np.zeros_like(pitch)
        foot = ankle_point - np.stack(ankle_positions(geometry, zero, zero, zero, pitch), axis=1)
        points.update({f'{name}_hip': origin, f'{name}_knee': knee_point,
                       f'{name}_ankle': ankle_point, f'{name}_foot': foot,
                       f'{name}_pitch': pitch})
    return points


def limit_violations(subject, angles, excess, tolerance=1e-9):
    """
    Say what the legs cannot do in these samples: a list of reasons (empty when they can).

    A leg that would have to be longer than thigh + shank, or a joint outside the subject's
    range of motion (subject.<joint>_min / _max), gives one reason each with the worst value.
    """
    reasons = []
    for leg, side in enumerate(('left', 'right')):
        worst = float(np.max(excess[:, leg]))
        if worst > tolerance:
            reasons.append(f'the {side} leg would have to be {1000.0 * worst:.1f} mm longer than '
                           f'thigh + shank ({LegGeometry.of(subject).reach:.3f} m)')
        for joint, (low_key, high_key) in zip(JOINTS, LIMIT_KEYS):
            column = angles[:, 4 * leg + JOINTS.index(joint)]
            low, high = getattr(subject, low_key), getattr(subject, high_key)
            if column.min() < low - tolerance:
                reasons.append(f'{side} {joint.replace("_", " ")} {math.degrees(column.min()):.1f}'
                               f' deg is below subject.{low_key} ({math.degrees(low):.1f} deg)')
            if column.max() > high + tolerance:
                reasons.append(f'{side} {joint.replace("_", " ")} {math.degrees(column.max()):.1f}'
                               f' deg is above subject.{high_key} ({math.degrees(high):.1f} deg)')
    return reasons


#: Samples per step when a speed's legs are checked (feasibility).
CHECK_SAMPLES = 120


#: Events of rows that stand: walking share 0 (the timing is then unused).
STANDING_EVENTS = (0.5, 0.75, 0.0)
#: The swinging leg's weight in the pelvis solve of a step on demand, lighter than walking's
#: SWING_WEIGHT: from rest the CoM shifts quasi-statically over the support foot, and a heavier
#: swinging leg pulls the pelvis down on its side (list -11.2 deg at the default step with
#: walking's former 0.26, -6.4 with 0.02; docs/model.md 8.4).
REST_SWING_WEIGHT = 0.02


def step_events(step, tau):
    """
    Return the events (pelvis_pose) of a step at times `tau`: its timing and walking share.

    The share eases in over a start step and out over a stop step (smootherstep of tau / T,
    C2 at both ends), so that the pelvis leaves and reaches its standing pose at a walk. A
    step on demand (on_demand.RestStep, kind 'rest') is solved as standing throughout (it
    starts and ends at rest), but for its swinging leg's weight, which eases down to
    REST_SWING_WEIGHT while the foot is in the air and back, as in walking.
    """
    if step.kind == 'rest':
        return STANDING_EVENTS + (step.solve_weights(tau, REST_SWING_WEIGHT),)
    ease = smootherstep(np.asarray(tau, dtype=float) / step.duration)
    share = ease if step.kind == 'start' else 1.0 - ease if step.kind == 'stop' else 1.0
    return step.heel_strike_phase, step.toe_off_phase, share


def step_limits(step):
    """Say what the legs cannot do over one planned step: a list of reasons (empty: they can)."""
    times = np.linspace(0.0, step.duration, CHECK_SAMPLES)
    values, _ = step.evaluate(times)
    angles, excess, centre = leg_angles(step.subject, values, step_events(step, times))
    return (limit_violations(step.subject, angles, excess)
            + pelvis_violations(step.subject, values, centre))


def pelvis_violations(subject, values, centre):
    """
    Say where the solved pelvis leaves the body: a list of reasons (empty when it stays).

    The hips may move against the CoM (the legs' own motion moves the body's CoM against the
    pelvis) by at most PELVIS_SLACK_RATIO h from their standing hip_drop below it.
    """
    geometry = LegGeometry.of(subject)
    deviation = centre[:, 2] - values[:, COM_Z] + geometry.hip_drop
    allowed = PELVIS_SLACK_RATIO * subject.body_height
    worst = float(deviation[np.argmax(np.abs(deviation))])
    if abs(worst) <= allowed:
        return []
    return [f'the pelvis would have to sit {1000.0 * abs(worst):.0f} mm '
            f'{"above" if worst > 0 else "below"} its standing height under the CoM '
            f'(subject.hip_drop_ratio; allowed {1000.0 * allowed:.0f} mm: legs too short or '
            f'too long for this gait)']


#: Planner rows with joints: step.CHANNELS, the pelvis centre, the 11 angles, their 11 rates.
PELVIS_CENTRE = slice(len(CHANNELS), len(CHANNELS) + 3)
JOINT_ANGLES = slice(PELVIS_CENTRE.stop, PELVIS_CENTRE.stop + ANGLE_COUNT)
JOINT_VELOCITIES = slice(JOINT_ANGLES.stop, JOINT_ANGLES.stop + ANGLE_COUNT)
ROW_WITH_JOINTS = JOINT_VELOCITIES.stop
#: Time step of the central differences that give joint velocities (s).
VELOCITY_STEP = 1e-5


def evaluate_with_joints(step, times):
    """
    Rows with joints (n, ROW_WITH_JOINTS) and phase codes of a step at sorted `times`.

    Velocities: on three or more samples, second-order differences of the angles over the
    samples themselves (np.gradient, one-sided at the ends; the planner's grid is 1 kHz or
    finer in time than the joints move: O(h^2), about 1e-3 rad/s); on fewer, central
    differences VELOCITY_STEP either side. One evaluation and one inverse kinematics either
    way.
    """
    times = np.asarray(times, dtype=float)
    count = len(times)
    if count >= 3 and np.all(np.diff(times) > 0.0):
        values, phase = step.evaluate(times)
        angles, _, centre = leg_angles(step.subject, values, step_events(step, times))
        rates = np.gradient(angles, times, axis=0, edge_order=2)
        return np.hstack([values, centre, angles, rates]), phase
    later = np.minimum(times + VELOCITY_STEP, step.duration)
    earlier = np.maximum(times - VELOCITY_STEP, 0.0)
    together = np.concatenate((times, later, earlier))
    order = np.argsort(together, kind='stable')
    rows, codes = step.evaluate(together[order])
    values, phase = np.empty_like(rows), np.empty_like(codes)
    values[order], phase[order] = rows, codes
    angles, _, centre = leg_angles(step.subject, values, step_events(step, together))
    rates = (angles[count:2 * count] - angles[2 * count:]) / (later - earlier)[:, None]
    return np.hstack([values[:count], centre[:count], angles[:count], rates]), phase[:count]


def leg_excess(subject, rows, geometry=None):
    """How much further each ankle is from its hip than thigh + shank (n, 2), of joint rows."""
    geometry = geometry or LegGeometry.of(subject)
    centre, pelvis = rows[:, PELVIS_CENTRE], rows[:, JOINT_ANGLES][:, PELVIS_ANGLES]
    excess = np.empty((rows.shape[0], 2))
    for leg, side in enumerate((1, -1)):
        ankle = ankle_positions(geometry, *(rows[:, c] for c in _side_columns(side)))
        hip = hip_positions(geometry, centre, pelvis, side)
        excess[:, leg] = np.sqrt(sum((a - h) ** 2 for a, h in zip(ankle, hip))) - geometry.reach
    return excess


def sample_joints(steps, times):
    """Rows with joints and phase codes of consecutive steps at sorted world times in them."""
    return sample_steps(steps, times, evaluate_with_joints, ROW_WITH_JOINTS)
