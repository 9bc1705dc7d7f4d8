"""
The offline command line of helicoid_sim: ``helicoid-sim COMMAND``.

Runs the physics core without ROS. It reads the node's params files and parameter names, so
one file configures both::

    helicoid-sim simulate --params-file config/closed.yaml --duration 1 --output traj.csv
    helicoid-sim simulate -p omega:=20 -p casing:=false --duration 1 --output traj.csv
    helicoid-sim params
    helicoid-sim steady --params-file config/closed.yaml --omega 10 --omega 20

Each subcommand is a module of this package with ``add_parser(commands, formatter)`` and
``run(args) -> int``, listed in COMMANDS; heavy imports happen inside ``run``, so that every
command starts fast.

Exit codes: 0 done (a terminal event such as reaching the shaft may end a run early: that is a
result, not an error); 1 a run failed (state no longer finite; what was computed is written)
or an output could not be written; 2 bad input, reported in one line on stderr before
anything runs or is written; 130 and 143 on SIGINT and SIGTERM; 141 when the reader of its
output went away (``| head``). Outputs are written to a
temporary file beside the target and renamed into place, so no run leaves a partial file.

"""

from importlib import import_module
import os
import sys

from .common import Formatter, Parser, PROG, RunError, Terminated, UsageError

# The subcommands, in the order --help lists them: module names in this package.
COMMANDS = ('simulate', 'sweep', 'steady', 'design', 'fit', 'plot', 'figures', 'report',
            'params', 'bag_repair')


def _modules():
    return [import_module(f'{__name__}.{name}') for name in COMMANDS]


def build_parser():
    """Return the argument parser of ``helicoid-sim`` (defaults shown in --help)."""
    parser = Parser(prog=PROG, formatter_class=Formatter,
                    description='Simulate a particle on the rotating blade of a vertical '
                                'screw conveyor, offline (no ROS needed).')
    commands = parser.add_subparsers(dest='command', metavar='COMMAND', parser_class=Parser)
    commands.required = True
    for module in _modules():
        module.add_parser(commands, Formatter).set_defaults(run=module.run)
    return parser


def one_line(text: str) -> str:
    """Return text with what a terminal would not print escaped (a form feed, a newline)."""
    # A message quotes the user's input, which may hold line breaks of any kind.
    return ''.join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def main(argv=None) -> int:
    """
    Run the command line with argv (default: sys.argv[1:]) and return the exit code.

    0: done; 1: a run failed or an output could not be written; 2: bad input (one line on
    stderr, nothing written); 130, 143: interrupted by SIGINT, SIGTERM.

    """
    try:
        args = build_parser().parse_args(argv)
        return args.run(args)
    except UsageError as error:
        print(f'{PROG}: error: {one_line(str(error))}', file=sys.stderr)
        return 2
    except RunError as error:
        print(f'{PROG}: error: {one_line(str(error))}', file=sys.stderr)
        return 1
    except Terminated:
        print(f'{PROG}: terminated', file=sys.stderr)
        return 143
    except SystemExit as done:  # --help prints and exits through argparse
        return done.code if isinstance(done.code, int) else 0
    except KeyboardInterrupt:
        print(f'{PROG}: interrupted', file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (``| head``): stop quietly, as a process killed by SIGPIPE
        # does, and keep Python from reporting the pipe again when it flushes at exit.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == '__main__':
    sys.exit(main())
