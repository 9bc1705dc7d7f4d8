"""
Time the first pose of sim_node and the first ``helicoid-sim simulate`` after each install.

The install paths: ``make`` (this checkout's install/, after ``make build``), ``colcon``
(``colcon build --packages-select helicoid_sim`` alone, of a copy of the package's files in a
new workspace, as a fresh clone has them) and ``pip`` (``pip install .`` of such a copy into
a new venv, no ROS: ``simulate`` only). For each, the time of the build, then the starts:
warm, the cache as the build leaves it (its install step compiles the engine); cold, its numba
cache (``core/__pycache__/*.nbi``, ``*.nbc``) removed first, so that the start compiles it;
warm again, the cache that start wrote. pip's first start is the cold one (a wheel carries
no cache), its second the warm. Each cold start prints whether it said first that it
compiles. The node runs config/closed.yaml with particles 1 (the Simulator alone) or 100
(the cloud's many-member entry point too); ``simulate`` runs 0.5 s of config/closed.yaml.
Wall times; the machine may be shared (the load is printed).

Run after ``make build``, with install/setup.bash sourced::

    .venv/bin/python benchmarks/bench_start.py [--paths make,colcon,pip]

"""

import argparse
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'test'))
import node_harness as harness  # noqa: E402, I100
from geometry_msgs.msg import PoseStamped  # noqa: E402, I100
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402, I100

# What a fresh clone holds of the package (test/package/test_pip_install.py copies the same).
PACKAGE_FILES = ('setup.py', 'setup.cfg', 'package.xml', 'requirements.txt',
                 'requirements-noble.txt', 'MANIFEST.in',
                 'resource', 'config', 'rviz', 'launch', 'scripts', 'helicoid_sim')
COMPILE_LINE = 'compiling the physics engine (numba'


def clear_cache(base: pathlib.Path) -> int:
    """Remove the numba cache files of the core installed under base; return how many."""
    files = [p for p in base.rglob('*.nb[ic]')
             if p.parent.name == '__pycache__' and p.parent.parent.name == 'core']
    for path in files:
        path.unlink()
    return len(files)


def node_start(env: dict, particles: int) -> tuple:
    """Return the seconds from starting sim_node to its first pose, and what it printed."""
    start = time.monotonic()
    node = harness.NodeProcess(harness.find_executable(env), env,
                               ['--params-file', str(ROOT / 'config/closed.yaml'), '-p',
                                f'particles:={particles}'])
    tester = harness.Tester(watch=False)
    got = []
    tester.node.create_subscription(PoseStamped, 'pose', got.append,
                                    QoSProfile(depth=10,
                                               reliability=ReliabilityPolicy.RELIABLE))
    try:
        if not tester.spin_until(lambda: bool(got), 900.0):
            raise SystemExit(f'no pose from the node:\n{node.output()}')
        return time.monotonic() - start, node.output()
    finally:
        tester.close()
        node.stop()
        node.kill()


def simulate(command: str, env: dict) -> tuple:
    """Return the wall seconds of ``helicoid-sim simulate`` (0.5 s of closed.yaml), its stderr."""
    with tempfile.TemporaryDirectory() as tmp:
        start = time.monotonic()
        done = subprocess.run([command, 'simulate', '--params-file',
                               str(ROOT / 'config/closed.yaml'), '--duration', '0.5',
                               '--output', str(pathlib.Path(tmp) / 'run.csv')], env=env,
                              capture_output=True, text=True, check=True, timeout=900)
        return time.monotonic() - start, done.stderr


def fill_cache(env: dict) -> None:
    """Compile the engine into the cache of the install env has, as its build does, or load it."""
    subprocess.run([sys.executable, '-c', 'from helicoid_sim.core.engine import compile_engine;'
                    ' compile_engine()'], env=env, cwd=tempfile.gettempdir(),
                   capture_output=True, check=True, timeout=1800)


def starts(name: str, base: pathlib.Path, env: dict, run) -> None:
    """Print the warm, cold (cache removed) and warm again starts of run() on install base."""
    fill_cache(env)  # as the build left it, whatever a cold start before compiled
    warm, _ = run()
    removed = clear_cache(base)
    cold, said = run()
    again, quiet = run()
    told = 'said so first' if COMPILE_LINE in said else 'SAID NOTHING'
    extra = ', but said it compiles' if COMPILE_LINE in quiet else ''
    print(f'  {name}: warm {warm:.2f} s; cold {cold:.1f} s ({removed} cache files removed, '
          f'{told}); warm again {again:.2f} s{extra}', flush=True)


