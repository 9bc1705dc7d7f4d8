"""
Signals from the first instant: SIGINT or SIGTERM during start-up is a quiet exit 0.

A ROS program spends its first second importing (numpy, rclpy, message packages) and
building its node; before rclpy.init installs rclpy's handlers, Python's own turn SIGINT into
a KeyboardInterrupt traceback and leave SIGTERM to kill the process (exit -15), and a signal
while the node is built makes rclpy raise on its shut-down context.

``guarded(main)`` (in scripts/sim_node and scripts/record) installs handlers before anything
heavy is imported, which end the process at once with exit code 0. The program calls
``disarm()`` once rclpy.init has installed rclpy's handlers (which shut the context down and
still call these, then doing nothing), before it creates anything that must be closed (the
node, the bag), and treats a context shut down while it builds them as a normal stop.

Only the interpreter's own start-up, before the script's first lines, is left to Python's
defaults: the scripts run ``python -S`` and add the site directories (``site.main``, the
venv's .pth files: 0.1 to 0.4 s on a loaded machine) once the handlers are set.

``guarded`` also makes the program stop, as on SIGTERM, once the process that started it is
gone (``watch_parent``, Linux only). A parent killed with SIGKILL, or a launch that fails
after it started the node, cannot stop its children; the kernel tells them instead.

This module imports nothing but the standard library, so that it costs nothing to import.

"""

from importlib import import_module
import os
import signal
import sys
from typing import Callable

SIGNALS = (signal.SIGINT, signal.SIGTERM)
# What the kernel sends when the parent is gone. Not SIGTERM: it comes also when the parent's
# thread that started this process ends, so it is only a reason to look at the parent pid.
PARENT_GONE = signal.SIGUSR2  # SIGUSR1 is the recorder's stack dump (record.py)
PR_SET_PDEATHSIG = 1  # <linux/prctl.h>

_armed = False


def _on_signal(signum, frame) -> None:
    # Exit at once rather than raise: an exception raised here lands wherever the main
    # thread is, and C code importing a module (numpy's: "PyCapsule_Import could not import
    # module datetime") turns it into an ImportError with a traceback. Before disarm nothing
    # has been created that needs closing: no node, no bag.
    if _armed:
        os._exit(0)


def arm() -> None:
    """Make SIGINT and SIGTERM end the process at once with exit code 0, until ``disarm``."""
    global _armed
    _armed = True
    for sig in SIGNALS:
        signal.signal(sig, _on_signal)


def watch_parent() -> None:
    """
    Stop this process with SIGTERM once its parent process is gone (Linux; elsewhere no-op).

    The kernel sends PARENT_GONE when the parent's thread that started this process ends
    (prctl PR_SET_PDEATHSIG), not only when the parent ends: the handler stops the process
    only if the parent pid is no longer the one it had. A parent gone before prctl is seen
    at once. A parent gone before this function runs, during the interpreter's start-up, is
    not seen.

    """
    parent = os.getppid()
    if not sys.platform.startswith('linux'):
        return
    import ctypes
    signal.signal(PARENT_GONE, lambda signum, frame: _stop_if_orphaned(parent))
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(PR_SET_PDEATHSIG, int(PARENT_GONE), 0, 0, 0) == 0:
        _stop_if_orphaned(parent)


def _stop_if_orphaned(parent: int) -> None:
    # SIGTERM to itself: before rclpy.init the start-up handler ends the process, after it
    # rclpy shuts the context down and the program stops as on any SIGTERM.
    if os.getppid() != parent:
        os.kill(os.getpid(), signal.SIGTERM)


def guarded(main: Callable[[], int], before: Callable[[], None] = None) -> int:
    """
    Run before (if any) and main with the start-up handlers in place; return main's code.

    From the start the program also stops when its parent is gone (``watch_parent``).

    """
    arm()
    watch_parent()
    if before is not None:
        before()
    return main()


def disarm() -> None:
    """Let rclpy's handlers alone deal with signals from now on (call after rclpy.init)."""
    global _armed
    _armed = False


def run_guarded(module: str, before: Callable[[], None] = None) -> int:
    """Import module and run its main(), guarded (the sim_node and record executables)."""
    return guarded(lambda: import_module(module).main(), before)
