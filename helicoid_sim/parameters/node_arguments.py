"""
The node's command line read before rcl reads it: the one check that must come first.

rcl parses the node's ``--params-file``s and ``-p``s in ``rclpy.init``, and the node takes
every value from rcl. This module only checks, before that, what rcl would answer badly:

- a file over MAX_FILE_BYTES, which rcl would read for minutes (100 MB);
- a file with anchors or aliases, or malformed, named here in one line with its line number;
- a file with no section for the node's full name (``-r __ns:=``, ``-r __node:=`` applied),
  which rcl takes silently, starting the node on its defaults;
- a bad ``qos_overrides.*`` value, for which rclpy's publisher fails with a message that
  names neither the policy nor the value.

It also returns the names given, so that the node warns about the ones that are no
parameter of it (rclpy ignores them). No rclpy here: it reads argv as rcl's arguments.c does.

"""

from typing import Any, Iterable, List, Sequence, Tuple

from .files import (check_qos_override, node_section_values, ParamsFileError, QOS_PREFIX,
                    read_override)


def check_node_arguments(argv: Sequence[str], node_name: str) -> List[str]:
    """
    Check the ROS arguments of argv as above; return the parameter names they give.

    Raises ParamsFileError, in one line naming the file or the ``-p`` and the problem.

    """
    names = []
    arguments = list(ros_arguments(argv))
    fqn = node_fqn(node_name, [value for flag, value in arguments if flag == '-r'])
    for flag, value in arguments:
        if flag == '--params-file':
            for name, (raw, line) in node_section_values(value, fqn).items():
                _check_qos(name, raw, f'{value}: line {line}')
                names.append(name)
        elif flag == '-p':
            name, raw = read_override(value)
            _check_qos(name, raw, f'-p {value}')
            names.append(name)
    return names


def node_fqn(node_name: str, remaps: Sequence[str]) -> str:
    """Return the node's fully qualified name after the ``__node`` and ``__ns`` remaps."""
    namespace = ''
    for rule in remaps:
        head, _, replacement = rule.partition(':=')
        target, _, source = head.rpartition(':')
        if target and target != node_name:
            continue  # a rule for another node (``other:__node:=x``)
        if source == '__node':
            node_name = replacement
        elif source == '__ns':
            namespace = replacement.rstrip('/')
    return f'{namespace}/{node_name}'


def _check_qos(name: str, value: Any, where: str) -> None:
    if not name.startswith(QOS_PREFIX):
        return
    try:
        check_qos_override(name, value)
    except ParamsFileError as err:
        raise ParamsFileError(f'{where}: {err}') from None


def ros_arguments(argv: Sequence[str]) -> Iterable[Tuple[str, str]]:
    """
    Yield (flag, value) of the ``--params-file``, ``-p``, ``-r`` of argv's ROS arguments.

    As rcl's arguments.c reads them: after ``--ros-args``, up to ``--``; ``-p`` or
    ``--param``, ``-r`` or ``--remap``. rclpy has no public reader of its own arguments.

    """
    in_ros = False
    args = list(argv)
    for i, arg in enumerate(args):
        if arg == '--ros-args':
            in_ros = True
        elif arg == '--':
            in_ros = False
        elif in_ros and i + 1 < len(args):
            if arg == '--params-file':
                yield '--params-file', args[i + 1]
            elif arg in ('-p', '--param'):
                yield '-p', args[i + 1]
            elif arg in ('-r', '--remap'):
                yield '-r', args[i + 1]
