"""
``helicoid-sim bag-repair DIR``: make a bag cut short readable again (rosbag2 ``reindex``).

    helicoid-sim bag-repair rosbag2_2026_12_15-06_00_00

A recorder killed (kill -9, a power cut) or stopped by a full disk leaves its MCAP file
without an ending and no metadata.yaml, and a copy cut short loses the file's end; rosbags,
``helicoid-sim plot`` and ``fit --bag`` need both. This keeps the MCAP up to its last whole
chunk (what was lost is at most the chunk being written, as with rosbag2), closes it with a
summary and a footer, writes metadata.yaml from its own records, reads it back, and says
how many messages it kept and lost (helicoid_sim/ros/bag_repair.py). A complete bag only
gets metadata.yaml written again. Exit codes: 0 repaired, 1 the files could not be written,
2 not a bag it can make readable (nothing whole in it, or not MCAP).

"""

from .common import plural, RunError, UsageError

NAME = 'bag-repair'


def add_parser(commands, formatter):
    """Add the ``bag-repair`` subcommand to the subparsers ``commands``; return its parser."""
    parser = commands.add_parser(
        NAME, formatter_class=formatter,
        help='make a bag cut short (kill -9, a full disk) readable: rebuild metadata.yaml',
        description='Repair a rosbag2 bag (MCAP storage) whose recorder died: cut its MCAP '
                    'file after the last whole record, close it, and write metadata.yaml '
                    "from the file's own records, so that rosbags, plot and the project's "
                    'readers open it. Works in place, with a few KB of free space.')
    parser.add_argument('bag', metavar='DIR', help='the bag directory (holding one .mcap)')
    parser.add_argument('-q', '--quiet', action='store_true', help='print nothing on success')
    return parser


def run(args) -> int:
    """Repair the bag; return the exit code."""
    from ..ros.bag_repair import repair_bag, RepairError
    try:
        salvage = repair_bag(args.bag)
    except RepairError as error:
        raise UsageError(str(error)) from None
    except OSError as error:
        raise RunError(f'{args.bag}: cannot write: {error.strerror or error}') from None
    if not args.quiet:
        print(f'{args.bag}: {_what(salvage)}; metadata.yaml written')
    return 0


def _what(salvage) -> str:
    """Return what the repair kept and lost, in words."""
    topics = plural(len(salvage.channels), 'topic')
    if salvage.complete:
        return f'{plural(salvage.message_count, "message")} on {topics} (complete)'
    lost = (f'lost {salvage.lost}' if salvage.lost_exact else
            f'lost at least {salvage.lost} (no count of the whole to compare with)')
    return (f'kept {plural(salvage.message_count, "message")} on {topics}, {lost}; the MCAP '
            f'cut after byte {salvage.end} and closed with a new summary')
