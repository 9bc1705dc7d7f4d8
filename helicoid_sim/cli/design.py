"""
``helicoid-sim design``: the blade speed that meets a target, and the figures at that speed.

    helicoid-sim design --params-file config/closed.yaml --throughput 5
    helicoid-sim design -p friction:=0.4 --min-energy --omega-range 0 100 --plot design.png

One target: a steady lift speed (m/s), a throughput (t/h), or the least specific energy
over --omega-range, all from the closed-form steady state at the casing (design/throughput.py:
every grain is taken to move as the one at the casing, which overestimates the flow). On a
tilted screw (axis_tilt_deg > 0) from the means of the periodic state at the casing instead
(design/inclined.py): the bulk is taken to move along the axis at the grain's mean axial
speed, with the user's fill factor.

"""

from .common import (add_params_arguments, json_safe, Outputs, resolve_params,
                     speed_in_rad_s, UsageError)

DEFAULT_RANGE = (0.0, 100.0)  # rad/s
PLOT_POINTS = 401
# A tilted screw's plot: each point is a periodic state, a shooting solve (design/inclined.py).
TILTED_PLOT_POINTS = 41
# A lift speed this close to the target, relatively, meets it. Near omega_cr one float step
# of omega changes the lift by about 5e-17 m/s: a target not resolved so gets a note.
RESOLVED = 1e-3
# What the text output lists, in order: (figure name, label); units from core FIGURE_UNITS.
REPORT = (
    ('omega_rpm', 'speed'), ('froude', 'Froude number R omega^2/g'),
    ('lift_speed', 'lift speed'), ('mass_flow', 'mass flow'), ('volume_flow', 'volume flow'),
    ('shaft_torque', 'shaft torque'), ('blade_power', 'blade power'),
    ('lift_power', '  lifting'), ('blade_friction_power', '  friction on the blade'),
    ('casing_friction_power', '  friction on the casing'),
    ('specific_energy', 'specific energy'), ('lift_efficiency', 'lifting efficiency'),
    ('volumetric_efficiency', 'volumetric efficiency'),
    ('drive_power_per_height', 'drive power per metre of height'),
)
# A tilted screw's: means over the periodic state's revolution round the casing.
TILTED_REPORT = (
    ('omega_rpm', 'speed'), ('froude', 'Froude number R omega^2/g'),
    ('period', 'period round the casing'), ('axial_speed', 'mean axial speed'),
    ('lift_speed', 'mean lift speed'), ('mass_flow', 'mass flow'),
    ('volume_flow', 'volume flow'), ('shaft_torque', 'mean shaft torque'),
    ('blade_power', 'mean blade power'), ('lift_power', '  lifting'),
    ('blade_friction_power', '  friction on the blade'),
    ('casing_friction_power', '  friction on the casing'),
    ('specific_energy', 'specific energy'), ('lift_efficiency', 'lifting efficiency'),
    ('volumetric_efficiency', 'volumetric efficiency'),
    ('drive_power_per_height', 'drive power per metre of screw'),
)
TILTED_ASSUMPTION = ('tilted screw: the means of the periodic state at the casing; the bulk '
                     "moves along the axis at the grain's mean axial speed, with the fill "
                     'factor given')


def add_parser(commands, formatter):
    """Add the ``design`` subcommand to the subparsers ``commands``; return its parser."""
    design = commands.add_parser(
        'design', formatter_class=formatter,
        help='find the blade speed for a lift speed, a throughput or the least energy',
        description='Find the blade speed that meets one target, from the closed-form '
                    'steady state at the casing, and print the design figures there: power '
                    'per unit mass and its split, torque, specific energy, efficiencies, '
                    'throughput. Parameters as for simulate (bulk_density, fill_factor and '
                    'shaft_diameter set the throughput). On a tilted screw (axis_tilt_deg > '
                    '0) from the means of the periodic state at the casing instead: the bulk '
                    "is taken to move along the axis at the single grain's mean axial "

                    'speed, with the fill factor given, and a lift speed is the mean '
                    'vertical one.')
    add_params_arguments(design)
    target = design.add_mutually_exclusive_group(required=True)
    target.add_argument('--lift-speed', metavar='V', type=float,
                        help='target steady lift speed, m/s')
    target.add_argument('--throughput', metavar='T_PER_H', type=float,
                        help='target mass flow, t/h')
    target.add_argument('--min-energy', action='store_true',
                        help='the least specific energy (J/(kg m)) over --omega-range')
    design.add_argument('--omega-range', metavar=('LO', 'HI'), type=float, nargs=2,
                        default=None,
                        help='blade speeds to search, rad/s (rpm with --rpm); default '
                             f'{DEFAULT_RANGE[0]:g} {DEFAULT_RANGE[1]:g} rad/s')
    design.add_argument('--rpm', action='store_true',
                        help='--omega-range is in revolutions per minute')
    design.add_argument('--plot', metavar='FILE.png', default=None,
                        help='also write a PNG of power, efficiency and throughput against '
                             'omega over --omega-range, the speed found marked')
    design.add_argument('--json', action='store_true',
                        help='print JSON instead of the text (NaN and inf as null)')
    return design


