"""
Benchmark the whole ``helicoid-sim sweep`` against the engine alone, on the same members.

The issue's case: a closed blade without a casing, 0.1 s from rest at 0.03 m, omega 5 to 30
rad/s by --omegas, start angle -3 to 3 rad by 100 (200,000 members by default). In one
process, taken in turn so that both see the same load, best of --repeat after a warm-up:

- the engine alone: ``members_from_values`` and ``Batch(members).run(0.1)`` on every member
  at once, the engine on every core (as benchmarks/bench_batch.py);
- the sweep through ``cli.main`` as a user's command runs it (its default, ``--jobs 1``,
  then ``--jobs N``, the pool): the grid, the members, the engine in chunks, the design
  columns, the CSV written to a temporary file. Python's start and imports are not in it
  (the process is warm, as the engine's figure is).

A loop of solve_ivp (bench_batch.solve_ivp_loop) runs --sample of the members; its rate
scales to all. Printed: members/s of each, the sweep's share of the engine's rate (target
TARGET_SHARE) and its ratio to solve_ivp (target TARGET_RATIO), with the load average, and
the CPU time of this process (every thread; a pool's workers are not counted), which a
loaded machine changes less than the wall time. A missed target is printed, never an
error: this machine may be shared.

Run after ``make build``::

    .venv/bin/python benchmarks/bench_sweep_engine.py [--omegas 2000] [--repeat 3]

"""

import argparse
import contextlib
import io
import os
import pathlib
import sys
import tempfile
import time

HERE = pathlib.Path(__file__).resolve().parent
sys.path[:0] = [str(HERE.parent), str(HERE)]  # run from a checkout
from bench_batch import solve_ivp_loop  # noqa: E402, I100
from helicoid_sim.cli import main as cli  # noqa: E402, I100
from helicoid_sim.core import Params  # noqa: E402, I100
from helicoid_sim.core.batch import Batch, members_from_values  # noqa: E402, I100
import numpy as np  # noqa: E402, I100

DURATION = 0.1  # s
ANGLES = 100
TARGET_SHARE = 0.8  # of the engine's members/s
TARGET_RATIO = 300  # times solve_ivp's members/s


def grid_argv(omegas: int) -> list:
    """Return the sweep's arguments of the case (no --output)."""
    return ['-p', 'casing:=false', '-s', f'omega=5:30:{omegas}', '-s',
            f'start_angle=-3:3:{ANGLES}', '--duration', str(DURATION)]


def case(omegas: int):
    """Return (base Params, omega per member, start angle per member) of the sweep's grid."""
    omega, angle = np.meshgrid(np.linspace(5.0, 30.0, omegas), np.linspace(-3.0, 3.0, ANGLES),
                               indexing='ij')
    return Params.from_flat({'casing': False}), omega.ravel(), angle.ravel()


def engine_seconds(base, omega, angle):
    """Return the (wall, CPU) time (s) of building and running the members with the engine."""
    start, cpu = time.perf_counter(), time.process_time()
    members = members_from_values(base, {'omega': omega, 'start_angle': angle})
    Batch(members).run(DURATION)
    return time.perf_counter() - start, time.process_time() - cpu


def sweep_seconds(argv, output):
    """Return the (wall, CPU) time (s) of ``helicoid-sim sweep argv --output output`` here."""
    start, cpu = time.perf_counter(), time.process_time()
    with contextlib.redirect_stdout(io.StringIO()):
        code = cli(['sweep', '-q', '--output', output] + argv)
    if code != 0:
        raise SystemExit(f'sweep {argv} exited {code}')
    return time.perf_counter() - start, time.process_time() - cpu


def load() -> str:
    return ' '.join(f'{x:.1f}' for x in os.getloadavg())


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0].strip())
    parser.add_argument('--omegas', type=int, default=2000, help='omega values (x 100 angles)')
    parser.add_argument('--repeat', type=int, default=3, help='runs of each, best kept')
    parser.add_argument('--sample', type=int, default=100, help='members run by solve_ivp')
    options = parser.parse_args(argv)
    base, omega, angle = case(options.omegas)
    n = omega.size
    cores = len(os.sched_getaffinity(0))
    kinds = {'default': [], f'--jobs {cores}': ['--jobs', str(cores)]}
    extra_processes = {'default': False, f'--jobs {cores}': True}  # CPU time not all here
    print(f'{n} members, {cores} cores, load average {load()}', flush=True)
    best = dict.fromkeys(['engine', *kinds], (np.inf, np.inf))  # (wall, CPU), each's best
    with tempfile.TemporaryDirectory() as tmp:
        output = os.path.join(tmp, 'sweep.csv')
        for turn in range(options.repeat + 1):  # the first a warm-up
            seconds = {'engine': engine_seconds(base, omega, angle)}
            seconds.update({kind: sweep_seconds(grid_argv(options.omegas) + extra, output)
                            for kind, extra in kinds.items()})
            if turn:
                best = {kind: tuple(map(min, best[kind], seconds[kind])) for kind in best}
    cpu = {kind: best[kind][1] for kind in best}
    best = {kind: best[kind][0] for kind in best}
    picked = np.random.default_rng(1).choice(n, min(options.sample, n), replace=False)
    ivp_cpu = time.process_time()
    ivp_seconds = solve_ivp_loop(base, omega, angle, picked)[0]
    ivp_cpu = (time.process_time() - ivp_cpu) / len(picked) * n  # s of CPU for all members
    ivp_rate = len(picked) / ivp_seconds
    engine_rate = n / best['engine']
    print(f'engine alone: {best["engine"]:.2f} s, {engine_rate:,.0f} members/s, '
          f'{cpu["engine"]:.2f} s of CPU; solve_ivp {ivp_rate:,.1f} members/s ({len(picked)} '
          f'run, scaled); load average {load()}')
    for kind in kinds:
        rate = n / best[kind]
        share, ratio = rate / engine_rate, rate / ivp_rate
        verdict = ', '.join(f'{what} {"met" if value >= target else "MISSED"}' for what, value,
                            target in (('share', share, TARGET_SHARE),
                                       ('ratio', ratio, TARGET_RATIO)))
        print(f'sweep {kind:>9}: {best[kind]:.2f} s, {rate:,.0f} members/s, {100 * share:.0f} % '
              f'of the engine (target {100 * TARGET_SHARE:.0f} %), {ratio:,.0f} times solve_ivp '
              f'(target {TARGET_RATIO}): {verdict}' + (
                  '' if extra_processes[kind] else
                  f'; per CPU second {100 * cpu["engine"] / cpu[kind]:.0f} % of the '
                  f"engine's rate and {ivp_cpu / cpu[kind]:,.0f} times solve_ivp's "
                  f'({cpu[kind]:.2f} s of CPU, the engine {cpu["engine"]:.2f} s, solve_ivp '
                  f'{ivp_cpu:,.0f} s scaled)'))
    return 0


if __name__ == '__main__':
    sys.exit(main())
