"""
Benchmark the engine on many members against a loop of solve_ivp, on one core and on all.

In one process and on the same members (seeded), for each case:

- stage 1: a closed blade without a casing, omega uniform in [5, 30] rad/s, start angle
  uniform in [-pi, pi], 0.1 s of sliding (no event), rtol 1e-9, atol 1e-12;
- stage 2: on the blade's edge at the casing (start_radius = R, start_alpha_dot 20 rad/s,
  casing_friction 0.2), omega uniform in [20, 40] rad/s, 0.1 s of lifting (no event).

Beside them, the stage-1 members on a screw tilted by TILTS degrees (axis_tilt_deg): the CPU
time per member on one core, best of ``--repeats``, and how their runs end (some stick,
slip and end at the shaft; no solve_ivp loop for these).

The engine (``Batch(members).run(0.1)``, members built and validated, timed best of
``--repeats``) runs on one core and on all (numba.set_num_threads); a loop of
``scipy.integrate.solve_ivp`` (DOP853, the same tolerances, the core's own right-hand side
in Python, no events) runs a sample of the members, each checked against its engine member:
final positions within 1e-8 m (a larger difference is the one failure: exit 1). Printed:
members/s of both, their ratio, the speed-up from 1 core to all, and the figure as a share
of the right-hand-side bound: right-hand-side evaluations per member (solve_ivp's count on
the same steps, plus the 3 of each step's interpolant, which the engine builds to look for
events inside the step) times the measured CPU cost of one evaluation: the engine's own
right-hand side (rhs.py, compiled as the engine is) on a member's rows inside a step, at
independent states (the cost when nothing waits; the engine's lanes overlap 4 members'
chains). The cost of one chain, each state formed from the last derivative as one member's
DOP853 stages are, is printed too. Where the rest goes: the events' 5 looks a step (their
measured cost) and what remains (stage sums, step control, interpolant, output). A missed
target is printed, never an error: this machine may be shared.

Run after ``make build`` (``make bench`` does)::

    .venv/bin/python benchmarks/bench_batch.py [--members 40000] [--sample 200]

"""

import argparse
import os
import pathlib
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))  # run from a checkout
from helicoid_sim.core import casing, dynamics, geometry, jit, Params  # noqa: E402, I100
from helicoid_sim.core.batch import Batch, members_from_values  # noqa: E402, I100
from helicoid_sim.core.events import values  # noqa: E402, I100
from helicoid_sim.core.layout import S  # noqa: E402, I100
from helicoid_sim.core.rhs import rhs  # noqa: E402, I100
import numba  # noqa: E402, I100
import numpy as np  # noqa: E402, I100
from scipy.integrate import solve_ivp  # noqa: E402, I100

T_END = 0.1
AGREEMENT = 1e-8  # m
TARGET_RATE = 150_000  # members/s on the stage-1 case with every core
TARGET_SPEEDUP = 1.8
TILTS = (1e-9, 30.0, 90.0)  # deg: the tilted screw's code at a vertical screw's physics, two tilts
CASES = {
    'stage 1': ({'helicoid_type': 'closed', 'casing': False, 'rtol': 1e-9}, (5.0, 30.0)),
    'stage 2': ({'helicoid_type': 'closed', 'casing': True, 'rtol': 1e-9, 'start_radius': 0.1,
                 'start_alpha_dot': 20.0, 'casing_friction': 0.2}, (20.0, 40.0)),
}


def members(case: str, n: int):
    """Return the Members of a case and their omega (rad/s) and start angles (rad)."""
    flat, (low, high) = CASES[case]
    rng = np.random.default_rng(0)
    omega, angle = rng.uniform(low, high, n), rng.uniform(-np.pi, np.pi, n)
    base = Params.from_flat(flat)
    return base, omega, angle


def run_engine(case: str, n: int, repeats: int):
    """
    Return (best seconds of building and running n members, the last result, CPU split).

    The split: CPU seconds (all threads) of validating the members, starting them, and
    running them, in the best repeat.

    """
    base, omega, angle = members(case, n)
    best, result, split = np.inf, None, None
    for _ in range(repeats):
        start, cpu = time.perf_counter(), time.process_time()
        built = members_from_values(base, {'omega': omega, 'start_angle': angle})
        cpu_built = time.process_time()
        batch = Batch(built)
        cpu_started = time.process_time()
        result = batch.run(T_END)
        seconds = time.perf_counter() - start
        if seconds < best:
            best = seconds
            split = (cpu_built - cpu, cpu_started - cpu_built, time.process_time() - cpu_started)
    events = len(result.events['t'])
    if events or len(set(result.phase.tolist())) != 1:
        raise SystemExit(f'{case}: {events} events, phases {set(result.phase.tolist())}: '
                         'the baseline (no events) would differ')
    return best, result, split


