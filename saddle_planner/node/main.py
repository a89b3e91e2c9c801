"""
Entry point of the `planner` executable (`ros2 run saddle_planner planner`).

A bad parameter file or value stops the process with status 2 before anything is published, with
one line naming the parameter, the value and what is allowed.
"""

import sys

import rclpy
from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                              ParameterException)
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.lifecycle import TransitionCallbackReturn

from .parameters import check_parameter_files, ParameterFileError


def make_executor(kind):
    """Build the chosen executor (docs/performance.md has the measurements behind the default)."""
    if kind == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    return SingleThreadedExecutor()


def main(args=None):
    """Run the planner node until Ctrl-C or SIGTERM."""
    argv = list(sys.argv if args is None else args)
    try:
        check_parameter_files(argv)
    except ParameterFileError as error:
        print(f'saddle_planner: error: {error}', file=sys.stderr)
        return 2
    rclpy.init(args=argv)
    node = None
    status = 0
    try:
        from .planner_node import PlannerNode
        try:
            node = PlannerNode()
        except (InvalidParameterTypeException, InvalidParameterValueException,
                ParameterException) as error:
            print(f'saddle_planner: error: {error}', file=sys.stderr)
            return 2
        executor = make_executor(node.get_parameter('executor').value)
        executor.add_node(node)
        if node.get_parameter('autostart').value:
            if node.trigger_configure() != TransitionCallbackReturn.SUCCESS:
                print('saddle_planner: error: configure failed (see the log line above)',
                      file=sys.stderr)
                return 2
            node.trigger_activate()
        # spin_once with a timeout: EventsExecutor.spin() ignores signals in this rclpy.
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.2)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.stop_ticking()
            node.close_log()
            node.destroy_node()
        rclpy.try_shutdown()
    return status


if __name__ == '__main__':
    sys.exit(main())
