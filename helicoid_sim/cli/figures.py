"""
``helicoid-sim figures --output DIR``: our versions of the paper's Figs. 3-5, N(t), phases.

    helicoid-sim figures --output figs/

Runs the paper's cases with the core (``helicoid_sim.viz.report.PaperRuns``) and writes
fig3.png, fig4.png, fig5.png, normal_force.png and phases.png into DIR, all-or-nothing.

"""

from contextlib import contextmanager
import os
import time

from .common import Outputs, plural, sigterm_unwinds, UsageError

NAME = 'figures'


def add_parser(commands, formatter):
    """Add the ``figures`` subcommand to the subparsers ``commands``; return its parser."""
    parser = commands.add_parser(
        NAME, formatter_class=formatter,
        help="draw the paper's Figs. 3-5, N(t) and the phases for its cases, as PNGs",
        description="Run the paper's cases (inner radius 0.03 m, R 0.1 m, beta 15 deg, "
                    'f 0.3, omega 0, 10, 20 rad/s; closed and open) and draw our versions of '
                    'its Fig. 3 (closed: a, the path on the blade from above with its edges; '
                    'b, z(t)), Fig. 4 (the same, open), Fig. 5 (omega 20 rad/s, 1 s, '
                    'unbounded blade, closed against open, axonometric and plan), plus N(t) '
                    'and the phases over time, one PNG each.')
    add_output_directory(parser, 'the PNGs')
    return parser


def add_output_directory(parser, what: str) -> None:
    """Add --output DIR and -q to a parser that writes files into a directory."""
    parser.add_argument('--output', metavar='DIR', required=True,
                        help=f'directory to write {what} into (created if missing, its parent '
                             'must exist; files of the same names are replaced)')
    parser.add_argument('-q', '--quiet', action='store_true', help='print nothing on success')


def run(args) -> int:
    """Run the cases, write the figures all-or-nothing; return the exit code."""
    start = time.perf_counter()
    from ..viz import report
    with directory_outputs(args.output, report.FIGURE_FILES) as outputs:
        figures = report.figures(report.PaperRuns.compute())
        write_figures(outputs, figures, report.FIGURE_FILES)
        outputs.commit()
    if not args.quiet:
        print(f'{plural(len(figures), "figure")} to {args.output}: '
              f'{", ".join(report.FIGURE_FILES)} ({time.perf_counter() - start:.1f} s)')
    return 0


def write_figures(outputs: Outputs, figures: dict, names, first: int = 0) -> None:
    """Write figures[name] as PNG to output number first + i, for the i-th name."""
    from ..viz.plotting import png_bytes
    for index, name in enumerate(names, start=first):
        data = png_bytes(figures[name])
        outputs.write(index, lambda stream: stream.write(data), mode='wb')


@contextmanager
def directory_outputs(directory: str, names):
    """
    Yield Outputs for the files names in directory, checked before anything is computed.

    The directory is created if missing (its parent must exist); on any failure the
    temporary files are removed, and so is the directory if it was created here.

    """
    if os.path.exists(directory) and not os.path.isdir(directory):
        raise UsageError(f'--output {directory}: exists and is not a directory')
    # SIGTERM from here on unwinds through the finally below.
    with sigterm_unwinds():
        created = _make_directory(directory)
        outputs = None
        try:
            outputs = Outputs([('--output', os.path.join(directory, name)) for name in names])
            yield outputs
        finally:
            if outputs is not None:
                outputs.discard()
            if created and not os.listdir(directory):
                os.rmdir(directory)


def _make_directory(directory: str) -> bool:
    """Create directory unless it exists; return whether it was created here."""
    if os.path.isdir(directory):
        return False
    try:
        os.mkdir(directory)
    except OSError as error:
        raise UsageError(f'--output {directory}: cannot create the directory: '
                         f'{error.strerror or error}') from None
    return True
