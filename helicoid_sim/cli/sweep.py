r"""
``helicoid-sim sweep``: a grid of parameter sets, run together by the batch engine.

    helicoid-sim sweep -s omega=0:30:61 -s helix_angle_deg=5:30:26 --duration 1 \\
        --output sweep.csv --heatmap sweep.png

Each ``-s NAME=START:STOP:COUNT`` (numpy linspace: COUNT values from START to STOP, both
included) or ``-s NAME=A,B,C`` (a list, values typed as for -p) is an axis; the members are
every combination (the first axis varies slowest). NAME is a parameter, or ``omega_rpm``: the
blade speed in rpm (``-s omega_rpm=0:300:61``), the members' omega in rad/s. Base parameters
come from --params-file and -p as for ``simulate``. One CSV row per member: the swept values
(an ``omega_rpm`` axis as typed, in place of the result column below), then

- ``lift_height``: z - z0 at --duration (m), or where a terminal event held the particle
  (both stages, on the blade and at the casing, all in the batch engine);
- ``casing_time``, ``casing_height``: time (s) and lift height (m) at which it reached the
  casing (at_casing), empty when it did not;
- ``end_phase``, ``end_time``: the phase at the end, and when the run ended (s);
- ``mean_lift_speed``: lift_height / end_time (m/s);
- ``omega_rpm``, ``froude`` (R omega^2 / g), and the closed-form steady state at the casing:
  ``steady_lift_speed`` (m/s), ``steady_blade_power`` (W/kg), ``steady_specific_energy``
  (J/(kg m)), ``steady_lift_efficiency``, ``steady_mass_flow`` (t/h) (design/throughput.py,
  computed for all the members of a chunk at once by design/batch.py); empty for a member
  with axis_tilt_deg > 0, which has no steady state (docs/design.md).

Members run in chunks (``--chunk-size``): in this process one after the other, the engine
on every core (``--jobs 1``, the default), in a pool of spawned processes, one per core
(``--jobs N``, at most the cores, ``chunks.Pool``), or on a Dask cluster with
``--scheduler tcp://HOST:8786`` (``chunks.Dask``; dask.distributed is imported only then).
Rows are written in member order as soon as the chunks before them are done, so the CSV is
the same byte for byte wherever and in whatever order the chunks ran, and an interrupt
(Ctrl-C, SIGTERM) keeps the finished chunks in a complete file (exit 130 or 143). A grid of
more than ``--max-members`` is refused before it is built.

"""

import math
import os
import sys

from .common import (add_params_arguments, checked_duration, omega_from_rpm, Outputs, plural,
                     PROG, resolve_params, RunError, sigterm_unwinds, Terminated, UsageError)

# The columns _run_chunk returns, in the CSV's order after the swept values, with their
# units ('' a pure number, None text): the header, --value's choices (the numbers) and the
# figure's labels come from here.
# The last ones are the design figures at each member's steady state (design.batch.figures,
# by the name without 'steady_'), computed where each chunk runs.
STEADY_COLUMNS = {'omega_rpm': 'rpm', 'froude': '', 'steady_lift_speed': 'm/s',
                  'steady_blade_power': 'W/kg', 'steady_specific_energy': 'J/(kg m)',
                  'steady_lift_efficiency': '', 'steady_mass_flow': 't/h'}
RESULT_COLUMNS = {'lift_height': 'm', 'casing_time': 's', 'casing_height': 'm',
                  'end_phase': None, 'end_time': 's', 'mean_lift_speed': 'm/s',
                  **STEADY_COLUMNS}
# Refused above this many members unless --max-members says otherwise: a sweep holds its
# members and grid in memory (and its rows for --parquet), about MEMORY_PER_MEMBER bytes a
# member (measured, peak RSS over 400,000 members: 610 bytes, 750 with every row kept as
# --parquet keeps them), and writes RESULT_ROW_BYTES of results a row besides
# VALUE_BYTES per swept value (measured: 63 on the blade alone; 92 on average, 103 at most
# with the casing columns, on the 61 x 26 grid of config/closed.yaml; a value's repr and
# comma are up to 20 or so).
MAX_MEMBERS = 1_000_000
MEMORY_PER_MEMBER = 800
RESULT_ROW_BYTES = 100
VALUE_BYTES = 20
CHUNK_MAX = 5000  # members per chunk by default at most
# Axes typed in rpm, each for a parameter in rad/s: the CSV column keeps the axis's name and
# the values as typed, in place of the result column of that name.
RPM_AXES = {'omega_rpm': 'omega'}


