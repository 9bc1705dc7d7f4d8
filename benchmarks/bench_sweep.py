"""
Benchmark ``helicoid-sim sweep`` here against a two-worker Dask LocalCluster.

For each grid, in one process: the sweep as the CLI runs it (``cli.main``, in this process,
default chunks), then the same chunks of ``sweep._run_chunk`` on a pool of two spawned
processes (the local alternative, timed to re-check the choice of running chunks here one
after the other), then ``sweep --scheduler`` on a ``distributed.LocalCluster`` of two
single-threaded worker processes on 127.0.0.1. Every run is timed after a warm-up run of the
same kind (the compiled kernel loaded, the workers started). The cluster's CSV must be
byte-identical to the local one, and the pool's rows the same: otherwise the exit code is 1.
Times depend on what else the machine runs: the load average is printed with them.

Grids: the README's (config/closed.yaml, omega 0 to 30 rad/s by 61, helix angle 5 to 30 deg
by 26, 2 s, both stages) and a stage-1 one (no casing, 20 000 members, 0.1 s).

Run after ``make build`` (needs dask and distributed, as the tests do)::

    .venv/bin/python benchmarks/bench_sweep.py [--repeat 3]

"""

import argparse
import contextlib
import io
import multiprocessing
import os
import pathlib
import sys
import tempfile
import time

REPO = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))  # run from a checkout
from helicoid_sim.cli import build_parser, main as cli  # noqa: E402, I100
from helicoid_sim.cli import sweep  # noqa: E402, I100
from helicoid_sim.cli.common import resolve_params  # noqa: E402, I100
from helicoid_sim.core.batch import members_from_values  # noqa: E402, I100

GRIDS = {
    'closed.yaml 61 x 26, 2 s': ['--params-file', str(REPO / 'config/closed.yaml'), '-s',
                                 'omega=0:30:61', '-s', 'helix_angle_deg=5:30:26',
                                 '--duration', '2'],
    'stage 1, 200 x 100, 0.1 s': ['-p', 'casing:=false', '-s', 'omega=5:30:200', '-s',
                                  'start_angle=-3:3:100', '--duration', '0.1'],
}


def timed_sweep(argv, output):
    """Run ``helicoid-sim sweep argv --output output``; return its wall time (s)."""
    start = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):
        code = cli(['sweep', '-q', '--output', output] + argv)
    if code != 0:
        raise SystemExit(f'sweep {argv} exited {code}')
    return time.perf_counter() - start


def pool_rows(pool, argv, workers):
    """Run the grid's default chunks on a pool of processes; return (s, rows)."""
    args = build_parser().parse_args(['sweep', '--output', 'x'] + argv)
    base, _ = resolve_params(args.params_file, args.overrides)
    values = sweep.grid([sweep.parse_axis(text) for text in args.axes])
    start = time.perf_counter()
    settings = sweep.parameter_values(values)
    members = members_from_values(base, settings)
    steady = [name for name in sweep.STEADY_COLUMNS if name not in values]
    bounds = sweep._bounds(len(members), None, workers)
    calls = [pool.apply_async(sweep._run_chunk, (
        members, a, b, args.duration, base,
        {name: column[a:b] for name, column in settings.items()}, steady)) for a, b in bounds]
    chunks = [call.get() for call in calls]
    seconds = time.perf_counter() - start
    return seconds, {name: sum((c[name] for c in chunks), []) for name in chunks[0]}


def best(function, repeat):
    return min(function() for _ in range(repeat))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0].strip())
    parser.add_argument('--repeat', type=int, default=3, help='runs of each, best kept')
    options = parser.parse_args(argv)
    import distributed
    wrong = 0
    start = time.perf_counter()
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host='127.0.0.1', dashboard_address=None,
                                  env={'PYTHONPATH': str(REPO)}) as cluster, \
            tempfile.TemporaryDirectory() as tmp, \
            multiprocessing.get_context('spawn').Pool(2) as processes:
        # Spawned, not forked: a fork of a process that has run OpenMP (the engine's threads)
        # is unsafe, and GNU OpenMP ends the child.
        print(f'LocalCluster of 2 workers up in {time.perf_counter() - start:.1f} s')
        remote = ['--scheduler', cluster.scheduler_address]
        for name, grid in GRIDS.items():
            here, there = os.path.join(tmp, 'here.csv'), os.path.join(tmp, 'there.csv')
            timed_sweep(grid, here)  # warm-ups: the kernel loaded, here and on the workers
            timed_sweep(grid + remote, there)
            local = best(lambda: timed_sweep(grid, here), options.repeat)
            dask = best(lambda: timed_sweep(grid + remote, there), options.repeat)
            pool_rows(processes, grid, 2)  # warm-up: the engine loaded in each process
            pool, rows = min((pool_rows(processes, grid, 2) for _ in range(options.repeat)),
                             key=lambda run: run[0])
            same = pathlib.Path(here).read_bytes() == pathlib.Path(there).read_bytes()
            members = len(rows['end_phase'])
            expected = _rows_of(here, list(rows))
            pooled = {key: [sweep._cell(v) for v in column] for key, column in rows.items()}
            same_pool = pooled == expected
            wrong += not (same and same_pool)
            print(f'{name}: {members} members, load average '
                  f'{" ".join(f"{x:.1f}" for x in os.getloadavg())}')
            print(f'  here, one chunk after the other   {local:6.2f} s '
                  f'{members / local:8.0f} members/s')
            print(f'  here, pool of 2 processes         {pool:6.2f} s '
                  f'{members / pool:8.0f} members/s  ({local / pool:.2f}x)'
                  f'{"" if same_pool else "  ROWS DIFFER"}')
            print(f'  LocalCluster, 2 workers x 1 thread {dask:5.2f} s '
                  f'{members / dask:8.0f} members/s  ({local / dask:.2f}x)'
                  f'{"  CSV byte-identical" if same else "  CSV DIFFERS"}')
    return 1 if wrong else 0


def _rows_of(path, columns):
    """Return the columns of a sweep CSV as lists of their text."""
    import csv
    with open(path, newline='', encoding='utf-8') as stream:
        rows = list(csv.DictReader(stream))
    return {name: [row[name] for row in rows] for name in columns}


if __name__ == '__main__':
    sys.exit(main())
