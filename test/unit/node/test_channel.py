"""The one publish-and-log path, on its own: a Channel with stand-ins for rclpy (no DDS)."""

from types import SimpleNamespace

from rclpy.serialization import serialize_message
from saddle_planner import session
from saddle_planner.node.entities import Channel
from saddle_planner.node.session_log import SessionLog
from std_msgs.msg import Float64


def session_log():
    """Return a real SessionLog whose writer process is a list: what it would queue."""
    log = SessionLog.__new__(SessionLog)
    log.queued = []
    log.writer = SimpleNamespace(write=lambda *item: log.queued.append(item))
    return log


def publisher():
    sent = []
    return SimpleNamespace(publish=sent.append, sent=sent)


def test_an_out_topic_is_published_and_while_a_log_is_open_logged_as_sent():
    out = publisher()
    channel = Channel(session.COM_SETPOINT, out, '/ns/com_setpoint', session.SETPOINT_QOS)
    channel.publish_and_log(b'cdr', 5)                    # no log yet: published only
    log = channel.log = session_log()
    channel.publish_and_log(b'cdr2', 6)
    assert out.sent == [b'cdr', b'cdr2']
    assert log.queued == [('/ns/com_setpoint', b'cdr2', 6)]        # bytes: logged as sent
    message = Float64(data=1.0)
    channel.publish_and_log(message, 7)                   # a message: serialised by the log
    assert out.sent[-1] is message
    assert log.queued[-1] == ('/ns/com_setpoint', serialize_message(message), 7)


def test_an_in_or_bag_only_topic_is_only_logged():
    subscription = SimpleNamespace(publish=None)
    for topic, entity in ((session.TARGET_SPEED, subscription), (session.APPLIED_COMMAND, None)):
        channel = Channel(topic, entity, f'/ns/{topic.last_name}', topic.qos)
        assert channel.publisher is None
        channel.publish_and_log(Float64(data=0.5), 9)     # nothing published, no log: nothing
        log = channel.log = session_log()
        channel.publish_and_log(Float64(data=0.7), 10)
        assert log.queued == [(f'/ns/{topic.last_name}', serialize_message(Float64(data=0.7)),
                               10)]