def baseline(case: str, n: int, picked):
    """Run solve_ivp on members ``picked``: (seconds, positions (3, k), evaluations, steps)."""
    return solve_ivp_loop(*members(case, n), picked)


def solve_ivp_loop(base, omega, angle, picked):
    """
    Run solve_ivp on members ``picked`` of base with omega, start angle (rad/s, rad) each.

    Return (seconds, positions (3, k), evaluations, steps) as ``baseline``.

    """
    out, evaluations, steps = np.empty((3, len(picked))), [], []
    start = time.perf_counter()
    for k, i in enumerate(picked):
        params = base.with_values(omega=float(omega[i]), start_angle=float(angle[i]))
        blade, part, start_ = params.blade, params.particle, params.start
        if blade.casing:  # lifting on the edge, alpha' > 0 throughout (s1 = +1)
            y0 = [casing.edge_terms(blade)[0], start_.start_angle, 0.0, start_.start_alpha_dot]
            rhs, args = casing.edge_rhs, (blade, params.omega, part.friction, part.f_casing,
                                          part.gravity, 1.0)
        else:
            y0 = [blade.u_of_rho(start_.start_radius), start_.start_angle, 0.0, 0.0]
            rhs, args = dynamics.sliding_rhs, (blade, params.omega, part.friction,
                                               part.gravity)
        sol = solve_ivp(rhs, (0.0, T_END), y0, method='DOP853', rtol=params.rtol,
                        atol=params.atol, args=args)
        evaluations.append(sol.nfev + 3 * (len(sol.t) - 1))
        steps.append(len(sol.t) - 1)
        u, a = sol.y[0, -1], sol.y[1, -1]
        out[:, k] = geometry.absolute_position(blade, -params.omega * T_END, u, a)
    return time.perf_counter() - start, out, float(np.mean(evaluations)), float(np.mean(steps))


@numba.njit(**{**jit.ENTRY_OPTIONS, 'cache': False})  # as the engine is compiled
def _rhs_loop(count, prm, st, chained):
    """
    Evaluate the engine's right-hand side count times on a member's rows; return a checksum.

    Chained: each state is formed from the last derivative, as a DOP853 stage is from the
    stages before it (the engine's case: each evaluation waits for the one before).
    Independent: states that need no earlier result (the core may overlap evaluations).

    """
    y0 = (st[S.Y], st[S.Y + 1], st[S.Y + 2], st[S.Y + 3])
    y, acc = y0, 0.0
    for i in range(count):
        d = rhs(prm, st, 1e-6, y)
        acc += d[2]
        if chained:
            y = (y0[0] + 1e-12 * d[0], y0[1] + 1e-12 * d[1], y0[2] + 1e-12 * d[2],
                 y0[3] + 1e-12 * d[3])
        else:
            y = (y0[0] + 1e-12 * i, y0[1], y0[2], y0[3])
    return acc


@numba.njit(**{**jit.ENTRY_OPTIONS, 'cache': False})  # as the engine is compiled
def _look_loop(count, prm, st):
    """Look at the events count times inside the member's last step; return a checksum."""
    acc, t_old, t_new = 0.0, st[S.TAU_OLD], st[S.TAU_NEW]
    for i in range(count):
        acc += values(prm, st, t_old + (t_new - t_old) * ((i % 4 + 1) / 5.0), 0.0)[0][1]
    return acc


def _cpu_per_call(loop, count, *args) -> float:
    """Return the best CPU time (s) per call of a compiled loop over 3 runs of count calls."""
    loop(10, *args)
    best = np.inf
    for _ in range(3):
        start = time.process_time()
        loop(count, *args)
        best = min(best, time.process_time() - start)
    return best / count


def unit_costs(case: str) -> dict:
    """
    Return the CPU cost (s) of the engine's own pieces on a member of the case, in a step.

    ``chained`` / ``independent``: one right-hand-side evaluation (see _rhs_loop); ``look``:
    one look at the events at a time inside a step (the engine looks 5 times a step).

    """
    base, omega, angle = members(case, 1)
    batch = Batch(members_from_values(base, {'omega': omega, 'start_angle': angle}))
    batch.advance_to(T_END / 20)  # inside a step of the case's own kind
    prm, st = batch._prm[0].copy(), batch._st[0].copy()
    return {'chained': _cpu_per_call(_rhs_loop, 2_000_000, prm, st, True),
            'independent': _cpu_per_call(_rhs_loop, 2_000_000, prm, st, False),
            'look': _cpu_per_call(_look_loop, 2_000_000, prm, st)}


