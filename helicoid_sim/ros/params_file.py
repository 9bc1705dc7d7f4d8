"""
Read helicoid_sim parameters the way ROS 2 does: params files and ``name:=value`` overrides.

A params file has the shape that ``ros2 run ... --ros-args --params-file FILE`` takes::

    helicoid_sim:            # the node's name; also accepted: /helicoid_sim, /**, /**/helicoid_sim
      ros__parameters:
        omega: 10.0
        casing: true

so one file configures both the node and the offline CLI. Values are typed as rcl types them
(rcl_yaml_param_parser): an unquoted ``10`` is an integer, ``1e-10`` and ``.inf`` are doubles,
``true``/``yes``/``on`` are booleans, anything quoted is a string. Names are checked against the
core's PARAMETERS table and the node-only names in ``NODE_ONLY_PARAMETERS``; a mistake raises
``ParamsFileError`` (a core ``ParameterError``) with a one-line message naming the file, the line
and the problem. Ranges and consistency are the core's business (``Params.from_flat``).

This module imports PyYAML and the core's parameter table only, never rclpy.

"""

import difflib
import math
import re
from typing import Any, Dict, Iterable, List, Mapping, Optional, Tuple

import yaml

from .node_params import NODE_PARAMETERS, STANDARD_ROS_PARAMETERS
from ..core.params import coerce, ParameterError, SPECS

NODE_NAME = 'helicoid_sim'
"""The node's default name, and the params-file section the CLI reads."""

NODE_ONLY_PARAMETERS = {spec.name: spec.description for spec in NODE_PARAMETERS}
NODE_ONLY_PARAMETERS.update(STANDARD_ROS_PARAMETERS)
"""
Names that configure the ROS node only, with what they mean: the CLI accepts them in a
params file or a ``-p`` and ignores them, so the same file configures both.

"""

NODE_ONLY_PREFIXES = ('qos_overrides.',)
"""Prefixes of standard ROS parameter names that only a node understands (QoS overrides)."""

_SECTION = 'ros__parameters'

# rcl_yaml_param_parser's get_value: the unquoted spellings of booleans, then an integer as C's
# strtol(value, &end, 0) reads it (decimal, 0x hex, 0 octal), then a double as strtod reads it.
_TRUE = frozenset('Y y yes Yes YES true True TRUE on On ON'.split())
_FALSE = frozenset('N n no No NO false False FALSE off Off OFF'.split())
_INT = re.compile(r'\s*([+-]?)(0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)')
_FLOAT = re.compile(r'\s*[+-]?(([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?|inf(inity)?|nan)',
                    re.IGNORECASE)
_YAML_SPECIAL_FLOATS = {'.nan': math.nan, '.NaN': math.nan, '.NAN': math.nan}
_YAML_SPECIAL_FLOATS.update({sign + inf: (-math.inf if sign == '-' else math.inf)
                             for sign in ('', '+', '-') for inf in ('.inf', '.Inf', '.INF')})
_INT64 = 2 ** 63


class ParamsFileError(ParameterError):
    """
    A params file or override that cannot be read: its message names the file and the problem.

    A subclass of the core's ParameterError, so one ``except ParameterError`` catches both
    this and the core's own validation errors.

    """


def parse_value(text: str, quoted: bool = False) -> Any:
    """
    Return the value of a scalar as rcl types it: bool, int, float or (else) str.

    Parameters
    ----------
    text
        The scalar as written, without quotes.
    quoted
        Whether it was written in quotes; a quoted scalar is always a string.

    """
    if quoted:
        return text
    if text in _TRUE:
        return True
    if text in _FALSE:
        return False
    match = _INT.fullmatch(text)
    if match:
        digits = match.group(2)
        base = 16 if digits[:2] in ('0x', '0X') else 8 if digits.startswith('0') else 10
        value = int(digits, base) * (-1 if match.group(1) == '-' else 1)
        if -_INT64 <= value < _INT64:
            return value
        return float(value)  # strtol overflows, strtod then reads it as a double
    if text in _YAML_SPECIAL_FLOATS:
        return _YAML_SPECIAL_FLOATS[text]
    if _FLOAT.fullmatch(text):
        return float(text)
    return text


