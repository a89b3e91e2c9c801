"""
The node's guards around rclpy's lifecycle machinery (rclpy 7.1, Jazzy).

A transition callback that raises is logged with its traceback and fails the transition
(`said_if_raised`); a `~/change_state` request for a transition not valid in the current state is
refused with a warning instead of ending the process (`guard_change_state`).
"""

import functools
import traceback

from rclpy.lifecycle import TransitionCallbackReturn


def said_if_raised(transition):
    """
    Log an exception a lifecycle callback raises, with its traceback, and fail the transition.

    rclpy 7.1 turns it into ERROR without a word (lifecycle/node.py: "TODO: log sth here"),
    which left a node in the error state with no reason given.
    """
    @functools.wraps(transition)
    def logged(self, state):
        try:
            return transition(self, state)
        except Exception as error:
            self.get_logger().error(f'{transition.__name__} failed: {error!r}\n'
                                    f'{traceback.format_exc()}')
            return TransitionCallbackReturn.ERROR
    return logged


def guard_change_state(node):
    """
    Answer every ~/change_state request of `node`, refusing invalid transitions instead of dying.

    rclpy 7.1 raises RCLError out of the executor for a transition id that is not valid
    in the current state, which ends the process and its setpoints; here such a request
    gets success = false and a warning naming the state and the valid transitions.
    """
    service = getattr(node, '_service_change_state', None)
    if service is None:
        return
    handle = service.callback

    def guarded(request, response):
        machine = node._state_machine
        state = machine.current_state[1]
        valid = {item[0]: item[1] for item in machine.available_transitions}
        wanted = request.transition.label or request.transition.id
        try:
            if not request.transition.label and request.transition.id not in valid:
                raise ValueError('not valid')
            return handle(request, response)
        except Exception as error:
            node.get_logger().warning(
                f'~/change_state: transition {wanted!r} refused in state {state!r} '
                f'({error}); valid here: '
                f'{", ".join(f"{i} {label}" for i, label in valid.items()) or "none"}')
            response.success = False
            return response
    service.callback = guarded
