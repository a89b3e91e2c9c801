"""
The one QoS adapter: rclpy QoSProfiles from the session contract, from recorded offers, and back.

The node offers its topics with the contract's `Qos` (`profile`) and records in the session bag
what it offered, overrides included (`contract_qos`, which the session log turns into rosbag2's
offered_qos_profiles record); `replay` plays a topic with the QoS its recorded offers agree on
(`offered_qos`, ros2 bag play's rule) or with the policies of a `--qos-profile-overrides-path`
file (`overridden_qos`).
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
import yaml

from .session import Qos

#: Depth when the offers do not say (ros2 bag play's).
DEFAULT_DEPTH = 10


def profile(qos):
    """Return the rclpy QoSProfile of a session contract Qos (history keep-last)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=qos.depth,
                      reliability=(ReliabilityPolicy.RELIABLE if qos.reliable
                                   else ReliabilityPolicy.BEST_EFFORT),
                      durability=(DurabilityPolicy.TRANSIENT_LOCAL if qos.transient_local
                                  else DurabilityPolicy.VOLATILE))


def contract_qos(qos_profile):
    """Return the session contract Qos of an rclpy QoSProfile (what a bag records of it)."""
    return Qos(reliable=qos_profile.reliability == ReliabilityPolicy.RELIABLE,
               depth=qos_profile.depth,
               transient_local=qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL)


def _policy(kind, value):
    """Return the rclpy QoS policy `kind` of a recorded value (a short name or a number)."""
    try:
        return kind(value) if isinstance(value, int) else kind.get_from_short_key(value)
    except (KeyError, ValueError, TypeError, AttributeError):
        return None


def offered_qos(text):
    """Return the QoS to play a topic with, from its recorded offers (ros2 bag play's rule)."""
    # No (usable) offers: reliable and volatile as ros2 bag play, but keep-all rather than
    # depth 10, so that a burst recorded at one instant is not overwritten before delivery.
    fallback = QoSProfile(depth=DEFAULT_DEPTH, history=HistoryPolicy.KEEP_ALL,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
    try:
        offers = yaml.safe_load(text) if text else None
    except yaml.YAMLError:
        return fallback
    if not isinstance(offers, list) or not offers or \
            not all(isinstance(offer, dict) for offer in offers):
        return fallback
    keys = {(_policy(HistoryPolicy, offer.get('history')),
             _policy(ReliabilityPolicy, offer.get('reliability')),
             _policy(DurabilityPolicy, offer.get('durability')),
             offer.get('depth', DEFAULT_DEPTH))
            for offer in offers}
    if len(keys) != 1:
        return fallback
    history, reliability, durability, depth = keys.pop()
    # History unknown or depth 0 (older rosbag2 records that): keep all, so that a burst of
    # messages recorded at one instant is delivered rather than overwritten.
    keep_all = history in (HistoryPolicy.KEEP_ALL, HistoryPolicy.UNKNOWN,
                           HistoryPolicy.SYSTEM_DEFAULT, None) or not depth
    return QoSProfile(
        depth=depth if isinstance(depth, int) and depth > 0 else DEFAULT_DEPTH,
        history=HistoryPolicy.KEEP_ALL if keep_all else HistoryPolicy.KEEP_LAST,
        reliability=(ReliabilityPolicy.BEST_EFFORT if reliability == ReliabilityPolicy.BEST_EFFORT
                     else ReliabilityPolicy.RELIABLE),
        durability=(DurabilityPolicy.TRANSIENT_LOCAL
                    if durability == DurabilityPolicy.TRANSIENT_LOCAL
                    else DurabilityPolicy.VOLATILE))


def overridden_qos(qos, policies):
    """Return `qos` with the policies of one topic's override applied (short names, depth)."""
    history = policies.get('history')
    return QoSProfile(
        history=HistoryPolicy.get_from_short_key(history) if history else qos.history,
        depth=policies.get('depth', qos.depth),
        reliability=(ReliabilityPolicy.get_from_short_key(policies['reliability'])
                     if 'reliability' in policies else qos.reliability),
        durability=(DurabilityPolicy.get_from_short_key(policies['durability'])
                    if 'durability' in policies else qos.durability))
