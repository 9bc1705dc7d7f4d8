"""
The fuzz harness of the command line: generated argument lists and input files, and the check.

Strategies (hypothesis) build one ``helicoid-sim`` argument list per case, for every
subcommand, with the files it names made in the case's own directory: params files (YAML,
well-formed or not), CSVs (lift speeds, trajectories, mutated from a real one), bag directories
(mutated from a real one: cut, a byte flipped, metadata missing or broken) and output paths
(new, existing, in a missing directory, a directory, the wrong suffix).

:func:`check` runs ``helicoid_sim.cli.main(argv)`` in this process and asserts the property
of issue 21: exit 0 with valid output, or exit 2 with one line on stderr and nothing written;
never a traceback, a hang, a partial file or a warning.

"""

from contextlib import contextmanager, redirect_stderr, redirect_stdout
import csv
import io
import json
import os
import pathlib
import shutil
import signal
import sys
import traceback
import warnings

from hypothesis import strategies as st

# Numbers as a user might type them: in range, at the edges, out of range, not numbers.
EDGE_NUMBERS = ('0', '-0', '1', '-1', '0.5', '2', '3', '10', '20', '100', '1e-3', '1e-9',
                '1e-17', '1e-300', '5e-324', '1e300', '-1e300', '1e6', 'nan', 'inf', '-inf',
                '1e309', '0x10', '1_000', ' 5', '', 'ten', '--1')


# Half the cases are clean: every piece drawn from what the command should accept (numbers
# in range, parameters of the core in their ranges, new output files, no stray token), so
# that the runs themselves get fuzzed, not only the refusals. The command's strategy draws
# the mode first (start_case); the pieces drawn after it follow it.
CLEAN = [False]


def start_case(draw) -> None:
    """Draw whether this case is clean (see CLEAN)."""
    CLEAN[0] = draw(st.booleans())


@st.composite
def number_text(draw, low: float = -1e3, high: float = 1e3) -> str:
    """Return a number text: the edge cases above, and floats in [low, high] (only, clean)."""
    if CLEAN[0]:
        return repr(draw(st.floats(low, high, allow_nan=False)))
    return draw(st.one_of(st.sampled_from(EDGE_NUMBERS),
                          st.floats(low, high, allow_nan=False).map(repr),
                          st.integers(-100, 100).map(str)))


@st.composite
def count_text(draw, low: int, high: int) -> str:
    """Return a count's text: an integer in [low, high] (clean), else any number text."""
    if CLEAN[0]:
        return str(draw(st.integers(low, high)))
    return draw(number_text(low, high))


def core_specs():
    """Return the core's parameter specs (name -> ParameterSpec)."""
    from helicoid_sim.core.params import SPECS
    return SPECS


NODE_ONLY = ('rate_hz', 'frame_id', 'real_time_factor', 'on_end', 'publish_clock',
             'use_sim_time', 'particles')
# Parameters that a clean case sets: any value in range of each gives a model (a random
# inner_radius, outer_radius or start_radius mostly does not fit the others).
CLEAN_NAMES = ('omega', 'friction', 'casing_friction', 'helix_angle_deg', 'mass',
               'start_angle', 'casing', 'helicoid_type', 'end_time', 'conveyor_height')
TYPOS = ('omgea', 'Omega', 'friction ', 'x', '', 'casing.friction', 'qos_overrides./pose.x')


@st.composite
def parameter_value(draw, name: str):
    """Return a Python value for parameter name: often in range, sometimes anything."""
    spec = core_specs().get(name)
    if spec is not None and (CLEAN[0] or draw(st.booleans())):
        if spec.choices:
            return draw(st.sampled_from(spec.choices))
        if spec.type is bool:
            return draw(st.booleans())
        low = spec.low if spec.low is not None else -1e3
        high = spec.high if spec.high is not None else 1e3
        value = draw(st.one_of(st.just(spec.default), st.just(low), st.just(high),
                               st.floats(min(low, high), max(low, high))))
        return int(value) if spec.type is int else value
    return draw(st.one_of(
        st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**20, 10**20),
        st.booleans(), st.none(), st.text(max_size=8), st.sampled_from(['open', 'closed']),
        st.lists(st.integers(0, 3), max_size=3), st.dictionaries(st.just('a'), st.integers())))