def add_parser(commands, formatter):
    """Add the ``sweep`` subcommand to the subparsers ``commands``; return its parser."""
    sweep = commands.add_parser(
        'sweep', formatter_class=formatter,
        help='run a grid of parameter sets together and write one CSV row per member',
        description='Run every combination of the -s axes (the batch engine, in chunks '
                    'of members) for --duration and write one CSV row per member: the swept '
                    f'values, {", ".join(RESULT_COLUMNS)} '
                    '(SI units), through both stages (on the blade, then at '
                    'the casing up to conveyor_height). Base parameters as for simulate.',
        epilog='Interrupting (Ctrl-C, SIGTERM) keeps the rows of the finished chunks: the '
               'output is then a complete CSV of fewer rows, and the exit code 130 or 143. '
               'With --jobs N they run in N processes here, with --scheduler on a Dask '
               'cluster (dask scheduler; dask worker ADDRESS, where helicoid_sim is '
               'installed); the CSV is the same.')
    add_params_arguments(sweep)
    sweep.add_argument('-s', '--sweep', metavar='NAME=START:STOP:COUNT', action='append',
                       default=[], dest='axes', required=True,
                       help='one axis: COUNT values from START to STOP (numpy linspace), or '
                            'NAME=A,B,C (a list); may be repeated, the grid is every '
                            'combination; NAME a parameter, or omega_rpm for the blade '
                            'speed in rpm')
    sweep.add_argument('--duration', metavar='T', type=float, required=True,
                       help='simulated time to run each member, s')
    sweep.add_argument('--output', metavar='sweep.csv', required=True,
                       help='CSV to write: header, then one row per member')
    sweep.add_argument('--parquet', metavar='sweep.parquet', default=None,
                       help='also write the rows as Parquet (needs pyarrow installed)')
    sweep.add_argument('--heatmap', metavar='fig.png', default=None,
                       help='plot a heat map of --value over a 2-axis grid (PNG, SVG, PDF)')
    sweep.add_argument('--value', default='lift_height',
                       choices=[name for name, unit in RESULT_COLUMNS.items() if unit is not None],
                       help='the column the heat map shows')
    sweep.add_argument('--chunk-size', metavar='N', type=int, default=None, dest='chunk',
                       help='members per chunk, written as each chunk finishes (default: '
                            'two chunks or more per worker, a whole number each: one worker '
                            'in this process, --jobs N processes, or the threads of '
                            f'the workers of --scheduler; at most {CHUNK_MAX} members)')
    sweep.add_argument('-j', '--jobs', metavar='N', type=int, default=None,
                       help='run the chunks in N processes of this machine, one core each, '
                            'at most one per core (default 1: in this process, the engine '
                            'on every core)')
    sweep.add_argument('--scheduler', metavar='ADDRESS', default=None,
                       help='run the chunks on the Dask cluster of this scheduler '
                            '(tcp://HOST:8786; needs dask.distributed), not in this process')
    sweep.add_argument('--connect-timeout', metavar='S', type=float, default=10.0,
                       help='give up on reaching --scheduler after this many seconds')
    sweep.add_argument('--max-members', metavar='N', type=int, default=MAX_MEMBERS,
                       help='refuse a grid of more members than this (it would take about '
                            f'{MEMORY_PER_MEMBER} bytes of memory each)')
    sweep.add_argument('-q', '--quiet', action='store_true',
                       help='print nothing on success, and no progress bar')
    return sweep


