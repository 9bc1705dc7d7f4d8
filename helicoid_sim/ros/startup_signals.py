"""
Signals from the first instant: SIGINT or SIGTERM during start-up is a quiet exit 0.

A ROS program spends its first second importing (numpy, rclpy, message packages) and
building its node; before rclpy.init installs rclpy's handlers, Python's own turn SIGINT into
a KeyboardInterrupt traceback and leave SIGTERM to kill the process (exit -15), and a signal
while the node is built makes rclpy raise on its shut-down context.

``guarded(main)`` (in scripts/sim_node and scripts/record) installs handlers before anything
heavy is imported, which end the program (exit 0) by raising StartupSignal. The program calls
``disarm()`` once rclpy.init has installed rclpy's handlers (which shut the context down and
still call these, then doing nothing), and treats StartupSignal and a shut-down context as a
normal stop. Only the interpreter's own start-up, before the script's first lines, is left to
Python's defaults: the scripts run ``python -S`` and add the site directories (``site.main``,
the venv's .pth files: 0.1 to 0.4 s on a loaded machine) once the handlers are set.

This module imports nothing but the standard library, so that it costs nothing to import.

"""

from importlib import import_module
import signal
from typing import Callable

SIGNALS = (signal.SIGINT, signal.SIGTERM)

_armed = False


class StartupSignal(BaseException):
    """SIGINT or SIGTERM arrived during start-up: stop quietly (a BaseException, like ^C)."""


def _on_signal(signum, frame) -> None:
    if _armed:
        raise StartupSignal(signum)


def arm() -> None:
    """Make SIGINT and SIGTERM raise StartupSignal, until ``disarm``."""
    global _armed
    _armed = True
    for sig in SIGNALS:
        signal.signal(sig, _on_signal)


def guarded(main: Callable[[], int], before: Callable[[], None] = None) -> int:
    """
    Run before (if any) and main with the start-up handlers in place; return main's code.

    A signal that arrives before ``disarm`` makes the code 0 (a quiet stop).

    """
    arm()
    try:
        if before is not None:
            before()
        return main()
    except StartupSignal:
        return 0


def disarm() -> None:
    """Let rclpy's handlers alone deal with signals from now on (call after rclpy.init)."""
    global _armed
    _armed = False


def run_guarded(module: str, before: Callable[[], None] = None) -> int:
    """Import module and run its main(), guarded (the sim_node and record executables)."""
    return guarded(lambda: import_module(module).main(), before)
