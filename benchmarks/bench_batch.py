"""
Benchmark the batch engine against a loop of solve_ivp, and the node with many particles.

Part 1, in one process and on the same cases: N members (closed blade without a casing,
omega uniform in [5, 25] rad/s, start angle uniform in [-pi, pi], seeded; each slides for the
whole 1 s) run by ``Batch.run(1.0)`` (members built, validated and run, after a warm-up run
that loads the compiled kernel), and by a loop of
``scipy.integrate.solve_ivp`` (DOP853, the same rtol 1e-10 and atol 1e-12, the Python
right-hand side ``dynamics.sliding_rhs``, no events) per member. For 10 000 and 100 000
members the baseline is timed on a sample of members (``--sample``, default 200) and its
members per second taken from that. Every baseline member is checked against its batch
member: final positions within 1e-8 m. Peak memory of the batch run: tracemalloc (numpy's
arrays included) in a second, untimed run, and the process's peak RSS.

Part 2 (``--node``, default on): the colcon-built node at rate_hz 100 with particles 1, 100,
1000 (config/unbounded.yaml, end_time 0): poses received per second and the node's CPU share,
with benchmarks/bench_node.py's machinery.

Run after ``make build`` (``make bench`` does)::

    .venv/bin/python benchmarks/bench_batch.py [--counts 1 100 10000 100000] [--no-node]

BLAS runs on one thread (OPENBLAS_NUM_THREADS=1, set here before numpy loads): the batch
engine's stage sums are small matrix products, and a second BLAS thread on a shared 2-core
machine made them up to five times slower.

"""

import argparse
import os
import pathlib
import resource
import sys
import time
import tracemalloc

os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))  # run from a checkout
from helicoid_sim.core import dynamics, geometry, Params  # noqa: E402, I100
from helicoid_sim.core.batch import Batch, members_from_values  # noqa: E402, I100
import numpy as np  # noqa: E402, I100
from scipy.integrate import solve_ivp  # noqa: E402, I100

T_END = 1.0
AGREEMENT = 1e-8  # m
BASE = {'helicoid_type': 'closed', 'casing': False}


def cases(n: int, seed: int = 0):
    """Return the omega (rad/s) and start_angle (rad) arrays of n members."""
    rng = np.random.default_rng(seed)
    return rng.uniform(5.0, 25.0, n), rng.uniform(-np.pi, np.pi, n)


def run_batch(n: int):
    """Build and run n members; return (seconds, result)."""
    omega, angle = cases(n)
    base = Params.from_flat(BASE)
    start = time.perf_counter()
    members = members_from_values(base, {'omega': omega, 'start_angle': angle})
    result = Batch(members).run(T_END)
    return time.perf_counter() - start, result


def peak_memory(n: int) -> float:
    """Return the tracemalloc peak (MB) of building and running n members."""
    omega, angle = cases(n)
    tracemalloc.start()
    members = members_from_values(Params.from_flat(BASE), {'omega': omega,
                                                           'start_angle': angle})
    Batch(members).run(T_END)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak / 1e6


def baseline(indices, n: int):
    """Run solve_ivp for the members ``indices`` of n; return (seconds, final positions)."""
    omega, angle = cases(n)
    base = Params.from_flat(BASE)
    out = np.empty((3, len(indices)))
    start = time.perf_counter()
    for k, i in enumerate(indices):
        params = base.with_values(omega=float(omega[i]), start_angle=float(angle[i]))
        blade, part = params.blade, params.particle
        y0 = [blade.u_of_rho(params.start.start_radius), params.start.start_angle, 0.0, 0.0]
        sol = solve_ivp(dynamics.sliding_rhs, (0.0, T_END), y0, method='DOP853',
                        rtol=params.rtol, atol=params.atol,
                        args=(blade, params.omega, part.friction, part.gravity))
        u, a = sol.y[0, -1], sol.y[1, -1]
        out[:, k] = geometry.absolute_position(blade, -params.omega * T_END, u, a)
    return time.perf_counter() - start, out


def bench_members(counts, sample: int) -> list:
    """Print and return a row per member count: members/s of each, ratio, memory."""
    rows = []
    run_batch(10)  # loads (or, in a fresh install, compiles) the kernel: not timed
    print(f'{"members":>8} {"batch s":>9} {"batch /s":>10} {"baseline /s":>12} '
          f'{"ratio":>7} {"agree m":>9} {"peak MB":>8}  baseline timed on', flush=True)
    for n in counts:
        seconds, result = run_batch(n)
        if set(result.phase.tolist()) != {'sliding'} or len(result.events['t']):
            raise SystemExit('a case met an event: the baseline (no events) would differ')
        picked = np.arange(n) if n <= sample else \
            np.random.default_rng(1).choice(n, sample, replace=False)
        base_s, positions = baseline(picked, n)
        got = np.array([result.x[-1, picked], result.y[-1, picked], result.z[-1, picked]])
        worst = float(np.abs(got - positions).max())
        if worst > AGREEMENT:
            raise SystemExit(f'batch and solve_ivp differ by {worst} m at n = {n}')
        batch_rate, base_rate = n / seconds, len(picked) / base_s
        peak = peak_memory(n)
        rows.append((n, seconds, batch_rate, base_rate, batch_rate / base_rate, worst, peak))
        which = 'all members' if len(picked) == n else f'a sample of {len(picked)}'
        print(f'{n:>8} {seconds:>9.3f} {batch_rate:>10.0f} {base_rate:>12.1f} '
              f'{batch_rate / base_rate:>6.0f}x {worst:>9.1e} {peak:>8.1f}  {which}',
              flush=True)
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3
    print(f'peak RSS of this process: {rss:.0f} MB', flush=True)
    return rows


def bench_node(particles, seconds: float) -> None:
    """Print the node's publish rate and CPU share at rate_hz 100 per particle count."""
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
    import bench_node
    for count in particles:
        r = bench_node.measure(100.0, seconds, 1.0, 'config/unbounded.yaml',
                               ['end_time:=0.0', f'particles:={count}'])
        ok = abs(r['rate_error_pct']) <= 5.0
        print(f"particles {count}: {r['received_rate_hz']:.2f} poses/s at rate_hz 100 "
              f"({r['rate_error_pct']:+.2f} %), {r['late']} late, {r['skipped']} skipped "
              f"ticks, node CPU {r['cpu_pct']:.1f} % of one core"
              f"{'' if ok else '  <-- outside 5 %'}", flush=True)


def main(argv=None) -> int:
    """Run both parts and print their tables."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--counts', type=int, nargs='+', default=[1, 100, 10000, 100000])
    parser.add_argument('--sample', type=int, default=200,
                        help='baseline members timed at larger counts')
    parser.add_argument('--particles', type=int, nargs='+', default=[1, 100, 1000])
    parser.add_argument('--seconds', type=float, default=10.0, help='node window, s')
    parser.add_argument('--no-node', action='store_true', help='skip the node part')
    args = parser.parse_args(argv)
    cpu = next((line.split(':', 1)[1].strip() for line in
                pathlib.Path('/proc/cpuinfo').read_text().splitlines()
                if line.startswith('model name')), 'unknown CPU')
    print(f'machine: {os.cpu_count()} CPUs ({cpu}); numpy {np.__version__}; '
          f'OPENBLAS_NUM_THREADS={os.environ["OPENBLAS_NUM_THREADS"]}', flush=True)
    bench_members(args.counts, args.sample)
    if not args.no_node:
        bench_node(args.particles, args.seconds)
    return 0


if __name__ == '__main__':
    sys.exit(main())