def run(args) -> int:
    """Find the speed, print the figures there, write the plot; return 0."""
    from ..core import ParameterError
    from ..design.throughput import DesignError, figures
    # The design answers come from the steady state, which does not use the start.
    params, _ = resolve_params(args.params_file, args.overrides, check_start=False)
    low, high = (DEFAULT_RANGE if args.omega_range is None else
                 [speed_in_rad_s(w, args.rpm) for w in args.omega_range])
    try:
        omega, target = _solve(params, args, low, high)
        result = {'target': target, 'omega': omega, 'figures': figures(params, omega)}
    except (DesignError, ParameterError) as error:
        raise UsageError(str(error)) from None
    if args.plot:
        _write_plot(params, args.plot, low, high, omega, target)
    if args.json:
        import json
        print(json.dumps(json_safe(dict(result, parameters=params.flat(),
                                        omega_range=[low, high])), indent=2))
        return 0
    _print(params, result)
    return 0


def _solve(params, args, low: float, high: float):
    """Return (omega (rad/s), the target in words) for the target of args."""
    from ..design import throughput
    if args.min_energy:
        return throughput.least_energy_speed(params, low, high), 'least specific energy'
    if args.throughput is None:
        omega = throughput.speed_for_lift_speed(params, args.lift_speed, low, high)
        note = _resolved(params, omega, args.lift_speed)
        return omega, f'lift speed {args.lift_speed:g} m/s{note}'
    lift = throughput.lift_speed_for_throughput(params, args.throughput)
    speed = 'axial speed' if params.blade.axis_tilt_deg > 0.0 else 'lift speed'
    try:
        omega = throughput.speed_for_throughput(params, args.throughput, low, high)
    except throughput.DesignError as error:
        raise throughput.DesignError(f'throughput {args.throughput:g} t/h ({speed} '
                                     f'{lift:.6g} m/s): {error}') from None
    return omega, f'throughput {args.throughput:g} t/h' + _resolved(params, omega, lift)


def _resolved(params, omega: float, lift: float) -> str:
    """Return a note when the lift at omega is not lift (m/s): a target below resolution."""
    from ..design.steady import steady_state
    if params.blade.axis_tilt_deg > 0.0:  # inclined.speed_for_mean refuses what it misses
        return ''
    reached = steady_state(params, omega).lift_speed
    if abs(reached - lift) <= RESOLVED * lift:
        return ''
    return f' (the nearest lift speed resolved, just above omega_cr, is {reached:.3g} m/s)'


def _print(params, result) -> None:
    import math
    from ..design.inclined import TILT_COLUMNS
    from ..design.throughput import FIGURE_UNITS
    units = dict(FIGURE_UNITS, **TILT_COLUMNS)
    blade, part, bulk = params.blade, params.particle, params.bulk
    print(f'{blade.helicoid_type} blade, R = {blade.outer_radius:g} m, beta = '
          f'{blade.helix_angle_deg:g} deg; f1 = {part.friction:g}, f2 = {part.f_casing:g}; '
          f'bulk density {bulk.bulk_density:g} kg/m^3, fill {bulk.fill_factor:g}, shaft '
          f'{2.0 * params.shaft_radius:g} m')
    found = result['figures']
    report = REPORT
    if blade.axis_tilt_deg > 0.0:
        report = TILTED_REPORT
        print(f'axis tilted {blade.axis_tilt_deg:g} deg; {TILTED_ASSUMPTION}')
    print(f'{result["target"]}: omega = {result["omega"]:.6g} rad/s ({found["regime"]})')
    width = max(len(label) for _, label in report)
    for name, label in report:
        value, unit = found[name], units[name]
        text = 'n/a' if not math.isfinite(value) else f'{value:.6g}'
        print(f'  {label.ljust(width)}  {text} {"" if unit == "-" else unit}'.rstrip())


def _write_plot(params, path: str, low: float, high: float, omega: float, target: str):
    """Write the plot all-or-nothing (a temporary file beside path, renamed at the end)."""
    import numpy as np
    from ..design.throughput import figures
    from ..viz.plotting import design_curves, figure_bytes
    if params.blade.axis_tilt_deg > 0.0:
        from ..design.inclined import scan
        omegas = np.linspace(low, high, TILTED_PLOT_POINTS)
        rows = scan(params, omegas)
    else:
        omegas = np.linspace(low, high, PLOT_POINTS)
        rows = [figures(params, w) for w in omegas]
    curves = {name: np.array([row[name] for row in rows], dtype=float)
              for name in rows[0] if name != 'regime'}
    label = f'{target}: {omega:.4g} rad/s'
    png = figure_bytes(design_curves(params, curves, omega, label), 'png')
    outputs = Outputs([('--plot', path)])
    try:
        outputs.write(0, lambda stream: stream.write(png), mode='wb')
        outputs.commit()
    finally:
        outputs.discard()
