"""
``helicoid-sim steady``: the closed-form steady state at the casing (stage 2), as a table.

On a tilted screw (axis_tilt_deg > 0) the periodic state instead (design/periodic.py).

    helicoid-sim steady --params-file config/closed.yaml
    helicoid-sim steady -p helicoid_type:=open --omega 10 --omega 20 --json
    helicoid-sim steady --params-file config/closed.yaml --omega 20 --tilt-plot tilt.png

The critical blade speed omega_cr, the co-rotation band, and for each blade speed the
steady regime, the particle's angular velocity, its lift speed, N1 and N2 (design/steady.py),
with the design figures there (design/throughput.py): speed in rpm, R omega^2 / g, torque and
power per unit mass and their split, specific energy, efficiencies, and the throughput.

"""

from .common import (add_params_arguments, json_safe, resolve_params, speed_in_rad_s,
                     UsageError)

OMEGA_MAX = 40.0  # rad/s, the plot's upper end by default
TILT_POINTS = 19
COLUMNS = (('omega', 'omega rad/s'), ('regime', 'regime'), ('omega_rpm', 'rpm'),
           ('angular_velocity', 'Omega rad/s'), ('lift_speed', 'lift m/s'),
           ('climb_angle', 'climb rad'), ('normal_force', 'N1 N'), ('casing_force', 'N2 N'),
           ('blade_power', 'P W/kg'), ('specific_energy', 'e J/(kg m)'),
           ('lift_efficiency', 'eta_lift'), ('volumetric_efficiency', 'eta_vol'),
           ('mass_flow', 'flow t/h'), ('drive_power_per_height', 'P/H W/m'))


def add_parser(commands, formatter):
    """Add the ``steady`` subcommand to the subparsers ``commands``; return its parser."""
    steady = commands.add_parser(
        'steady', formatter_class=formatter,
        help='print the steady lift at the casing and the critical speed (closed form)',
        description='Print the closed-form steady state of stage 2 (the particle on the '
                    "blade's outer edge and on the casing): the critical blade speed "
                    'omega_cr above which it rises, the co-rotation band in which it rides '
                    'round at rest on the blade, and the steady motion at each blade speed. '
                    'Parameters as for simulate.')
    add_params_arguments(steady)
    steady.add_argument('--omega', metavar='W', type=float, action='append', default=[],
                        help='blade speed to evaluate, rad/s (rpm with --rpm); may be '
                             'repeated (default: the omega parameter)')
    steady.add_argument('--rpm', action='store_true',
                        help='--omega and --omega-max are in revolutions per minute')
    steady.add_argument('--json', action='store_true',
                        help='print JSON instead of the table (NaN and inf as null)')
    steady.add_argument('--plot', metavar='FILE.png', default=None,
                        help='also write a PNG of the steady lift speed against omega, for '
                             'the closed and the open blade of this compartment')
    steady.add_argument('--tilt-plot', metavar='FILE.png', default=None,
                        help='also write a PNG of omega_cr and of the mean axial speed at '
                             'each --omega against the axis tilt, 0 to 90 deg, for this '
                             'compartment at any axis_tilt_deg (design/periodic.py)')
    steady.add_argument('--tilt-points', metavar='N', type=int, default=TILT_POINTS,
                        help=f'number of tilts from 0 to 90 deg in --tilt-plot (default '
                             f'{TILT_POINTS}: 5 deg apart)')
    steady.add_argument('--omega-max', metavar='W', type=float, default=None,
                        help=f'upper end of the plot, rad/s (rpm with --rpm); default '
                             f'{OMEGA_MAX:g} rad/s')
    return steady


def run(args) -> int:
    """Print the steady states; return 0."""
    import math
    from ..design import steady
    from ..core.params import SPECS
    from ..design.throughput import figures
    from ..design.power import rpm
    # The steady state does not use the start: a start off this blade is no error here.
    params, _ = resolve_params(args.params_file, args.overrides, check_start=False)
    omegas = [speed_in_rad_s(w, args.rpm) for w in args.omega] or [params.omega]
    omega_max = (OMEGA_MAX if args.omega_max is None
                 else speed_in_rad_s(args.omega_max, args.rpm))
    top = SPECS['omega'].high  # the range of the omega parameter
    for omega in omegas:
        if not (math.isfinite(omega) and abs(omega) <= top):
            raise UsageError(f'--omega must be a finite number of rad/s in [-{top:g}, {top:g}], '
                             f'got {omega}')
    if args.plot and not (math.isfinite(omega_max) and 0.0 < omega_max <= top):
        raise UsageError(f'--omega-max must be a positive number of rad/s up to {top:g}, got '
                         f'{omega_max}')
    if args.tilt_plot and not 2 <= args.tilt_points <= 181:
        raise UsageError(f'--tilt-points must be a whole number from 2 to 181, got '
                         f'{args.tilt_points}')
    if args.tilt_plot:
        _write_tilt_plot(params, args.tilt_plot, args.tilt_points, omegas)
    if params.blade.axis_tilt_deg > 0.0:
        return _periodic(params, omegas, args)
    low, high = steady.co_rotation_band(params)
    critical = steady.critical_speed(params)
    result = {
        'critical_speed': critical,
        'critical_speed_rpm': rpm(critical),
        'co_rotation_band': [low, high],
        'states': [dict(steady.steady_state(params, omega).as_dict(), **figures(params, omega))
                   for omega in omegas],
    }
    if args.plot:
        _write_plot(params, args.plot, omega_max)
    if args.json:
        import json
        print(json.dumps(json_safe(dict(result, parameters=params.flat())), indent=2))
        return 0
    _print_table(params, result)
    return 0


