"""
Time the power figures: per node tick (one Sample), per trajectory, and the work of a run.

Prints the median wall time of power.sample_figures on one Sample (what the node computes
each tick for its power and specific_energy topics), of add_power_columns on a 1 s
trajectory sampled every 1 ms, of the plain run itself, and of work.run_work (its runs and
quadrature) on the paper's open start at omega 20 rad/s for 0.5 s.

Run: .venv/bin/python benchmarks/bench_power.py [--repeats N] (make bench runs it too)
"""

import argparse
import pathlib
import statistics
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))  # run from a checkout
from helicoid_sim.core import Params, Simulator  # noqa: E402, I100
from helicoid_sim.design.power import add_power_columns, sample_figures  # noqa: E402, I100
from helicoid_sim.design.work import run_work  # noqa: E402, I100
import numpy as np  # noqa: E402, I100

OPEN = {'helicoid_type': 'open', 'inner_radius': 0.03, 'start_radius': 0.03, 'omega': 20.0}


def median_time(call, repeats: int, inner: int = 1) -> float:
    """Return the median wall time (s) of call() over repeats rounds of inner calls."""
    call()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(inner):
            call()
        times.append((time.perf_counter() - start) / inner)
    return statistics.median(times)


def main() -> None:
    """Print the timings."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--repeats', type=int, default=7)
    repeats = parser.parse_args().repeats
    params = Params.from_flat(OPEN)
    sample = Simulator(params).advance_to(0.3)
    t_eval = np.linspace(0.0, 1.0, 1001)
    run = Simulator(params).run(1.0, t_eval)
    timings = {
        'sample_figures, one Sample (a node tick)': median_time(
            lambda: sample_figures(sample, params), repeats, 200),
        'add_power_columns, 1001 rows': median_time(
            lambda: add_power_columns(run.columns, params), repeats, 20),
        'Simulator.run, 1 s, 1001 rows (for scale)': median_time(
            lambda: Simulator(params).run(1.0, t_eval), repeats),
        'run_work, 0.5 s (runs and quadrature)': median_time(
            lambda: run_work(params, 0.5), repeats),
    }
    for name, seconds in timings.items():
        print(f'{name}: {seconds * 1e3:.3f} ms (median of {repeats})')


if __name__ == '__main__':
    main()
