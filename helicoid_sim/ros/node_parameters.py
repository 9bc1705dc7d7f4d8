"""
The node's parameter plumbing: declared from the tables, read at start-up, changes checked.

The tables are the core's PARAMETERS and NODE_PARAMETERS (node_params.py); this module turns
them into ROS parameters of a node and back:

- ``declare_parameters`` declares each with its descriptor (``describe``: description with
  the unit, range, read_only) and returns the start-up values, checked; an integer given for
  a double at start-up (``-p omega:=20``) is converted, as ``as_doubles`` converts one given
  later (``ros2 param set omega 20``, the pre-set callback);
- ``parameter_changes`` checks a set of changes as a whole (the core's
  ``Params.with_values``, the node parameters' own checks) for the on-set and post-set
  callbacks;
- ``StartupArgs`` reads what the command line gives the node (``--params-file``, ``-p``)
  with the one params-file reader (params_file.py) before rcl parses it, so that a file the
  CLI refuses (too large, anchors or aliases, a bad ``qos_overrides.*`` value, no section for
  the node) is refused by the node too, and names that are no parameter of the node are
  warned about.

"""

import difflib
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple

from helicoid_sim.core import ParameterError, PARAMETERS, ParameterSpec, Params
from helicoid_sim.core.params import checked
from helicoid_sim.ros.node_params import check_frame_id, NODE_PARAMETERS, READ_ONLY
from helicoid_sim.ros.params_file import (check_qos_override, node_section_values,
                                          ParamsFileError, QOS_PREFIX, read_override)
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType, SetParametersResult)
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.parameter import Parameter

CORE_NAMES = frozenset(spec.name for spec in PARAMETERS)
ALL_SPECS = {spec.name: spec for spec in PARAMETERS + NODE_PARAMETERS}
DOUBLE_NAMES = frozenset(spec.name for spec in ALL_SPECS.values() if spec.type is float)

_ROS_TYPES = {float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING,
              bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER}

# Node parameters checked beyond their type, range and choices.
_NODE_CHECKS = {'frame_id': check_frame_id}


class StartupError(Exception):
    """A parameter given at start-up that the node cannot run with."""


def describe(spec: ParameterSpec) -> ParameterDescriptor:
    """
    Return the ROS parameter descriptor of one parameter spec.

    The description carries the unit and says whether a change restarts the particle; the
    range becomes a FloatingPointRange, which rclpy enforces, and choices are named in
    ``additional_constraints``.

    """
    text = spec.description
    if spec.unit:
        text += f' [{spec.unit}]'
    if spec.name in CORE_NAMES:
        text += ('; applies at once, the particle carries on' if spec.live
                 else '; a change restarts the particle from its start')
    descriptor = ParameterDescriptor(name=spec.name, type=_ROS_TYPES[spec.type],
                                     description=text, read_only=spec.name in READ_ONLY)
    if spec.type is float and spec.low is not None and spec.high is not None:
        descriptor.floating_point_range = [
            FloatingPointRange(from_value=float(spec.low), to_value=float(spec.high), step=0.0)]
    if spec.type is int and spec.low is not None and spec.high is not None:
        descriptor.integer_range = [
            IntegerRange(from_value=int(spec.low), to_value=int(spec.high), step=1)]
    if spec.choices:
        descriptor.additional_constraints = 'one of: ' + ', '.join(spec.choices)
    return descriptor


def declare_parameters(node) -> Tuple[Params, Dict[str, Any]]:
    """
    Declare every parameter on node; return the core Params and the node values at start-up.

    Raises StartupError, with the reason, for a value the node cannot run with.

    """
    values = {spec.name: _declare(node, spec) for spec in PARAMETERS + NODE_PARAMETERS}
    try:
        params = Params.from_flat({name: values[name] for name in CORE_NAMES})
        node_values = {spec.name: node_value(spec.name, values[spec.name])
                       for spec in NODE_PARAMETERS}
    except ParameterError as err:
        raise StartupError(str(err)) from None
    return params, node_values


def _declare(node, spec: ParameterSpec):
    """
    Declare one parameter; accept an integer override (``-p omega:=20``) for a double.

    rclpy raises InvalidParameterTypeException when an override's type differs from the
    declared one, before any callback runs: then read the override through a dynamically
    typed declaration, convert and check it, and declare the typed parameter with it.

    """
    try:
        return node.declare_parameter(spec.name, spec.default, describe(spec)).value
    except (InvalidParameterTypeException, InvalidParameterValueException):
        pass
    raw = node.declare_parameter(
        spec.name, None, ParameterDescriptor(dynamic_typing=True)).value
    node.undeclare_parameter(spec.name)
    try:
        value = checked(spec, raw)
    except ParameterError as err:
        raise StartupError(str(err)) from None
    return node.declare_parameter(spec.name, value, describe(spec),
                                  ignore_override=True).value