@st.composite
def parameter_name(draw) -> str:
    """Return a parameter name: the core's, node-only ones, typos (the core's only, clean)."""
    if CLEAN[0]:
        return draw(st.sampled_from(CLEAN_NAMES))
    return draw(st.one_of(st.sampled_from(sorted(core_specs())), st.sampled_from(NODE_ONLY),
                          st.sampled_from(TYPOS)))


@st.composite
def override(draw) -> str:
    """Return one ``NAME:=VALUE`` text for -p (or something that is not one)."""
    name = draw(parameter_name())
    value = draw(parameter_value(name))
    import yaml
    text = value if isinstance(value, str) else yaml.safe_dump(
        value, default_flow_style=True).strip().removesuffix('...').strip()
    if CLEAN[0]:
        return f'{name}:={text}'.replace('\n', ' ')
    return draw(st.sampled_from([f'{name}:={text}', f'{name}={text}', f'{name}:=',
                                 f':={text}', f'{name}:={text}'])).replace('\n', ' ')


@st.composite
def params_file_text(draw) -> bytes:
    """Return the bytes of a params file: mostly well-formed, sometimes not YAML at all."""
    import yaml
    kind = 'good' if CLEAN[0] else draw(st.sampled_from(['good', 'good', 'good', 'shape',
                                                         'text', 'binary', 'bomb']))
    if kind == 'binary':
        return draw(st.binary(max_size=64))
    if kind == 'text':
        return draw(st.text(max_size=64)).encode('utf-8', 'surrogatepass')
    if kind == 'bomb':
        sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
        import node_harness
        return node_harness.alias_bomb(4, 4).encode()
    names = draw(st.lists(parameter_name(), max_size=4, unique=True))
    values = {name: draw(parameter_value(name)) for name in names}
    if kind == 'shape':
        document = draw(st.sampled_from([
            values, [values], {'helicoid_sim': values}, {'helicoid_sim': {'ros__parameters':
                                                                          [1, 2]}},
            {'helicoid_simm': {'ros__parameters': values}}, None, 'text']))
    else:
        key = draw(st.sampled_from(['helicoid_sim', '/**', '/helicoid_sim']))
        document = {key: {'ros__parameters': values}}
    return yaml.safe_dump(document).encode()


def params_arguments(directory: pathlib.Path):
    """Return a strategy of --params-file and -p arguments, writing the files in directory."""
    @st.composite
    def arguments(draw):
        argv = []
        for index in range(draw(st.integers(0, 2))):
            path = directory / f'params{index}.yaml'
            if not CLEAN[0] and draw(st.integers(0, 9)) == 0:
                path = directory / 'missing.yaml'
            else:
                path.write_bytes(draw(params_file_text()))
            argv += ['--params-file', str(path)]
        for _ in range(draw(st.integers(0, 3))):
            argv += ['-p', draw(override())]
        return argv
    return arguments()


def output_path(directory: pathlib.Path, suffix: str):
    """Return a strategy of output paths: mostly new files, sometimes bad or odd places."""
    @st.composite
    def path(draw):
        kind = 'new' if CLEAN[0] else draw(st.sampled_from(
            ['new'] * 6 + ['existing', 'missing_dir', 'directory', 'suffix', 'devnull']))
        if kind == 'existing':
            target = directory / f'old{suffix}'
            target.write_text('old\n')
            return str(target)
        if kind == 'missing_dir':
            return str(directory / 'no' / f'out{suffix}')
        if kind == 'directory':
            return str(directory)
        if kind == 'suffix':
            return str(directory / draw(st.sampled_from(['out.txt', 'out', 'out.PNG',
                                                         'out.csv.gz'])))
        if kind == 'devnull':
            return os.devnull
        return str(directory / f'out{draw(st.integers(0, 3))}{suffix}')
    return path()


def junk(argv_strategy):
    """Return argv_strategy with, sometimes, a stray token put in somewhere."""
    @st.composite
    def with_junk(draw):
        argv = draw(argv_strategy)
        if not CLEAN[0] and draw(st.integers(0, 5)) == 0:
            token = draw(st.sampled_from(['--bogus', '-x', '', '--', 'extra', '-', '--help',
                                          '-q', '--output', '-p']))
            argv.insert(draw(st.integers(1, len(argv))), token)
        return argv
    return with_junk()


