"""
What every ``helicoid-sim`` subcommand shares: errors, argument parsing, parameters, outputs.

Errors map to exit codes in ``helicoid_sim.cli.main``: UsageError 2 (bad input, one line on
stderr, nothing written), RunError 1 (a run that could not finish), Terminated 143 (SIGTERM).
Outputs go to a temporary file beside each target, renamed into place at the end, so no
command ever leaves a partial file.

"""

import argparse
from contextlib import contextmanager
import math
import os
import signal
import tempfile
import threading

PROG = 'helicoid-sim'


class UsageError(Exception):
    """Bad input on the command line: reported in one line, exit code 2."""


class RunError(Exception):
    """A run that could not finish (an output could not be written): one line, exit code 1."""


class Terminated(Exception):
    """SIGTERM arrived: stop, removing temporary files on the way out."""


class Formatter(argparse.ArgumentDefaultsHelpFormatter):
    """Show defaults in --help, except where there is none to show."""

    def _get_help_string(self, action):
        if action.default in (None, [], False):
            return action.help
        return super()._get_help_string(action)


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (no usage block), for main to report."""

    def error(self, message):
        raise UsageError(f'{message} (see {self.prog} --help)')


def add_params_arguments(parser: argparse.ArgumentParser) -> None:
    """Add --params-file and -p, which set the model's parameters as for the ROS node."""
    parser.add_argument('--params-file', metavar='FILE.yaml', action='append', default=[],
                        help='ROS 2 params file (helicoid_sim: or /**: ros__parameters:); '
                             'may be repeated, later files win')
    parser.add_argument('-p', '--param', metavar='NAME:=VALUE', action='append',
                        default=[], dest='overrides',
                        help='set one parameter, value typed as ROS types YAML (10, 1e-3, '
                             'true, open); may be repeated, applied after the files')


def speed_in_rad_s(value: float, in_rpm: bool) -> float:
    """Return a blade speed typed on the command line in rad/s (value in rpm when in_rpm)."""
    from ..design.power import rad_per_s
    return rad_per_s(value) if in_rpm else value


def omega_from_rpm(speed_rpm: float, where: str) -> float:
    """
    Return a blade speed typed in rpm as omega, rad/s, within the omega parameter's range.

    UsageError, in one line starting with ``where`` (the option or axis) and the speed, for
    a speed that is not finite or is out of that range once converted.

    """
    from ..core import ParameterError
    from ..core.params import checked, SPECS
    from ..design.power import rad_per_s
    try:
        return checked(SPECS['omega'], rad_per_s(speed_rpm))
    except ParameterError as error:
        raise UsageError(f'{where} {speed_rpm:g}: {error}') from None


SHORTEST_DURATION = 1e-9  # s: a stamp's resolution (ns)


def checked_duration(duration: float, option: str = '--duration') -> float:
    """
    Return a simulated duration, s: from 1 ns up to the longest end_time (its range's top).

    UsageError in one line otherwise: a longer run would not finish (1e300 s ran for ever),
    and a shorter one is no run (5e-324 s overflowed the specific energy's division).

    """
    from ..core.params import SPECS
    longest = SPECS['end_time'].high
    if not (math.isfinite(duration) and SHORTEST_DURATION <= duration <= longest):
        raise UsageError(f'{option} must be a number of seconds from {SHORTEST_DURATION:g} '
                         f'to {longest:g} (the longest end_time), got {duration}')
    return duration


def resolve_params(files, overrides, check_start: bool = True, omega_rpm=None):
    """
    Return validated Params (defaults, files, -p in order) and the node-only names seen.

    A value the model refuses raises UsageError with the core's one-line reason;
    ``check_start`` False, for commands that do not use the start state, leaves it unchecked.
    ``omega_rpm`` (an ``--omega-rpm``, rpm), when given, sets omega after the files; with a
    ``-p omega:=...`` too it is refused (UsageError), as two speeds for one run.

    """
    from ..core import ParameterError, Params
    from ..parameters.files import load_params_file, parse_override, split_node_only
    try:
        values = {}
        for path in files:
            values.update(load_params_file(path))
        for text in overrides:
            name, value = parse_override(text)
            if name == 'omega' and omega_rpm is not None:
                raise UsageError(f'--omega-rpm {omega_rpm:g} and -p {text} both set the '
                                 'blade speed; give one of them')
            values[name] = value
        if omega_rpm is not None:
            values['omega'] = omega_from_rpm(omega_rpm, '--omega-rpm')
        core, node_only = split_node_only(values)  # node-only names configure sim_node only
        return Params.from_flat(core, check_start), sorted(node_only)
    except ParameterError as error:
        raise UsageError(str(error)) from None