def parse_axis(text: str, max_members=MAX_MEMBERS):
    """
    Return (name, values) of one ``NAME=START:STOP:COUNT`` or ``NAME=A,B,C`` axis.

    The values are as typed, in rpm for an axis of RPM_AXES (``parameter_values`` converts
    them), and within the range of the parameter they set. A COUNT above max_members is
    refused before the values are made (UsageError).

    """
    from ..core import ParameterError
    from ..core.params import checked, coerce, SPECS
    name, sep, spec = text.partition('=')
    name = name.strip()
    if not sep or not name or not spec:
        raise UsageError(f'-s {text}: expected NAME=START:STOP:COUNT or NAME=A,B,C')
    parameter = RPM_AXES.get(name, name)
    if parameter not in SPECS:
        raise UsageError(f'-s {text}: unknown parameter {name!r}; see {PROG} params')
    values = _typed_values(text, parameter, spec, max_members)
    try:
        if name in RPM_AXES:  # the range is the parameter's, in rad/s
            values = [coerce(parameter, value) for value in values]
            for value in values:
                omega_from_rpm(value, f'-s {text}: {name}')
            return name, values
        return name, [checked(SPECS[name], value) for value in values]
    except ParameterError as error:
        raise UsageError(f'-s {text}: {error}') from None


def _typed_values(text: str, name: str, spec: str, max_members):
    """Return the values of parameter name that spec lists (axis text), typed, unchecked."""
    import numpy as np
    from ..core import ParameterError
    from ..core.params import SPECS
    from ..parameters.files import parse_override
    parts = spec.split(':')
    if len(parts) == 3:
        try:
            start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
        except ValueError:
            raise UsageError(f'-s {text}: START and STOP must be numbers, COUNT an '
                             'integer') from None
        if SPECS[name].type is not float:
            raise UsageError(f'-s {text}: {name} is not a number; give a list A,B')
        if count < 1 or not (math.isfinite(start) and math.isfinite(stop)):
            raise UsageError(f'-s {text}: COUNT must be at least 1, START and STOP finite')
        _check_size(f'-s {text}', count, 1, max_members)
        return np.linspace(start, stop, count).tolist()
    if len(parts) == 1:
        values = []
        for item in spec.split(','):
            try:
                values.append(parse_override(f'{name}:={item.strip()}')[1])
            except ParameterError as error:
                raise UsageError(f'-s {text}: {error}') from None
        return values
    raise UsageError(f'-s {text}: expected NAME=START:STOP:COUNT or NAME=A,B,C')


def parameter_values(values) -> dict:
    """Return grid values ({axis name: values}) by parameter name, rpm axes in rad/s."""
    from ..design.power import rad_per_s
    return {RPM_AXES.get(name, name): [rad_per_s(v) for v in column] if name in RPM_AXES
            else column for name, column in values.items()}


def grid(axes, max_members=MAX_MEMBERS):
    """
    Return {name: values per member} for every combination of the axes (first slowest).

    A grid of more than max_members is refused before it is built, with its size, what it
    would take, and the flag that allows it (UsageError).

    """
    import numpy as np
    names = [name for name, _ in axes]
    parameters = [RPM_AXES.get(name, name) for name in names]
    if len(set(parameters)) != len(parameters):
        twice = next(p for p in parameters if parameters.count(p) > 1)
        setting = [name for name, p in zip(names, parameters) if p == twice]
        raise UsageError(f'-s names the parameter {twice} twice ({", ".join(setting)})')
    sizes = [len(values) for _, values in axes]
    _check_size('the grid', math.prod(sizes), len(axes), max_members)
    # Axis i repeats each value for every combination of the axes after it, and the whole
    # for every combination of those before it (numpy over objects: the values as typed).
    out = {}
    for i, (name, values) in enumerate(axes):
        column = np.empty(len(values), dtype=object)
        column[:] = values
        out[name] = np.tile(np.repeat(column, math.prod(sizes[i + 1:])),
                            math.prod(sizes[:i])).tolist()
    return out


def _check_size(what, members, axes, max_members):
    """Refuse (UsageError) more than max_members, saying what they would take and the flag."""
    if members > max_members:
        csv_bytes = members * (RESULT_ROW_BYTES + VALUE_BYTES * axes)
        raise UsageError(f'{what} has {members} members (about {_size(csv_bytes)} of CSV and '
                         f'{_size(members * MEMORY_PER_MEMBER)} of memory), more than '
                         f'--max-members {max_members}; give --max-members {members} to '
                         'run it')