# The commands ---------------------------------------------------------------------------

def simulate_args(directory: pathlib.Path):
    """Return a strategy of ``simulate`` argument lists."""
    @st.composite
    def argv(draw):
        start_case(draw)
        args = ['simulate'] + draw(params_arguments(directory))
        if CLEAN[0] or draw(st.booleans()):
            args += ['--duration', draw(st.one_of(number_text(0.0, 0.5),
                                                  st.sampled_from(['0.05', '0.2', '1'])))]
        if draw(st.booleans()):
            args += ['--dt', draw(st.one_of(number_text(1e-4, 0.5),
                                            st.sampled_from(['1e-3', '0.01'])))]
        if CLEAN[0] or draw(st.integers(0, 5)) > 0:
            args += ['--output', draw(output_path(directory, '.csv'))]
        if draw(st.booleans()):
            args += ['--summary', draw(output_path(directory, '.json'))]
        if draw(st.integers(0, 5)) == 0:
            args += ['--omega-rpm', draw(number_text(-200.0, 400.0))]
        if draw(st.integers(0, 5)) == 0:
            args += ['--max-rows', draw(count_text(1, 10000))]
        if draw(st.integers(0, 7)) == 0:
            args += ['--bag', str(directory / draw(st.sampled_from(['bag', 'no/bag', '.'])))]
        return args + ['-q'] * draw(st.integers(0, 1))
    return junk(argv())


def sweep_args(directory: pathlib.Path):
    """Return a strategy of ``sweep`` argument lists (grids of a few members)."""
    @st.composite
    def axis(draw):
        name = draw(st.one_of(st.sampled_from(['omega', 'friction', 'omega_rpm', 'start_angle',
                                               'casing_friction', 'helicoid_type']),
                              parameter_name()))
        spec = draw(st.one_of(
            st.tuples(number_text(0.0, 30.0), number_text(0.0, 30.0),
                      st.sampled_from(['1', '2', '3'] if CLEAN[0] else
                                      ['1', '2', '3', '0', '-1', 'x', '1.5', '10000000',
                                       '2'])).map(':'.join),
            st.lists(number_text(0.0, 30.0), min_size=1, max_size=3).map(','.join),
            st.sampled_from(['', '1:2', '1:2:3:4', 'open,closed'])))
        return f'{name}={spec}'

    @st.composite
    def argv(draw):
        start_case(draw)
        args = ['sweep'] + draw(params_arguments(directory))
        for _ in range(draw(st.integers(1 if CLEAN[0] else 0, 2))):
            args += ['-s', draw(axis())]
        if CLEAN[0] or draw(st.integers(0, 5)) > 0:
            args += ['--duration', draw(st.one_of(number_text(0.0, 0.3),
                                                  st.sampled_from(['0.05', '0.1'])))]
        if CLEAN[0] or draw(st.integers(0, 5)) > 0:
            args += ['--output', draw(output_path(directory, '.csv'))]
        if draw(st.integers(0, 4)) == 0:
            args += ['--heatmap', draw(output_path(directory, draw(st.sampled_from(
                ['.png', '.svg', '.pdf']))))]
            if draw(st.booleans()):
                args += ['--value', draw(st.sampled_from(['lift_height', 'froude', 'bogus']))]
        if draw(st.integers(0, 6)) == 0:
            args += ['--parquet', draw(output_path(directory, '.parquet'))]
        if draw(st.integers(0, 4)) == 0:
            args += ['--chunk-size', draw(count_text(1, 10))]
        if draw(st.integers(0, 4)) == 0:
            args += ['--jobs', draw(st.sampled_from(JOBS))]
        if draw(st.integers(0, 6)) == 0:
            args += ['--scheduler', draw(st.sampled_from(
                ['notaurl', 'tcp://', 'tcp://127.0.0.1:1', 'tcp://127.0.0.1:99999', '',
                 'inproc://x', 'tcp://[::1', 'http://127.0.0.1:1']))]
            args += ['--connect-timeout', draw(st.sampled_from(['0.5', '0', '-1', 'nan',
                                                                '1', 'inf']))]
        if draw(st.integers(0, 4)) == 0:
            args += ['--max-members', draw(count_text(1, 10))]
        return args + ['-q'] * draw(st.integers(0, 1))
    return junk(argv())