def copy_package(dest: pathlib.Path) -> pathlib.Path:
    """Copy the package's files (no caches, no build output) to dest; return it."""
    dest.mkdir(parents=True)
    for name in PACKAGE_FILES:
        path = ROOT / name
        if path.is_dir():
            shutil.copytree(path, dest / name, ignore=shutil.ignore_patterns('__pycache__'))
        else:
            shutil.copy2(path, dest / name)
    return dest


def timed(command, **kwargs) -> float:
    """Run command (it must succeed); return its wall seconds."""
    start = time.monotonic()
    done = subprocess.run(command, capture_output=True, text=True, **kwargs)
    if done.returncode != 0:
        raise SystemExit(f'{command[:3]} failed:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}')
    return time.monotonic() - start


def node_env(base: pathlib.Path) -> dict:
    """Return the environment of a shell that sourced base/setup.bash, the node's bin on PATH."""
    env = harness.sourced_environment(base)
    env['PATH'] = f'{base}/helicoid_sim/lib/helicoid_sim{os.pathsep}{env["PATH"]}'
    return env


def make_path(work: pathlib.Path) -> None:
    """Print the starts after ``make build`` (this checkout's install/)."""
    base = pathlib.Path(os.environ.get('HELICOID_SIM_INSTALL', ROOT / 'install')).resolve()
    env = node_env(base)
    print(f'make build ({base}):', flush=True)
    for particles in (1, 100):
        starts(f'sim_node, particles {particles}', base, env, lambda: node_start(env, particles))
    starts('helicoid-sim simulate 0.5 s', base, env, lambda: simulate('helicoid-sim', env))
    fill_cache(env)  # the install as make build left it, both entry points


def outside_env() -> dict:
    """Return this environment without this checkout's install (no prefix, no PYTHONPATH)."""
    env = {k: v for k, v in os.environ.items()
           if k not in ('AMENT_PREFIX_PATH', 'COLCON_PREFIX_PATH', 'PYTHONPATH')}
    kept = [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep)
            if p and not p.startswith(str(ROOT))]
    if kept:
        env['PYTHONPATH'] = os.pathsep.join(kept)
    return env


def colcon_path(work: pathlib.Path) -> None:
    """Print the build and the starts of ``colcon build --packages-select helicoid_sim``."""
    copy_package(work / 'ws' / 'src' / 'helicoid_sim')
    colcon = pathlib.Path(sys.executable).with_name('colcon')
    seconds = timed([str(colcon if colcon.exists() else 'colcon'), 'build',
                     '--packages-select', 'helicoid_sim'], cwd=work / 'ws', env=outside_env(),
                    timeout=1800)
    base = work / 'ws' / 'install'
    env = node_env(base)
    print(f'colcon build alone: {seconds:.0f} s (its install step compiles the engine)',
          flush=True)
    starts('sim_node, particles 1', base, env, lambda: node_start(env, 1))
    starts('helicoid-sim simulate 0.5 s', base, env, lambda: simulate('helicoid-sim', env))


def pip_path(work: pathlib.Path) -> None:
    """Print ``pip install .`` into a new venv (no ROS), the first and second ``simulate``."""
    source = copy_package(work / 'src')
    venv = work / 'venv'
    timed([sys.executable, '-m', 'venv', str(venv)], timeout=300)
    env = outside_env()
    seconds = timed([str(venv / 'bin' / 'python'), '-m', 'pip', 'install', '--quiet',
                     str(source)], cwd=work, env=env, timeout=1800)
    print(f'pip install . into a new venv: {seconds:.0f} s (a wheel: no compile, no cache)',
          flush=True)
    cli = str(venv / 'bin' / 'helicoid-sim')
    cold, said = simulate(cli, env)
    warm, quiet = simulate(cli, env)
    told = 'said so first' if COMPILE_LINE in said else 'SAID NOTHING'
    extra = ', but said it compiles' if COMPILE_LINE in quiet else ''
    print(f'  helicoid-sim simulate 0.5 s: cold (the first after the install) {cold:.1f} s '
          f'({told}); warm {warm:.2f} s{extra}', flush=True)


PATHS = {'make': make_path, 'colcon': colcon_path, 'pip': pip_path}


def main() -> int:
    """Print the build and start times of each install path asked for."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--paths', default='make,colcon,pip',
                        help='install paths, comma-separated: make, colcon, pip')
    names = parser.parse_args().paths.split(',')
    unknown = sorted(set(names) - set(PATHS))
    if unknown:
        parser.error(f'unknown install paths: {", ".join(unknown)} (make, colcon, pip)')
    print(f'machine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}', flush=True)
    for name in names:
        with tempfile.TemporaryDirectory(prefix=f'bench_start_{name}_') as tmp:
            PATHS[name](pathlib.Path(tmp))
        print(f'  (load average {os.getloadavg()[0]:.1f})', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
