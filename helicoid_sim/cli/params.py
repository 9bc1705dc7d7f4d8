"""``helicoid-sim params``: list every parameter with type, default, range, unit and meaning."""


def add_parser(commands, formatter):
    """Add the ``params`` subcommand to the subparsers ``commands``; return its parser."""
    return commands.add_parser(
        'params', formatter_class=formatter,
        help='list the parameters: name, type, default, unit, meaning',
        description='List every parameter the core and the CLI take, with type, default, '
                    'range and unit, then the node-only ones.')


def run(args) -> int:
    """Print one line per parameter; return 0."""
    from ..core import PARAMETERS
    from ..ros.params_file import NODE_ONLY_PARAMETERS
    from .common import yaml_scalar
    for spec in PARAMETERS:
        if spec.choices:
            domain = '|'.join(spec.choices)
        elif spec.low is not None:
            domain = f'[{spec.low:g}, {spec.high:g}]'
        else:
            domain = ''
        unit = f' {spec.unit}' if spec.unit else ''
        print(f'{spec.name} ({spec.type.__name__}, default {yaml_scalar(spec.default)}'
              f'{unit}{", " + domain if domain else ""}): {spec.description}')
    for name, description in NODE_ONLY_PARAMETERS.items():
        print(f'{name} (node only, ignored here): {description}')
    return 0