def _size(nbytes: int) -> str:
    """Return a byte count as '1.2 GB' (decimal units)."""
    for unit, scale in (('GB', 1e9), ('MB', 1e6), ('kB', 1e3)):
        if nbytes >= scale:
            return f'{nbytes / scale:.1f} {unit}'
    return f'{nbytes} bytes'


def run(args) -> int:
    """Run the sweep chunk by chunk, writing rows as chunks finish; return the exit code."""
    from ..core import ParameterError
    from ..core.batch import members_from_values
    base, _ = resolve_params(args.params_file, args.overrides)
    _check_numbers(args)
    axes = [parse_axis(text, args.max_members) for text in args.axes]
    if args.heatmap and (len(axes) != 2 or min(len(v) for _, v in axes) < 2):
        raise UsageError('--heatmap needs exactly two -s axes of at least 2 values each')
    if args.parquet:
        _require_pyarrow()
    values = grid(axes, args.max_members)
    settings = parameter_values(values)
    try:
        members = members_from_values(base, settings)
    except ParameterError as error:
        raise UsageError(str(error)) from None
    # Connected before any output exists: an unreachable cluster writes nothing.
    backend = _backend(args)
    targets = [('--output', args.output)]
    targets += [('--parquet', args.parquet)] if args.parquet else []
    with sigterm_unwinds():
        outputs = figure = None
        try:
            outputs = Outputs(targets)
            # The figure apart: an interrupted sweep keeps its rows, but draws no figure.
            figure = Outputs([('--heatmap', args.heatmap)]) if args.heatmap else None
            phases = _run_chunks(outputs, figure, backend, members, (values, settings), args,
                                 base)
        finally:
            backend.close()
            for out in (outputs, figure):
                if out is not None:
                    out.discard()
    if not args.quiet:
        print(f'{plural(phases.total(), "member")} to {args.output}: end phases '
              + ', '.join(f'{name} {count}' for name, count in phases.most_common()))
    return 0


def _check_numbers(args):
    """Refuse a --duration, --chunk-size, --connect-timeout or --max-members out of range."""
    checked_duration(args.duration)
    if args.chunk is not None and args.chunk < 1:
        raise UsageError(f'--chunk-size must be at least 1, got {args.chunk}')
    if not (math.isfinite(args.connect_timeout) and args.connect_timeout > 0.0):
        raise UsageError(f'--connect-timeout must be a positive number of seconds, got '
                         f'{args.connect_timeout}')
    if args.max_members < 1:
        raise UsageError(f'--max-members must be at least 1, got {args.max_members}')
    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f'--jobs must be at least 1, got {args.jobs}')
    if args.jobs is not None and args.scheduler:
        raise UsageError('--jobs runs the chunks on this machine, --scheduler on a Dask '
                         'cluster; give one of them')


def _backend(args):
    """
    Return where the chunks run: on --scheduler's cluster, in a pool of processes, or here.

    --jobs None is 1: here, the engine on every core. More --jobs than the cores this
    process may run on are capped at their number, with a line on stderr (unless --quiet).

    """
    from .chunks import Dask, Local, Pool
    if args.scheduler:
        return Dask(args.scheduler, args.connect_timeout)
    jobs, cores = args.jobs or 1, len(os.sched_getaffinity(0))
    if jobs > cores:
        if not args.quiet:
            print(f'{PROG}: --jobs {jobs} capped at {cores}: one process per core this '
                  'process may run on', file=sys.stderr)
        jobs = cores
    return Pool(jobs) if jobs > 1 else Local()


def _bounds(total, chunk, slots):
    """Return (start, stop) of each chunk: chunk members each (None: the default size)."""
    # Two chunks per slot at least keep every slot busy while the output streams; the
    # engine runs a large chunk faster per member (numpy over the chunk), up to about
    # CHUNK_MAX. A whole number of chunks per slot: no slot runs one more than the others.
    count = slots * max(2, math.ceil(total / (slots * CHUNK_MAX)))
    size = chunk or max(1, math.ceil(total / count))
    return [(start, min(start + size, total)) for start in range(0, total, size)]


