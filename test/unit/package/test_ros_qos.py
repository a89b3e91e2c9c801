"""The one QoS adapter: contract Qos to rclpy and back, recorded offers, overrides (no DDS)."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy
from saddle_planner import session
from saddle_planner.bag.definitions import qos_dict
from saddle_planner.ros_qos import contract_qos, offered_qos, overridden_qos, profile
import yaml


def test_every_contract_qos_becomes_a_keep_last_profile_and_comes_back_unchanged():
    for topic in session.TOPICS:
        offered = profile(topic.qos)
        assert offered.history == HistoryPolicy.KEEP_LAST and offered.depth == topic.qos.depth
        assert contract_qos(offered) == topic.qos, topic.name
    latched = profile(session.LATCHED_QOS)
    assert latched.reliability == ReliabilityPolicy.RELIABLE
    assert latched.durability == DurabilityPolicy.TRANSIENT_LOCAL
    fast = profile(session.Qos(reliable=False, depth=3))
    assert fast.reliability == ReliabilityPolicy.BEST_EFFORT
    assert fast.durability == DurabilityPolicy.VOLATILE and fast.depth == 3


def test_a_topic_is_played_with_the_qos_its_offers_agree_on():
    offers = yaml.safe_dump([qos_dict(reliable=False, transient_local=True, depth=4)] * 2)
    played = offered_qos(offers)
    assert played.history == HistoryPolicy.KEEP_LAST and played.depth == 4
    assert played.reliability == ReliabilityPolicy.BEST_EFFORT
    assert played.durability == DurabilityPolicy.TRANSIENT_LOCAL
    numbers = yaml.safe_dump([{'history': 1, 'depth': 2, 'reliability': 1, 'durability': 2}])
    played = offered_qos(numbers)                    # older rosbag2 records policy numbers
    assert (played.history, played.depth) == (HistoryPolicy.KEEP_LAST, 2)
    assert played.reliability == ReliabilityPolicy.RELIABLE
    assert played.durability == DurabilityPolicy.VOLATILE


def test_without_usable_or_agreeing_offers_a_topic_is_played_reliable_volatile_keep_all():
    disagree = yaml.safe_dump([qos_dict(depth=1), qos_dict(depth=2)])
    for text in ('', None, '[unclosed', 'just text', '[]', '[1, 2]', disagree):
        played = offered_qos(text)
        assert played.history == HistoryPolicy.KEEP_ALL, text
        assert played.reliability == ReliabilityPolicy.RELIABLE
        assert played.durability == DurabilityPolicy.VOLATILE


def test_depth_zero_or_an_unknown_history_keeps_all_so_that_a_burst_is_not_overwritten():
    for offer in ({'history': 'keep_last', 'depth': 0}, {'history': 'unknown', 'depth': 5},
                  {'history': 'system_default', 'depth': 5}, {'depth': 5}):
        played = offered_qos(yaml.safe_dump([offer]))
        assert played.history == HistoryPolicy.KEEP_ALL, offer
        assert played.depth == (offer['depth'] or 10)


def test_an_override_replaces_only_the_policies_it_names():
    recorded = profile(session.SETPOINT_QOS)
    assert overridden_qos(recorded, {}) == recorded
    changed = overridden_qos(recorded, {'history': 'keep_all', 'reliability': 'best_effort'})
    assert changed.history == HistoryPolicy.KEEP_ALL
    assert changed.reliability == ReliabilityPolicy.BEST_EFFORT
    assert changed.depth == recorded.depth and changed.durability == recorded.durability
    deeper = overridden_qos(recorded, {'depth': 50, 'durability': 'transient_local'})
    assert deeper.depth == 50 and deeper.durability == DurabilityPolicy.TRANSIENT_LOCAL
