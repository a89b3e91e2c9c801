"""
What the node sends from its plan: each tick's setpoints, the joint trajectory, the visuals.

No rclpy: the messages go out through the contract's Channels (entities.py), which publish and
log them. Every tick: the CoM and feet PoseStamped (and with joints the JointState and pelvis
pose) as CDR bytes (fast_cdr.py, no message objects in the tick), gait_phase when it changes,
gait_cycle every `cycle_every` ticks (reused messages). At each step start and when a command
changes the next step: the joint trajectory of the rest of this segment and all of the next.
On the housekeeping timer: the planned CoM path and markers of the feet and CoM.
"""

from std_msgs.msg import Float64, UInt8

from .fast_cdr import JointStateCdr, JointTrajectoryCdr, SetpointsCdr
from .messages import gait_markers, planned_path, trajectory_points
from .. import session
from ..model.legs import JOINT_ANGLES, JOINT_VELOCITIES
from ..model.step import CYCLE
from ..units import NS_PER_S


class SetpointStream:
    """The tick's and the trajectory's messages for the Channels of `entities`."""

    def __init__(self, entities, settings):
        channel = entities.get
        self._com, self._left, self._right = (channel(t) for t in session.SETPOINTS)
        self._phase, self._cycle = channel(session.GAIT_PHASE), channel(session.GAIT_CYCLE)
        self._joints, self._pelvis, self._trajectory = (
            channel(t) for t in (session.JOINT_SETPOINTS, session.PELVIS_SETPOINT,
                                 session.JOINT_TRAJECTORY))
        joints, names = settings.planner.joints, settings.joint_names
        self._path, self._markers = channel(session.PLANNED_PATH), channel(session.GAIT_MARKERS)
        self._frame_id, self._foot = settings.frame_id, settings.subject.foot_cor_distance
        self._setpoints = SetpointsCdr(settings.frame_id)
        self._joint_cdr = JointStateCdr(names) if joints else None
        self._trajectory_cdr = JointTrajectoryCdr(names) if joints else None
        self._phase_msg, self._cycle_msg = UInt8(), Float64()

    def tick(self, values, phase, run, ticks, now_ns):
        """Send one tick's messages of planner row `values` (a list) at node-clock `now_ns`."""
        sec, nanosec = divmod(now_ns, NS_PER_S)
        com, left, right = self._setpoints.serialize(values, sec, nanosec)
        self._com.publish_and_log(com, now_ns)
        self._left.publish_and_log(left, now_ns)
        self._right.publish_and_log(right, now_ns)
        joint_cdr = self._joint_cdr
        if joint_cdr is not None:                       # the pelvis is solved with the joints
            self._joints.publish_and_log(joint_cdr.serialize(
                sec, nanosec, values[JOINT_ANGLES], values[JOINT_VELOCITIES]), now_ns)
            self._pelvis.publish_and_log(self._setpoints.pelvis(values, sec, nanosec), now_ns)
        if phase != run.last_phase:
            self._phase_msg.data = phase
            self._phase.publish_and_log(self._phase_msg, now_ns)
            run.last_phase = phase
        if ticks % run.cycle_every == 0:
            self._cycle_msg.data = values[CYCLE]
            self._cycle.publish_and_log(self._cycle_msg, now_ns)
        run.row = values

    def trajectory(self, plan, run, now_ns):
        """Send the joint trajectory of `plan` from node-clock `now_ns` (without joints: none)."""
        channel = self._trajectory
        if channel is None or not channel.publisher.is_activated:
            return
        from_now, rows = trajectory_points(plan, run.plan_time(now_ns))
        sec, nanosec = divmod(now_ns, NS_PER_S)
        channel.publish_and_log(self._trajectory_cdr.serialize(
            sec, nanosec, from_now, rows[:, JOINT_ANGLES], rows[:, JOINT_VELOCITIES]), now_ns)

    def visuals(self, plan, run, stamp, now_ns):
        """Send the planned CoM path and (once a tick has run) the feet and CoM markers."""
        path = planned_path(plan, run.origin_ns, self._frame_id, stamp)
        self._path.publish_and_log(path, now_ns)        # logged too: Foxglove and RViz show it
        if run.row is not None:
            self._markers.publish_and_log(gait_markers(run.row, path.header, self._foot), now_ns)
