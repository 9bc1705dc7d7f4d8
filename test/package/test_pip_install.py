"""
``pip install .`` in a fresh venv without ROS gives a working ``helicoid-sim``, and bags too.

The package's files are copied to a temporary directory first (an in-tree build would leave
build/ and *.egg-info in the checkout), and installed into a new venv of this Python without
--system-site-packages, so that a dependency setup.py does not declare is missing there as
it is for a user. Wheels come from pip's index and cache as configured on the machine.
The package's own wheel is built once, as ``pip install .`` builds it; the same venv then
gets the extras ``[plot,bag]`` from that wheel, and the bag commands run without ROS. The
venv is made without pip of its own: this Python's pip installs into it (``--python``).

"""

import csv
import os
import shutil
import subprocess
import sys

from helicoid_sim.core import engine
import node_harness as harness
import numba
import pytest

PACKAGE_FILES = ('setup.py', 'setup.cfg', 'package.xml', 'requirements.txt',
                 'requirements-noble.txt', 'MANIFEST.in',
                 'resource', 'config', 'rviz', 'launch', 'scripts', 'helicoid_sim')


def venv_env(host: bool = False) -> dict:
    """
    Return this environment without PYTHONPATH, for the venv's commands (or with host, pip's).

    Under `make test` PYTHONPATH holds the colcon install, whose helicoid_sim (and its engine
    cache) the venv's CLI would import instead of its own. The venv's commands also go
    without PYTHONDONTWRITEBYTECODE (CI sets it): with it, and pip's byte-compiling left out
    (install), every command in the venv compiled numpy, scipy, numba and matplotlib from
    source again, 4 s of CPU each here. A user's Python writes that bytecode at the first
    import, as the venv's now does. This Python's own pip and venv write none.

    """
    drop = ('PYTHONPATH',) if host else ('PYTHONPATH', 'PYTHONDONTWRITEBYTECODE')
    return {k: v for k, v in os.environ.items() if k not in drop}


def run(*args, timeout=300, host=False, **kwargs):
    # The timeouts (s) stop a hang, scaled to the machine: the engine's compile alone took
    # more than 300 s at a load of 14 on 2 cores (2026-12-24).
    done = subprocess.run([str(a) for a in args], capture_output=True, text=True,
                          timeout=harness.deadline(timeout), env=venv_env(host), **kwargs)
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
    run(sys.executable, '-m', 'pip', 'wheel', '--quiet', '--no-deps', '--wheel-dir',
        tmp_path / 'wheels', source, timeout=600, cwd=tmp_path, host=True)
    wheel, = (tmp_path / 'wheels').glob('helicoid_sim-*.whl')
    venv = tmp_path / 'venv'
    run(sys.executable, '-m', 'venv', '--without-pip', venv, host=True)
    python, cli = venv / 'bin' / 'python', venv / 'bin' / 'helicoid-sim'
    install(python, wheel, tmp_path)

    # A wheel carries no numba cache: a user's first run compiles the engine, and says so
    # first (test/core/test_compile.py). The compile itself, 46 s of CPU, is not repeated
    # here when the venv's numba is this one: the source tree's cache, of the same sources,
    # is copied into the venv. (make test-noble's venv gets the newest numba from pip.)
    would = run(python, '-c', 'import numba; from helicoid_sim.core import engine, jit; '
                'print(jit.will_compile(engine.one), jit.will_compile(engine.many), '
                'numba.__version__)', cwd=tmp_path)
    assert would.stdout.split()[:2] == ['True', 'True']
    copied = would.stdout.split()[2] == numba.__version__
    if copied:
        engine.compile_engine()  # the source tree's cache, compiled or loaded
        cache, = venv.glob('lib/python3*/site-packages/helicoid_sim/core')
        (cache / '__pycache__').mkdir(exist_ok=True)
        for path in (harness.REPO / 'helicoid_sim/core/__pycache__').glob('engine.*.nb[ic]'):
            shutil.copy2(path, cache / '__pycache__' / path.name)
    out = tmp_path / 'run.csv'
    done = run(cli, 'simulate', '--duration', '0.2', '--output', out, cwd=tmp_path)
    assert done.stderr == ('' if copied else engine.one.compile_line + '\n')
    with open(out, newline='') as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 201 and float(rows[-1]['t']) == 0.2
    assert 'lift height' in done.stdout
    # The venv has no ROS: the CLI ran without it.
    probe = subprocess.run([python, '-c', 'import rclpy'], capture_output=True,
                           timeout=harness.deadline(60),
                           env=venv_env())
    assert probe.returncode != 0

    # Without the bag extra, --bag is refused in one line naming it, before the run.
    bag = tmp_path / 'bag'
    refused = subprocess.run([cli, 'simulate', '--duration', '0.1', '--output',
                              tmp_path / 'b.csv', '--bag', bag],
                             capture_output=True, text=True, timeout=harness.deadline(120),
                             cwd=tmp_path, env=venv_env())
    assert refused.returncode == 2 and refused.stdout == ''
    assert refused.stderr.count('\n') == 1 and "pip install '.[bag]'" in refused.stderr
    assert not bag.exists() and not (tmp_path / 'b.csv').exists()
    bags_without_ros(python, cli, wheel, tmp_path)


def install(python, wheel, cwd, extras=''):
    # --no-compile: pip's byte-compiling of every module of scipy and numba (11 s here) is no
    # part of the check; the modules the CLI imports are compiled as it imports them.
    run(sys.executable, '-m', 'pip', '--python', python, 'install', '--quiet', '--no-compile',
        f'{wheel}{extras}', timeout=600, cwd=cwd, host=True)


def bags_without_ros(python, cli, wheel, tmp_path):
    """With [plot,bag]: simulate --bag, then bag-repair, plot, fit --bag on it, no ROS."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    install(python, wheel, tmp_path, '[plot,bag]')
    out, bag = tmp_path / 'p.csv', tmp_path / 'pbag'
    done = run(cli, 'simulate', '-p', 'omega:=20', '--duration', '0.5', '--output', out,
               '--bag', bag, cwd=tmp_path)
    assert done.stderr == ''
    with open(out, newline='') as f:
        rows = list(csv.DictReader(f))
    with open(next(bag.glob('*.mcap')), 'rb') as f:
        poses = [(m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec, m.pose.position)
                 for _, _, _, m in make_reader(f, decoder_factories=[DecoderFactory()])
                 .iter_decoded_messages(topics=['/pose'])]
    assert [(p.x, p.y, p.z) for _, p in poses] == [
        (float(r['x']), float(r['y']), float(r['z'])) for r in rows]
    stamps = [t for t, _ in poses]
    assert all(b > a for a, b in zip(stamps, stamps[1:])) and len(stamps) == len(rows) > 100
    assert 'complete' in run(cli, 'bag-repair', bag, cwd=tmp_path).stdout
    run(cli, 'plot', bag, '-p', 'omega:=20', '--output', tmp_path / 'p.png', cwd=tmp_path)
    assert (tmp_path / 'p.png').stat().st_size > 10_000
    fitted = run(cli, 'fit', '-p', 'omega:=20', '--bag', bag, '--fit', 'friction',
                 cwd=tmp_path)
    assert fitted.stdout.startswith('friction = '), fitted.stdout
    probe = subprocess.run([python, '-c', 'import rclpy'], capture_output=True,
                           timeout=harness.deadline(60),
                           env=venv_env())
    assert probe.returncode != 0
