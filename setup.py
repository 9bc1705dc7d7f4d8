"""
Build the ament_python package helicoid_sim (``colcon build``), or its CLI (``pip install .``).

``pip install .`` installs the physics core and ``helicoid-sim`` with what they need to run
(numpy, scipy, PyYAML, numba, llvmlite); the extras ``[plot]`` (matplotlib, for ``plot``,
``figures``, ``report``, ``steady --plot``) and ``[bag]`` (rosbags, for ``simulate --bag``).
Each is declared with its floor, the oldest version tested: requirements-noble.txt, Ubuntu
24.04's own packages (``make test-noble``); requirements.txt pins the newest tested (the dev
venv). colcon's ament_python build installs with --single-version-externally-managed, which
installs no dependency: under ROS they come from rosdep (package.xml) or requirements.txt.

The install step compiles the physics engine (numba) into the install's cache, next to the
installed core, so that no first start waits for it: ``setup.py install`` (colcon build) and
``setup.py develop`` (colcon build --symlink-install). A wheel (``pip install .``) carries no
cache, which numba keys on this machine's CPU: there the first use compiles, and says so.

"""

from glob import glob
import importlib.util
import os
import pathlib
import re
import subprocess
import sys
import time

from setuptools import setup
from setuptools.command.develop import develop
from setuptools.command.install import install

package_name = 'helicoid_sim'
RUNTIME = ('numpy', 'scipy', 'PyYAML', 'numba', 'llvmlite')
EXTRAS = {'plot': ('matplotlib',), 'bag': ('rosbags',)}


def floors(names):
    """Return 'name>=version' for names, from requirements-noble.txt (the oldest tested)."""
    text = (pathlib.Path(__file__).resolve().parent / 'requirements-noble.txt').read_text()
    oldest = dict(re.findall(r'^([A-Za-z0-9_.\-]+)==(\S+)', text, re.MULTILINE))
    missing = [name for name in names if name not in oldest]
    if missing:
        raise SystemExit(f'requirements-noble.txt has no {", ".join(missing)}')
    return [f'{name}>={oldest[name]}' for name in names]


def version():
    """Return the package's version, from package.xml, the one place it is written."""
    text = (pathlib.Path(__file__).resolve().parent / 'package.xml').read_text()
    return re.search(r'<version>([^<]+)</version>', text).group(1)


def compile_engine(path: str) -> None:
    """Compile the engine of the helicoid_sim found at path into its cache, in a new Python."""
    if importlib.util.find_spec('numba') is None:
        print('numba is not installed: the physics engine compiles at its first use')
        return
    start = time.monotonic()
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join([path] + [p for p in env.get('PYTHONPATH', '').split(
        os.pathsep) if p])
    subprocess.run([sys.executable, '-c', 'from helicoid_sim.core.engine import compile_engine;'
                    ' compile_engine()'], cwd=path, env=env, stderr=subprocess.STDOUT,
                   check=True)
    seconds = time.monotonic() - start
    print(f'the physics engine (numba) is in the cache of the install: {seconds:.0f} s')


class InstallCompiled(install):
    """``install``, then the engine compiled; not into a staging root (a wheel, a package)."""

    def run(self):
        super().run()
        if self.root is None:
            compile_engine(os.path.abspath(self.install_lib))


class DevelopCompiled(develop):
    """``develop`` (colcon's --symlink-install), then the engine compiled where it is linked."""

    def run(self):
        super().run()
        if not self.uninstall:
            compile_engine(os.path.abspath(self.egg_path))


setup(
    name=package_name,
    version=version(),
    # The layers: parameters (the one table, params files), core (physics, no ROS), design
    # (the designer's answers over it), ros (the node), viz (figures), cli (on top).
    packages=[package_name] + [f'{package_name}.{layer}' for layer in
                               ('parameters', 'core', 'design', 'ros', 'viz', 'cli')],
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', sorted(glob('config/*.yaml'))),
        ('share/' + package_name + '/rviz', sorted(glob('rviz/*.rviz'))),
        ('share/' + package_name + '/launch', sorted(glob('launch/*.launch.py'))),
    ],
    # sim_node and record: scripts that set their signal handlers first (startup_signals.py).
    scripts=['scripts/sim_node', 'scripts/record'],
    install_requires=['setuptools'] + floors(RUNTIME),
    extras_require={extra: floors(names) for extra, names in EXTRAS.items()},
    python_requires='>=3.10',
    zip_safe=True,
    maintainer='helicoid_sim maintainers',
    maintainer_email='helicoid-sim@example.org',
    description='A particle on a rotating vertical helicoid: physics core, CLI and ROS 2 node.',
    license='Apache-2.0',
    cmdclass={'install': InstallCompiled, 'develop': DevelopCompiled},
    entry_points={
        'console_scripts': [
            'helicoid-sim = helicoid_sim.cli:main',
        ],
    },
)
