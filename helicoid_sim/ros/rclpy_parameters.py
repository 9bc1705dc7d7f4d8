"""
The parameter table as rclpy parameters: declared, read at start-up, changes checked.

Everything here needs rclpy; the table and its checks are helicoid_sim/parameters/table.py.

- ``declare_parameters`` declares each of the model's and the node's rows with its
  descriptor (``describe``: description with the unit, range, read_only) and returns the
  start-up values, checked; an integer given for a double at start-up (``-p omega:=20``) is
  converted, as ``as_doubles`` converts one given later (``ros2 param set omega 20``, the
  pre-set callback);
- ``parameter_changes`` checks a set of changes as a whole (the core's
  ``Params.with_values``, the node rows' own checks) for the on-set and post-set callbacks;
- ``warn_unknown`` warns about names given at start-up that are no parameter of the node.

"""

import difflib
from typing import Any, Callable, Dict, Iterable, List, Optional, Sequence, Tuple

from helicoid_sim.core import ParameterError, Params
from helicoid_sim.parameters.files import QOS_PREFIX
from helicoid_sim.parameters.table import (ALL_SPECS, checked, NODE_PARAMETERS, PARAMETERS,
                                           ParameterSpec)
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType, SetParametersResult)
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.parameter import Parameter

CORE_NAMES = frozenset(spec.name for spec in PARAMETERS)
NODE_NAMES = frozenset(spec.name for spec in NODE_PARAMETERS)
DOUBLE_NAMES = frozenset(spec.name for spec in ALL_SPECS.values() if spec.type is float)

_ROS_TYPES = {float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING,
              bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER}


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
                                     description=text, read_only=spec.read_only)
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
    return checked(ALL_SPECS[name], value)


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
        elif p.name in NODE_NAMES:
            node[p.name] = node_value(p.name, p.value)
    return (params.with_values(**core) if core else None), node


def validation(params: Params, parameters: Iterable[Parameter],
               check: Optional[Callable[[Params], None]] = None) -> SetParametersResult:
    """
    Return the on-set callback's verdict on a set of changes (no side effects).

    ``check``, when given, is the node's own rule on the new core Params (raising
    ParameterError), beyond the core's checks: the cloud's, say.

    """
    try:
        new_params, _ = parameter_changes(params, parameters)
        if check is not None and new_params is not None:
            check(new_params)
    except ParameterError as err:
        return SetParametersResult(successful=False, reason=str(err))
    return SetParametersResult(successful=True)


def warn_unknown(node, names: Sequence[str]) -> None:
    """Warn about the names given that are no parameter of node (rclpy ignores them)."""
    for name in dict.fromkeys(names):
        if not node.has_parameter(name) and not name.startswith(QOS_PREFIX):
            close = difflib.get_close_matches(name, list(ALL_SPECS), n=1)
            hint = f' (did you mean {close[0]}?)' if close else ''
            node.get_logger().warning(f'ignoring unknown parameter {name!r}{hint}')