def _run_chunks(outputs, figure, backend, members, grid_values, args, base):
    """
    Run and write chunk by chunk; return the count of each end phase (a Counter).

    grid_values: the grid by axis name, as the CSV writes it, and by parameter name
    (``parameter_values``), as the members run. On an interrupt, commit the finished rows
    and re-raise. Only the columns that Parquet or the heat map need are kept in memory
    besides the CSV.

    """
    from collections import Counter
    from .chunks import ChunkFailed, in_order, signals_held
    from .progress import Progress
    values, settings = grid_values
    names = list(values)
    # An axis named as a result column (omega_rpm) is that column: it is not repeated.
    header = names + [name for name in RESULT_COLUMNS if name not in names]
    steady = [name for name in STEADY_COLUMNS if name not in names]
    total = len(members)
    bounds = _bounds(total, args.chunk, backend.slots())
    # Each chunk carries its own members and settings only (views here, pickled alone for a
    # cluster), and computes its steady-state figures where it runs: on a cluster's workers.
    calls = ((_run_chunk, (_part(members, start, stop), 0, stop - start, args.duration, base,
                           {name: column[start:stop] for name, column in settings.items()},
                           steady))
             for start, stop in bounds)
    kept = header if args.parquet else [args.value] if args.heatmap else []
    rows, phases = {name: [] for name in kept}, Counter()
    progress = Progress.on_terminal(total, 'members', args.quiet)
    try:
        with open(outputs.path(0), 'w', encoding='utf-8', newline='') as stream:
            stream.write(','.join(header) + '\n')
            stream.flush()
            for (start, stop), chunk in zip(bounds, in_order(backend, calls)):
                for name in names:
                    chunk[name] = values[name][start:stop]
                with signals_held():  # a chunk is written and counted, or neither
                    _write_rows(stream, header, chunk)
                    for name in kept:
                        rows[name].extend(_as_list(chunk[name]))
                    phases.update(chunk['end_phase'])
                progress.update(phases.total())
    except OSError as error:
        raise RunError(f'--output {args.output}: cannot write: '
                       f'{error.strerror or error}') from None
    except (KeyboardInterrupt, Terminated, ChunkFailed):
        progress.close()
        _finish(outputs, None, rows, header, args)
        print(f'{PROG}: kept {plural(phases.total(), "finished member")} of {total} '
              f'in {args.output}', file=sys.stderr)
        raise
    progress.close()
    _finish(outputs, figure, rows, header, args)
    return phases


def _as_list(column) -> list:
    """Return a chunk's column as a list of Python values (a float array's tolist)."""
    return column.tolist() if hasattr(column, 'tolist') else list(column)


def _finish(outputs, figure, rows, header, args):
    """Write Parquet and the heat map (figure None: none), then rename into place."""
    if args.parquet:
        outputs.write(1, lambda stream: _write_parquet(stream, rows, header), mode='wb')
    outputs.commit()
    if figure is not None:
        _plot(figure.path(0), rows, args)
        figure.commit()


def _part(members, start, stop):
    """Return members[start:stop] as Members (views of the arrays)."""
    from dataclasses import fields
    from ..core.batch import Members
    return Members(**{f.name: getattr(members, f.name)[start:stop] for f in fields(Members)})


def _run_chunk(members, start, stop, duration, base=None, settings=None, steady=()):
    """
    Run members[start:stop] to duration (s); return their result columns (float arrays).

    The batch engine runs them through both stages, as the Simulator would one by one. With
    ``steady`` column names, also their steady-state figures (design.batch.sweep_figures:
    base with settings[name][i] for member i of the chunk, all members at once). A pure
    function of its arguments, so that a Dask worker can run it (and run it again).

    """
    import numpy as np
    from ..core.batch import Batch
    part = _part(members, start, stop)
    result = Batch(part).run(duration)
    lift, phase, end_time = result.lift_height[-1], result.phase, result.t_final
    casing_time = result.first_event_time('at_casing')
    casing_height = result.first_event_z('at_casing') - part.z0
    with np.errstate(divide='ignore', invalid='ignore'):
        speed = np.where(end_time > 0.0, lift / end_time, np.nan)
    columns = {'lift_height': lift, 'casing_time': casing_time, 'casing_height': casing_height,
               'end_phase': phase.tolist(), 'end_time': end_time, 'mean_lift_speed': speed}
    if steady:
        from ..design.batch import designs_from_values, sweep_figures
        columns.update(sweep_figures(designs_from_values(base, settings), steady))
    return columns


