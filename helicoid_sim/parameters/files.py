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
parameter table (table.py); a mistake raises ``ParamsFileError`` (a ``ParameterError``) with a
one-line message naming the file, the line and the problem. Ranges and consistency are the
core's business (``Params.from_flat``) and the node's.

The file is read as rcl reads it, bounded: anchors and aliases are refused (rcl: "Will not
support aliasing"; here also because nine aliases nested nine deep expand a 600-byte file to
gigabytes), and so is a file over MAX_FILE_BYTES. A section applies to a node as in rclcpp:
a key without a leading slash is taken as absolute (``helicoid_sim`` is ``/helicoid_sim``),
``*`` stands for one name token and ``**`` for any number, matched against the node's fully
qualified name; a file with no section for the node is refused, naming the sections found.
Every ``qos_overrides.*`` value is checked here too (``check_qos_override``), as rclpy would
check it when the node creates the publisher.

This module imports PyYAML and the parameter table only, never rclpy.

"""

import difflib
import math
import re
from typing import Any, Dict, Iterable, List, Mapping, Optional, Tuple

import yaml

from .table import (ALL_SPECS, as_type, coerce, MODEL, NODE_NAME, ParameterError, SPECS,
                    TABLE)

NODE_ONLY_PARAMETERS = {spec.name: spec.description for spec in TABLE if spec.applies != MODEL}
"""
Names that configure the ROS node only, with what they mean: the CLI accepts them in a
params file or a ``-p`` and ignores them, so the same file configures both.

"""

QOS_PREFIX = 'qos_overrides.'
NODE_ONLY_PREFIXES = (QOS_PREFIX,)
"""Prefixes of standard ROS parameter names that only a node understands (QoS overrides)."""

MAX_FILE_BYTES = 1 << 20
"""The largest params file read, bytes: this package's files are under 2 KB."""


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

# rclpy's QoS overrides (qos_overriding_options): enum policies as their lower-case names,
# the rest as integers (depth: a count, which DDS keeps in 32 bits; durations: ns).
_QOS_ENUMS = {
    'history': ('system_default', 'keep_last', 'keep_all'),
    'reliability': ('system_default', 'reliable', 'best_effort', 'best_available'),
    'durability': ('system_default', 'transient_local', 'volatile', 'best_available'),
    'liveliness': ('system_default', 'automatic', 'manual_by_topic', 'best_available'),
}
_QOS_INTEGERS = {'depth': 2 ** 31 - 1, 'deadline': _INT64 - 1,
                 'lifespan': _INT64 - 1, 'liveliness_lease_duration': _INT64 - 1}
_QOS_NAME = re.compile(r'qos_overrides\.(/[^.]*)\.(publisher|subscription)(_[A-Za-z0-9_]+)?'
                       r'\.([a-z_]+)')


