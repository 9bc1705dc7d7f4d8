"""
Shared fixtures and the test tiers.

The folders are the layers of the package: core/ (the physics core's units), physics/ (the
model against closed forms, invariants and independent references), design/ (the design
layer: design, fit, power, its batch), cli/ and viz/ (the offline command line and the
figures, as subprocesses or through ``main``), ros/ (the node, bags and the recorder: they
need the ROS 2 packages, and most run the colcon-built node over DDS) and package/ (the
package as colcon, catkin_pkg and the linters see it). Constants and helpers they share are
in helpers.py, the node tests' own in node_harness.py.

Markers: every test under ros/ is marked ``ros``; tests that take a second or more of CPU
(most start a process) are marked ``slow``, so that ``pytest -m "not slow"`` is a quick
loop. ``pytest -m "not ros"`` does not even collect ros/, so the ROS-free suite runs
without importing rclpy or any ROS message package.

"""

import ast
import collections
import itertools
import os
import pathlib
import signal
import sys

import pytest

HERE = pathlib.Path(__file__).resolve().parent
ROS_DIR = HERE / 'ros'
# Under xdist, the nice increment of a worker that begins with tests outside ros/.
OTHERS_NICE = 10
# The shared helpers (node_harness) live beside this file; the test folders hold no
# __init__.py, so put this folder on sys.path for the modules below it.
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))


# The parts of a -m expression (pytest's grammar is a subset of Python's) that _selects_ros
# evaluates; anything else (keyword arguments of marks, say) is left to pytest.
MARK_EXPRESSION_NODES = (ast.Expression, ast.BoolOp, ast.And, ast.Or, ast.UnaryOp, ast.Not,
                         ast.Name, ast.Load)


def _selects_ros(config) -> bool:
    """
    Tell whether the -m expression can select a test marked ros (with any other marks).

    An expression this cannot read is taken to select one: ros/ is then collected and
    pytest's own -m deselects what it must.

    """
    expression = config.getoption('markexpr')
    if not expression:
        return True
    try:
        tree = ast.parse(expression, mode='eval')
    except SyntaxError:
        return True
    if not all(isinstance(node, MARK_EXPRESSION_NODES) for node in ast.walk(tree)):
        return True
    code = compile(tree, '<-m>', 'eval')
    others = sorted({node.id for node in ast.walk(tree) if isinstance(node, ast.Name)} - {'ros'})
    return any(eval(code, {'__builtins__': {}}, dict(zip(others, values), ros=True))
               for values in itertools.product((False, True), repeat=len(others)))


def pytest_configure(config):
    """Give SIGINT its default handler when the suite was started with it ignored."""
    # A shell that starts a command in the background (`make test &` in a script) starts it
    # with SIGINT ignored, and so are the processes it starts, which then never see the
    # interrupts that the tests send them. The tests are of a command started in a terminal.
    if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


def pytest_ignore_collect(collection_path, config):
    """Leave ros/ uncollected (its modules import rclpy) when -m deselects ros."""
    if collection_path == ROS_DIR and not _selects_ros(config):
        return True
    return None


@pytest.hookimpl(tryfirst=True)  # before the -m deselection, which reads the marks
def pytest_collection_modifyitems(config, items):
    """Mark every test under ros/ with ``ros``."""
    for item in items:
        if ROS_DIR in item.path.parents:
            item.add_marker(pytest.mark.ros)


@pytest.hookimpl(optionalhook=True)  # xdist's hook: unknown without it (-p no:xdist)
def pytest_xdist_make_scheduler(config, log):
    """Under ``pytest -n N --dist loadscope`` (``make test``), run units (scheduling.py)."""
    if config.getvalue('dist') != 'loadscope':
        return None
    from scheduling import UnitScheduling
    from xdist.workermanage import parse_tx_spec_config
    folders = [folder.relative_to(config.rootpath).as_posix() + '/'
               for folder in (ROS_DIR, HERE / 'package')]
    return UnitScheduling(config, folders, len(parse_tx_spec_config(config)))


_DURATIONS = collections.Counter()


def pytest_runtest_logreport(report):
    """In the process that schedules (xdist's controller, or the only one), add up times."""
    if 'PYTEST_XDIST_WORKER' not in os.environ:
        _DURATIONS[report.nodeid] += report.duration


def pytest_sessionfinish(session):
    """Record each test's time (set-up, call and teardown) for the next run's order."""
    if 'PYTEST_XDIST_WORKER' not in os.environ:
        from scheduling import record_durations
        record_durations(session.config, {k: round(v, 3) for k, v in _DURATIONS.items()})


_WORKER = {'ran_ros': False, 'niced': False}


def pytest_runtest_setup(item):
    """
    Under xdist, lower the priority of a worker whose first test is outside ros/ (if any is).

    The node tests wait on a node process and a tester that must keep up with it in real
    time; the other modules mostly compute. The worker of the ros scope (the largest, so
    scheduled first) keeps the usual priority, and the other worker, with the processes it
    starts, gets what CPU time the node tests leave: so they run beside it as they run alone.

    """
    if 'PYTEST_XDIST_WORKER' not in os.environ:
        return
    if item.get_closest_marker('ros'):
        _WORKER['ran_ros'] = True
    elif not (_WORKER['ran_ros'] or _WORKER['niced']):
        _WORKER['niced'] = True
        if any(other.get_closest_marker('ros') for other in item.session.items):
            os.nice(OTHERS_NICE)


@pytest.fixture(scope='module')
def env():
    """Return the environment of a shell that sourced the colcon install (setup.bash)."""
    import node_harness as harness
    return harness.sourced_environment(harness.install_base())


@pytest.fixture(scope='module')
def tester():
    """Return a DDS test node (node_harness.Tester) subscribed to the node's topics."""
    import node_harness as harness
    t = harness.Tester()
    yield t
    t.close()
