"""
Spinning a node until SIGINT or SIGTERM, as the ROS 2 demos do, without their races.

rclpy turns both signals into a shutdown of the default context. Spinning in 0.1 s slices
sees it even if the executor's wake-up is missed; and a signal landing between
``rclpy.ok()`` and the executor's wait makes that wait raise RCLError on the dead context,
which is a shutdown too, not an error.

"""

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

SLICE = 0.1  # seconds per spin_once: the longest a shutdown can go unnoticed


def spin_until_shutdown(node) -> None:
    """Spin ``node`` until the default context shuts down (Ctrl-C, SIGTERM); then return."""
    if not rclpy.ok():
        # A signal while the node was built: an executor made on the shut-down context fails
        # half-way through its constructor, and its __del__ then prints a traceback.
        return
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=SLICE)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:  # rclpy's RCLError, not public API, is a RuntimeError
        if rclpy.ok():  # not the shutdown race: a real failure
            raise
    finally:
        executor.remove_node(node)
