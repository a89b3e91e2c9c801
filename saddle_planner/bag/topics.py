"""
What a bag records, without importing the MCAP library.

Its topics, and the error for a bag that cannot be created.

The node describes its session log with these before the writer process starts, so that a
planner with logging off runs where the `mcap` package is not installed.
"""

from .definitions import full_definition, qos_dict, type_hash


class BagError(OSError):
    """The bag cannot be created where asked."""


class Topic:
    """One recorded topic: name, type, the QoS it was offered with, and its definition."""

    def __init__(self, name, type_name, qos=None, schema=None, type_hash_text=None):
        self.name, self.type_name = name, type_name
        self.qos = qos or [qos_dict()]
        self.schema = schema        # the definition to store; None: the installed one
        #: RIHS01 hash; None: the installed type's (a copied topic keeps the one it had).
        self.type_hash = type_hash(type_name) if type_hash_text is None else type_hash_text
        self.count = 0

    def definition(self):
        """Return the full ros2msg text (bytes) to store with this topic."""
        return self.schema if self.schema is not None else full_definition(
            self.type_name).encode()

    def metadata(self):
        """Return the rosbag2 topic_metadata mapping."""
        return {'name': self.name, 'type': self.type_name, 'serialization_format': 'cdr',
                'offered_qos_profiles': self.qos, 'type_description_hash': self.type_hash}
