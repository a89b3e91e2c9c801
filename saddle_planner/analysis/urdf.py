"""
`gait urdf`: a URDF of a subject's leg model, for RViz or Foxglove to pose from joint_setpoints.

The legs are the model's (docs/model.md, section 6), joint for joint: hip abduction (about +x
for the left leg, -x for the right: positive moves the foot away from the midline), hip flexion
(about -y: positive swings the thigh forward), knee flexion (about +y: positive bends) and ankle
dorsiflexion (about -y: positive lifts the toes), with the segment lengths and range-of-motion
limits of the subject file; and the pelvis's three angles, the last three of joint_setpoints.
URDF forward kinematics equals `legs.leg_points` (1e-6 m, tested):

- The base link `pelvis` is at the pelvis centre (the midpoint of the hip joint centres),
  aligned with the heading (odom) frame. Actuated joints turn it as legs.hip_positions does,
  R_z(rotation) R_y(tilt) R_x(list): `pelvis_rotation` (about +z), `pelvis_tilt` (about +y),
  `pelvis_list` (about +x), in that order, to the link `pelvis_body`, which carries the hips
  at +-w/2 on its y axis.
- Hip flexion and abduction are relative to the pelvis, while the model's legs hang in the
  heading frame: thigh angle from vertical = hip_flexion - tilt, leg-plane roll = hip_abduction
  + side * list. So at each hip centre passive mimic joints turn back to the heading frame
  (`<side>_hip_counter_list`, `_tilt`, `_rotation`), `<side>_hip_list` turns by side * list
  about the abduction axis before the abduction, and `<side>_hip_tilt` by -tilt about the
  flexion axis before the flexion.
- The model keeps the foot level in roll (a 2-DOF ankle). A pitch-only ankle on a leg whose
  plane is rolled by alpha would roll the foot by alpha and move its sole point by up to a few
  mm, so passive mimic joints of zero length (`<side>_foot_level_1..8`, functions of the hip,
  knee and pelvis angles only) undo the leg plane's roll at the ankle; robot_state_publisher
  computes them.

The foot link's frame is at the ankle joint centre; `<side>_foot_cor` is the sole point midway
between heel and metatarsus (the foot setpoints' point), d_xA ahead of and d_zA below the ankle.
"""

import math
import re
from xml.sax.saxutils import quoteattr

from ..model.errors import InputError
from ..model.legs import DEFAULT_JOINT_NAMES, JOINTS, LegGeometry, LIMIT_KEYS, PELVIS_ANGLES

#: Placeholder actuator limits (URDF requires them; the planner knows no torques).
EFFORT, VELOCITY = 1000.0, 20.0
#: Range given to the pelvis joints (rad): far beyond any walk's.
PELVIS_LIMIT = math.pi / 4
COUNT = len(DEFAULT_JOINT_NAMES)


class UrdfError(InputError):
    """The joint names asked for cannot name the model's joints."""


def parse_names(text):
    """Split `--names` into the 11 joint names, checked as the node checks joints.names."""
    if text is None:
        return DEFAULT_JOINT_NAMES
    names = tuple(name.strip() for name in text.split(','))
    if len(names) != COUNT:
        raise UrdfError(f'--names: {len(names)} names; allowed: {COUNT}, in the order left hip '
                        f'flexion, hip abduction, knee flexion, ankle dorsiflexion, then right, '
                        f'then pelvis tilt, list, rotation')
    for name in names:
        if not name or not all(c.isalnum() or c in '_-./' for c in name):
            raise UrdfError(f'--names: {name[:40]!r}; allowed: letters, digits and _-./')
    if len(set(names)) != COUNT:
        raise UrdfError(f'--names: a name is given twice; allowed: {COUNT} distinct names')
    return names


def _number(value):
    return f'{value:.9g}'


def _vector(*values):
    return ' '.join(_number(v) for v in values)


def _visual(shape, xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0), colour='grey'):
    return (f'    <visual>\n      <origin xyz="{_vector(*xyz)}" rpy="{_vector(*rpy)}"/>\n'
            f'      <geometry>{shape}</geometry>\n      <material name="{colour}"/>\n'
            f'    </visual>\n')