def node_value(name: str, value: Any) -> Any:
    """Return a node parameter's value checked (type, range, choices, its own rule)."""
    value = checked(ALL_SPECS[name], value)
    if name in _NODE_CHECKS:
        _NODE_CHECKS[name](value)
    return value


def as_doubles(parameters: List[Parameter]) -> List[Parameter]:
    """Turn an INTEGER given for a DOUBLE parameter into a DOUBLE (``param set omega 20``)."""
    out = []
    for p in parameters:
        if p.name in DOUBLE_NAMES and p.type_ == Parameter.Type.INTEGER:
            p = Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
        out.append(p)
    return out


def parameter_changes(params: Params,
                      parameters: Iterable[Parameter]) -> Tuple[Optional[Params], Dict]:
    """
    Check a set of changes as a whole; return the new core Params (or None) and node values.

    Raises ParameterError, whose message names the problem, when a change is refused.

    """
    core, node = {}, {}
    for p in parameters:
        if p.name in CORE_NAMES:
            core[p.name] = p.value
        elif p.name in ALL_SPECS:
            node[p.name] = node_value(p.name, p.value)
    return (params.with_values(**core) if core else None), node


def validation(params: Params, parameters: Iterable[Parameter]) -> SetParametersResult:
    """Return the on-set callback's verdict on a set of changes (no side effects)."""
    try:
        parameter_changes(params, parameters)
    except ParameterError as err:
        return SetParametersResult(successful=False, reason=str(err))
    return SetParametersResult(successful=True)


class StartupArgs:
    """
    The parameters the command line gives the node: its ``--params-file``s and ``-p``s.

    ``StartupArgs(argv, node_name)`` reads them from the ROS arguments of argv with
    params_file.py's reader, before ``rclpy.init`` hands them to rcl (which would take
    minutes over a 100 MB file, and starts a node silently on defaults when no section of a
    file is for it), and raises StartupError for what the CLI refuses too: a file too large,
    with anchors or aliases, with no section for the node's full name (``-r __ns:=``,
    ``-r __node:=`` applied), or a bad ``qos_overrides.*`` value. ``warn_unknown(node)``
    then warns about names that are no parameter of the node.

    """

    def __init__(self, argv: Sequence[str] = (), node_name: str = ''):
        self.names = []
        arguments = list(_ros_arguments(argv))
        fqn = _node_fqn(node_name, [value for flag, value in arguments if flag == '-r'])
        try:
            for flag, value in arguments:
                if flag == '--params-file':
                    self._read_file(value, fqn)
                elif flag == '-p':
                    name, raw = read_override(value)
                    if name.startswith(QOS_PREFIX):
                        _check_qos(name, raw, f'-p {value}')
                    self.names.append(name)
        except ParamsFileError as err:
            raise StartupError(str(err)) from None

    def _read_file(self, path: str, fqn: str) -> None:
        for name, (value, line) in node_section_values(path, fqn).items():
            if name.startswith(QOS_PREFIX):
                _check_qos(name, value, f'{path}: line {line}')
            self.names.append(name)

    def warn_unknown(self, node) -> None:
        """Warn about the names given that are no parameter of node (rclpy ignores them)."""
        for name in dict.fromkeys(self.names):
            if not node.has_parameter(name) and not name.startswith(QOS_PREFIX):
                close = difflib.get_close_matches(name, list(ALL_SPECS), n=1)
                hint = f' (did you mean {close[0]}?)' if close else ''
                node.get_logger().warning(f'ignoring unknown parameter {name!r}{hint}')


def _node_fqn(node_name: str, remaps: Sequence[str]) -> str:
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
    try:
        check_qos_override(name, value)
    except ParamsFileError as err:
        raise ParamsFileError(f'{where}: {err}') from None


def _ros_arguments(argv: Sequence[str]) -> Iterable[Tuple[str, str]]:
    """
    Yield (flag, value) of the ``--params-file``, ``-p``, ``-r`` of argv's ROS arguments.

    rclpy has no public reader of its own arguments, and rcl reads them only inside
    ``rclpy.init``: the one place that reads them itself, as rcl's arguments.c does (after
    ``--ros-args``, up to ``--``; ``-p`` or ``--param``, ``-r`` or ``--remap``).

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
