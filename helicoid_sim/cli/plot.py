"""
``helicoid-sim plot INPUT --output fig.png``: one run at a glance, from a CSV or a bag.

    helicoid-sim simulate --params-file config/open.yaml --duration 1 --output run.csv
    helicoid-sim plot run.csv --params-file config/open.yaml --output run.png

INPUT is a trajectory CSV written by ``helicoid-sim simulate`` or a rosbag2 directory (read
by ``helicoid_sim.ros.bag.read_columns``). The figure shows the path on the blade seen from above
with the blade's edges, z(t), N(t) and the phases. The edges come from the run's parameters,
given as for ``simulate``; they are checked against the data, which tell the offset r of the
generatrix (rho^2 = r^2 + u^2) and how far from the axis the particle went.

"""

import math
import os

from .common import (add_params_arguments, Outputs, read_bag_columns, read_csv_columns,
                     resolve_params, sigterm_unwinds, UsageError)

NAME = 'plot'
# The columns the figure needs (of CSV_COLUMNS); text columns, the others are numbers.
NEEDED = ('t', 'x', 'y', 'z', 'u', 'alpha', 'rho', 'normal_force', 'phase')
TEXT_COLUMNS = ('phase',)
R_TOLERANCE = 1e-6  # m: how closely the data's r and rho must fit the parameters' blade


def add_parser(commands, formatter):
    """Add the ``plot`` subcommand to the subparsers ``commands``; return its parser."""
    parser = commands.add_parser(
        NAME, formatter_class=formatter,
        help='draw one run (a CSV or a rosbag2 directory) as a PNG',
        description='Draw one run at a glance as a PNG: its path on the blade seen from '
                    "above with the blade's edges, z(t), N(t) and its phases. INPUT: a "
                    'trajectory CSV from helicoid-sim simulate, or a rosbag2 directory '
                    '(simulate --bag, record). Give the parameters of the run (--params-file, '
                    "-p, as for simulate) for the blade's edges; they are checked against "
                    'the data.')
    parser.add_argument('input', metavar='INPUT',
                        help='trajectory CSV (simulate --output) or rosbag2 directory')
    add_params_arguments(parser)
    parser.add_argument('--output', metavar='fig.png', required=True, help='PNG to write')
    parser.add_argument('--title', default=None, help='figure title (default: INPUT)')
    parser.add_argument('-q', '--quiet', action='store_true', help='print nothing on success')
    return parser


def run(args) -> int:
    """Read INPUT, draw it, write the PNG all-or-nothing; return the exit code."""
    # Only the blade is drawn from the parameters: the start is not checked.
    params, _ = resolve_params(args.params_file, args.overrides, check_start=False)
    if not args.output.lower().endswith('.png'):
        raise UsageError(f'--output {args.output}: must be a .png file')
    columns = read_input(args.input, params.blade.tilt)
    check_blade(params.blade, columns, args.input)
    title = drawable(args.title if args.title is not None else os.path.basename(
        os.path.normpath(args.input)))
    outputs = None
    with sigterm_unwinds():
        try:
            outputs = Outputs([('--output', args.output)])
            from ..viz import plotting
            # matplotlib leaves a label that starts with _ out of the legend (and warns).
            label = ' ' + title if title.startswith('_') else title
            fig = plotting.overview(columns, params.blade, label=label, title=title)
            data = plotting.png_bytes(fig)
            outputs.write(0, lambda stream: stream.write(data), mode='wb')
            outputs.commit()
        finally:
            if outputs is not None:
                outputs.discard()
    if not args.quiet:
        rows = len(columns['t'])
        print(f'{rows} rows of {args.input} to {args.output}: t from {columns["t"][0]:.6g} '
              f'to {columns["t"][-1]:.6g} s, end phase {columns["phase"][-1]}')
    return 0


def drawable(title: str) -> str:
    """
    Return title as matplotlib draws it literally (a $ is not mathtext), or raise UsageError.

    A character the figure's font has no glyph for is refused: matplotlib would draw a box
    and warn (a line on stderr per use).

    """
    if not title.strip():
        raise UsageError(f'--title {title!r}: give a title that is not blank (it names the '
                         'run in the legend)')
    from matplotlib import font_manager, ft2font
    font = ft2font.FT2Font(font_manager.findfont(font_manager.FontProperties()))
    missing = sorted({c for c in title if c != '\n' and font.get_char_index(ord(c)) == 0})
    if missing:
        raise UsageError(f'--title {title!r}: the font {font.family_name} has no '
                         f'{"".join(missing)!r}')
    return title.replace('$', r'\$')


def read_input(path: str, tilt: float = 0.0) -> dict:
    """
    Return the columns of a trajectory CSV or a rosbag2 directory (UsageError if neither).

    tilt (rad), the run's axis tilt, gives a bag's rho, the distance from the screw's axis.

    """
    if os.path.isdir(path):
        columns = read_bag_columns(path, tilt=tilt)
    elif os.path.exists(path):
        columns = read_csv(path)
    else:
        raise UsageError(f'{path}: no such file or directory')
    return _checked_columns(path, columns)


def read_csv(path: str) -> dict:
    """
    Return the columns of a trajectory CSV written by ``simulate`` (name -> numpy array).

    Numbers as float arrays (s, m, rad, m/s, rad/s, N), ``phase`` as strings; UsageError
    names the line of a malformed row.

    """
    return read_csv_columns(path, NEEDED, text=TEXT_COLUMNS, what='a trajectory CSV')


def _checked_columns(path: str, columns: dict) -> dict:
    missing = [name for name in NEEDED if name not in columns]
    if missing:
        raise UsageError(f'{path}: not a helicoid-sim trajectory: no column '
                         f'{", ".join(missing)}')
    if len(columns['t']) == 0:
        raise UsageError(f'{path}: no rows')
    return columns


def check_blade(blade, columns: dict, path: str) -> None:
    """Raise UsageError when the data were not run on this blade (r, and R with a casing)."""
    import numpy as np
    rho, u = np.asarray(columns['rho'], float), np.asarray(columns['u'], float)
    r = float(np.median(np.sqrt(np.maximum(rho * rho - u * u, 0.0))))
    if not math.isclose(r, blade.r, abs_tol=R_TOLERANCE):
        kind = f'an open blade with r = {r:.6g} m' if r > R_TOLERANCE else 'a closed blade'
        raise UsageError(f'{path} was run on {kind}, but the parameters give a '
                         f'{blade.helicoid_type} one (r = {blade.r:g} m): give the '
                         'parameters of the run (--params-file, -p helicoid_type:=...)')
    far = float(np.max(rho))
    if blade.casing and far > blade.outer_radius * (1.0 + 1e-9) + R_TOLERANCE:
        raise UsageError(f'{path} goes out to rho = {far:.6g} m, beyond R = '
                         f'{blade.outer_radius:g} m of a blade with a casing: give the '
                         'parameters of the run (--params-file, -p casing:=false, ...)')