@contextmanager
def signals_held():
    """
    Hold SIGINT and SIGTERM back until the block is done; they take effect just after it.

    Their handlers raise where the program is: between a temporary file's creation and its
    record, the file would be left behind; between writing a chunk's rows and counting them,
    the message would say fewer members were kept than the file holds; inside a Dask Future's
    construction, the half-made Future fails in its __del__. (Masking them would not do:
    another thread, Dask's or numba's, would take them.) Outside the main thread, where no
    handler can be set, it holds nothing.

    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    held = (signal.SIGINT, signal.SIGTERM)
    previous = [signal.signal(number, lambda n, _: caught.append(n)) for number in held]
    try:
        yield
    finally:
        for number, handler in zip(held, previous):
            signal.signal(number, handler)
        if caught:
            signal.raise_signal(caught[0])


def _raise_terminated(signum, frame):
    raise Terminated()


@contextmanager
def sigterm_unwinds():
    """Within the block, SIGTERM raises Terminated, so finally clauses remove temporaries."""
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


class Outputs:
    """
    Output files written all-or-nothing: temporary files beside each target, renamed at the end.

    Creating the temporary files first checks that every target can be written before the
    simulation runs. A target that exists and is not a regular file (/dev/null, a pipe) is
    written directly. A symbolic link is followed: the file it names is replaced.

    """

    def __init__(self, targets):
        self._temps, self._targets, self._options = [], [], []
        seen = {}
        try:
            with signals_held():  # a signal now would come between a file and its record
                for option, path in targets:
                    self._add(option, path, seen)
        except BaseException:  # a UsageError, or a signal held until the files were listed
            self.discard()
            raise

    def _add(self, option, path, seen):
        real = os.path.realpath(path)
        if real in seen:
            raise UsageError(f'{option} and {seen[real]} name the same file {path}')
        seen[real] = option
        if os.path.isdir(real):
            raise UsageError(f'{option} {path}: is a directory')
        temp = None
        if not os.path.exists(real) or os.path.isfile(real):
            try:
                fd, temp = tempfile.mkstemp(dir=os.path.dirname(real), suffix='.tmp',
                                            prefix=f'.{os.path.basename(real)}.')
            except OSError as error:
                raise UsageError(f'{option} {path}: cannot write there: '
                                 f'{error.strerror or error}') from None
            os.close(fd)
        elif not os.access(real, os.W_OK):
            raise UsageError(f'{option} {path}: not writable')
        self._temps.append(temp)
        self._targets.append(real)
        self._options.append(f'{option} {path}')

    def path(self, index) -> str:
        """Return the file to fill for target number index (its temporary file)."""
        return self._temps[index] or self._targets[index]

    def write(self, index, writer, mode='w'):
        """Fill target number index (its temporary file), calling writer(stream) on it."""
        encoding = None if 'b' in mode else 'utf-8'
        newline = None if 'b' in mode else ''
        try:
            with open(self.path(index), mode, encoding=encoding, newline=newline) as stream:
                writer(stream)
        except OSError as error:
            raise RunError(f'{self._options[index]}: cannot write: '
                           f'{error.strerror or error}') from None

    def commit(self):
        """Give the files the mode a new file gets, and rename each onto its target."""
        umask = os.umask(0)
        os.umask(umask)
        try:
            for index, (temp, target) in enumerate(zip(self._temps, self._targets)):
                if temp is not None:
                    os.chmod(temp, 0o666 & ~umask)
                    os.replace(temp, target)
                    self._temps[index] = None
        except OSError as error:
            raise RunError(f'{self._options[index]}: cannot write: '
                           f'{error.strerror or error}') from None

    def discard(self):
        """Remove the temporary files not renamed yet."""
        for temp in self._temps:
            if temp is not None:
                try:
                    os.remove(temp)
                except OSError:
                    pass
        self._temps = [None] * len(self._temps)


def json_safe(value):
    """Return value with numpy values as Python ones, tuples as lists, NaN and inf as None."""
    if isinstance(value, dict):
        return {key: json_safe(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(item) for item in value]
    if isinstance(value, str):
        return str(value)
    if isinstance(value, bool) or value is None:
        return value
    if hasattr(value, 'tolist') and getattr(value, 'ndim', 0) > 0:  # a numpy array
        return json_safe(value.tolist())
    if isinstance(value, int):
        return int(value)
    try:
        number = float(value)
    except (TypeError, ValueError):
        return str(value)
    return number if math.isfinite(number) else None


def yaml_scalar(value) -> str:
    """Return value as a params file would write it (true/false for booleans)."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    return str(value)


