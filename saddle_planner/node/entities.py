"""
The node's rclpy entities, made from the session contract, and the one publish-and-log path.

Every topic of `session.TOPICS` becomes a Channel (the joint topics only with joints.enabled):
an out topic a lifecycle publisher, with QoS overrides where the contract allows them; an in
topic a subscription that calls the node's callback with its Channel and the message; a
bag-only topic just its resolved name. `Channel.publish_and_log` publishes (out topics) and
writes the same message, or the same CDR bytes, to the session log while one is open (logged
topics). A new output topic is a TopicSpec in session.py and the node's call of its channel.
"""

import functools

from rclpy.qos_overriding_options import QoSOverridingOptions

from .. import session
from ..ros_qos import contract_qos, profile
from ..session import message_class


class Channel:
    """One contract topic of the node: its rclpy entity, resolved name and offered QoS."""

    __slots__ = ('topic', 'entity', 'publisher', 'name', 'offered', 'log')

    def __init__(self, topic, entity, name, offered):
        self.topic, self.entity, self.name, self.offered = topic, entity, name, offered
        self.publisher = entity if topic.direction == 'out' else None
        self.log = None                 # the SessionLog while one is open and this is logged

    def publish_and_log(self, message, time_ns):
        """Publish `message` (a message or CDR bytes) and log it at `time_ns` (node clock, ns)."""
        publisher = self.publisher
        if publisher is not None:
            publisher.publish(message)
        log = self.log
        if log is not None:
            log.write(self.name, message, time_ns)


class Entities:
    """
    Every Channel of the contract, by TopicSpec, and the node's services.

    `callbacks`: {in TopicSpec: callback(channel, message)}; `services`: {name: (type,
    callback)}.
    """

    def __init__(self, node, callbacks, joints, services=()):
        self._node = node
        overrides = QoSOverridingOptions.with_default_policies()
        self.channels = {}
        for topic in session.TOPICS:
            if topic in session.JOINT_TOPICS and not joints:
                continue
            channel = self.channels[topic] = Channel(topic, None, None, topic.qos)
            if topic.direction == 'out':
                options = ({'qos_overriding_options': overrides}
                           if topic in session.OVERRIDABLE else {})
                channel.entity = channel.publisher = node.create_lifecycle_publisher(
                    message_class(topic.type_name), topic.name, profile(topic.qos), **options)
                channel.offered = contract_qos(channel.entity.qos_profile)  # overrides included
            elif topic.direction == 'in':
                channel.entity = node.create_subscription(
                    message_class(topic.type_name), topic.name,
                    functools.partial(callbacks[topic], channel), profile(topic.qos))
            channel.name = (channel.entity.topic_name if channel.entity is not None
                            else f'{node.get_fully_qualified_name()}/{topic.name[2:]}')  # bag only
        self.services = [node.create_service(kind, name, callback)
                         for name, (kind, callback) in dict(services).items()]

    def __getitem__(self, topic):
        """Return the Channel of a contract TopicSpec."""
        return self.channels[topic]

    def get(self, topic):
        """Return the Channel of a contract TopicSpec, or None if it was not made."""
        return self.channels.get(topic)

    def logged(self):
        """Return (resolved name, type name, offered session.Qos) of every logged topic."""
        return [(channel.name, topic.type_name, channel.offered)
                for topic, channel in self.channels.items() if topic.logged]

    def log_to(self, log):
        """Write every logged topic's messages to `log` from now on (None: to no log)."""
        for topic, channel in self.channels.items():
            channel.log = log if topic.logged else None

    def destroy(self):
        """Destroy every publisher, subscription and service made."""
        node = self._node
        for channel in self.channels.values():
            if channel.publisher is not None:
                node.destroy_lifecycle_publisher(channel.entity)
            elif channel.entity is not None:
                node.destroy_subscription(channel.entity)
        for service in self.services:
            node.destroy_service(service)
        self.channels, self.services = {}, []
