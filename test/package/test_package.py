"""
The ament_python package: what colcon, catkin_pkg and ``ros2 run`` need, and the docs.

``ros2 run helicoid_sim sim_node`` takes the first prefix on AMENT_PREFIX_PATH that holds
share/ament_index/resource_index/packages/helicoid_sim and runs lib/helicoid_sim/sim_node
there; ros2cli is not installed here, so the tests check that contract directly.

"""

import functools
import os
import pathlib
import subprocess
import sys

from helpers import REPO
import node_harness as harness
import pytest
from test_layers import external_imports

LINTED = ['setup.py', 'scripts/sim_node', 'scripts/record', 'helicoid_sim', 'test',
          'benchmarks', 'launch']
"""What the ament linters check: all the Python of the package, its tests and benchmarks."""


def test_colcon_sees_an_ament_python_package():
    colcon = pathlib.Path(sys.executable).with_name('colcon')
    out = subprocess.run([str(colcon), 'list', '--paths', str(REPO)], capture_output=True,
                         text=True, check=True, timeout=120).stdout
    assert out.split() == ['helicoid_sim', str(REPO), '(ros.ament_python)']


# rosdep keys (ros/rosdistro rosdep/python.yaml) of the imports whose key is not their name;
# a ROS package's key is its name.
KEYS = {'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'yaml': 'python3-yaml',
        'matplotlib': 'python3-matplotlib', 'numba': 'python3-numba',
        'rosbags': 'python3-rosbags-pip', 'sympy': 'python3-sympy', 'pytest': 'python3-pytest',
        'hypothesis': 'python3-hypothesis',
        '_pytest': 'python3-pytest', 'xdist': 'python3-pytest-xdist',
        'catkin_pkg': 'python3-catkin-pkg',
        # mcap has no key: mcap-ros2-support's brings it (pip).
        'mcap': 'mcap-ros2-support', 'mcap_ros2': 'mcap-ros2-support'}
# Imports with no key in rosdistro; the code imports them only for the option that needs
# them, the tests skip without them (package.xml says so).
NO_KEY = {'dask', 'distributed', 'pyarrow'}
# What runs installed (exec_depend) and what only the tests import (test_depend too).
RUN_SOURCES = ('helicoid_sim', 'launch', 'scripts')


@functools.lru_cache(maxsize=1)
def _imports() -> tuple:
    """Return (file, import, whether it runs installed) for each import outside the package."""
    local = {'helicoid_sim'} | {p.stem for p in (REPO / 'test').rglob('*.py')}
    found = []
    for folder in RUN_SOURCES + ('test',):
        for path in sorted((REPO / folder).rglob('*')):
            if not path.is_file() or not (
                    path.suffix == '.py' or path.read_bytes().startswith(b'#!python')):
                continue
            names = set(external_imports(path)) - local - NO_KEY - set(sys.stdlib_module_names)
            found += [(str(path.relative_to(REPO)), name, folder != 'test')
                      for name in sorted(names)]
    # The message packages the node imports by name (ros/msgtypes.py), not in an import.
    from helicoid_sim.ros.msgtypes import USED
    found += [('helicoid_sim/ros/msgtypes.py', name, True)
              for name in sorted({full.split('/')[0] for full in USED})]
    return tuple(found)


def missing_keys(package) -> list:
    """Return (file, import, key) for each import whose key package.xml does not declare."""
    exec_keys = {d.name for d in package.exec_depends}
    test_keys = exec_keys | {d.name for d in package.test_depends}
    return [(path, name, KEYS.get(name, name)) for path, name, runs in _imports()
            if KEYS.get(name, name) not in (exec_keys if runs else test_keys)]


def test_package_xml_is_format_3_and_has_the_key_of_every_import():
    from catkin_pkg.package import parse_package
    package = parse_package(str(REPO / 'package.xml'))
    package.validate()
    assert package.package_format == 3
    assert package.name == 'helicoid_sim'
    assert package.get_build_type() == 'ament_python'
    assert missing_keys(package) == []


def test_the_key_check_fails_for_each_key_removed():
    import copy
    from catkin_pkg.package import parse_package
    package = parse_package(str(REPO / 'package.xml'))
    kinds = ('exec_depends', 'test_depends')
    declared = {d.name for kind in kinds for d in getattr(package, kind)}
    # The reader sees the imports of the package, the launch file and the tests.
    for key in ('rclpy', 'launch', 'launch_ros', 'ament_index_python', 'python3-rosbags-pip',
                'python3-pytest-xdist', 'python3-catkin-pkg', 'mcap-ros2-support'):
        assert key in declared
    imported = declared - {'python3-pytest-timeout'}  # a plugin: the Makefile's --timeout
    for key in sorted(imported):
        without = copy.deepcopy(package)
        for kind in kinds:
            setattr(without, kind, [d for d in getattr(without, kind) if d.name != key])
        assert key in {k for _, _, k in missing_keys(without)}, key


