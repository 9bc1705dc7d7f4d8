"""
The plot of the steady lift speed at the casing against the blade speed, open and closed.

The only module that imports matplotlib for it (headless, Agg); ``helicoid-sim steady --plot
FILE.png`` calls it. The data come from core/steady.py.

"""

from typing import Sequence

import numpy as np

from .core import Params, steady

KINDS = ('closed', 'open')
COLOURS = {'closed': 'tab:blue', 'open': 'tab:orange'}


def steady_curves(params: Params, omegas: Sequence[float]) -> dict:
    """Return {kind: (lift speeds m/s, omega_cr rad/s)} over omegas (rad/s) for both blades."""
    out = {}
    for kind in KINDS:
        blade = params.with_values(helicoid_type=kind)
        speeds = np.array([steady.steady_state(blade, w).lift_speed for w in omegas])
        out[kind] = (speeds, steady.critical_speed(blade))
    return out


def plot_steady_lift(params: Params, target, omega_max: float = 40.0,
                     marks: Sequence[float] = (10.0, 20.0)) -> None:
    """Write the plot as PNG to target (a path or a binary stream): omega in [0, omega_max]."""
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot

    omegas = np.linspace(0.0, omega_max, 801)
    curves = steady_curves(params, omegas)
    figure, axes = pyplot.subplots(figsize=(7.0, 4.2), dpi=120)
    for kind, (speeds, omega_cr) in curves.items():
        colour = COLOURS[kind]
        axes.plot(omegas, speeds, color=colour, label=f'{kind} blade')
        axes.axvline(omega_cr, color=colour, linestyle='--', linewidth=0.8,
                     label=f'{kind}: $\\omega_{{cr}}$ = {omega_cr:.3f} rad/s')
        blade = params.with_values(helicoid_type=kind)
        for w in marks:
            v = steady.steady_state(blade, w).lift_speed
            axes.plot([w], [v], 'o', color=colour, markersize=4)
    blade, part = params.blade, params.particle
    axes.set_title(f'Steady lift at the casing: R = {blade.outer_radius:g} m, '
                   f'$\\beta$ = {blade.helix_angle_deg:g}°, r = {blade.inner_radius:g} m '
                   f'(open), $f_1$ = {part.friction:g}, $f_2$ = {part.f_casing:g}',
                   fontsize=9)
    axes.set_xlabel('blade speed $\\omega$, rad/s')
    axes.set_ylabel('steady lift speed, m/s')
    axes.grid(True, linewidth=0.3)
    axes.legend(fontsize=8, loc='upper left')
    figure.tight_layout()
    figure.savefig(target, format='png')
    pyplot.close(figure)
