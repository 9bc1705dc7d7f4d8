"""
``helicoid-sim params``: every parameter with type, default, range, unit and meaning.

The one parameter table (helicoid_sim/parameters/table.py) is the source. ``--markdown``
renders it as the page docs/parameters.md, which ``make docs`` writes and a test checks, so
the reference cannot drift from what the code declares.

"""

PAGE_HEAD = """# Parameters

<!-- Generated from the parameter table by `helicoid-sim params --markdown` (`make docs`);
test/package/test_docs.py checks it. Do not edit by hand. -->

The same names, units and defaults in a params file, on the node (`--ros-args -p`,
`ros2 param set`) and on the command line (`-p NAME:=VALUE`). Angles in radians except
`helix_angle_deg`; every other value SI. "While running" is what a change does to the
node's particle: it carries on where it is, restarts from its start state, or cannot be
changed after start-up (read only).
"""


TABLE_HEAD = ['| name | type | default | unit | range | meaning | while running |',
              '|---|---|---|---|---|---|---|']


def add_parser(commands, formatter):
    """Add the ``params`` subcommand to the subparsers ``commands``; return its parser."""
    parser = commands.add_parser(
        'params', formatter_class=formatter,
        help='list the parameters: name, type, default, unit, meaning',
        description='List every parameter the core and the CLI take, with type, default, '
                    'range and unit, then the node-only ones.')
    parser.add_argument('--markdown', action='store_true',
                        help='print the reference page docs/parameters.md instead')
    return parser


def run(args) -> int:
    """Print one line per parameter (or the Markdown page); return 0."""
    print(parameters_page() if args.markdown else _lines(), end='')
    return 0


def _lines() -> str:
    from ..parameters.table import MODEL, TABLE
    from .common import yaml_scalar
    out = []
    for spec in TABLE:
        if spec.applies != MODEL:
            out.append(f'{spec.name} (node only, ignored here): {spec.description}\n')
            continue
        unit = f' {spec.unit}' if spec.unit else ''
        domain = _domain(spec)
        out.append(f'{spec.name} ({spec.type.__name__}, default {yaml_scalar(spec.default)}'
                   f'{unit}{", " + domain if domain else ""}): {spec.description}\n')
    return ''.join(out)


def _domain(spec) -> str:
    if spec.choices:
        return '|'.join(spec.choices)
    if spec.low is not None:
        return f'[{spec.low:g}, {spec.high:g}]'
    return ''


# What a change does while the node runs, as the page says it.
_CHANGES = {'live': 'applies at once', 'restart': 'restarts the particle',
            'read_only': 'read only'}


def parameters_page() -> str:
    """Return docs/parameters.md: the model's, the node's and the standard parameters."""
    from ..parameters.table import NODE_PARAMETERS, PARAMETERS, ROS_PARAMETERS
    standard = [f'| `{spec.name}` | {spec.description} |' for spec in ROS_PARAMETERS]
    sections = [
        ('The model', 'The node, `simulate`, `steady`, `sweep` and the other commands.',
         TABLE_HEAD + [_row(spec) for spec in PARAMETERS]),
        ("The node's own", '`sim_node` only; the offline commands accept them in a params '
         'file and ignore them, so one file configures both.',
         TABLE_HEAD + [_row(spec) for spec in NODE_PARAMETERS]),
        ('Standard ROS parameters', 'Every rclpy node has these; a params file may set '
         'them.', ['| name | meaning |', '|---|---|'] + standard)]
    body = ''.join(f'\n## {title}\n\n{text}\n\n' + '\n'.join(rows) + '\n'
                   for title, text, rows in sections)
    return (PAGE_HEAD + body + '\nAnd read-only `qos_overrides./<topic>.publisher.*` for the '
            'state topics (for example\n`-p qos_overrides./pose.publisher.reliability:='
            'best_effort`).\n')


def _row(spec) -> str:
    """Return the Markdown table row of one ParameterSpec."""
    type_name = {float: 'double', str: 'string', bool: 'bool', int: 'integer'}[spec.type]
    default = ('true' if spec.default else 'false') if isinstance(spec.default, bool) else \
        repr(spec.default) if isinstance(spec.default, float) else str(spec.default)
    domain = _domain(spec).replace('|', ' \\| ')
    return (f'| `{spec.name}` | {type_name} | `{default}` | {spec.unit or "-"} | {domain} | '
            f'{spec.description} | {_CHANGES[spec.change]} |')
