"""
The ament_python package: what colcon, catkin_pkg and ``ros2 run`` need, and the docs.

``ros2 run helicoid_sim sim_node`` takes the first prefix on AMENT_PREFIX_PATH that holds
share/ament_index/resource_index/packages/helicoid_sim and runs lib/helicoid_sim/sim_node
there; ros2cli is not installed here, so the tests check that contract directly.

"""

import ast
import os
import pathlib
import subprocess
import sys

import node_harness as harness
import pytest

REPO = harness.REPO
LINTED = ['setup.py', 'scripts/sim_node', 'scripts/record', 'helicoid_sim', 'test',
          'benchmarks', 'launch']
"""What the ament linters check: all the Python of the package, its tests and benchmarks."""


def test_colcon_sees_an_ament_python_package():
    colcon = pathlib.Path(sys.executable).with_name('colcon')
    out = subprocess.run([str(colcon), 'list', '--paths', str(REPO)], capture_output=True,
                         text=True, check=True, timeout=120).stdout
    assert out.split() == ['helicoid_sim', str(REPO), '(ros.ament_python)']


def test_package_xml_is_format_3_and_depends_on_everything_imported():
    from catkin_pkg.package import parse_package
    package = parse_package(str(REPO / 'package.xml'))
    package.validate()
    assert package.package_format == 3
    assert package.name == 'helicoid_sim'
    assert package.get_build_type() == 'ament_python'
    exec_depends = {d.name for d in package.exec_depends}
    keys = {'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'yaml': 'python3-yaml',
            'matplotlib': 'python3-matplotlib', 'numba': 'python3-numba'}
    # rosbags has no rosdep key (ros/rosdistro rosdep/python.yaml): the README says to pip
    # install it for record and simulate --bag, which import it only when they run.
    pip_only = {'rosbags'}
    stdlib = set(sys.stdlib_module_names) | {'helicoid_sim'}
    imported = set()
    for path in (REPO / 'helicoid_sim').rglob('*.py'):
        tree = ast.parse(path.read_text())
        optional = {id(n) for t in ast.walk(tree) if isinstance(t, ast.Try) and any(
            isinstance(h.type, ast.Name) and h.type.id == 'ImportError' for h in t.handlers)
            for n in ast.walk(t)}  # imports under `except ImportError` are optional
        for node in ast.walk(tree):
            if id(node) in optional:
                continue
            if isinstance(node, ast.Import):
                imported.update(a.name.split('.')[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                imported.add(node.module.split('.')[0])
    needed = {keys.get(name, name) for name in imported - stdlib - pip_only}
    assert needed <= exec_depends, f'missing exec_depend: {sorted(needed - exec_depends)}'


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


def test_flake8():
    from ament_flake8.main import main_with_errors
    rc, errors = main_with_errors(argv=[str(REPO / f) for f in LINTED])
    assert rc == 0, f'{len(errors)} flake8 errors: {errors}'


def test_pep257():
    from ament_pep257.main import main
    assert main(argv=[str(REPO / f) for f in LINTED]) == 0