def test_ros2_run_finds_the_executable_through_the_ament_index(env):
    base = harness.install_base()
    assert str(base / 'helicoid_sim') in env['AMENT_PREFIX_PATH'].split(os.pathsep)
    path = pathlib.Path(harness.find_executable(env))
    assert path == base / 'helicoid_sim' / 'lib' / 'helicoid_sim' / 'sim_node'
    assert os.access(path, os.X_OK)
    assert os.access(path.with_name('helicoid-sim'), os.X_OK)
    with pytest.raises(LookupError):
        harness.find_executable(env, executable='sim-node')
    # ament_index_python, as ros2cli uses it, agrees.
    code = ('from ament_index_python.packages import get_package_prefix, '
            'get_package_share_directory as share; '
            'print(get_package_prefix("helicoid_sim")); print(share("helicoid_sim"))')
    out = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True,
                         check=True, timeout=60).stdout.split()
    assert out == [str(base / 'helicoid_sim'), str(base / 'helicoid_sim/share/helicoid_sim')]
    share = pathlib.Path(out[1])
    assert (share / 'package.xml').read_text() == (REPO / 'package.xml').read_text()
    installed = sorted(p.name for p in (share / 'config').glob('*.yaml'))
    assert installed == sorted(p.name for p in (REPO / 'config').glob('*.yaml'))
    assert installed


def test_setup_cfg_puts_scripts_where_ros2_run_looks():
    import configparser
    cfg = configparser.ConfigParser()
    cfg.read(REPO / 'setup.cfg')
    assert cfg['develop']['script_dir'] == '$base/lib/helicoid_sim'
    assert cfg['install']['install_scripts'] == '$base/lib/helicoid_sim'


def test_requirements_are_pinned():
    lines = [line.split('#')[0].strip()
             for line in (REPO / 'requirements.txt').read_text().splitlines()]
    requirements = [line for line in lines if line]
    assert requirements
    assert all('==' in line for line in requirements), requirements
    names = {line.split('==')[0].split('[')[0].lower() for line in requirements}
    assert {'ros-jazzy-rclpy', 'ros-jazzy-common-interfaces', 'ros-jazzy-ament-package',
            'numpy', 'scipy', 'colcon-common-extensions', 'colcon-ros', 'rosbags'} <= names


def _release(version):
    return tuple(int(part) for part in version.split('.'))


def _versions(name):
    lines = [line.split('#')[0].strip() for line in (REPO / name).read_text().splitlines()]
    return dict(line.split('==') for line in lines if line)


# Ubuntu 24.04's versions of what our dependencies depend on: pinned in the noble venv as the
# system has them, but no floor of ours (requirements-noble.txt says why each is there).
TRANSITIVE = {'pyparsing'}


def test_the_oldest_versions_are_setup_pys_floors_and_below_the_pins(tmp_path):
    oldest, pinned = _versions('requirements-noble.txt'), _versions('requirements.txt')
    assert {'numpy', 'scipy', 'numba', 'llvmlite', 'matplotlib'} <= set(oldest)
    for name in TRANSITIVE:
        del oldest[name]
    for name, version in oldest.items():  # make test-noble swaps the one for the other
        assert name in pinned and _release(version) <= _release(pinned[name]), name
    done = subprocess.run([sys.executable, 'setup.py', '-q', 'egg_info', '--egg-base',
                           str(tmp_path)], cwd=REPO, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    requires = (tmp_path / 'helicoid_sim.egg-info' / 'requires.txt').read_text()
    declared = {line for line in requires.splitlines() if '>=' in line}
    assert declared == {f'{name}>={version}' for name, version in oldest.items()}


@pytest.mark.slow
def test_flake8():
    from ament_flake8.main import main_with_errors
    rc, errors = main_with_errors(argv=[str(REPO / f) for f in LINTED])
    assert rc == 0, f'{len(errors)} flake8 errors: {errors}'


@pytest.mark.slow
def test_pep257():
    from ament_pep257.main import main
    assert main(argv=[str(REPO / f) for f in LINTED]) == 0
