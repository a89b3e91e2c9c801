"""
What the node takes in: speed and yaw-rate commands, step triggers and the ~/stop service.

Made with the node's entities in on_configure (its methods are their callbacks), armed in
on_activate with that activation's Commands and Triggers, disarmed when setpoints stop. A
message or call that arrives while the node is not active is logged and answered, never
planned; a bad one never raises into the executor.
"""

import functools

from std_srvs.srv import Trigger

from .commands import Commands, SPEED, YAW_RATE
from .triggers import take_step, Triggers
from .. import session

#: What a message of each command topic asks for: {SPEED: m/s, YAW_RATE: rad/s}. A cmd_vel's
#: yaw rate is taken first, so a walk it starts turns from its first step.
COMMANDED = {session.TARGET_SPEED: lambda msg: {SPEED: msg.data},
             session.CMD_VEL: lambda msg: {YAW_RATE: msg.angular.z, SPEED: msg.linear.x},
             session.TARGET_YAW_RATE: lambda msg: {YAW_RATE: msg.data}}


class Inputs:
    """The command and trigger callbacks of one configured node (see the module text)."""

    def __init__(self, planner, plan_lock, clock_ns, on_plan_changed, warn):
        self._planner, self._lock, self._clock_ns = planner, plan_lock, clock_ns
        self._on_plan_changed, self._warn = on_plan_changed, warn
        self.entities = None                  # the node's Entities, set once they exist
        #: Commands and Triggers of the current activation; None while not active.
        self.commands = self._triggers = None

    def subscriptions(self):
        """Return {topic: callback(channel, msg)} for every command topic and step_request."""
        callbacks = {topic: functools.partial(self.receive, COMMANDED[topic])
                     for topic in session.COMMANDS}
        callbacks[session.STEP_REQUEST] = self.receive_step
        return callbacks

    def services(self):
        """Return {service name: (type, callback)}: ~/stop and ~/step."""
        return {'~/stop': (Trigger, self.on_stop), '~/step': (Trigger, self.on_step)}

    def arm(self, run):
        """Plan from here on for activation `run`: its Commands and Triggers."""
        applied = {SPEED: self.entities[session.APPLIED_COMMAND],
                   YAW_RATE: self.entities[session.APPLIED_YAW_RATE]}
        commands = Commands(self._planner, self._lock, run, applied, self._clock_ns,
                            self._on_plan_changed, self._warn)
        self._triggers = Triggers(self._planner, self._lock, run,
                                  self.entities[session.STEP_TRIGGER], self._clock_ns,
                                  self._on_plan_changed, self._warn)
        self.commands = commands

    def disarm(self):
        """Refuse inputs (still logged) until the next arm: setpoints have stopped."""
        self.commands = self._triggers = None

    def receive(self, commanded, channel, msg):
        """Log a command topic's message as received, then command what it asks."""
        try:
            now_ns = self._clock_ns()
            channel.publish_and_log(msg, now_ns)            # logged as received, bad ones too
            commands = self.commands
            if commands is not None:
                commands.receive(commanded(msg), channel.name, now_ns)
        except Exception as error:
            self._warn('receive', f'{channel.name}: command not handled: {error!r}')

    def receive_step(self, channel, msg):
        """Log a step_request as received, then take the step (rate-gated like commands)."""
        try:
            now_ns = self._clock_ns()
            channel.publish_and_log(msg, now_ns)            # logged as received, bad ones too
            self._step(msg.data, channel.name, now_ns, gated=True)
        except Exception as error:
            self._warn('receive', f'{channel.name}: step request not handled: {error!r}')

    def on_step(self, request, response):
        """Take one step on demand (~/step); the response says whether, or why not."""
        response.success, response.message = self._step(0.0, '~/step', self._clock_ns())
        return response

    def on_stop(self, request, response):
        """Finish the current step, then stand (~/stop)."""
        commands = self.commands
        if commands is None:
            response.success, response.message = False, 'not active'
            return response
        commands.command(0.0, '~/stop')
        response.success = True
        response.message = ('stopping: finishing the current step, then standing'
                            if self._planner.walking else 'already standing')
        return response

    def _step(self, length, source, now_ns, gated=False):
        log = self.entities.get(session.STEP_TRIGGER) if self.entities is not None else None
        return take_step(self._triggers, log, length, source, now_ns, gated)
