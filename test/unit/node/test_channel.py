"""The one publish-and-log path, on its own: a Channel with stand-ins for rclpy (no DDS)."""

from types import SimpleNamespace

from saddle_planner import session
from saddle_planner.node.entities import Channel
from std_msgs.msg import Float64


class Log:
    """A SessionLog stand-in: messages serialised by write(), bytes through writer.write()."""

    def __init__(self):
        self.messages, self.raw = [], []
        self.writer = SimpleNamespace(write=lambda *item: self.raw.append(item))

    def write(self, topic, message, time_ns):
        self.messages.append((topic, message, time_ns))


def publisher():
    sent = []
    return SimpleNamespace(publish=sent.append, sent=sent)


def test_an_out_topic_is_published_and_while_a_log_is_open_logged_as_sent():
    out = publisher()
    channel = Channel(session.COM_SETPOINT, out, '/ns/com_setpoint', session.SETPOINT_QOS)
    channel.publish_and_log(b'cdr', 5)                    # no log yet: published only
    log = channel.log = Log()
    channel.publish_and_log(b'cdr2', 6)
    assert out.sent == [b'cdr', b'cdr2']
    assert log.raw == [('/ns/com_setpoint', b'cdr2', 6)] and not log.messages
    message = Float64(data=1.0)
    channel.publish_and_log(message, 7)                   # a message: serialised by the log
    assert out.sent[-1] is message and log.messages == [('/ns/com_setpoint', message, 7)]


def test_an_in_or_bag_only_topic_is_only_logged():
    subscription = SimpleNamespace(publish=None)
    for topic, entity in ((session.TARGET_SPEED, subscription), (session.APPLIED_COMMAND, None)):
        channel = Channel(topic, entity, f'/ns/{topic.last_name}', topic.qos)
        assert channel.publisher is None
        channel.publish_and_log(Float64(data=0.5), 9)     # nothing published, no log: nothing
        log = channel.log = Log()
        channel.publish_and_log(Float64(data=0.7), 10)
        assert [(name, m.data, t) for name, m, t in log.messages] == [
            (f'/ns/{topic.last_name}', 0.7, 10)]
