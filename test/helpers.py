"""
Constants and helpers shared by the test folders (the node's own are in node_harness.py).

The paper's conveyor is spelled out here once. Its values are also the defaults of Params:
the tests name them so that a change of a default does not silently change what they check.

"""

import contextlib
import functools
import importlib
import io
import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import threading
import traceback
import warnings

REPO = pathlib.Path(__file__).resolve().parents[1]
CONFIG = REPO / 'config'

G = 9.81  # m/s^2
# The paper's blade (m, deg), its friction with the grain and gravity (m/s^2).
PAPER = {'inner_radius': 0.03, 'outer_radius': 0.1, 'helix_angle_deg': 15.0, 'friction': 0.3,
         'gravity': G}
# m/rad: the blade's screw parameter p = R tan(beta) at the outer edge.
P_SCREW = PAPER['outer_radius'] * math.tan(math.radians(PAPER['helix_angle_deg']))
# kg: not the default 1, so that a force per unit mass taken for a force shows.
MASS = 2.0
# The integrator's tolerances for comparisons with references to 1e-9 and better.
TIGHT = {'rtol': 1e-12, 'atol': 1e-14}


def source_env() -> dict:
    """Return this environment with the source tree first on PYTHONPATH."""
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join(
        [str(REPO)] + [p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p])
    return env


def run_cli_process(*args, cwd=None, timeout: float = 300.0):
    """
    Run ``python -m helicoid_sim.cli`` from the source tree in cwd; return the CompletedProcess.

    For what only a process shows: its entry point, signals and exit codes, what it prints
    at interpreter exit. The timeout (s) only stops a hang: it is no measure of speed.

    """
    return subprocess.run([sys.executable, '-m', 'helicoid_sim.cli', *map(str, args)],
                          cwd=cwd, env=source_env(), capture_output=True, text=True,
                          timeout=timeout)


def run_cli(*args, cwd=None):
    """
    Run ``helicoid_sim.cli.main`` in this process in cwd, as a subprocess would run it.

    Return a CompletedProcess: the exit code, and stdout and stderr as text. It saves the
    1.3 s of CPU a new interpreter spends on imports and the engine's cache before it does
    anything. What it cannot show (signals, import-time warnings, output at interpreter exit)
    is for run_cli_process.

    """
    out, err = _pipe('strict'), _pipe('backslashreplace')  # the interpreter's error handlers
    argv = [str(arg) for arg in args]
    handlers = _signal_handlers()
    here = os.getcwd()
    try:
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = _main_as_a_process(argv, err)
    finally:
        os.chdir(here)  # the next test, and pytest's own paths, are relative to it
        # A handler left behind would turn this worker's SIGINT or SIGTERM into the CLI's.
        for number, handler in handlers.items():
            if signal.getsignal(number) != handler:
                signal.signal(number, handler)
    return subprocess.CompletedProcess(argv, code, _text(out), _text(err))


def _pipe(errors: str) -> io.TextIOWrapper:
    # Bytes, as a pipe takes them: the CLI may write to sys.stdout.buffer, which StringIO has
    # not. BytesIO is no terminal, so isatty() is False and no progress bar is drawn.
    return io.TextIOWrapper(io.BytesIO(), encoding='utf-8', errors=errors, write_through=True)


def _text(stream: io.TextIOWrapper) -> str:
    stream.flush()
    # As subprocess.run(text=True) decodes: universal newlines.
    data = stream.buffer.getvalue().decode('utf-8', stream.errors)
    return data.replace('\r\n', '\n').replace('\r', '\n')


def _signal_handlers() -> dict:
    return {number: signal.getsignal(number) for number in signal.valid_signals()
            if signal.getsignal(number) is not None}


def _main_as_a_process(argv, err) -> int:
    """Return main(argv)'s exit code; print its warnings and traceback, as Python would."""
    from helicoid_sim.cli import main
    # pytest records warnings, and the registry of warnings already shown once per place
    # is process-wide: a warning of an earlier run would not show again, and a test of "no
    # warning on stderr" would pass falsely. Entering catch_warnings clears that registry;
    # the filters are those of a new interpreter, and what they let through goes to stderr.
    with warnings.catch_warnings(record=True) as caught, _default_hooks():
        warnings.resetwarnings()
        for action, message, category, module, line in fresh_warning_filters():
            warnings.filterwarnings(action, message, category, module, line, append=True)
        try:
            code = main(argv)
        except SystemExit as done:  # as the interpreter takes sys.exit's argument
            code = _exit_code(done.code, err)
        except Exception:  # noqa: B902 -- the interpreter prints any uncaught exception
            # Not BaseException: pytest-timeout's failure and pytest's own exit are not the
            # CLI's and must reach pytest. (main turns KeyboardInterrupt into 130 itself.)
            traceback.print_exc(file=err)
            code = 1
    for warning in caught:
        err.write(warnings.formatwarning(warning.message, warning.category, warning.filename,
                                         warning.lineno, warning.line))
    return code


@contextlib.contextmanager
def _default_hooks():
    """Within the block, "Exception ignored" and a thread's traceback go to sys.stderr."""
    # pytest puts hooks of its own there, which turn them into warnings of the test.
    hooks = sys.unraisablehook, threading.excepthook
    sys.unraisablehook, threading.excepthook = sys.__unraisablehook__, threading.__excepthook__
    try:
        yield
    finally:
        sys.unraisablehook, threading.excepthook = hooks


def _exit_code(code, err) -> int:
    if code is None or isinstance(code, int):
        return code or 0
    print(code, file=err)
    return 1


@functools.lru_cache(maxsize=None)
def fresh_warning_filters() -> tuple:
    """
    Return the warning filters of a new interpreter here, as filterwarnings arguments.

    Python's defaults, and what PYTHONWARNINGS adds to them.

    """
    # A filter's message and module are patterns, or None, or (Python's own defaults) text
    # that must match exactly.
    code = ('import json, re, warnings\n'
            'def pattern(p):\n'
            '    return "" if p is None else getattr(p, "pattern", None) or '
            're.escape(p) + r"\\Z"\n'
            'print(json.dumps([(a, pattern(m), c.__module__, c.__qualname__, pattern(n), line)'
            ' for a, m, c, n, line in warnings.filters]))')
    listed = subprocess.run([sys.executable, '-c', code], env=source_env(), check=True,
                            capture_output=True, text=True).stdout
    return tuple((action, message, getattr(importlib.import_module(module), name), where, line)
                 for action, message, module, name, where, line in json.loads(listed))