PERIODIC_COLUMNS = (('omega', 'omega rad/s'), ('regime', 'regime'), ('period', 'T s'),
                    ('mean_angular_velocity', 'Omega rad/s'), ('mean_axial_speed', 'axial m/s'),
                    ('mean_lift_speed', 'lift m/s'), ('blade_power', 'P W/kg'),
                    ('blade_friction_power', 'P_f1 W/kg'),
                    ('casing_friction_power', 'P_f2 W/kg'), ('lift_power', 'P_lift W/kg'),
                    ('lift_efficiency', 'eta_lift'), ('volumetric_efficiency', 'eta_vol'))


def _periodic(params, omegas, args) -> int:
    """Print the periodic states of a tilted screw (design/periodic.py); return 0."""
    from ..design.periodic import periodic_state
    if args.plot:
        raise UsageError('--plot draws the steady lift of a vertical screw: it needs '
                         'axis_tilt_deg 0')
    states = [periodic_state(params, omega).as_dict() for omega in omegas]
    if args.json:
        import json
        print(json.dumps(json_safe({'periodic_states': states, 'parameters': params.flat()}),
                         indent=2))
        return 0
    blade, part = params.blade, params.particle
    print(f'{blade.helicoid_type} blade, R = {blade.outer_radius:g} m, beta = '
          f'{blade.helix_angle_deg:g} deg, r = {blade.r:g} m, axis tilted '
          f'{blade.axis_tilt_deg:g} deg; f1 = {part.friction:g}, f2 = {part.f_casing:g}')
    print('the periodic state at the casing: one revolution of the grain round it, means '
          'over it per unit mass (docs/model.md §11)')
    rows = [[name for _, name in PERIODIC_COLUMNS]]
    rows += [[_cell(state[key]) for key, _ in PERIODIC_COLUMNS] for state in states]
    widths = [max(len(row[i]) for row in rows) for i in range(len(PERIODIC_COLUMNS))]
    for row in rows:
        print('  '.join(cell.rjust(width) for cell, width in zip(row, widths)))
    for state in states:
        if state['regime'] != 'periodic':
            print(f'omega {state["omega"]:g} rad/s, {state["regime"]}: {state["message"]}')
    return 0


def _write_plot(params, path: str, omega_max: float) -> None:
    """Write the plot all-or-nothing (a temporary file beside path, renamed at the end)."""
    from .common import Outputs
    from ..viz.plotting import figure_bytes, steady_lift
    outputs = Outputs([('--plot', path)])
    try:
        png = figure_bytes(steady_lift(params, omega_max), 'png')
        outputs.write(0, lambda stream: stream.write(png), mode='wb')
        outputs.commit()
    finally:
        outputs.discard()


def _write_tilt_plot(params, path: str, points: int, omegas) -> None:
    """Write the figure against the tilt all-or-nothing (as _write_plot)."""
    import numpy as np
    from .common import Outputs
    from ..design.periodic import tilt_curves as curves_of
    from ..viz.plotting import figure_bytes, tilt_curves
    outputs = Outputs([('--tilt-plot', path)])
    try:
        curves = curves_of(params, np.linspace(0.0, 90.0, points), omegas)
        png = figure_bytes(tilt_curves(params, curves, omegas), 'png')
        outputs.write(0, lambda stream: stream.write(png), mode='wb')
        outputs.commit()
    finally:
        outputs.discard()


def _print_table(params, result) -> None:
    import math
    blade, part = params.blade, params.particle
    print(f'{blade.helicoid_type} blade, R = {blade.outer_radius:g} m, beta = '
          f'{blade.helix_angle_deg:g} deg, r = {blade.r:g} m; f1 = {part.friction:g}, '
          f'f2 = {part.f_casing:g}, f_s = {part.f_static:g}, m = {part.mass:g} kg')
    low, high = result['co_rotation_band']
    band = 'none' if math.isnan(low) else f'[{low:.9g}, {high:.9g}] rad/s'
    print(f'critical speed omega_cr = {result["critical_speed"]:.9g} rad/s '
          f'({result["critical_speed_rpm"]:.6g} rpm); co-rotation band {band}')
    rows = [[name for _, name in COLUMNS]]
    for state in result['states']:
        rows.append([_cell(state[key]) for key, _ in COLUMNS])
    widths = [max(len(row[i]) for row in rows) for i in range(len(COLUMNS))]
    for row in rows:
        print('  '.join(cell.rjust(width) for cell, width in zip(row, widths)))
    if any(UNDEFINED in row for row in rows[1:]):
        print(f'{UNDEFINED}: not defined there (no lift, or no steady state); null in --json')


UNDEFINED = '-'


def _cell(value) -> str:
    if isinstance(value, str):
        return value
    return UNDEFINED if value != value else f'{value:.9g}'  # NaN: a figure with no value
