"""
`gait replan`: re-run the planner on a session's recorded commands and compare its setpoints.

The bag holds the resolved parameters, each activation's time origin, every command the
planner took, at the time it took it, and every trigger of a step on demand with its verdict,
the length taken and the on-demand speed; fed the same, the planner reproduces the recorded
setpoints exactly (docs/model.md, section 4), so any deviation is real.
"""

import json
import math

from .. import session
from ..bag.reader import Bag, BagReadError, refuse_damaged
from ..bag.tools import decode, typed_topics
from ..model import StepPlanner
from ..model.frames import quaternion_pelvis, quaternion_pose
from ..model.legs import JOINT_ANGLES, PELVIS_ANGLES, PELVIS_CENTRE
from ..model.planner import REJECTED
from ..model.step import (COM_X, COM_YAW, LEFT_PITCH, LEFT_X, LEFT_YAW, RIGHT_PITCH, RIGHT_X,
                          RIGHT_YAW)
from ..settings import settings_from
from ..units import NS_PER_S, S_PER_NS

#: Each setpoint topic: its first position channel and its (pitch, yaw) channels (the CoM:
#: no pitch; PELVIS: the pelvis's tilt, list and rotation about the CoM's heading, compared as
#: angles_rad).
PELVIS = 'pelvis'
COLUMNS = {session.COM_SETPOINT.last_name: (COM_X, (None, COM_YAW)),
           session.LEFT_FOOT_SETPOINT.last_name: (LEFT_X, (LEFT_PITCH, LEFT_YAW)),
           session.RIGHT_FOOT_SETPOINT.last_name: (RIGHT_X, (RIGHT_PITCH, RIGHT_YAW)),
           session.PELVIS_SETPOINT.last_name: (PELVIS_CENTRE.start, PELVIS)}
#: Each logged command topic and the planner's method that took it.
TAKEN = {session.APPLIED_COMMAND: 'command', session.APPLIED_YAW_RATE: 'command_yaw_rate',
         session.APPLIED_SYMMETRY: 'set_symmetry', session.APPLIED_MODE: 'set_mode'}
#: The pelvis's angles in a row with joints.
PELVIS_COLUMNS = slice(JOINT_ANGLES.start + PELVIS_ANGLES.start,
                       JOINT_ANGLES.start + PELVIS_ANGLES.stop)
POSES = session.SETPOINTS + (session.PELVIS_SETPOINT,)


def replan(path):
    """Re-run the planner on a session's recorded commands; largest deviation per setpoint."""
    bag = Bag(path)
    refuse_damaged(bag, 'replan')
    if not bag.message_count:
        raise BagReadError(f'{path}: the bag holds no messages')
    record = bag.metadata.get('saddle_planner')
    if not record or 'parameters' not in record:
        raise BagReadError(f'{path}: not a saddle_planner session (no `saddle_planner` '
                           f'metadata with the parameters)')
    try:
        settings = settings_from(json.loads(record['parameters']))
    except (ValueError, KeyError, TypeError) as error:
        raise BagReadError(f'{path}: the recorded parameters cannot be used: {error}') from None
    planner = StepPlanner(settings.subject, settings.planner)
    topics = typed_topics(bag, (session.ACTIVATION, session.STEP_TRIGGER) + tuple(TAKEN) +
                          POSES)
    if not any(spec is session.ACTIVATION for spec, _ in topics.values()):
        raise BagReadError(f'{path}: no activation topic: not a saddle_planner session')
    worst = {spec.last_name: dict({'count': 0, 'position_m': 0.0},
                                  **({'angles_rad': 0.0} if spec is session.PELVIS_SETPOINT
                                     else {'pitch_rad': 0.0, 'yaw_rad': 0.0}))
             for spec, _ in topics.values() if spec in POSES}
    origin = None
    for topic, _, data, log_time, _ in bag.messages(set(topics)):
        spec, kind = topics[topic]
        message = decode(data, kind, topic, log_time)
        if spec is session.ACTIVATION:
            origin = message.sec * NS_PER_S + message.nanosec
        elif spec in TAKEN:
            getattr(planner, TAKEN[spec])(
                message.data, None if origin is None else (log_time - origin) * S_PER_NS)
        elif spec is session.STEP_TRIGGER:
            _trigger(planner, message, None if origin is None else (log_time - origin) * S_PER_NS)
        elif origin is not None:
            stamp = message.header.stamp.sec * NS_PER_S + message.header.stamp.nanosec
            row, _ = planner.sample((stamp - origin) * S_PER_NS)
            first, angle_columns = COLUMNS[spec.last_name]
            position = message.pose.position
            error = max(abs(position.x - row[first]), abs(position.y - row[first + 1]),
                        abs(position.z - row[first + 2]))
            entry = worst[spec.last_name]
            entry['count'] += 1
            entry['position_m'] = max(entry['position_m'], error)
            orientation = message.pose.orientation
            if angle_columns is PELVIS:
                angles = quaternion_pelvis(orientation.x, orientation.y, orientation.z,
                                           orientation.w)
                tilt, list_, rotation = row[PELVIS_COLUMNS]
                expected = (tilt, list_, rotation + row[COM_YAW])
                entry['angles_rad'] = max(entry['angles_rad'], max(
                    _angle(a - b) for a, b in zip(angles, expected)))
            else:
                pitch_column, yaw_column = angle_columns
                pitch, yaw = quaternion_pose(orientation.x, orientation.y, orientation.z,
                                             orientation.w)
                if pitch_column is not None:
                    entry['pitch_rad'] = max(entry['pitch_rad'],
                                             _angle(pitch - row[pitch_column]))
                entry['yaw_rad'] = max(entry['yaw_rad'], _angle(yaw - row[yaw_column]))
    if not any(entry['count'] for entry in worst.values()):
        raise BagReadError(f'{path}: no setpoints to compare')
    return worst


def _trigger(planner, status, now):
    """Feed a logged trigger back: the length the node's planner took, at its on-demand speed."""
    verdict, length, speed = session.logged_trigger(status)
    if verdict == REJECTED:
        return                              # a refused trigger changed nothing
    planner.set_on_demand(speed, True)      # queued ones were queued: the queue was on
    planner.trigger(length, now)


def _angle(difference):
    """Return the size of an angle difference (rad), wrapped to [0, pi]."""
    return abs(math.remainder(difference, math.tau))
