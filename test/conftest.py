"""
Shared fixtures and the test tiers.

The folders are the layers of the package: core/ (the physics core's units), physics/ (the
model against closed forms, invariants and independent references), cli/ and viz/ (the
offline command line and the figures, as subprocesses or through ``main``), ros/ (the node,
bags and the recorder: they need the ROS 2 packages, and most run the colcon-built node over
DDS) and package/ (the package as colcon, catkin_pkg and the linters see it).

Markers: every test under ros/ is marked ``ros``; tests that take more than a few seconds
are marked ``slow``. ``pytest -m "not ros"`` does not even collect ros/, so the ROS-free
suite runs without importing rclpy or any ROS message package.

"""

import pathlib
import sys

import pytest

HERE = pathlib.Path(__file__).resolve().parent
ROS_DIR = HERE / 'ros'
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
