"""
``record``: a rosbag2 bag of the node's topics where ``ros2 bag record`` is not installed.

Run it with ``ros2 run helicoid_sim record -o run1`` (or install/.../lib/helicoid_sim/record);
its options are ``build_parser``'s, and ``main`` runs it.
It subscribes to every topic of sim_node (helicoid_sim/ros/topics.py) and /clock once it is
advertised, with the QoS its publishers offer (as ros2 bag record adapts its requests to
them), and writes each message as received, serialized, with its receive time, into a new
bag directory: MCAP storage, metadata version 9, as Jazzy's ros2 bag record does. Ctrl-C
(SIGINT) or SIGTERM, at any moment, stops it with every received message on disk and
metadata.yaml written, exit code 0. A full disk stops it with what reached the disk kept,
metadata.yaml written, one line and exit code 1 (after kill -9: ``helicoid-sim bag-repair``).
Bad input (an existing output directory, an unknown topic, an invalid namespace) is one line
on stderr and exit code 2, before anything is written.

"""

import argparse
import datetime
import faulthandler
import signal
import sys
from typing import Dict, Tuple

PROG = 'record'
TEARDOWN = 10.0  # s: the longest the node's destruction and rclpy's shutdown may take


class RecordError(ValueError):
    """A namespace or topic the node does not have, or a bag that cannot be created."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (no usage block), for main to report."""

    def error(self, message):
        raise RecordError(f'{message} (see {self.prog} --help)')


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``record`` (its ROS arguments are removed first)."""
    from helicoid_sim.ros.topics import CLOCK, TOPICS
    parser = _Parser(
        prog=PROG,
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
    """
    Record until SIGINT or SIGTERM; return 0 then, 2 for bad input (one line, no bag).

    The options are checked before anything is created.

    """
    from rclpy.utilities import remove_ros_args
    from helicoid_sim.ros.bag import BagError, check_new_bag_dir
    argv = remove_ros_args(sys.argv if args is None else args)[1:]
    try:
        options = build_parser().parse_args(argv)
        topics = resolve_topics(options.namespace or '', options.topics)
        path = check_new_bag_dir(options.output or default_output())
    except (RecordError, BagError) as error:
        print(f'{PROG}: error: {error}', file=sys.stderr)
        return 2
    except SystemExit as done:  # --help
        return done.code if isinstance(done.code, int) else 0
    return record(args, path, topics, options.quiet)


def resolve_topics(namespace: str, names=None) -> Dict[str, Tuple[str, str]]:
    """
    Return {absolute topic name: (type name, QoS kind)} of the topics to record.

    Raises RecordError for a namespace or a topic name the node does not have.

    """
    from helicoid_sim.ros.topics import CLOCK, TOPICS
    if namespace not in ('', '/'):
        _check_namespace(namespace)
    prefix = namespace.rstrip('/') + '/'
    table = {topic.name: topic for topic in TOPICS + (CLOCK,)}
    chosen = list(table) if names is None else []
    for name in names or ():
        relative = name[len(prefix):] if name.startswith(prefix) else name
        if relative not in table:
            raise RecordError(f'unknown topic {name!r}; the node has: {", ".join(table)}')
        chosen.append(relative)
    return {_absolute(prefix, name): (table[name].type, table[name].qos)
            for name in dict.fromkeys(chosen)}


def _check_namespace(namespace: str) -> None:
    """Raise RecordError unless namespace is valid as rcl validates it (rclpy's own check)."""
    from rclpy.exceptions import InvalidNamespaceException
    from rclpy.validate_namespace import validate_namespace
    try:
        validate_namespace(namespace)
    except InvalidNamespaceException as error:
        reason = str(error).splitlines()[0].rstrip(':')
        reason = reason.partition('Invalid namespace: ')[2] or reason
        raise RecordError(f'--namespace {namespace!r}: {reason}; give an absolute namespace '
                          'such as /conveyor1') from None


def _absolute(prefix: str, name: str) -> str:
    return name if name.startswith('/') else prefix + name


def default_output() -> str:
    """Return the bag name ros2 bag record uses: rosbag2_YYYY_MM_DD-HH_MM_SS, local time."""
    return datetime.datetime.now().strftime('rosbag2_%Y_%m_%d-%H_%M_%S')


RECORD_DEPTH = 1000
"""The recorder's queue on every topic: deeper than any publisher's, so a busy recorder loses
nothing (a latched phase comes every tick too)."""


def subscription_qos(kind: str, offers=()):
    """
    Return the QoS the recorder requests for a topic of a QoS kind of topics.py.

    As ros2 bag record does (rosbag2_transport's adapt_request_to_offers), from the QoS
    profiles ``offers`` of the publishers found on the topic: reliable if every one is
    reliable, else best effort (a reliable request matches no best-effort publisher: the
    node's ``qos_overrides./pose.publisher.reliability:=best_effort``); transient local if
    every one is transient local (latched markers: the last one is received at once), else
    volatile. With no offer, what the node offers for that kind (topics.QOS), with a queue of
    RECORD_DEPTH.

    """
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
    from helicoid_sim.ros.topics import qos_profile
    qos = qos_profile(kind, depth=RECORD_DEPTH)
    offers = list(offers)
    if offers:
        if not all(o.reliability == ReliabilityPolicy.RELIABLE for o in offers):
            qos.reliability = ReliabilityPolicy.BEST_EFFORT
        if not all(o.durability == DurabilityPolicy.TRANSIENT_LOCAL for o in offers):
            qos.durability = DurabilityPolicy.VOLATILE
        else:
            qos.durability = DurabilityPolicy.TRANSIENT_LOCAL
    return qos


DISCOVERY_PERIOD = 0.1  # s: how often topics not yet advertised are looked for (rosbag2's)


def make_recorder(writer, topics: Dict[str, Tuple[str, str]], **node_kwargs):
    """
    Return an rclpy node that writes every message of topics, raw, at its receive time.

    Like ros2 bag record, it subscribes to a topic once a publisher of it is discovered
    (looked for every DISCOVERY_PERIOD s), with the QoS adapted to what is offered
    (``subscription_qos``), so it can start before the node.

    """
    from rclpy.node import Node
    from helicoid_sim.ros.topics import message_class
    # No /rosout: its log goes to the console, where a user reads it; a line logged while a
    # signal shuts the context down would otherwise print rcl's 'Failed to publish log
    # message to rosout: publisher's context is invalid' after it.
    node = Node('helicoid_sim_record', **{'enable_rosout': False, **node_kwargs})
    clock = node.get_clock()
    waiting = dict(topics)

    def writer_of(topic):
        first = [True]

        def write(data: bytes) -> None:
            writer.write(topic, clock.now().nanoseconds, data)
            if first[0]:  # discovery can take seconds: say when a topic's data arrives
                first[0] = False
                node.get_logger().info(f'receiving {topic}')
        return write

    def subscribe_advertised():
        for topic, (type_name, kind) in list(waiting.items()):
            offers = [info.qos_profile for info in node.get_publishers_info_by_topic(topic)]
            if not offers:
                continue
            qos = subscription_qos(kind, offers)
            node.create_subscription(message_class(type_name), topic, writer_of(topic), qos,
                                     raw=True)
            del waiting[topic]
            node.get_logger().debug(f'subscribed to {topic}')
        if not waiting:
            timer.cancel()

    timer = node.create_timer(DISCOVERY_PERIOD, subscribe_advertised)
    subscribe_advertised()
    return node


def record(args, path, topics, quiet: bool) -> int:
    """
    Record topics into the new bag directory path until SIGINT or SIGTERM; return 0.

    A bag that cannot be written on (a full disk) ends the recording: what reached the disk
    is kept, with its metadata.yaml (BagWriter.close), one line says so, and the exit code
    is 1.

    """
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from helicoid_sim.ros.bag import BagError, BagWriter
    from helicoid_sim.ros.spinning import spin_until_shutdown
    from helicoid_sim.ros.startup_signals import disarm
    try:
        rclpy.init(args=args)
    except RuntimeError as error:  # rclpy's RCLError: malformed --ros-args
        print(f'{PROG}: error: cannot start: {str(error).splitlines()[0]}', file=sys.stderr)
        return 2
    disarm()  # rclpy's handlers from now on: a signal shuts the context down
    # SIGUSR1 prints every thread's stack and goes on: how a stuck recorder can be asked
    # where it is (test_startup_signals does, before it kills one that did not stop).
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    writer = node = None
    failure = None
    try:
        writer = BagWriter(path, topics)
        node = make_recorder(writer, topics)
        if not quiet and rclpy.ok():  # not on a context a signal shut down (rosout)
            node.get_logger().info(f'recording {len(topics)} topics into {path}: '
                                   f'{", ".join(topics)}')
        spin_until_shutdown(node)
    except (KeyboardInterrupt, ExternalShutdownException):  # during construction
        pass
    except OSError as error:  # the disk is full (ENOSPC), or the bag's directory is gone
        failure = f'cannot write {path}: {error.strerror or error}'
    except Exception:  # noqa: B902 -- rclpy on a context shut down by a signal: a stop
        if rclpy.ok():
            raise
    finally:
        # A second Ctrl-C must not cut the bag short while it is finalized.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        try:  # the bag first: no callback runs once spinning stopped, whatever rclpy does
            if writer is not None:
                writer.close()
        except BagError as error:
            failure = f'{failure}; {error}' if failure else str(error)
        finally:
            _tear_down(node, rclpy)
    return _report(path, writer, failure, quiet)


def _tear_down(node, rclpy) -> None:
    """
    Destroy the node and shut rclpy down, or print every stack and exit 1 after TEARDOWN s.

    The bag is closed before: a middleware that never returns from its teardown (a race of
    rclpy's signal thread, say) must leave the user neither a stuck process nor a hidden
    fault. faulthandler's timer is a thread of C code, so it fires even where the stuck
    call holds the interpreter lock.

    """
    faulthandler.dump_traceback_later(TEARDOWN, exit=True)
    try:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    finally:
        faulthandler.cancel_dump_traceback_later()


def _report(path, writer, failure, quiet: bool) -> int:
    """Print what the bag holds (or why it stopped, in one line); return the exit code."""
    salvage = writer.salvage if writer is not None else None
    if failure is None and salvage is not None:  # the disk filled up as the bag was closed
        failure = f'cannot write {path}: {writer.write_error}'
    if failure is not None:
        kept = (f'; kept {salvage.message_count} messages with metadata.yaml'
                if salvage is not None else '')
        print(f'{PROG}: error: {failure}{kept}', file=sys.stderr)
        return 1
    if not quiet:
        counts = ', '.join(f'{topic} {count}' for topic, count in writer.counts.items())
        print(f'{PROG}: {sum(writer.counts.values())} messages in {path} ({counts})',
              file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