def parse_override(text: str) -> Tuple[str, Any]:
    """
    Parse one ``name:=value`` override (as after ``-p``) into a checked name and its value.

    The value is read as a YAML document, typed as rcl types it (see ``parse_value``); a core
    parameter's value is converted to its type (an int for a float is accepted). Raises
    ParamsFileError for a missing ``:=``, an unknown name or a malformed value.

    """
    name, sep, value_text = text.partition(':=')
    name = name.strip()
    where = f'-p {text}'
    if not sep or not name:
        raise ParamsFileError(f'{where}: expected name:=value')
    node = _compose(value_text, where)
    if node is None or (isinstance(node, yaml.ScalarNode) and node.value == ''
                        and node.style is None):
        raise ParamsFileError(f'{where}: no value for {name}')
    return name, _checked(name, _to_python(node, where), where)


def load_params_file(path: str, node_name: str = NODE_NAME) -> Dict[str, Any]:
    """
    Read a params file and return the node's parameters as a dict of flat names to values.

    Sections for ``/**``, ``/**/<node_name>``, ``<node_name>`` and ``/<node_name>`` are merged
    in that order (the node's own section wins over a wildcard, as in rclcpp); sections for
    other nodes are skipped. Nested mappings under ``ros__parameters`` give dotted names, as
    in ROS. Core parameter values are converted to their types; node-only ones are returned
    as read. Raises ParamsFileError (one line: file, line, problem) when the file is missing,
    unreadable, malformed, of the wrong shape, has no section for the node, or names an
    unknown parameter or gives a value of the wrong type.

    """
    try:
        with open(path, encoding='utf-8') as stream:
            text = stream.read()
    except FileNotFoundError:
        raise ParamsFileError(f'{path}: no such params file') from None
    except IsADirectoryError:
        raise ParamsFileError(f'{path}: is a directory, not a params file') from None
    except (OSError, UnicodeDecodeError) as error:
        reason = getattr(error, 'strerror', None) or str(error)
        raise ParamsFileError(f'{path}: cannot read params file: {reason}') from None
    root = _compose(text, path)
    shape = f'expected {node_name}: {_SECTION}: name: value'
    if root is None:
        raise ParamsFileError(f'{path}: the file is empty; {shape}')
    if not isinstance(root, yaml.MappingNode):
        raise ParamsFileError(f'{path}: line {_line(root)}: the top level must be a mapping of '
                              f'node names; {shape}')
    wanted = ('/**', f'/**/{node_name}', node_name, f'/{node_name}')
    sections = {}
    for key, value in _pairs(root, path):
        if key in wanted:
            sections[key] = value
        elif not isinstance(value, yaml.MappingNode):
            raise ParamsFileError(
                f'{path}: line {_line(value)}: {key!r} is not a node section; {shape}')
    if not sections:
        names = ', '.join(repr(key) for key, _ in _pairs(root, path))
        raise ParamsFileError(f'{path}: no section for {node_name} (found {names}); '
                              f'{shape}, or /**: {_SECTION}: ...')
    values = {}
    for key in sorted(sections, key=wanted.index):
        for name, value, line in _section(sections[key], key, path, shape):
            values[name] = _checked(name, value, f'{path}: line {line}')
    return values


def split_node_only(values: Mapping[str, Any]) -> Tuple[Dict[str, Any], Dict[str, Any]]:
    """Split checked values into (core parameters, node-only parameters)."""
    core = {name: value for name, value in values.items() if not is_node_only(name)}
    node = {name: value for name, value in values.items() if is_node_only(name)}
    return core, node


def is_node_only(name: str) -> bool:
    """Tell whether name is a parameter of the ROS node only (see NODE_ONLY_PARAMETERS)."""
    return name in NODE_ONLY_PARAMETERS or name.startswith(NODE_ONLY_PREFIXES)


