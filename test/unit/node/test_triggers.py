"""A trigger's log record: what the node writes and what gait replan reads back (no DDS)."""

import math

from rclpy.serialization import deserialize_message, serialize_message
from saddle_planner.model.planner import CLAMPED, REJECTED, TriggerResult
from saddle_planner.node.triggers import refusal, trigger_status
from saddle_planner.session import logged_trigger, message_class, STEP_TRIGGER


def round_trip(status):
    kind = message_class(STEP_TRIGGER.type_name)
    return deserialize_message(serialize_message(status), kind)


def test_a_trigger_reads_back_exactly_through_cdr():
    length = 0.1 + 0.2                          # not a short decimal: repr keeps every bit
    result = TriggerResult(2.0, length, CLAMPED, 'length: 2.000 m is longer ...')
    status = round_trip(trigger_status(result, 'step_request', 0.4))
    assert status.name == 'step_request' and status.level == status.WARN
    assert status.message == result.reason
    assert logged_trigger(status) == (CLAMPED, length, 0.4)


def test_refusals_are_errors_with_their_reason():
    result = TriggerResult(math.nan, 0.0, REJECTED, 'length: nan m is not finite')
    status = round_trip(trigger_status(result, '~/step', 0.4))
    assert status.level == status.ERROR and logged_trigger(status)[0] == REJECTED
    status = round_trip(refusal('~/step', 'not active'))
    assert status.level == status.ERROR and status.message == 'not active'
    assert logged_trigger(status)[0] == REJECTED