def plural(count: int, word: str) -> str:
    """Return '1 row', '2 rows'."""
    return f'{count} {word}' if count == 1 else f'{count} {word}s'


def read_bag_columns(path: str, option: str = '', tilt: float = 0.0) -> dict:
    """
    Return the run in a rosbag2 bag as the CSV's columns (ros/bag.py read_columns).

    Every command that reads a bag reads it here: a bag that cannot be read (cut short, not
    a bag, no rosbags) is a UsageError in one line, starting with ``option`` ('--bag ').
    tilt (rad) is the run's axis tilt, for rho.

    """
    from ..ros.bag import BagError, read_columns
    try:
        return read_columns(path, tilt)
    except BagError as error:  # its message names the directory and the problem
        raise UsageError(f'{option}{error}') from None


def read_csv_columns(path: str, wanted, required=(), text=(), what: str = 'a CSV',
                     max_rows: int = None) -> dict:
    """
    Return the columns of the CSV at path that are in wanted (name -> numpy array).

    Numbers as float arrays, the ``text`` columns as strings. UsageError, in one line, for a
    file that cannot be read or is not ``what`` (a CSV), a row of the wrong length or a value
    that is not a number (naming the line), a ``required`` column that is missing, or more
    than max_rows rows after the header (counted while reading, so a huge file is refused
    without being read whole). Only the wanted columns are kept in memory.

    """
    import csv
    try:
        with open(path, newline='', encoding='utf-8') as stream:
            header, fields = _csv_fields(path, csv.reader(stream), wanted, required, what,
                                         max_rows)
    except OSError as error:
        raise UsageError(f'{path}: cannot read: {error.strerror or error}') from None
    except (UnicodeDecodeError, csv.Error) as error:
        raise UsageError(f'{path}: not {what} ({error})') from None
    return {name: _csv_column(path, name, values, name in text)
            for name, values in zip(header, fields) if name is not None}


def _csv_fields(path: str, reader, wanted, required, what: str, max_rows):
    """Return (header, the fields of each column) with None and [] for unwanted columns."""
    header = next(reader, None)
    if header is None:
        raise UsageError(f'{path}: empty, not {what}')
    header = [name.strip() for name in header]
    missing = [name for name in required if name not in header]
    if missing:
        raise UsageError(f'{path}: no column {", ".join(missing)} (need '
                         f'{", ".join(required)})')
    # A repeated name keeps its last column, as a dict of the header would.
    last = {name: i for i, name in enumerate(header) if name in wanted}
    keep = [name if last.get(name) == i else None for i, name in enumerate(header)]
    fields = [[] for _ in header]
    for number, row in enumerate(reader, start=2):
        if len(row) != len(header):
            raise UsageError(f'{path}, line {number}: {len(row)} fields, the header has '
                             f'{len(header)}')
        if max_rows is not None and number - 1 > max_rows:
            raise UsageError(f'{path}: more than {max_rows} rows, the most --max-rows '
                             'allows; give a larger --max-rows to read it')
        for name, field, value in zip(keep, fields, row):
            if name is not None:
                field.append(value)
    return keep, fields


def _csv_column(path: str, name: str, texts, is_text: bool):
    import numpy as np
    if is_text:
        return np.array(texts, dtype=object)
    for line, value in enumerate(texts, start=2):
        try:
            float(value)
        except ValueError:
            raise UsageError(f'{path}, line {line}: column {name} is not a number: '
                             f'{value!r}') from None
    return np.array([float(value) for value in texts])