def check_name(name: str, where: str = '') -> None:
    """Raise ParamsFileError unless name is a core or node-only parameter."""
    if name in SPECS or is_node_only(name):
        return
    prefix = f'{where}: ' if where else ''
    close = difflib.get_close_matches(name, list(SPECS) + list(NODE_ONLY_PARAMETERS), n=1)
    hint = f' (did you mean {close[0]}?)' if close else ''
    raise ParamsFileError(
        f'{prefix}unknown parameter {name!r}{hint}; known: {", ".join(SPECS)}; '
        f'node only: {", ".join(NODE_ONLY_PARAMETERS)}')


def _checked(name: str, value: Any, where: str) -> Any:
    check_name(name, where)
    if is_node_only(name):
        return value
    try:
        return coerce(name, value)
    except ParameterError as error:
        raise ParamsFileError(f'{where}: {error}') from None


def _section(node: yaml.Node, key: str, path: str,
             shape: str) -> Iterable[Tuple[str, Any, int]]:
    """Yield (name, value, line) of one node section's ros__parameters."""
    if not isinstance(node, yaml.MappingNode):
        raise ParamsFileError(f'{path}: line {_line(node)}: section {key!r} must be a mapping '
                              f'with {_SECTION}; {shape}')
    params = None
    for inner_key, inner in _pairs(node, path):
        if inner_key != _SECTION:
            raise ParamsFileError(
                f'{path}: line {_line(inner)}: {inner_key!r} under {key!r}, where only '
                f'{_SECTION} belongs; {shape}')
        params = inner
    if params is None:
        raise ParamsFileError(f'{path}: line {_line(node)}: section {key!r} has no '
                              f'{_SECTION}; {shape}')
    if _is_null(params):
        return
    if not isinstance(params, yaml.MappingNode):
        raise ParamsFileError(f'{path}: line {_line(params)}: {_SECTION} of {key!r} must be a '
                              f'mapping of parameter names to values')
    yield from _flatten(params, '', path)


def _flatten(node: yaml.MappingNode, prefix: str,
             path: str) -> Iterable[Tuple[str, Any, int]]:
    for key, value in _pairs(node, path):
        name = prefix + key
        if isinstance(value, yaml.MappingNode):
            yield from _flatten(value, name + '.', path)
        elif _is_null(value):
            raise ParamsFileError(f'{path}: line {_line(value)}: no value for {name}')
        else:
            yield name, _to_python(value, path), _line(value)


def _pairs(node: yaml.MappingNode, path: str) -> List[Tuple[str, yaml.Node]]:
    """Return the (key text, value node) pairs of a mapping; keys must be unique scalars."""
    pairs, seen = [], set()
    for key_node, value_node in node.value:
        if not isinstance(key_node, yaml.ScalarNode):
            raise ParamsFileError(f'{path}: line {_line(key_node)}: a key must be a name')
        key = key_node.value
        if key in seen:
            raise ParamsFileError(f'{path}: line {_line(key_node)}: duplicate key {key!r}')
        seen.add(key)
        pairs.append((key, value_node))
    return pairs


def _to_python(node: yaml.Node, where: str) -> Any:
    if isinstance(node, yaml.ScalarNode):
        return parse_value(node.value, quoted=node.style in ('"', "'"))
    if isinstance(node, yaml.SequenceNode):
        return [_to_python(item, where) for item in node.value]
    raise ParamsFileError(f'{where}: line {_line(node)}: expected a value, got a mapping')


def _is_null(node: yaml.Node) -> bool:
    # rcl: 'No value at line N' for an empty plain scalar; '~' and 'null' are strings to it.
    return isinstance(node, yaml.ScalarNode) and node.style is None and node.value == ''


def _compose(text: str, where: str) -> Optional[yaml.Node]:
    """Parse YAML text into its node tree (scalars untyped), or raise a one-line error."""
    try:
        return yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
        at = f'line {mark.line + 1}, column {mark.column + 1}: ' if mark else ''
        problem = error.problem or error.context or 'cannot parse'
        raise ParamsFileError(f'{where}: malformed YAML: {at}{problem}') from None
    except yaml.YAMLError as error:
        message = ' '.join(str(error).split())
        raise ParamsFileError(f'{where}: malformed YAML: {message}') from None


def _line(node: yaml.Node) -> int:
    return node.start_mark.line + 1
