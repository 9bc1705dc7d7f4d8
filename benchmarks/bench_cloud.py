"""
Benchmark the node's cloud in one process: the CPU time of its part of a tick.

What the node does for ``cloud`` at each tick of ``--rate`` Hz over ``--seconds`` of
simulated time: ``Cloud.advance_to(t)`` for ``--particles`` - 1 grains (core/stream.py:
advance, feed the ended runs again, place the grains) and the PoseArray's bytes
(ros.messages.PoseArrayEncoder). Printed: CPU time per tick (process time, every thread)
of each part, mean, median and worst, and the batch's member count; with ``--profile``,
cProfile's top functions (wall time). Without DDS: bench_node.py measures the node itself.

Run after ``make build`` (``make bench`` does), with the install sourced::

    .venv/bin/python benchmarks/bench_cloud.py [--particles 10000] [--rate 100]
        [--seconds 3] [-p end_time:=1.0] [-p conveyor_height:=5.0] [--profile]

"""

import argparse
import cProfile
import pathlib
import pstats
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))  # run from a checkout
from helicoid_sim.core import Params  # noqa: E402, I100
from helicoid_sim.core.stream import Cloud  # noqa: E402, I100
from helicoid_sim.ros.messages import PoseArrayEncoder  # noqa: E402, I100
from helicoid_sim.parameters.files import load_params_file, read_override  # noqa: E402, I100
import numpy as np  # noqa: E402, I100


def measure(params: Params, particles: int, rate: float, seconds: float) -> np.ndarray:
    """Return the CPU time (s) of each tick's two parts, shape (ticks, 2)."""
    cloud = Cloud(params, particles - 1)
    encoder = PoseArrayEncoder('world', particles)
    positions = np.zeros((3, particles))  # particle 0 (the Simulator's) left at 0 here
    ticks = int(round(seconds * rate))
    cost = np.zeros((ticks, 2))
    for i in range(1, ticks + 1):
        start = time.process_time()
        positions[:, 1:] = cloud.advance_to(i / rate)
        placed = time.process_time()
        encoder.encode(i // int(rate), 0, positions)
        cost[i - 1] = placed - start, time.process_time() - placed
    return cost, cloud


def main(argv=None) -> int:
    """Run the cloud at one rate and print its CPU time per tick."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--particles', type=int, default=10000)
    parser.add_argument('--rate', type=float, default=100.0, help='ticks per second, Hz')
    parser.add_argument('--seconds', type=float, default=3.0, help='simulated time, s')
    parser.add_argument('--params-file', default='config/unbounded.yaml')
    parser.add_argument('-p', dest='overrides', action='append', default=[],
                        metavar='NAME:=VALUE', help='parameter overrides')
    parser.add_argument('--profile', action='store_true', help="print cProfile's top 15")
    args = parser.parse_args(argv)
    values = load_params_file(args.params_file)
    values.update(read_override(text) for text in args.overrides)
    params = Params.from_flat({k: v for k, v in values.items() if k in Params().flat()})
    profile = cProfile.Profile() if args.profile else None
    if profile:
        profile.enable()
    cost, cloud = measure(params, args.particles, args.rate, args.seconds)
    if profile:
        profile.disable()
        pstats.Stats(profile).sort_stats('cumulative').print_stats(15)
    ms = cost * 1e3
    total = ms.sum(axis=1)
    print(f'particles {args.particles}, {args.rate:g} Hz, {len(ms)} ticks, '
          f'{cloud.members} batch members ({cloud.batch.n} kept), {cloud.refed} grains fed '
          f'again; CPU per tick: '
          f'advance and place {ms[:, 0].mean():.2f} ms (median {np.median(ms[:, 0]):.2f}, '
          f'worst {ms[:, 0].max():.1f}), encode {ms[:, 1].mean():.2f} ms; total '
          f'{total.mean():.2f} ms = {total.mean() * args.rate / 10:.1f} % of a core')
    return 0


if __name__ == '__main__':
    sys.exit(main())