def _link(name, visual=''):
    return f'  <link name={quoteattr(name)}>\n{visual}  </link>\n' if visual else \
        f'  <link name={quoteattr(name)}/>\n'


def _joint(name, kind, parent, child, xyz=(0.0, 0.0, 0.0), axis=None, limits=None, mimic=None):
    text = (f'  <joint name={quoteattr(name)} type="{kind}">\n'
            f'    <parent link={quoteattr(parent)}/>\n    <child link={quoteattr(child)}/>\n'
            f'    <origin xyz="{_vector(*xyz)}" rpy="0 0 0"/>\n')
    if axis is not None:
        text += f'    <axis xyz="{_vector(*axis)}"/>\n'
    if limits is not None:
        text += (f'    <limit lower="{_number(limits[0])}" upper="{_number(limits[1])}" '
                 f'effort="{_number(EFFORT)}" velocity="{_number(VELOCITY)}"/>\n')
    if mimic is not None:
        text += f'    <mimic joint={quoteattr(mimic[0])} multiplier="{_number(mimic[1])}"/>\n'
    return text + '  </joint>\n'


def leg_urdf(subject, names=DEFAULT_JOINT_NAMES):
    """Return the URDF text of the subject's legs (see the module docstring for the frames)."""
    geometry = LegGeometry.of(subject)
    h, d = subject.body_height, subject.foot_cor_distance
    half = geometry.hip_half_width
    robot = f'saddle_planner_{subject.name}'.replace(' ', '_')
    tilt, list_, rotation = names[PELVIS_ANGLES]
    pelvis_box = _visual(f'<box size="{_vector(0.06 * h, 2 * half, 0.04 * h)}"/>')
    parts = [f'<?xml version="1.0"?>\n<!-- The leg model of subject {subject.name!s} '
             f'(h = {h:g} m) by `gait urdf` (saddle_planner/analysis/urdf.py): joints named '
             f'and signed as joint_setpoints. -->\n<robot name={quoteattr(robot)}>\n',
             '  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>\n'
             '  <material name="left"><color rgba="0.12 0.47 0.71 1"/></material>\n'
             '  <material name="right"><color rgba="0.84 0.15 0.16 1"/></material>\n',
             _link('pelvis')]
    limits = (-PELVIS_LIMIT, PELVIS_LIMIT)
    parent = 'pelvis'
    for name, child, axis in ((rotation, 'pelvis_yawed', (0, 0, 1)),
                              (tilt, 'pelvis_tilted', (0, 1, 0)),
                              (list_, 'pelvis_body', (1, 0, 0))):
        parts.append(_link(child, pelvis_box if child == 'pelvis_body' else ''))
        parts.append(_joint(name, 'revolute', parent, child, axis=axis, limits=limits))
        parent = child
    for leg, (side, sign) in enumerate((('left', 1.0), ('right', -1.0))):
        joint = dict(zip(JOINTS, names[len(JOINTS) * leg:len(JOINTS) * (leg + 1)]))
        limits = {j: (getattr(subject, low), getattr(subject, high))
                  for j, (low, high) in zip(JOINTS, LIMIT_KEYS)}
        colour = side

        def chain(parent, origin, steps):
            """Append passive mimic joints of zero length after the first; return the last."""
            for child, axis, mimicked, multiplier in steps:
                parts.append(_link(child))
                parts.append(_joint(child, 'continuous', parent, child, origin, axis=axis,
                                    mimic=(mimicked, multiplier)))
                parent, origin = child, (0.0, 0.0, 0.0)
            return parent
        # Back to the heading frame at the hip centre (R_x(-list) R_y(-tilt) R_z(-rotation)),
        # then the leg plane's roll in it gains side * list.
        parent = chain('pelvis_body', (0.0, sign * half, 0.0), (
            (f'{side}_hip_counter_list', (1, 0, 0), list_, -1.0),
            (f'{side}_hip_counter_tilt', (0, 1, 0), tilt, -1.0),
            (f'{side}_hip_counter_rotation', (0, 0, 1), rotation, -1.0),
            (f'{side}_hip_list', (sign, 0, 0), list_, sign)))
        parts.append(_link(f'{side}_hip'))
        parts.append(_joint(joint['hip_abduction'], 'revolute', parent, f'{side}_hip',
                            axis=(sign, 0, 0), limits=limits['hip_abduction']))
        # The thigh's angle from the vertical is hip_flexion - tilt.
        parent = chain(f'{side}_hip', (0.0, 0.0, 0.0),
                       ((f'{side}_hip_tilt', (0, -1, 0), tilt, -1.0),))
        thigh = geometry.thigh
        parts.append(_link(f'{side}_thigh', _visual(
            f'<cylinder radius="{_number(0.035 * h)}" length="{_number(thigh)}"/>',
            (0.0, 0.0, -thigh / 2.0), colour=colour)))
        parts.append(_joint(joint['hip_flexion'], 'revolute', parent, f'{side}_thigh',
                            axis=(0, -1, 0), limits=limits['hip_flexion']))
        shank = geometry.shank
        parts.append(_link(f'{side}_shank', _visual(
            f'<cylinder radius="{_number(0.025 * h)}" length="{_number(shank)}"/>',
            (0.0, 0.0, -shank / 2.0), colour=colour)))
        parts.append(_joint(joint['knee_flexion'], 'revolute', f'{side}_thigh',
                            f'{side}_shank', (0.0, 0.0, -thigh), axis=(0, 1, 0),
                            limits=limits['knee_flexion']))
        # The level foot: R_y(a) R_x(-s alpha) R_y(-a) with a = flexion - tilt - knee (the
        # shank's lead) and alpha = abduction + s list (the leg plane's roll): in the heading
        # frame this is a turn about x through the ankle, undoing the leg plane's roll.
        level = ((joint['hip_flexion'], 1.0, (0, 1, 0)), (tilt, -1.0, (0, 1, 0)),
                 (joint['knee_flexion'], -1.0, (0, 1, 0)),
                 (joint['hip_abduction'], -1.0, (sign, 0, 0)), (list_, -sign, (sign, 0, 0)),
                 (joint['knee_flexion'], 1.0, (0, 1, 0)), (tilt, 1.0, (0, 1, 0)),
                 (joint['hip_flexion'], -1.0, (0, 1, 0)))
        parent = chain(f'{side}_shank', (0.0, 0.0, -shank), (
            (f'{side}_foot_level_{k}', axis, mimicked, multiplier)
            for k, (mimicked, multiplier, axis) in enumerate(level, start=1)))
        ahead, down = geometry.ankle_behind, geometry.ankle_height
        parts.append(_link(f'{side}_foot', _visual(
            f'<box size="{_vector(2.0 * d, 0.04 * h, 0.01 * h)}"/>',
            (ahead, 0.0, -down + 0.005 * h), colour=colour)))
        parts.append(_joint(joint['ankle_dorsiflexion'], 'revolute', parent, f'{side}_foot',
                            axis=(0, -1, 0), limits=limits['ankle_dorsiflexion']))
        parts.append(_link(f'{side}_foot_cor'))
        parts.append(_joint(f'{side}_foot_cor_joint', 'fixed', f'{side}_foot',
                            f'{side}_foot_cor', (ahead, 0.0, -down)))
    parts.append('</robot>\n')
    text = ''.join(parts)
    clash = sorted(set(names) & set(_internal_names(text)))
    if clash:
        raise UrdfError(f'--names: {", ".join(clash)}: the URDF names its own joints or links '
                        f'so; choose another name')
    return text


def _internal_names(text):
    """Names of the links and passive joints `leg_urdf` makes itself (not joint_setpoints')."""
    return (re.findall(r'<link name="([^"]+)"', text)
            + re.findall(r'<joint name="([^"]+)" type="(?:continuous|fixed)"', text))


def write_urdf(subject, path, names=DEFAULT_JOINT_NAMES):
    """Write the URDF to `path` (.urdf); return the number of joints named as the messages."""
    if not str(path).lower().endswith('.urdf'):
        raise UrdfError(f'--out {path}: allowed: a file name ending in .urdf')
    text = leg_urdf(subject, names)
    try:
        with open(path, 'w', encoding='utf-8') as stream:
            stream.write(text)
    except OSError as error:
        raise UrdfError(f'--out: cannot write {path}: {error.strerror}') from None
    return text