# --jobs values: more than the cores is capped at them (issue 21 part 4).
JOBS = ('-1', '0', '1', 'x', '1.5', '2', '1000', '1000000000')


def steady_args(directory: pathlib.Path):
    """Return a strategy of ``steady`` argument lists."""
    @st.composite
    def argv(draw):
        start_case(draw)
        args = ['steady'] + draw(params_arguments(directory))
        for _ in range(draw(st.integers(0, 3))):
            args += ['--omega', draw(number_text(-100.0, 100.0))]
        if draw(st.booleans()):
            args.append('--rpm')
        if draw(st.booleans()):
            args.append('--json')
        if draw(st.integers(0, 3)) == 0:
            args += ['--plot', draw(output_path(directory, '.png'))]
        if draw(st.integers(0, 3)) == 0:
            args += ['--omega-max', draw(number_text(-10.0, 200.0))]
        return args
    return junk(argv())


def design_args(directory: pathlib.Path):
    """Return a strategy of ``design`` argument lists."""
    @st.composite
    def argv(draw):
        start_case(draw)
        args = ['design'] + draw(params_arguments(directory))
        targets = [['--lift-speed', draw(number_text(-1.0, 5.0))],
                   ['--throughput', draw(number_text(-1.0, 100.0))], ['--min-energy']]
        size = (1, 1) if CLEAN[0] else (0, 2)
        for target in draw(st.lists(st.sampled_from(targets), min_size=size[0],
                                    max_size=size[1])):
            args += target
        if draw(st.integers(0, 2)) == 0:
            args += ['--omega-range', draw(number_text(-10.0, 200.0)),
                     draw(number_text(-10.0, 200.0))]
        return args + draw(answer_options(directory))
    return junk(argv())


@st.composite
def answer_options(draw, directory: pathlib.Path) -> list:
    """Return the options design and fit share: --rpm, --json and --plot."""
    args = ['--rpm'] if draw(st.booleans()) else []
    if draw(st.booleans()):
        args.append('--json')
    if draw(st.integers(0, 3)) == 0:
        args += ['--plot', draw(output_path(directory, '.png'))]
    return args


@st.composite
def csv_text(draw, header, low: float, high: float, rows: int = 12) -> str:
    """Return a CSV: header (or a broken one), then rows of number texts."""
    names = draw(st.one_of(st.just(list(header)), st.permutations(list(header)),
                           st.lists(st.sampled_from(list(header) + ['q', '']), max_size=4)))
    lines = [','.join(names)] if draw(st.integers(0, 9)) else []
    for _ in range(draw(st.integers(0, rows))):
        count = len(names) if draw(st.integers(0, 9)) else draw(st.integers(0, 5))
        lines.append(','.join(draw(number_text(low, high)) for _ in range(count)))
    return '\n'.join(lines) + draw(st.sampled_from(['\n', '', '\r\n', '\n\n']))


def fit_args(directory: pathlib.Path, trajectory: pathlib.Path, bag):
    """Return a strategy of ``fit`` argument lists with their data files."""
    @st.composite
    def argv(draw):
        start_case(draw)
        args = ['fit'] + draw(params_arguments(directory))
        source = draw(st.sampled_from(['lift', 'lift', 'trajectory', 'real', 'bag'] +
                                      ([] if CLEAN[0] else ['none'])))
        if source == 'lift':
            path = directory / 'lift.csv'
            path.write_text(draw(csv_text(('omega', 'v_z'), -50.0, 100.0)))
            args += ['--lift-speeds', str(path)]
        elif source == 'trajectory':
            path = directory / 'traj.csv'
            path.write_text(draw(csv_text(('t', 'x', 'y', 'z'), -1.0, 1.0, rows=8)))
            args += ['--trajectory', str(path)]
        elif source == 'real':
            args += ['--trajectory', str(draw(mutated_csv(directory, trajectory)))]
        elif source == 'bag' and bag is not None:
            args += ['--bag', str(draw(mutated_bag(directory, bag)))]
        for _ in range(draw(st.integers(0, 2))):
            args += ['--fit', draw(st.sampled_from(['friction', 'casing_friction', 'f1', '']))]
        return args + draw(answer_options(directory))
    return junk(argv())


