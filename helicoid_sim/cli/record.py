"""
The command line of ``record`` (``ros2 run helicoid_sim record``): options, then the recorder.

The recorder itself is helicoid_sim/ros/record.py; this module only parses its options (ROS
arguments removed first), checks them before anything is created, and maps errors to exit
codes as ``helicoid-sim`` does: bad input is one line on stderr and exit code 2.

"""

import sys

from .common import Formatter, Parser, UsageError

PROG = 'record'


def build_parser() -> Parser:
    """Return the argument parser of ``record`` (its ROS arguments are removed first)."""
    from ..ros.topics import CLOCK, TOPICS
    parser = Parser(
        prog=PROG, formatter_class=Formatter,
        description="Record helicoid_sim's topics into a rosbag2 bag (MCAP, metadata version "
                    '9) until Ctrl-C or SIGTERM, as ros2 bag record does.',
        epilog='Topics: ' + ', '.join(topic.name for topic in TOPICS + (CLOCK,))
               + '. Timestamps in the bag are receive times; the header stamps are the '
               'simulated time.')
    parser.add_argument('-o', '--output', metavar='DIR', default=None,
                        help='bag directory to create; it must not exist (default: '
                             'rosbag2_YYYY_MM_DD-HH_MM_SS, as ros2 bag record names it)')
    parser.add_argument('--namespace', metavar='NS', default=None,
                        help="the node's namespace (sim_node --ros-args -r __ns:=NS), e.g. "
                             '/conveyor1')
    parser.add_argument('--topics', metavar='TOPIC', nargs='+', default=None,
                        help='record only these topics: names of the node (pose, markers, '
                             '...) relative to the namespace, or /clock; default: all')
    parser.add_argument('-q', '--quiet', action='store_true',
                        help='print nothing but errors')
    return parser


def main(args=None) -> int:
    """Record until SIGINT or SIGTERM; return 0 then, 2 for bad input (one line, no bag)."""
    from rclpy.utilities import remove_ros_args
    from ..ros.bag import BagError, check_new_bag_dir
    from ..ros.record import default_output, record, RecordError, resolve_topics
    argv = remove_ros_args(sys.argv if args is None else args)[1:]
    try:
        options = build_parser().parse_args(argv)
        topics = resolve_topics(options.namespace or '', options.topics)
        path = check_new_bag_dir(options.output or default_output())
    except (UsageError, RecordError, BagError) as error:
        print(f'{PROG}: error: {error}', file=sys.stderr)
        return 2
    except SystemExit as done:  # --help
        return done.code if isinstance(done.code, int) else 0
    return record(args, path, topics, options.quiet)


if __name__ == '__main__':
    sys.exit(main())
