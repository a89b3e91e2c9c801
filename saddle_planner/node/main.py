"""
Entry point of the `planner` executable (`ros2 run saddle_planner planner`).

A bad parameter file or value stops the process with status 2 before anything is published, with
one line naming the parameter, the value and what is allowed.
"""

import sys

import rclpy
from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                              ParameterException)
from rclpy.executors import SingleThreadedExecutor
from rclpy.lifecycle import TransitionCallbackReturn

from .parameters import check_parameter_files, ParameterFileError
from ..ros_entry import ExitStatus, run_node


def make_executor(kind):
    """Build the chosen executor (docs/performance.md has the measurements behind the default)."""
    if kind == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    return SingleThreadedExecutor()


#: GIL hand-over interval for the node process (s). CPython's 5 ms default lets any other
#: Python thread hold the tick thread off for up to 5 ms (docs/performance.md).
SWITCH_INTERVAL = 0.0002


def main(args=None):
    """Run the planner node until Ctrl-C or SIGTERM."""
    argv = list(sys.argv if args is None else args)
    try:
        sources = check_parameter_files(argv)
    except ParameterFileError as error:
        print(f'saddle_planner: error: {error}', file=sys.stderr)
        return 2
    sys.setswitchinterval(SWITCH_INTERVAL)

    def build():
        from .planner_node import PlannerNode
        try:
            return PlannerNode(parameter_sources=sources)
        except (InvalidParameterTypeException, InvalidParameterValueException,
                ParameterException) as error:
            print(f'saddle_planner: error: {error}', file=sys.stderr)
            raise ExitStatus(2) from None

    def spin(node):
        executor = make_executor(node.get_parameter('executor').value)
        executor.add_node(node)
        if node.get_parameter('autostart').value:
            if node.trigger_configure() != TransitionCallbackReturn.SUCCESS:
                return 2            # the node has logged the one line that says why
            node.trigger_activate()
        # spin_once with a timeout: EventsExecutor.spin() ignores signals in this rclpy.
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.2)
        return 0

    def cleanup(node):
        node.stop_ticking()
        node.close_log()
    return run_node(argv, build, spin, cleanup)


if __name__ == '__main__':
    sys.exit(main())