class ParamsFileError(ParameterError):
    """
    A params file or override that cannot be read: its message names the file and the problem.

    A subclass of ParameterError, so one ``except ParameterError`` catches both this and the
    core's own validation errors.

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
    name, value = read_override(text)
    return name, _checked(name, value, f'-p {text}')


def read_override(text: str) -> Tuple[str, Any]:
    """Return (name, value as rcl types it) of a ``name:=value``; the name is not checked."""
    name, sep, value_text = text.partition(':=')
    name = name.strip()
    where = f'-p {text}'
    if not sep or not name:
        raise ParamsFileError(f'{where}: expected name:=value')
    node = _compose(value_text, where)
    if node is None or (isinstance(node, yaml.ScalarNode) and node.value == ''
                        and node.style is None):
        raise ParamsFileError(f'{where}: no value for {name}')
    return name, _to_python(node, where)


def load_params_file(path: str, node_name: str = NODE_NAME) -> Dict[str, Any]:
    """
    Read a params file and return the node's parameters as a dict of flat names to values.

    The sections for the node ``/<node_name>`` are merged (see ``node_section_values``);
    every value is converted to its parameter's type (``qos_overrides.*`` checked as rclpy
    would). Raises ParamsFileError (one line: file, line, problem)
    when the file is missing, unreadable, too large, malformed, uses anchors or aliases, is
    of the wrong shape, has no section for the node, or names an unknown parameter or gives
    a value of the wrong type.

    """
    return {name: _checked(name, value, f'{path}: line {line}')
            for name, (value, line) in node_section_values(path, '/' + node_name).items()}


def node_section_values(path: str, node_fqn: str) -> Dict[str, Tuple[Any, int]]:
    """
    Return {flat name: (value as typed by rcl, line)} of a params file's sections for a node.

    ``node_fqn`` is the node's fully qualified name (``/helicoid_sim``, ``/ns/helicoid_sim``).
    Every section whose key matches it applies, wildcard keys first and the node's own last
    (the node's own section wins over a wildcard, as in rclcpp), each in file order. Names
    are not checked against any table. Raises ParamsFileError as ``load_params_file`` does.

    """
    sections = read_sections(path)
    shape = f'expected {node_fqn.rsplit("/", 1)[-1]}: {_SECTION}: name: value'
    matching = [key for key in sections if section_matches(key, node_fqn)]
    if not matching:
        names = ', '.join(repr(key) for key in sections) or 'none'
        raise ParamsFileError(f'{path}: no section for {node_fqn} (found {names}); '
                              f'{shape}, or /**: {_SECTION}: ...')
    values = {}
    for key in sorted(matching, key=lambda key: '*' not in key):
        for name, value, line in sections[key]:
            values[name] = (value, line)
    return values


def read_sections(path: str) -> Dict[str, List[Tuple[str, Any, int]]]:
    """
    Return {section key: [(flat name, value, line)]} of every node section of a params file.

    Raises ParamsFileError when the file is missing, unreadable, over MAX_FILE_BYTES,
    malformed, uses an anchor or an alias, or is not of the params-file shape.

    """
    root = _compose(_read_text(path), path)
    shape = f'expected {NODE_NAME}: {_SECTION}: name: value'
    if root is None:
        raise ParamsFileError(f'{path}: the file is empty; {shape}')
    if not isinstance(root, yaml.MappingNode):
        raise ParamsFileError(f'{path}: line {_line(root)}: the top level must be a mapping of '
                              f'node names; {shape}')
    sections = {}
    for key, value in _pairs(root, path):
        if not isinstance(value, yaml.MappingNode):
            raise ParamsFileError(
                f'{path}: line {_line(value)}: {key!r} is not a node section; {shape}')
        for section, parameters in _sections(value, key, path, shape):
            if section in sections:
                raise ParamsFileError(f'{path}: line {_line(value)}: section {section!r} '
                                      'given twice')
            sections[section] = parameters
    return sections


def section_matches(key: str, node_fqn: str) -> bool:
    """
    Tell whether a params-file section key applies to the node of fully qualified name.

    As rclcpp matches them: a key without a leading slash is absolute; ``*`` matches one
    token of the name, ``**`` any number of tokens (``/**`` every node).

    """
    absolute = key if key.startswith('/') else '/' + key
    pattern = ''.join('(/[^/]+)*' if token == '**' else '/[^/]+' if token == '*'
                      else '/' + re.escape(token) for token in absolute.split('/')[1:])
    return re.fullmatch(pattern, node_fqn) is not None


def _read_text(path: str) -> str:
    """Return the text of a params file of at most MAX_FILE_BYTES, or raise ParamsFileError."""
    try:
        with open(path, 'rb') as stream:
            data = stream.read(MAX_FILE_BYTES + 1)
        if len(data) > MAX_FILE_BYTES:
            raise ParamsFileError(f'{path}: larger than {MAX_FILE_BYTES} bytes, the most a '
                                  'params file may have')
        return data.decode('utf-8')
    except FileNotFoundError:
        raise ParamsFileError(f'{path}: no such params file') from None
    except IsADirectoryError:
        raise ParamsFileError(f'{path}: is a directory, not a params file') from None
    except (OSError, UnicodeDecodeError) as error:
        reason = getattr(error, 'strerror', None) or str(error)
        raise ParamsFileError(f'{path}: cannot read params file: {reason}') from None


def check_qos_override(name: str, value: Any) -> None:
    """
    Raise ParamsFileError unless name and value are a QoS override rclpy can apply.

    ``qos_overrides.<topic>.publisher.<policy>`` (or ``subscription``, optionally with an
    ``_<id>``): history, reliability, durability, liveliness as their names (``keep_last``,
    ``best_effort``, ...); depth a count; deadline, lifespan, liveliness_lease_duration a
    duration in ns (integers >= 0); avoid_ros_namespace_conventions a bool.

    """
    match = _QOS_NAME.fullmatch(name)
    if match is None:
        raise ParamsFileError(f'{name}: not a QoS override; expected '
                              'qos_overrides./TOPIC.publisher.POLICY')
    policy = match.group(4)
    if policy in _QOS_ENUMS:
        if not isinstance(value, str) or value.lower() not in _QOS_ENUMS[policy]:
            raise ParamsFileError(f'{name} must be one of {", ".join(_QOS_ENUMS[policy])}, '
                                  f'got {value!r}')
    elif policy in _QOS_INTEGERS:
        if type(value) is not int or not 0 <= value <= _QOS_INTEGERS[policy]:
            raise ParamsFileError(f'{name} must be an integer from 0 to '
                                  f'{_QOS_INTEGERS[policy]}, got {value!r}')
    elif policy == 'avoid_ros_namespace_conventions':
        if type(value) is not bool:
            raise ParamsFileError(f'{name} must be a bool (true or false), got {value!r}')
    else:
        known = list(_QOS_ENUMS) + list(_QOS_INTEGERS) + ['avoid_ros_namespace_conventions']
        raise ParamsFileError(f'{name}: unknown QoS policy {policy!r}; known: '
                              f'{", ".join(known)}')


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
    try:
        if name.startswith(QOS_PREFIX):
            check_qos_override(name, value)
            return value
        if name in SPECS:
            return coerce(name, value)
        # A node parameter: its type and its own rule; its range is the node's business.
        spec = ALL_SPECS[name]
        value = as_type(spec, value)
        if spec.check is not None:
            spec.check(value)
        return value
    except ParameterError as error:
        raise ParamsFileError(f'{where}: {error}') from None


def _sections(node: yaml.Node, key: str, path: str,
              shape: str) -> Iterable[Tuple[str, List[Tuple[str, Any, int]]]]:
    """
    Yield (section key, [(name, value, line)]) of a node section and the sections inside it.

    As in rcl, a section may hold sections of nodes in its namespace (``ns: node:
    ros__parameters: ...`` is the section ``ns/node``) beside or instead of its own
    ros__parameters.

    """
    if not isinstance(node, yaml.MappingNode):
        raise ParamsFileError(f'{path}: line {_line(node)}: section {key!r} must be a mapping '
                              f'with {_SECTION}; {shape}')
    pairs = _pairs(node, path)
    if not pairs:
        raise ParamsFileError(f'{path}: line {_line(node)}: section {key!r} has no '
                              f'{_SECTION}; {shape}')
    for inner_key, inner in pairs:
        if inner_key == _SECTION:
            yield key, list(_parameters(inner, key, path))
        elif isinstance(inner, yaml.MappingNode):
            yield from _sections(inner, f'{key}/{inner_key}', path, shape)
        else:
            raise ParamsFileError(
                f'{path}: line {_line(inner)}: {inner_key!r} under {key!r}, where only '
                f'{_SECTION} belongs; {shape}')


def _parameters(params: yaml.Node, key: str, path: str) -> Iterable[Tuple[str, Any, int]]:
    """Yield (name, value, line) of one section's ros__parameters."""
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


class _NoAliasLoader(yaml.SafeLoader):
    """A YAML loader that refuses anchors and aliases before expanding anything (as rcl)."""

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent) or getattr(event, 'anchor', None) is not None:
            kind = 'an alias' if isinstance(event, yaml.AliasEvent) else 'an anchor'
            raise ParamsFileError(f'line {event.start_mark.line + 1}: {kind} '
                                  f'({"*" if kind == "an alias" else "&"}{event.anchor}); '
                                  'params files may not use anchors or aliases, as in rcl')
        return super().compose_node(parent, index)


def _compose(text: str, where: str) -> Optional[yaml.Node]:
    """Parse YAML text into its node tree (scalars untyped), or raise a one-line error."""
    try:
        return yaml.compose(text, Loader=_NoAliasLoader)
    except ParamsFileError as error:
        raise ParamsFileError(f'{where}: {error}') from None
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