def _cell(value) -> str:
    if isinstance(value, str):
        return value
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return '' if math.isnan(value) else float.__repr__(value)
    return str(value)


def _cells(column, distinct: bool = False) -> list:
    """
    Return the CSV cells of a column (a list, or a float array) as _cell writes them.

    A column of floats is written at once. Unless it is known to be distinct, each of its
    distinct values is written once: most columns repeat (the swept values, the design
    columns of a member's omega).

    """
    import numpy as np
    if isinstance(column, np.ndarray) and column.dtype != float:
        column = column.tolist()  # Python's bool, int and str, as _cell writes them
    if not isinstance(column, np.ndarray):
        kinds = set(map(type, column))
        if kinds == {str}:
            return column
        if kinds != {float}:
            return list(map(_cell, column))
        column = np.array(column, dtype=float)
    if distinct:
        return _float_cells(column.tolist())
    # Distinct by their bits, so that -0.0 stays apart from 0.0.
    bits, inverse = np.unique(column.view(np.int64), return_inverse=True)
    return np.array(_float_cells(bits.view(float).tolist()), dtype=object)[inverse].tolist()


def _float_cells(values) -> list:
    """Return the cells of a list of floats: float.__repr__, nan as an empty cell."""
    # A list's repr writes each float as float.__repr__ does; nan is the one repr with 'nan'.
    return repr(values)[1:-1].replace('nan', '').split(', ')


# Result columns that differ from member to member: their cells are written one by one.
DISTINCT = ('lift_height', 'mean_lift_speed')


def _write_rows(stream, header, chunk):
    columns = [_cells(chunk[name], name in DISTINCT) for name in header]
    # One write per chunk: an interrupt comes between chunks, never inside a row.
    stream.write('\n'.join(map(','.join, zip(*columns))) + '\n')
    stream.flush()


def _require_pyarrow():
    """Return pyarrow and pyarrow.parquet: optional, needed for --parquet only."""
    try:
        import pyarrow
        import pyarrow.parquet
    except ImportError:
        raise UsageError('--parquet needs pyarrow (pip install pyarrow)') from None
    return pyarrow, pyarrow.parquet


def _write_parquet(stream, rows, header):
    pa, pq = _require_pyarrow()
    pq.write_table(pa.table({name: rows[name] for name in header}), stream)


def _plot(path, rows, args):
    import numpy as np
    from ..viz.plotting import figure_bytes, heatmap
    axes = [parse_axis(text) for text in args.axes]
    (x_name, x_values), (y_name, y_values) = axes
    z = np.array(rows[args.value], dtype=float).reshape(len(x_values), len(y_values))
    x, y = np.array(x_values, dtype=float), np.array(y_values, dtype=float)
    # plotting.heatmap wants increasing centres: flip an axis given high to low.
    if x.size > 1 and x[0] > x[-1]:
        x, z = x[::-1], z[::-1]
    if y.size > 1 and y[0] > y[-1]:
        y, z = y[::-1], z[:, ::-1]
    figure = heatmap(x, y, z.T, _label(x_name), _label(y_name), _label(args.value),
                     title=f'{args.value} after {args.duration:g} s')
    ext = args.heatmap.rsplit('.', 1)[-1].lower() if '.' in args.heatmap else 'png'
    data = figure_bytes(figure, ext if ext in ('png', 'svg', 'pdf') else 'png')
    try:
        with open(path, 'wb') as stream:
            stream.write(data)
    except OSError as error:
        raise RunError(f'--heatmap {args.heatmap}: cannot write: '
                       f'{error.strerror or error}') from None


def _label(name: str) -> str:
    """Return a column or parameter name with its unit, for a figure."""
    from ..core.params import SPECS
    unit = RESULT_COLUMNS.get(name) or (SPECS[name].unit if name in SPECS else '')
    return f'{name} ({unit})' if unit else name