def mutated_csv(directory: pathlib.Path, original: pathlib.Path):
    """Return a strategy of copies of a real CSV: whole, cut, with a column or value broken."""
    @st.composite
    def mutated(draw):
        lines = original.read_text().splitlines()
        kind = 'whole' if CLEAN[0] else draw(st.sampled_from(
            ['whole', 'cut', 'rows', 'value', 'column', 'empty']))
        if kind == 'cut':
            text = '\n'.join(lines)
            text = text[:draw(st.integers(0, len(text)))]
        elif kind == 'rows':
            text = '\n'.join(lines[:draw(st.integers(0, min(len(lines), 6)))])
        elif kind == 'value':
            row = draw(st.integers(1, len(lines) - 1))
            fields = lines[row].split(',')
            fields[draw(st.integers(0, len(fields) - 1))] = draw(number_text())
            lines[row] = ','.join(fields)
            text = '\n'.join(lines)
        elif kind == 'column':
            drop = draw(st.integers(0, len(lines[0].split(',')) - 1))
            text = '\n'.join(','.join(f for i, f in enumerate(line.split(',')) if i != drop)
                             for line in lines)
        elif kind == 'empty':
            text = ''
        else:
            text = '\n'.join(lines)
        path = directory / 'input.csv'
        path.write_text(text + '\n')
        return path
    return mutated()


def mutated_bag(directory: pathlib.Path, original: pathlib.Path):
    """Return a strategy of copies of a real bag directory, whole or damaged."""
    @st.composite
    def mutated(draw):
        bag = directory / 'bag_copy'
        shutil.copytree(original, bag)
        mcap = next(bag.glob('*.mcap'))
        size = mcap.stat().st_size
        kind = draw(st.sampled_from(['whole', 'no_metadata'] if CLEAN[0] else
                                    ['whole', 'cut', 'cut', 'flip', 'no_metadata',
                                     'bad_metadata', 'no_mcap', 'two_mcaps', 'empty_mcap']))
        if kind in ('cut', 'no_metadata') or kind == 'flip' and draw(st.booleans()):
            (bag / 'metadata.yaml').unlink()
        if kind == 'cut':
            data = mcap.read_bytes()
            mcap.write_bytes(data[:draw(st.integers(0, size))])
        elif kind == 'flip':
            data = bytearray(mcap.read_bytes())
            at = draw(st.integers(0, size - 1))
            data[at] ^= draw(st.integers(1, 255))
            mcap.write_bytes(bytes(data))
        elif kind == 'bad_metadata':
            (bag / 'metadata.yaml').write_bytes(draw(params_file_text()))
        elif kind == 'no_mcap':
            mcap.unlink()
        elif kind == 'two_mcaps':
            shutil.copy(mcap, bag / 'second.mcap')
        elif kind == 'empty_mcap':
            mcap.write_bytes(b'')
        return bag
    return mutated()


def plot_args(directory: pathlib.Path, trajectory: pathlib.Path, bag):
    """Return a strategy of ``plot`` argument lists with their inputs."""
    @st.composite
    def argv(draw):
        start_case(draw)
        args = ['plot'] + draw(params_arguments(directory))
        source = draw(st.sampled_from(['csv', 'csv', 'bag', 'missing', 'directory']))
        if source == 'csv':
            args.append(str(draw(mutated_csv(directory, trajectory))))
        elif source == 'bag' and bag is not None:
            args.append(str(draw(mutated_bag(directory, bag))))
        elif source == 'missing':
            args.append(str(directory / 'missing.csv'))
        elif source == 'directory':
            args.append(str(directory))
        if CLEAN[0] or draw(st.integers(0, 5)) > 0:
            args += ['--output', draw(output_path(directory, '.png'))]
        if draw(st.booleans()):
            args += ['--title', draw(st.text(max_size=20))]
        return args + ['-q'] * draw(st.integers(0, 1))
    return junk(argv())


