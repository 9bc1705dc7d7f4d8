"""
``pip install .`` in a fresh venv without ROS gives a working ``helicoid-sim``.

The package's files are copied to a temporary directory first (an in-tree build would leave
build/ and *.egg-info in the checkout), and installed into a new venv of this Python without
--system-site-packages, so that a dependency setup.py does not declare is missing there as
it is for a user. Wheels come from pip's index and cache as configured on the machine.

"""

import csv
import shutil
import subprocess
import sys

from helicoid_sim.core import engine
import node_harness as harness
import pytest

PACKAGE_FILES = ('setup.py', 'setup.cfg', 'package.xml', 'requirements.txt', 'MANIFEST.in',
                 'resource', 'config', 'rviz', 'launch', 'scripts', 'helicoid_sim')


def run(*args, timeout=300, **kwargs):
    done = subprocess.run([str(a) for a in args], capture_output=True, text=True,
                          timeout=timeout, **kwargs)
    assert done.returncode == 0, f'{args}:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}'
    return done


@pytest.mark.slow
def test_pip_install_in_a_fresh_venv_gives_a_cli_that_runs_without_ros(tmp_path):
    source = tmp_path / 'src'
    source.mkdir()
    for name in PACKAGE_FILES:
        path = harness.REPO / name
        if path.is_dir():
            shutil.copytree(path, source / name, ignore=shutil.ignore_patterns('__pycache__'))
        else:
            shutil.copy2(path, source / name)
    venv = tmp_path / 'venv'
    run(sys.executable, '-m', 'venv', venv)
    python, cli = venv / 'bin' / 'python', venv / 'bin' / 'helicoid-sim'
    # --no-compile: pip's byte-compiling of every module of scipy and numba (11 s here) is no
    # part of the check; the modules the CLI imports are compiled as it imports them.
    run(python, '-m', 'pip', 'install', '--quiet', '--no-compile', source, timeout=600,
        cwd=tmp_path)

    # A wheel carries no numba cache: the first use compiles the engine, and says so first.
    out = tmp_path / 'run.csv'
    done = run(cli, 'simulate', '--duration', '0.2', '--output', out, cwd=tmp_path)
    assert done.stderr == engine.one.compile_line + '\n'
    assert run(cli, 'simulate', '--duration', '0.2', '--output', out, cwd=tmp_path).stderr == ''
    with open(out, newline='') as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 201 and float(rows[-1]['t']) == 0.2
    assert 'lift height' in done.stdout
    # The venv has no ROS: the CLI ran without it.
    probe = subprocess.run([python, '-c', 'import rclpy'], capture_output=True, timeout=60)
    assert probe.returncode != 0
