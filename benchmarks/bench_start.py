"""
Time a cold and a warm start of sim_node (to its first pose) and of ``helicoid-sim simulate``.

Cold: the engine's numba cache in the install (``__pycache__/*.nbi``, ``*.nbc`` next to the
installed core) is removed first, so the start compiles it (and caches it again); warm: the
start that follows, which loads the cache. The node runs config/closed.yaml with particles 1
(the Simulator alone) and then with particles 100 (the cloud's many-member entry point too);
``simulate`` runs 0.5 s of config/closed.yaml. Prints wall times; the machine may be shared
(the load is printed).

Run after ``make build``::

    .venv/bin/python benchmarks/bench_start.py

"""

import os
import pathlib
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'test'))
import node_harness as harness  # noqa: E402, I100
from geometry_msgs.msg import PoseStamped  # noqa: E402, I100
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402, I100


def clear_cache(base: pathlib.Path) -> int:
    """Remove the numba cache files of the install; return how many."""
    files = [p for p in base.rglob('*.nb[ic]')
             if p.parent.name == '__pycache__' and p.parent.parent.name == 'core']
    for path in files:
        path.unlink()
    return len(files)


def node_start(env: dict, particles: int) -> float:
    """Return the seconds from starting sim_node to receiving its first pose."""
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
        if not tester.spin_until(lambda: bool(got), 600.0):
            raise SystemExit(f'no pose from the node:\n{node.output()}')
        return time.monotonic() - start
    finally:
        tester.close()
        node.stop()
        node.kill()


def simulate(env: dict) -> float:
    """Return the wall seconds of ``helicoid-sim simulate`` for 0.5 s of closed.yaml."""
    with tempfile.TemporaryDirectory() as tmp:
        start = time.monotonic()
        subprocess.run(['helicoid-sim', 'simulate', '--params-file',
                        str(ROOT / 'config/closed.yaml'), '--duration', '0.5', '--output',
                        str(pathlib.Path(tmp) / 'run.csv')], env=env, check=True,
                       timeout=900)
        return time.monotonic() - start


def main() -> int:
    """Print cold and warm start times of the node and of simulate."""
    base = harness.install_base()
    env = harness.sourced_environment(base)
    env['PATH'] = f'{base}/helicoid_sim/lib/helicoid_sim{os.pathsep}{env["PATH"]}'
    print(f'machine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}', flush=True)
    for name, run in (('sim_node, particles 1', lambda: node_start(env, 1)),
                      ('sim_node, particles 100', lambda: node_start(env, 100)),
                      ('helicoid-sim simulate 0.5 s', lambda: simulate(env))):
        removed = clear_cache(base)
        cold = run()
        warm = run()
        print(f'{name}: cold {cold:.1f} s ({removed} cache files removed first), '
              f'warm {warm:.2f} s', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