def bag_repair_args(directory: pathlib.Path, bag):
    """Return a strategy of ``bag-repair`` argument lists with their (damaged) bags."""
    @st.composite
    def argv(draw):
        start_case(draw)
        kind = draw(st.sampled_from(['bag'] * 6 + ['missing', 'file', 'empty']))
        if kind == 'bag' and bag is not None:
            target = draw(mutated_bag(directory, bag))
        elif kind == 'file':
            target = directory / 'file.mcap'
            target.write_bytes(b'\x89MCAP0\r\n')
        elif kind == 'empty':
            target = directory / 'empty'
            target.mkdir()
        else:
            target = directory / 'missing'
        return ['bag-repair', str(target)] + ['-q'] * draw(st.integers(0, 1))
    return junk(argv())


def directory_args(command: str, directory: pathlib.Path, success: bool):
    """Return a strategy of ``figures`` or ``report`` argument lists (their --output DIR)."""
    @st.composite
    def argv(draw):
        start_case(draw)
        kinds = ['missing_parent', 'file', 'none', 'two']
        if success:
            kinds += ['new', 'existing']
        kind = draw(st.sampled_from(kinds))
        if kind == 'none':
            return [command]
        if kind == 'missing_parent':
            return [command, '--output', str(directory / 'no' / 'out')]
        if kind == 'file':
            path = directory / 'file'
            path.write_text('x')
            return [command, '--output', str(path)]
        if kind == 'two':
            return [command, '--output', str(directory / 'a'), '--output']
        out = directory / 'out'
        if kind == 'existing':
            out.mkdir()
        return [command, '--output', str(out)] + ['-q'] * draw(st.integers(0, 1))
    return junk(argv())


def params_args():
    """Return a strategy of ``params`` argument lists."""
    return junk(st.lists(st.sampled_from(['--markdown', '--json', 'x']), max_size=2).map(
        lambda rest: ['params'] + rest))


# The check ------------------------------------------------------------------------------

class Hang(BaseException):
    """A case that ran past its time limit (BaseException: no ``except Exception`` eats it)."""


@contextmanager
def time_limit(seconds: float):
    """Raise Hang in the block after ``seconds`` (main thread only; else no limit)."""
    import threading
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def expire(signum, frame):
        raise Hang(f'still running after {seconds:.0f} s')
    import time
    previous = signal.signal(signal.SIGALRM, expire)
    start = time.monotonic()
    pending, _ = signal.setitimer(signal.ITIMER_REAL, seconds)  # pytest-timeout's, if any
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        if pending:  # give the timer it had back, less the time this block took
            signal.setitimer(signal.ITIMER_REAL, max(pending - (time.monotonic() - start),
                                                     1e-3))


def snapshot(directory: pathlib.Path) -> dict:
    """Return every file under directory: relative path -> (size, mtime ns, is a directory)."""
    found = {}
    for root, dirs, files in os.walk(directory):
        for name in dirs + files:
            path = pathlib.Path(root, name)
            info = path.lstat()
            found[str(path.relative_to(directory))] = (info.st_size, info.st_mtime_ns,
                                                       path.is_dir())
    return found


class Result:
    """What one case did: exit code, stdout, stderr, warnings, and the files it changed."""

    def __init__(self, argv, code, out, err, caught, before, after):
        self.argv, self.code, self.out, self.err = argv, code, out, err
        self.warnings = [f'{w.category.__name__}: {w.message}' for w in caught]
        self.changed = sorted(name for name in set(before) | set(after)
                              if before.get(name) != after.get(name))

    def __repr__(self):
        return (f'argv {self.argv}\nexit {self.code}\nstdout {self.out[-2000:]!r}\n'
                f'stderr {self.err[-4000:]!r}\nwarnings {self.warnings}\n'
                f'changed {self.changed}')


def run_main(argv, directory: pathlib.Path, limit: float) -> Result:
    """Run helicoid_sim.cli.main(argv) in this process; return what it did."""
    from helicoid_sim.cli import main
    before = snapshot(directory)
    out, err = io.StringIO(), io.StringIO()
    unraisable = []
    hook, sys.unraisablehook = sys.unraisablehook, unraisable.append
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter('always')
            with redirect_stdout(out), redirect_stderr(err):
                try:
                    with time_limit(limit):
                        code = main(list(argv))
                except Hang as hang:
                    code = f'hang: {hang}'
                except SystemExit as done:
                    code = f'SystemExit({done.code!r}) escaped main'
                except BaseException:  # noqa: B902 -- a traceback is the finding
                    code = 'traceback'
                    err.write(traceback.format_exc())
    finally:
        sys.unraisablehook = hook
    for item in unraisable:
        err.write(f'Exception ignored in {item.object!r}: {item.exc_value!r}\n')
    return Result(argv, code, out.getvalue(), err.getvalue(), caught, before,
                  snapshot(directory))