def bench(case: str, n: int, sample: int, repeats: int) -> bool:
    """Print one case's figures; return whether the engine and solve_ivp agree."""
    cores = numba.config.NUMBA_NUM_THREADS
    rates, splits = {}, {}
    for threads in (1, cores):
        numba.set_num_threads(threads)
        seconds, result, splits[threads] = run_engine(case, n, repeats)
        rates[threads] = n / seconds
    picked = np.random.default_rng(1).choice(n, min(sample, n), replace=False)
    base_s, positions, evaluations, steps = baseline(case, n, picked)
    got = np.array([result.x[-1, picked], result.y[-1, picked], result.z[-1, picked]])
    worst = float(np.abs(got - positions).max())
    base_rate = len(picked) / base_s
    cost = unit_costs(case)
    rhs_s, chain_s = evaluations * cost['independent'], evaluations * cost['chained']
    looks_s = 5 * steps * cost['look']
    print(f'{case}: {n} members, engine {rates[1]:,.0f}/s on 1 core, {rates[cores]:,.0f}/s '
          f'on {cores} (x{rates[cores] / rates[1]:.2f}); solve_ivp {base_rate:,.1f}/s '
          f'(ratio {rates[cores] / base_rate:,.0f}); agreement {worst:.1e} m; '
          f'{evaluations:.0f} RHS per member in {steps:.1f} steps: 1-core bound '
          f'{1 / rhs_s:,.0f}/s, the engine at {100 * rates[1] * rhs_s:.0f} % of it', flush=True)
    built, started, ran = splits[1]
    ran_us = 1e6 * ran / n
    print(f'  one RHS: {1e9 * cost["independent"]:.1f} ns (independent evaluations: the '
          f'bound), {1e9 * cost["chained"]:.1f} ns chained as one member\'s stages are; one '
          f'look at the events {1e9 * cost["look"]:.1f} ns', flush=True)
    print(f'  1 core, CPU time per member: validating {1e6 * built / n:.2f} us, starting '
          f'{1e6 * started / n:.2f} us, running {ran_us:.2f} us: the RHS {1e6 * rhs_s:.2f} us '
          f'({1e6 * chain_s:.2f} us as one chain), the looks at events {1e6 * looks_s:.2f} us, '
          f'the rest (stage sums, step control, interpolant, output) '
          f'{ran_us - 1e6 * (rhs_s + looks_s):.2f} us; {n / sum(splits[1]):,.0f} members per '
          f'CPU second', flush=True)
    if case == 'stage 1':
        for what, value, target in (('members/s', rates[cores], TARGET_RATE),
                                    ('speed-up', rates[cores] / rates[1], TARGET_SPEEDUP)):
            if value < target:
                print(f'  target missed: {what} {value:,.2f} < {target:,}', flush=True)
    if worst > AGREEMENT:
        print(f'{case}: engine and solve_ivp differ by {worst} m', file=sys.stderr)
    return worst <= AGREEMENT


def bench_tilted(n: int, repeats: int) -> None:
    """Print the CPU time per member (one core) of the stage-1 members at each of TILTS."""
    numba.set_num_threads(1)
    base, omega, angle = members('stage 1', n)
    for tilt in TILTS:
        tilted = base.with_values(axis_tilt_deg=tilt)
        best, result = np.inf, None
        for _ in range(repeats):
            cpu = time.process_time()
            result = Batch(members_from_values(tilted, {'omega': omega, 'start_angle': angle}))\
                .run(T_END)
            best = min(best, time.process_time() - cpu)
        ends = ', '.join(f'{count} {name}' for name, count in
                         zip(*np.unique(result.phase, return_counts=True)))
        print(f'stage 1 tilted {tilt:g} deg: {n} members, 1 core, CPU time per member '
              f'{1e6 * best / n:.2f} us (built, started and run); at the end {ends}',
              flush=True)


def main(argv=None) -> int:
    """Run both cases; exit 1 only if a result is wrong."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--members', type=int, default=40_000)
    parser.add_argument('--sample', type=int, default=200, help='members run by solve_ivp')
    parser.add_argument('--repeats', type=int, default=3, help='engine runs, best taken')
    args = parser.parse_args(argv)
    cpu = next((line.split(':', 1)[1].strip() for line in
                pathlib.Path('/proc/cpuinfo').read_text().splitlines()
                if line.startswith('model name')), 'unknown CPU')
    print(f'machine: {os.cpu_count()} CPUs ({cpu}); load average '
          f'{os.getloadavg()[0]:.1f} (a shared machine slows every figure)', flush=True)
    Batch(members_from_values(Params(), {'omega': [10.0]})).run(1e-3)  # load the cache
    ok = [bench(case, args.members, args.sample, args.repeats) for case in CASES]
    bench_tilted(args.members, args.repeats)
    return 0 if all(ok) else 1


if __name__ == '__main__':
    sys.exit(main())
