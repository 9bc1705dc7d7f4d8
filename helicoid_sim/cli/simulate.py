"""
``helicoid-sim simulate``: one run of the physics core, written as CSV (and a JSON summary).

    helicoid-sim simulate --params-file config/closed.yaml --duration 1 --output traj.csv
    helicoid-sim simulate --omega-rpm 191 --duration 1 --output fast.csv   # 20.0 rad/s

Rows are every --dt of simulated time, interpolated on the integrator's dense output; a
terminal event ends them early with the state at the event as the last row (exit 0). After
the state columns come the power columns of design/power.py (per unit mass: W/kg, J/(kg m)),
and the summary has a ``work`` block: the work of each kind over the run and the energy
balance (design/work.py).

"""

import math
import sys

from .common import (add_params_arguments, checked_duration, json_safe, Outputs, plural, PROG,
                     resolve_params, RunError, sigterm_unwinds, UsageError)

DEFAULT_DT = 0.001  # seconds between output rows
MAX_ROWS = 2_000_000  # default --max-rows: more is taken for a mistake in --dt or --duration
# Measured peak memory per output row and CSV bytes per row, with the power columns (100k
# and 400k rows of the closed blade without casing, 2026-12-15, this machine: peak RSS 263 and
# 401 MB, so 460 B a row above what the engine itself takes; 394 B of CSV a row), for the
# estimate shown.
MEMORY_PER_ROW = 460  # bytes
CSV_PER_ROW = 395  # bytes
CHUNK_ROWS = 50_000  # output rows per call of the core: a step of the progress bar


def add_parser(commands, formatter):
    """Add the ``simulate`` subcommand to the subparsers ``commands``; return its parser."""
    simulate = commands.add_parser(
        'simulate', formatter_class=formatter,
        help='run one simulation and write its trajectory as CSV',
        description='Run one simulation and write its trajectory as CSV (SI units). '
                    'Parameters: the core defaults, then each --params-file in order, then '
                    'each -p in order; names as for the ROS node (helicoid-sim params lists '
                    'them). Node-only parameters (rate_hz, frame_id, ...) are accepted and '
                    'ignored.',
        epilog='A terminal event (discharge at conveyor_height, hole, shaft, end_time) may '
               'end the run before '
               '--duration; the CSV then ends with the state at the event, and the exit '
               'code is 0.')
    add_params_arguments(simulate)
    simulate.add_argument('--omega-rpm', metavar='N', type=float, default=None,
                          help='blade speed in revolutions per minute, set after the params '
                               'files (the omega parameter itself is in rad/s); not with '
                               '-p omega:=...')
    simulate.add_argument('--duration', metavar='T', type=float, required=True,
                          help='simulated time to run, s')
    simulate.add_argument('--dt', metavar='DT', type=float, default=DEFAULT_DT,
                          help='interval between output rows, s (the integrator takes its '
                               'own steps; rows are interpolated on its dense output)')
    simulate.add_argument('--output', metavar='traj.csv', required=True,
                          help='trajectory CSV to write: header line, then one row per '
                               'output time')
    simulate.add_argument('--summary', metavar='summary.json', default=None,
                          help='JSON summary to write: parameters, events, end phase, status')
    simulate.add_argument('--bag', metavar='DIR', default=None,
                          help='also write the run as a rosbag2 bag (MCAP) in the new '
                               "directory DIR: the node's topics, one tick per row, stamped "
                               'and timed with simulated time (needs rclpy)')
    simulate.add_argument('--max-rows', metavar='N', type=int, default=MAX_ROWS,
                          help='refuse a run of more output rows than this (each costs about '
                               f'{MEMORY_PER_ROW} B of memory and {CSV_PER_ROW} B of CSV): '
                               'the guard against a mistyped --dt or --duration')
    simulate.add_argument('-q', '--quiet', action='store_true',
                          help='print nothing on success, and no progress bar')
    return simulate