# Findings left to their owners (2026-12-23), counted apart so that the long runs go on:
# remove each once it is fixed. (what it is, words its stderr holds)
KNOWN = ()


def known(result: Result):
    """Return the KNOWN finding this result is, or None."""
    return next((what for what, words in KNOWN
                 if result.code == 'traceback' and all(w in result.err for w in words)), None)


FAILED_LINE = 'helicoid-sim: error: '


def check(result: Result, directory: pathlib.Path) -> None:
    """Assert the property on one case's result (see the module's docstring)."""
    assert result.code in (0, 2), result
    assert not result.warnings, result
    assert 'Traceback' not in result.err and 'Exception ignored' not in result.err, result
    assert not [name for name in result.changed if name.endswith('.tmp')
                and os.path.exists(directory / name)], result
    if result.code == 2:
        lines = result.err.splitlines()
        assert len(lines) == 1 and lines[0].startswith(FAILED_LINE), result
        assert not result.changed and not result.out, result
        return
    assert 'warning' not in result.err.lower(), result
    if asks_for_help(result.argv):  # argparse prints the help and exits 0, whatever else
        assert result.out.startswith('usage: ') and not result.changed, result
        return
    if '--json' in result.argv:
        json.loads(result.out, parse_constant=_refuse_constant)
    for name in result.changed:
        path = directory / name
        if path.is_file():
            check_output_file(path, result)


def asks_for_help(argv) -> bool:
    """Tell whether argv holds -h or --help before any --."""
    before = argv[:argv.index('--')] if '--' in argv else argv
    return bool({'-h', '--help'} & set(before))


def _refuse_constant(name):
    raise ValueError(f'{name} in JSON output')


MAGIC = {'.png': b'\x89PNG\r\n\x1a\n', '.pdf': b'%PDF', '.svg': b'<?xml'}


def check_output_file(path: pathlib.Path, result: Result) -> None:
    """Assert that an output file is whole: a CSV of equal rows, strict JSON, an image."""
    if path.suffix in MAGIC:
        data = path.read_bytes()
        assert data.startswith(MAGIC[path.suffix]), (path, result)
        if path.suffix == '.png':
            assert data.endswith(b'IEND\xaeB`\x82'), (path, result)
    elif path.suffix == '.csv':
        with open(path, newline='') as stream:
            rows = list(csv.reader(stream))
        assert rows and all(len(row) == len(rows[0]) for row in rows), (path, result)
    elif path.suffix == '.json':
        json.loads(path.read_text(), parse_constant=_refuse_constant)
    elif path.name == 'metadata.yaml' or path.suffix == '.mcap':
        check_bag(path.parent, result)


def check_bag(bag: pathlib.Path, result: Result) -> None:
    """Assert that rosbags reads every message of the bag directory."""
    from rosbags.highlevel import AnyReader
    try:
        with AnyReader([bag]) as reader:
            count, total = sum(1 for _ in reader.messages()), reader.message_count
    except Exception as error:  # noqa: B902 -- any error of the reader is the finding
        raise AssertionError(f'{bag} unreadable after exit 0: {error!r}\n{result}') from None
    assert count == total, (bag, result)


def summarize(path: str) -> str:
    """Return the totals of a counts file (HELICOID_SIM_FUZZ_COUNTS): cases by test and exit."""
    totals = {}
    with open(path) as stream:
        for line in stream:
            record = json.loads(line)
            test = totals.setdefault(record.pop('test'), {})
            for key, count in record.items():
                test[key] = test.get(key, 0) + count
    lines = [f'{test}: ' + ', '.join(f'{key} {count}' for key, count in sorted(counts.items()))
             for test, counts in sorted(totals.items())]
    total = sum(counts.get('cases', 0) for counts in totals.values())
    return '\n'.join(lines + [f'{total} cases in all'])


if __name__ == '__main__':
    print(summarize(sys.argv[1]))
