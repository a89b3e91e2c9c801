"""
Session bags written for tests without a node.

A planned walk as the node logs it (write_session_bag), and a bag chunked as the writer process
flushes it, to be damaged, with what each of its chunks holds (undamaged_session).
"""

import collections

from saddle_planner.bag.reader import Bag, chunk_header, chunk_records


def write_session_bag(directory, seconds=3.0, rate=100.0, topics=None):
    """Log a planned walk as the node logs it: setpoints, joints, cycle and phase (real MCAP)."""
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import serialize_message
    from saddle_planner import session
    from saddle_planner.bag.topics import Topic
    from saddle_planner.bag.writer_process import BagFiles
    from saddle_planner.model import SubjectParameters
    from saddle_planner.model.legs import DEFAULT_JOINT_NAMES, JOINT_ANGLES
    from saddle_planner.model.profiles import run_profile
    from saddle_planner.model.step import CYCLE
    from saddle_planner.node.fast_cdr import SetpointsCdr
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64, UInt8
    specs = topics or (session.COM_SETPOINT, session.LEFT_FOOT_SETPOINT,
                       session.RIGHT_FOOT_SETPOINT, session.JOINT_SETPOINTS,
                       session.PELVIS_SETPOINT, session.GAIT_CYCLE, session.GAIT_PHASE)
    pelvis = SetpointsCdr('')
    writer = BagFiles(directory, [Topic(f'/{spec.name}', spec.type_name) for spec in specs])
    times, values, phase, _, _ = run_profile(SubjectParameters(), [(0.0, 1.2)], rate, seconds)
    t0 = 1_700_000_000_000_000_000
    last_phase = None
    for t, row, code in zip(times, values, phase):
        stamp = t0 + int(round(t * 1e9))
        pose = PoseStamped()
        pose.header.stamp.sec, pose.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        messages = {}
        for spec, first in ((session.COM_SETPOINT, 0), (session.LEFT_FOOT_SETPOINT, 6),
                            (session.RIGHT_FOOT_SETPOINT, 10)):
            pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = \
                (float(v) for v in row[first:first + 3])
            messages[spec] = serialize_message(pose)
        joints = JointState(name=list(DEFAULT_JOINT_NAMES),
                            position=[float(v) for v in row[JOINT_ANGLES]])
        joints.header.stamp = pose.header.stamp
        messages[session.JOINT_SETPOINTS] = serialize_message(joints)
        messages[session.PELVIS_SETPOINT] = pelvis.pelvis(row.tolist(), *divmod(stamp, 10 ** 9))
        messages[session.GAIT_CYCLE] = serialize_message(Float64(data=float(row[CYCLE])))
        if code != last_phase:
            messages[session.GAIT_PHASE] = serialize_message(UInt8(data=int(code)))
            last_phase = code
        writer.write_batch([(f'/{spec.name}', data, stamp, stamp)
                            for spec, data in messages.items() if spec in specs])
    writer.close()
    assert not writer.error
    return directory


#: The bag written for damaging: RATE Hz poses and joints, SECONDS long, a chunk per CHUNK_S,
#: from log time T0.
RATE, SECONDS, CHUNK_S = 500, 10.0, 0.3
T0 = 1_700_000_000_000_000_000


def write_session(directory):
    """Write poses and joint states at RATE Hz, a chunk (a writer flush) per CHUNK_S."""
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import serialize_message
    from saddle_planner.bag.topics import Topic
    from saddle_planner.bag.writer_process import BagFiles
    from sensor_msgs.msg import JointState
    writer = BagFiles(directory, [Topic('/com_setpoint', 'geometry_msgs/msg/PoseStamped'),
                                  Topic('/joint_setpoints', 'sensor_msgs/msg/JointState')])
    pose, joints = PoseStamped(), JointState()
    joints.name = [f'joint_{k}' for k in range(8)]
    for i in range(int(SECONDS * RATE)):
        if i and i % int(CHUNK_S * RATE) == 0:
            writer.flush()              # as the writer process every flush_period
        stamp = T0 + i * 1_000_000_000 // RATE
        pose.header.stamp.sec, pose.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        pose.pose.position.x = i * 1e-3
        joints.header.stamp = pose.header.stamp
        joints.position = [i * 1e-3 + k for k in range(8)]
        writer.write_batch([('/com_setpoint', serialize_message(pose), stamp, stamp),
                            ('/joint_setpoints', serialize_message(joints), stamp, stamp)])
    writer.close()
    assert writer.written == 2 * SECONDS * RATE and not writer.error
    return directory / f'{directory.name}_0.mcap'


def undamaged_session(directory):
    """
    Write the session into `directory`; return its file, the file's bytes and its chunks.

    The chunks: [(offset, end, {(channel id, log_time)})] of every chunk, in file order.
    """
    path = write_session(directory)
    data = path.read_bytes()
    chunks, pos = [], data.find(b'\x06', 8)
    while pos >= 0:
        header = chunk_header(data, pos)
        if header is not None:
            messages = {(m.channel_id, m.log_time) for m in chunk_records(data, pos, header)
                        if hasattr(m, 'log_time')}
            chunks.append((pos, header.end, messages))
            pos = header.end
        pos = data.find(b'\x06', pos + 1)
    assert len(chunks) >= SECONDS / CHUNK_S - 1, len(chunks)
    return path, data, chunks


def messages_of(path):
    """Return a Counter of (topic, log_time) of every message a reader yields."""
    return collections.Counter((m[0], m[3]) for m in Bag(str(path)).messages())


def inside(chunks, index, fraction):
    """Return a byte offset `fraction` of the way into chunk `index`'s data."""
    offset, end, _ = chunks[index]
    return offset + 40 + int((end - offset - 40) * fraction)


def insert(data, offsets, what=b'\x00'):
    for offset in sorted(offsets, reverse=True):
        data[offset:offset] = what
    return data


# A mutation (unit/bag/test_bag_damage.py has them all) returns the damaged bytes and the
# indexes of the chunks it damaged.
def insert_one_byte(data, chunks):
    return insert(data, [inside(chunks, len(chunks) // 2, 0.5)]), [len(chunks) // 2]