def run(args) -> int:
    """Run the simulation, write its outputs all-or-nothing; return the exit code."""
    from ..core import ParameterError
    from ..core.results import ERROR
    params, ignored = resolve_params(args.params_file, args.overrides,
                                     omega_rpm=args.omega_rpm)
    t_eval = _output_times(args.duration, args.dt, args.max_rows)
    outputs = bag = None
    # On SIGTERM, unwind through the finally below, which removes the temporary files.
    with sigterm_unwinds():
        try:
            outputs = Outputs([('--output', args.output)] +
                              ([('--summary', args.summary)] if args.summary else []))
            bag = _new_bag(args.bag) if args.bag else None
            try:
                trajectory, rows = _run(params, t_eval, args.quiet)
            except ParameterError as error:
                raise UsageError(str(error)) from None
            outputs.write(0, lambda stream: _write_csv(stream, rows, args.quiet))
            if args.summary:
                outputs.write(1, lambda stream: _write_summary(
                    stream, params, ignored, args, trajectory, rows))
            if bag is not None:
                _write_bag(bag, params, trajectory)
            outputs.commit()
            if bag is not None:
                bag.commit()
        finally:
            for pending in (outputs, bag):
                if pending is not None:
                    pending.discard()
    count, last = len(rows['t']), _row(rows, -1)
    failed = trajectory.phase == ERROR
    if failed:
        print(f'{PROG}: the run failed at t = {last["t"]:.6g} s: {trajectory.message}',
              file=sys.stderr)
    elif not args.quiet:
        print(f'{plural(count, "row")} to {args.output}: end phase {trajectory.phase} '
              f'at t = {last["t"]:.6g} s, lift height {last["lift_height"]:.6g} m, '
              f'{plural(len(trajectory.events), "event")}')
    return 1 if failed else 0


def _new_bag(path):
    """Return a NewBag at path (``--bag``), or raise UsageError (it exists, say)."""
    from ..ros.bag import BagError, NewBag
    try:
        return NewBag(path)
    except BagError as error:
        raise UsageError(f'--bag {error}') from None


def _write_bag(bag, params, trajectory) -> None:
    """Write the run's ticks into bag, as the node publishes them (bag.run_messages)."""
    from ..ros.bag import node_topics, serialized_run_messages
    from ..parameters.table import DEFAULTS
    try:
        bag.write(node_topics(), serialized_run_messages(params, trajectory,
                                                         DEFAULTS['frame_id']))
    except OSError as error:
        raise RunError(f'--bag {bag.target}: cannot write: {error.strerror or error}') from None


def _output_times(duration: float, dt: float, max_rows: int = MAX_ROWS):
    """Return the output times 0, dt, 2 dt, ... and duration itself, s (at most max_rows)."""
    import numpy as np
    checked_duration(duration)
    if not (math.isfinite(dt) and dt > 0.0):
        raise UsageError(f'--dt must be a positive number of seconds, got {dt}')
    if max_rows < 1:
        raise UsageError(f'--max-rows must be a positive number of rows, got {max_rows}')
    steps = math.floor(duration / dt * (1.0 + 1e-12))
    rows = steps + 2  # at most: 0, dt, ..., steps dt and duration itself
    if rows > max_rows:
        raise UsageError(
            f'--dt {dt} s over --duration {duration} s gives up to {rows} rows, about '
            f'{_size(rows * MEMORY_PER_ROW)} of memory and {_size(rows * CSV_PER_ROW)} of '
            f'CSV, more than --max-rows {max_rows}; use a larger --dt, or --max-rows {rows} '
            'to run it anyway')
    times = np.arange(steps + 1) * dt
    # Round i*dt to the decimals dt is written with, so 0.001 * 7 reads 0.007, not
    # 0.007000000000000001 (a sub-ulp change of an output time, not of the physics).
    decimals = _decimals(dt)
    if decimals is not None:
        times = np.round(times, decimals)
    times = times[times < duration]
    return np.append(times, duration)


def _size(count: float) -> str:
    """Return a byte count as people read it: 4.9 GB, 312 MB."""
    for unit, scale in (('GB', 1e9), ('MB', 1e6), ('KB', 1e3)):
        if count >= scale:
            return f'{count / scale:.2g} {unit}' if count < 10 * scale else \
                f'{count / scale:.0f} {unit}'
    return f'{count:.0f} B'


def _decimals(value: float):
    """Return the number of decimals of value as repr writes it, or None beyond 15."""
    mantissa, _, exponent = repr(value).partition('e')
    decimals = len(mantissa.partition('.')[2]) - int(exponent or 0)
    return max(decimals, 0) if decimals <= 15 else None


def _run(params, t_eval, quiet: bool = True):
    """
    Run the simulation; return the trajectory and its rows (Sample field -> array).

    The core ends the rows at a terminal event, with the state there as the last row, and
    after a failure holds the last good state. It runs CHUNK_ROWS output times at a time, for
    the progress bar on a terminal; the core takes the same steps however its calls are
    spaced, so the rows are those of one call (checked by a test).

    """
    from ..core import Simulator
    from ..design.power import add_power_columns
    from ..core.results import SAMPLE_FIELDS, stack_columns, Trajectory
    from .progress import Progress
    simulator = Simulator(params)
    progress = Progress.on_terminal(len(t_eval), 'rows computed',
                                    quiet or len(t_eval) <= CHUNK_ROWS)
    parts = []
    try:
        for start in range(0, len(t_eval), CHUNK_ROWS):
            times = t_eval[start:start + CHUNK_ROWS]
            parts.append(simulator.run(times[-1], t_eval=times))
            progress.update(start + len(times))
            if simulator.finished:
                break
    finally:
        progress.close()
    last = parts[-1]
    trajectory = Trajectory(stack_columns([part.columns for part in parts]), simulator.events,
                            last.phase, last.status, last.message)
    # The one place the power columns join the engine's output (design/power.py).
    return trajectory, add_power_columns(
        {name: trajectory.column(name) for name in SAMPLE_FIELDS}, params)


