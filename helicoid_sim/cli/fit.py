"""
``helicoid-sim fit``: friction coefficients estimated from measurements (design/fit.py).

    helicoid-sim fit --params-file config/closed.yaml --lift-speeds measured.csv
    helicoid-sim fit -p helicoid_type:=open --trajectory traj.csv --fit friction --plot fit.png

From a CSV of steady lift speeds (columns omega in rad/s, or rpm with --rpm, and v_z in m/s)
against the closed-form steady state, or from a recorded trajectory (a CSV with t, x, y, z
as ``simulate`` writes it, or a bag of the node's topics) against Simulator runs.

"""

from .common import (add_params_arguments, json_safe, Outputs, read_bag_columns,
                     read_csv_columns, resolve_params, UsageError)

MODEL_POINTS = 401  # blade speeds of the fitted curve on the plot
# Default --max-rows. Every model evaluation of the fit covers every row (a steady state
# takes about 0.3 ms: docs/performance.md), so more is taken for a mistake.
MAX_ROWS = 100_000


def add_parser(commands, formatter):
    """Add the ``fit`` subcommand to the subparsers ``commands``; return its parser."""
    fit = commands.add_parser(
        'fit', formatter_class=formatter,
        help='estimate friction and/or casing_friction from measurements (least squares)',
        description='Estimate the friction coefficients f1 (friction) and/or f2 '
                    '(casing_friction), every other parameter fixed, by least squares, and '
                    'print the estimates, their standard errors from the Jacobian and the '
                    'residuals. The parameters (as for simulate) also give the start values. '
                    'Data that cannot determine a coefficient are refused (exit 2).')
    add_params_arguments(fit)
    data = fit.add_mutually_exclusive_group(required=True)
    data.add_argument('--lift-speeds', metavar='FILE.csv',
                      help='CSV with columns omega (rad/s) and v_z (m/s): steady lift speeds of a '
                           'vertical screw (axis_tilt_deg 0)')
    data.add_argument('--trajectory', metavar='FILE.csv',
                      help='trajectory CSV with columns t (s, from the start), x, y, z (m)')
    data.add_argument('--bag', metavar='DIR',
                      help="rosbag2 of the node's topics (pose with its stamps)")
    fit.add_argument('--fit', metavar='NAME', action='append', default=[],
                     help='coefficient to fit, friction or casing_friction; may be repeated '
                          '(default: both)')
    fit.add_argument('--rpm', action='store_true',
                     help='the omega column of --lift-speeds is in revolutions per minute')
    fit.add_argument('--max-rows', metavar='N', type=int, default=MAX_ROWS,
                     help='refuse a CSV or bag of more rows than this (counted while reading)')
    fit.add_argument('--plot', metavar='FILE.png', default=None,
                     help='also write a PNG of the data against the fitted model')
    fit.add_argument('--json', action='store_true',
                     help='print JSON instead of the text (NaN and inf as null)')
    return fit


def run(args) -> int:
    """Read the data, fit, print the result, write the plot; return 0."""
    from ..design import fit as design_fit
    params, _ = resolve_params(args.params_file, args.overrides)
    if args.max_rows < 1:
        raise UsageError(f'--max-rows must be a positive number of rows, got {args.max_rows}')
    names = args.fit or list(design_fit.FITTABLE)
    try:
        design_fit.checked_names(names)
    except design_fit.FitError as error:
        raise UsageError(f'--fit: {error}') from None
    x, data = _read(args)
    try:
        if args.lift_speeds:
            found = design_fit.fit_lift_speeds(params, x, data, names)
        else:
            found = design_fit.fit_trajectory(params, x, *data, names)
    except design_fit.FitError as error:
        raise UsageError(f'cannot fit: {error}') from None
    if args.plot:
        _write_plot(args, found, x, data)
    if args.json:
        import json
        print(json.dumps(json_safe(found.as_dict()), indent=2))
        return 0
    _print(found, 'm/s' if args.lift_speeds else 'm')
    return 0


def _read(args):
    """Return (omega or t, the data) of --lift-speeds, --trajectory or --bag."""
    if args.lift_speeds:
        return _lift_speeds(args.lift_speeds, args.rpm, args.max_rows)
    x, data = _trajectory(args)
    if len(x) > args.max_rows:  # a bag, read whole: a CSV is refused while it is read
        raise UsageError(f'--bag {args.bag}: {len(x)} poses, more than --max-rows '
                         f'{args.max_rows}; give a larger --max-rows to fit them')
    return x, data


def _lift_speeds(path: str, in_rpm: bool, max_rows: int):
    """Return (omega (rad/s), v_z (m/s)) arrays from a CSV with those columns."""
    import numpy as np
    from .common import speed_in_rad_s
    table = read_csv_columns(path, ('omega', 'v_z'), required=('omega', 'v_z'),
                             max_rows=max_rows)
    return speed_in_rad_s(np.asarray(table['omega']), in_rpm), np.asarray(table['v_z'])


def _trajectory(args):
    """Return (t (s), (x, y, z) (m)) from --trajectory or --bag."""
    if args.trajectory:
        names = ('t', 'x', 'y', 'z')
        table = read_csv_columns(args.trajectory, names, required=names,
                                 what='a trajectory CSV', max_rows=args.max_rows)
    else:
        table = read_bag_columns(args.bag, '--bag ')
    return table['t'], (table['x'], table['y'], table['z'])


def _print(found, unit: str) -> None:
    import math
    import numpy as np
    for name, value, error in zip(found.names, found.estimates, found.standard_errors):
        print(f'{name} = {value:.9g} +/- {error:.3g} (standard error)')
    if not math.isnan(found.correlation):
        print(f'correlation of the two estimates: {found.correlation:.3f}')
    worst = float(np.max(np.abs(found.residuals)))
    print(f'{found.residuals.size} residuals: rms {found.sigma:.3g} {unit} (n - k weighted), '
          f'largest {worst:.3g} {unit}')


def _write_plot(args, found, x, data) -> None:
    """Write data against the fitted model all-or-nothing."""
    import numpy as np
    from ..design import fit as design_fit
    from ..viz.plotting import figure_bytes, fit_comparison
    fitted = ', '.join(f'{n} = {v:.4g}' for n, v in zip(found.names, found.estimates))
    if args.lift_speeds:
        grid = np.linspace(0.0, float(np.max(x)) * 1.1, MODEL_POINTS)
        panels = [{'label': 'lift speeds', 'xlabel': 'blade speed $\\omega$, rad/s',
                   'ylabel': 'steady lift speed, m/s', 'x': x, 'data': data,
                   'model_x': grid, 'model': design_fit.lift_speed_model(found.params, grid)}]
    else:
        model = design_fit.trajectory_model(found.params, x).reshape(3, -1)
        panels = [{'label': name, 'xlabel': 't, s', 'ylabel': f'{name}, m', 'x': x,
                   'data': values, 'model_x': x, 'model': model[row]}
                  for row, (name, values) in enumerate(zip(('x', 'y', 'z'), data))]
    png = figure_bytes(fit_comparison(panels, f'Fitted: {fitted}'), 'png')
    outputs = Outputs([('--plot', args.plot)])
    try:
        outputs.write(0, lambda stream: stream.write(png), mode='wb')
        outputs.commit()
    finally:
        outputs.discard()
