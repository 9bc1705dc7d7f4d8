"""
Shared fixtures and the test tiers.

The folders are the layers of the package: core/ (the physics core's units), physics/ (the
model against closed forms, invariants and independent references), design/ (the design
layer: design, fit, power, its batch), cli/ and viz/ (the offline command line and the
figures, as subprocesses or through ``main``), ros/ (the node, bags and the recorder: they
need the ROS 2 packages, and most run the colcon-built node over DDS) and package/ (the
package as colcon, catkin_pkg and the linters see it). Constants and helpers they share are
in helpers.py, the node tests' own in node_harness.py.

Markers: every test under ros/ is marked ``ros``; tests that take more than a few seconds
are marked ``slow``. ``pytest -m "not ros"`` does not even collect ros/, so the ROS-free
suite runs without importing rclpy or any ROS message package.

"""

import os
import pathlib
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


def _selects_ros(config) -> bool:
    """Tell whether the -m expression can select a test marked ros (and nothing else)."""
    expression = config.getoption('markexpr')
    if not expression:
        return True
    from _pytest.mark.expression import Expression  # the parser -m itself uses
    return Expression.compile(expression).evaluate(lambda name, **kwargs: name == 'ros')


def pytest_ignore_collect(collection_path, config):
    """Leave ros/ uncollected (its modules import rclpy) when -m deselects ros."""
    if collection_path == ROS_DIR and not _selects_ros(config):
        return True
    return None


def pytest_collection_modifyitems(config, items):
    """Mark every test under ros/ with ``ros``."""
    for item in items:
        if ROS_DIR in pathlib.Path(item.fspath).parents:
            item.add_marker(pytest.mark.ros)


@pytest.hookimpl(optionalhook=True)  # xdist's hook: unknown without it (-p no:xdist)
def pytest_xdist_make_scheduler(config, log):
    """
    Under ``pytest -n N --dist loadscope`` (``make test``), make ros/ and package/ scopes.

    A scope runs on one worker, in order; xdist starts the scopes with the most tests first.
    The tests under ros/ are one, so that one node test runs at a time, as alone (on the one
    ROS_DOMAIN_ID of that worker), and it starts first. So is package/: its modules hold few
    tests, but long ones (the pip install, the linters), which would otherwise start last
    and keep one worker busy alone at the end. Any other module is a scope of its own, so that
    its module fixtures (the Dask cluster, say) are set up once. (xdist's own groups, the
    loadgroup marks, do not work with pytest 9: xdist renames nodeid, read-only there.)

    """
    if config.getvalue('dist') != 'loadscope':
        return None
    from xdist.scheduler import LoadScopeScheduling
    folders = [folder.relative_to(config.rootpath).as_posix() + '/'
               for folder in (ROS_DIR, HERE / 'package')]

    class FoldersAsScopes(LoadScopeScheduling):
        def _split_scope(self, nodeid):
            module = nodeid.split('::', 1)[0]
            return next((f for f in folders if module.startswith(f)), module)

        def remove_node(self, node):
            # As xdist's, but the test a crashed worker was running is reported (returned)
            # and not run again: xdist's queues it with the rest of its scope, where it ran
            # after the crash without the module state its earlier tests had made.
            workload = self.assigned_work.pop(node)
            pending = [(unit, nodeid) for unit in workload.values()
                       for nodeid, done in unit.items() if not done]
            if not pending:
                return None
            unit, crashed = pending[0]
            unit[crashed] = True
            self.workqueue.update({scope: unit for scope, unit in workload.items()
                                   if not all(unit.values())})
            for other in self.assigned_work:
                self._reschedule(other)
            return crashed

    return FoldersAsScopes(config, log)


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