def _row(rows, i) -> dict:
    """Return row i as a dict of Sample field names to values (see common.json_safe for JSON)."""
    return {name: column[i] for name, column in rows.items()}


def csv_header() -> tuple:
    """Return the trajectory CSV's columns: the core's CSV_COLUMNS, then the POWER_COLUMNS."""
    from ..core import CSV_COLUMNS
    from ..design.power import POWER_COLUMNS
    return CSV_COLUMNS + tuple(POWER_COLUMNS)


def _write_csv(stream, rows, quiet: bool = True, block=10000):
    """Write the csv_header columns of every row, floats at full precision (repr), by block."""
    from .progress import Progress
    header = csv_header()
    count = len(rows['t'])
    progress = Progress.on_terminal(count, 'rows written', quiet or count <= CHUNK_ROWS)
    stream.write(','.join(header) + '\n')
    try:
        for start in range(0, count, block):
            columns = [_csv_strings(name, rows[name][start:start + block]) for name in header]
            stream.writelines(','.join(fields) + '\n' for fields in zip(*columns))
            progress.update(min(start + block, count))
    finally:
        progress.close()


def _csv_strings(name, column):
    values = column.tolist()
    return list(map(str, values)) if name == 'phase' else list(map(float.__repr__, values))


def _write_summary(stream, params, ignored, args, trajectory, rows):
    import json
    from dataclasses import asdict
    last = _row(rows, -1)
    summary = {
        'parameters': params.flat(),
        'ignored_node_parameters': ignored,
        'params_files': list(args.params_file),
        'overrides': list(args.overrides),
        'omega_rpm_option': args.omega_rpm,
        'duration': args.duration,
        'dt': args.dt,
        'rows': len(rows['t']),
        'end_phase': trajectory.phase,
        'end_time': last['t'],
        'final_state': last,
        'status': trajectory.status,
        'message': trajectory.message,
        'events': [{'type': event.type, 't': event.t, 'detail': event.detail,
                    'state': asdict(event.sample)} for event in trajectory.events],
        'stage2': _stage2_summary(params, trajectory, last),
        'work': _work_summary(params, args.duration),
    }
    json.dump(json_safe(summary), stream, indent=2, allow_nan=False)
    stream.write('\n')


def _work_summary(params, duration) -> dict:
    """
    Return the work of each kind over the run and the energy balance, J/kg (design/work.py).

    From runs of their own (the quadrature's output times), so it costs about two more runs.

    """
    from ..design.work import run_work
    try:
        return run_work(params, duration).as_dict()
    except RuntimeError as error:
        raise RunError(f'--summary: the work of the run: {error}') from None


def _stage2_summary(params, trajectory, last) -> dict:
    """
    Return what the run did at the casing: entry, lift speed reached, discharge.

    ``casing_time`` (s), ``casing_height`` (lift height z - z0 there, m) and
    ``casing_energy_lost`` (J) of the first ``at_casing`` event; ``steady_lift_speed``, the
    closed form at omega (m/s, design/steady.py), and ``final_lift_speed``, vz at the end (m/s);
    ``discharge_time`` (s) and ``discharge_speed`` (absolute, m/s). None where it did not
    happen (or no steady state exists).

    """
    import math
    from ..design import steady
    entry = next((e for e in trajectory.events if e.type == 'at_casing'), None)
    top = next((e for e in trajectory.events if e.type == 'discharge'), None)
    state = steady.steady_state(params) if params.blade.casing else None
    return {
        'casing_time': entry.t if entry else None,
        'casing_height': entry.sample.lift_height if entry else None,
        'casing_energy_lost': entry.energy_lost if entry else None,
        'steady_regime': state.regime if state else None,
        'steady_lift_speed': state.lift_speed if state else None,
        'final_lift_speed': last['vz'],
        'discharge_time': top.t if top else None,
        'discharge_speed': math.sqrt(top.sample.vx ** 2 + top.sample.vy ** 2 +
                                     top.sample.vz ** 2) if top else None,
    }
