"""
The node's outgoing messages, built from planner rows: message classes only, no rclpy.

The tick's own setpoints are CDR bytes (fast_cdr.py); these are built on the housekeeping timer
for visualisation and per step for joint controllers. Orientation comes from model/frames.py.
"""

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
import numpy as np
from visualization_msgs.msg import Marker, MarkerArray

from ..model import PlannedStep
from ..model.frames import pose_quaternion
from ..model.step import (COM_X, COM_YAW, LEFT_PITCH, LEFT_X, LEFT_YAW, RIGHT_PITCH, RIGHT_X,
                          RIGHT_YAW)
from ..units import NS_PER_S, S_PER_NS

#: Spacing of joint_trajectory points (s): a JointTrajectoryController interpolates between.
TRAJECTORY_SPACING = 0.01
#: Poses per planned step in planned_path (enough to draw it, few enough to send at 5 Hz).
PATH_POSES_PER_STEP = 25
FOOT_COLOURS = ((0.1, 0.4, 1.0), (1.0, 0.3, 0.1))      # left blue, right orange
COM_COLOUR = (0.1, 0.8, 0.2)


def pose_stamped(frame_id, stamp_ns, row, first, pitch=0.0, yaw=0.0):
    """Return a PoseStamped of the position at row[first:first + 3], pitched and turned."""
    pose = PoseStamped()
    pose.header.frame_id = frame_id
    pose.header.stamp.sec, pose.header.stamp.nanosec = divmod(int(stamp_ns), NS_PER_S)
    pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (
        float(row[first]), float(row[first + 1]), float(row[first + 2]))
    orientation = pose.pose.orientation
    orientation.x, orientation.y, orientation.z, orientation.w = pose_quaternion(
        float(pitch), float(yaw))
    return pose


def planned_path(plan, origin_ns, frame_id, stamp):
    """Return the CoM path of the step under way and the planned-ahead one, as a nav Path."""
    path = Path()
    path.header.frame_id = frame_id
    path.header.stamp = stamp
    for planned in (plan.current, plan.upcoming):
        if not isinstance(planned, PlannedStep):
            continue
        stride = max(1, len(planned.times) // PATH_POSES_PER_STEP)
        for tau, row in zip(planned.times[::stride], planned.values[::stride]):
            stamp_ns = origin_ns + (planned.start_time + tau) * NS_PER_S
            path.poses.append(pose_stamped(frame_id, stamp_ns, row, COM_X, yaw=row[COM_YAW]))
    return path


def gait_markers(row, header, foot_cor_distance):
    """Return the feet (boxes as long as the foot, pitched) and the CoM (a sphere) of a row."""
    markers = MarkerArray()
    for ident, (first, pitch, yaw, colour) in enumerate((
            (LEFT_X, row[LEFT_PITCH], row[LEFT_YAW], FOOT_COLOURS[0]),
            (RIGHT_X, row[RIGHT_PITCH], row[RIGHT_YAW], FOOT_COLOURS[1]),
            (COM_X, None, row[COM_YAW], COM_COLOUR))):
        marker = Marker()
        marker.header = header
        marker.ns, marker.id = 'saddle_planner', ident
        marker.type = Marker.CUBE if pitch is not None else Marker.SPHERE
        marker.action = Marker.ADD
        marker.pose = pose_stamped(header.frame_id, 0, row, first, pitch or 0.0, yaw).pose
        marker.scale.x, marker.scale.y, marker.scale.z = (
            (2.0 * foot_cor_distance, 0.09, 0.02) if pitch is not None else (0.08, 0.08, 0.08))
        marker.color.r, marker.color.g, marker.color.b = colour
        marker.color.a = 0.9
        markers.markers.append(marker)
    return markers


def _segment_times(segment, start):
    """Plan times of `segment` from `start` to its end, TRAJECTORY_SPACING apart."""
    if not isinstance(segment, PlannedStep):        # standing: its one pose
        return np.array([start])
    count = max(1, int(np.ceil((segment.end_time - start) / TRAJECTORY_SPACING)))
    return np.linspace(start, segment.end_time, count + 1)


def trajectory_points(plan, now):
    """
    Return (time from now in ns, rows) of the rest of the segment under way and all of the next.

    `now` is a plan time (s); points are TRAJECTORY_SPACING apart. Standing contributes one point
    (its pose). The node sends their joint columns as a JointTrajectory (fast_cdr.py).
    """
    current, upcoming = plan.current, plan.upcoming
    start = max(now, current.start_time)
    times = _segment_times(current, start)
    rows = current.lookup_many(times)
    if upcoming is not None:
        following = _segment_times(upcoming, max(upcoming.start_time, start))
        following = following[following > times[-1] + S_PER_NS]     # 1 ns after the last
        times = np.concatenate([times, following])
        rows = np.vstack([rows, upcoming.lookup_many(following)])
    return np.round(np.maximum(times - now, 0.0) * NS_PER_S).astype(np.int64), rows
