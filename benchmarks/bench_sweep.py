"""
Benchmark ``helicoid-sim sweep``: in this process, on its pool of processes, on Dask.

For each grid, through the CLI (``cli.main``) in this process: ``--jobs 1`` (the chunks here,
one after the other, the engine on every core), ``--jobs N`` (the pool of N spawned
processes, one per core this process may use, started anew by each run as a user's sweep
starts it), then ``--scheduler`` on a ``distributed.LocalCluster`` of N single-threaded worker
processes on 127.0.0.1 (started once). Every run is timed after a warm-up run of the same
kind; the best of --repeat is kept. The pool's and the cluster's CSV must be byte-identical
to the one of ``--jobs 1``: otherwise the exit code is 1. Times depend on what else the
machine runs: the load average is printed with them.

First the pool's start-up: a 2-member sweep in N one-member chunks with ``--jobs N`` less
the same with ``--jobs 1`` (spawn, imports, the engine's cache loaded in each worker), which
a pool has to pay back (the default is ``--jobs 1``).

Grids: config/closed.yaml with omega 0 to 30 rad/s by 61 and helix angle 5 to 30 deg by 26,
for 2 s, both stages; the same at 201 x 100 for 1 s; and a stage-1 one (no casing, 20 000
members, 0.1 s).

Run after ``make build`` (needs dask and distributed, as the tests do)::

    .venv/bin/python benchmarks/bench_sweep.py [--repeat 3]

"""

import argparse
import contextlib
import io
import os
import pathlib
import sys
import tempfile
import time

REPO = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))  # run from a checkout
from helicoid_sim.cli import main as cli  # noqa: E402, I100

CLOSED = ['--params-file', str(REPO / 'config/closed.yaml')]
GRIDS = {
    'closed.yaml 61 x 26, 2 s': CLOSED + ['-s', 'omega=0:30:61', '-s',
                                          'helix_angle_deg=5:30:26', '--duration', '2'],
    'closed.yaml 201 x 100, 1 s': CLOSED + ['-s', 'omega=0:30:201', '-s',
                                            'helix_angle_deg=5:30:100', '--duration', '1'],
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


def best(function, repeat):
    function()  # warm-up
    return min(function() for _ in range(repeat))


def load() -> str:
    return ' '.join(f'{x:.1f}' for x in os.getloadavg())


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0].strip())
    parser.add_argument('--repeat', type=int, default=3, help='runs of each, best kept')
    options = parser.parse_args(argv)
    import distributed
    cores = len(os.sched_getaffinity(0))
    jobs = ['--jobs', str(cores)]
    wrong = 0
    with tempfile.TemporaryDirectory() as tmp:
        csv = {kind: os.path.join(tmp, f'{kind}.csv') for kind in ('here', 'pool', 'dask')}
        tiny = ['-s', 'omega=1,2', '--duration', '0.01', '--chunk-size', '1']
        start_up = (best(lambda: timed_sweep(tiny + jobs, csv['pool']), options.repeat)
                    - best(lambda: timed_sweep(tiny + ['--jobs', '1'], csv['here']),
                           options.repeat))
        print(f'{cores} cores; the pool of {cores} processes starts in {start_up:.2f} s '
              f'(load average {load()})')
        start = time.perf_counter()
        with distributed.LocalCluster(n_workers=cores, threads_per_worker=1, processes=True,
                                      host='127.0.0.1', dashboard_address=None,
                                      env={'PYTHONPATH': str(REPO)}) as cluster:
            print(f'LocalCluster of {cores} workers up in {time.perf_counter() - start:.1f} s')
            remote = ['--scheduler', cluster.scheduler_address]
            for name, grid in GRIDS.items():
                wrong += _compare(name, grid, jobs, remote, csv, options.repeat)
    return 1 if wrong else 0


def _compare(name, grid, jobs, remote, csv, repeat) -> bool:
    """Time and print one grid here, on the pool and on the cluster; return if rows differ."""
    here = best(lambda: timed_sweep(grid + ['--jobs', '1'], csv['here']), repeat)
    pool = best(lambda: timed_sweep(grid + jobs, csv['pool']), repeat)
    dask = best(lambda: timed_sweep(grid + remote, csv['dask']), repeat)
    data = pathlib.Path(csv['here']).read_bytes()
    same_pool = pathlib.Path(csv['pool']).read_bytes() == data
    same_dask = pathlib.Path(csv['dask']).read_bytes() == data
    members = data.count(b'\n') - 1
    cores = int(jobs[1])
    print(f'{name}: {members} members, load average {load()}')
    print(f'  --jobs 1 (this process)          {here:6.2f} s {members / here:8.0f} members/s')
    print(f'  --jobs {cores} (pool of processes)    {pool:6.2f} s {members / pool:8.0f} '
          f'members/s  ({here / pool:.2f}x)'
          f'{"  CSV byte-identical" if same_pool else "  CSV DIFFERS"}')
    print(f'  LocalCluster, {cores} workers x 1 thread {dask:5.2f} s {members / dask:8.0f} '
          f'members/s  ({here / dask:.2f}x)'
          f'{"  CSV byte-identical" if same_dask else "  CSV DIFFERS"}')
    return not (same_pool and same_dask)


if __name__ == '__main__':
    sys.exit(main())
