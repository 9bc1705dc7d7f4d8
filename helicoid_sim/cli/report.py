"""
``helicoid-sim report --output DIR``: the comparison with the paper, as Markdown and PNGs.

    helicoid-sim report --output docs/report      # what `make docs` runs

Runs the paper's cases with the core and writes DIR/report.md (the paper's Table 1 and Fig. 5
statements next to this model's values, with the differences and their reasons) and the
figures it shows, all-or-nothing.

"""

import time

from .common import plural
from .figures import add_output_directory, directory_outputs, write_figures

NAME = 'report'


def add_parser(commands, formatter):
    """Add the ``report`` subcommand to the subparsers ``commands``; return its parser."""
    parser = commands.add_parser(
        NAME, formatter_class=formatter,
        help='write the comparison with the paper (report.md and its figures)',
        description="Run the paper's cases and write report.md: the paper's Table 1 and "
                    "Fig. 5 statements next to this model's values for the same cases, each "
                    'difference with its reason (misprints, lift-off, the kinematic bound), '
                    "a table of this model's values, and the figures (as helicoid-sim "
                    'figures writes them). Every number is computed from the core.')
    add_output_directory(parser, 'report.md and the PNGs')
    return parser


def run(args) -> int:
    """Run the cases, write the report and its figures all-or-nothing; return the exit code."""
    start = time.perf_counter()
    from ..viz import report
    names = (report.REPORT_FILE,) + report.FIGURE_FILES
    with directory_outputs(args.output, names) as outputs:
        runs = report.PaperRuns.compute()
        text = report.markdown(runs)
        outputs.write(0, lambda stream: stream.write(text))
        figures = report.figures(runs)
        write_figures(outputs, figures, report.FIGURE_FILES, first=1)
        outputs.commit()
    if not args.quiet:
        print(f'{report.REPORT_FILE} and {plural(len(figures), "figure")} to {args.output} '
              f'({time.perf_counter() - start:.1f} s)')
    return 0
