"""
The one rclpy main loop of every executable (planner, speed_profile, replay).

`rclpy.init`, build the node, spin, and on Ctrl-C (KeyboardInterrupt) or SIGTERM
(ExternalShutdownException) end quietly; always clean up, destroy the node and `try_shutdown`.
"""


class ExitStatus(Exception):
    """Raised by a build or spin function to end the process with this status."""

    def __init__(self, status):
        super().__init__(status)
        self.status = status


def run_node(argv, build, spin, cleanup=None):
    """
    Run `spin(node)` on `node = build()` between rclpy.init and try_shutdown; return a status.

    `spin` returns the exit status (None: 0); `cleanup(node)` runs before the node is destroyed,
    also after Ctrl-C. ExitStatus from either ends with its status.
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException
    rclpy.init(args=argv)
    node, status = None, 0
    try:
        node = build()
        status = spin(node) or 0
    except ExitStatus as stop:
        status = stop.status
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            if cleanup is not None:
                cleanup(node)
            node.destroy_node()
        rclpy.try_shutdown()
    return status
