"""
The node's session log: which topics go into the bag, with what QoS and metadata.

The bag is written by a child process (bag/writer_process.py), off the tick thread's GIL.
"""

import json
import os
import time

from rclpy.serialization import serialize_message
import yaml

from .. import __version__
from ..bag.definitions import qos_dict
from ..bag.topics import BagError, Topic
from ..bag.writer_process import BagWriterProcess

MCAP_MISSING = ('log.enabled is true but the Python package {!r} is not installed: install it '
                'with rosdep (key mcap-ros2-support) or pip (mcap, which brings zstandard), or '
                'set log.enabled:=false')


def default_directory(now=None):
    """Return `saddle_planner_<YYYY_MM_DD-HH_MM_SS>` in the working directory, like rosbag2."""
    stamp = time.strftime('%Y_%m_%d-%H_%M_%S', time.localtime(now))
    base = os.path.abspath(f'saddle_planner_{stamp}')
    path, suffix = base, 1
    while os.path.exists(path):
        path, suffix = f'{base}_{suffix}', suffix + 1
    return path


def offered(qos):
    """Return the rosbag2 offered_qos_profiles record of a session contract Qos."""
    return [qos_dict(reliable=qos.reliable, transient_local=qos.transient_local,
                     depth=qos.depth)]


def check_mcap():
    """Raise BagError naming the package if mcap (or its zstandard) is not installed."""
    try:
        import mcap  # noqa: F401 (only when logging: it has no apt package)
        import zstandard  # noqa: F401 (mcap's, and the writer's compression)
    except ImportError as missing:
        raise BagError(MCAP_MISSING.format(missing.name)) from None


class SessionLog:
    """A bag writer process set up for the planner node's topics."""

    def __init__(self, settings, parameters, entities):
        """
        Set up the bag for these topics.

        `entities`: [(resolved name, type name, session.Qos as offered)] of every logged topic
        (the session contract's, entities.Entities.logged).
        """
        check_mcap()
        options = settings.log
        directory = options.directory or default_directory()
        topics = [Topic(name, type_name, offered(qos)) for name, type_name, qos in entities]
        subject = settings.subject.as_dict()
        custom = {'saddle_planner.version': __version__,
                  'saddle_planner.subject': yaml.safe_dump(subject, sort_keys=False),
                  'saddle_planner.parameters': json.dumps(parameters, sort_keys=True)}
        record = {'version': __version__, 'subject': subject['name'],
                  'parameters': json.dumps(parameters, sort_keys=True)}
        self.writer = BagWriterProcess(directory, topics, custom_data=custom,
                                       mcap_metadata={'saddle_planner': record},
                                       max_bag_size=options.max_bag_size,
                                       max_bag_duration=options.max_bag_duration,
                                       flush_period=options.flush_period)
        self.directory = self.writer.directory

    def write(self, topic, message, time_ns):
        """Queue one message, or its CDR bytes as published (log and publish time `time_ns`)."""
        data = message if isinstance(message, bytes) else serialize_message(message)
        self.writer.write(topic, data, time_ns)

    def close(self):
        """Finish the bag: index, final metadata."""
        self.writer.close()
