"""
Figures of helicoid_sim runs, drawn with matplotlib on its Agg canvas (headless).

This is the only module of the package that imports matplotlib: import it where a figure is
wanted, not at the top of a command that does not draw. It builds ``Figure`` objects
directly (no pyplot, no global backend switch), so it never needs a display and never
changes the backend of a program that imports it.

A run is given as trajectory columns: a dict of numpy arrays keyed by the CSV's column names
(``helicoid_sim.core.CSV_COLUMNS``: t s, x y z m, u m, alpha rad, u_dot m/s, alpha_dot rad/s,
rho m, lift_height m, normal_force N, phase); a ``Trajectory.columns`` and a CSV read back
both fit. Several runs are a dict of label -> columns, drawn in that order.

Every drawing function returns the Figure. What it plots can be read back without pixels:
each panel (Axes) has a label (``ax.get_label()``, e.g. ``'path'``, ``'z'``), each line a gid
(the run's label) and ``plotted_lines(fig)`` returns ``{(panel, run): (x, y[, z])}``; the
phase bands are Rectangles with gid ``run/phase`` (``phase_spans`` gives the same spans).

"""

from typing import Dict, List, Mapping, Optional, Sequence, Tuple

import matplotlib
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Rectangle
import numpy as np

from ..core import geometry, results
from ..core.params import Blade, Params
from ..core.results import MOVING_PHASES, TERMINAL_PHASES
from ..design import steady

Columns = Mapping[str, np.ndarray]
Runs = Mapping[str, Columns]
# Optional line properties per run label, e.g. {'open, 10': {'color': 'C1', 'linestyle': '--'}}.
Styles = Optional[Mapping[str, Mapping[str, object]]]

# One style for every figure (applied while a figure is built).
STYLE = {
    'font.size': 9.0,
    'axes.titlesize': 10.0,
    'axes.labelsize': 9.0,
    'legend.fontsize': 8.0,
    'axes.grid': True,
    'grid.alpha': 0.3,
    'lines.linewidth': 1.4,
    'axes.prop_cycle': matplotlib.cycler(color=[
        'tab:blue', 'tab:orange', 'tab:green', 'tab:red', 'tab:purple', 'tab:brown']),
}
DPI = 120  # dots per inch of the PNGs
PANEL_SIZE = (4.6, 3.8)  # inches per panel

# Preferred phase colours; any other phase (a new one in the core, or one only in the data)
# gets the next unused colour of FALLBACK_COLOURS, so no phase ever lacks one.
PREFERRED_COLOURS = {
    results.SLIDING: 'tab:blue', results.STUCK: 'tab:green', results.FLIGHT: 'tab:orange',
    results.LIFTING: 'tab:purple', results.CARRIED: 'tab:brown', results.ON_CASING: 'tab:pink',
    results.AT_CASING: 'dimgray', results.IN_HOLE: 'black', results.AT_SHAFT: 'darkgray',
    results.UNDER_BLADE: 'tab:olive', results.ENDED: 'silver', results.ERROR: 'tab:red',
}
FALLBACK_COLOURS = tuple(matplotlib.colormaps['tab20'].colors) + tuple(
    matplotlib.colormaps['Set3'].colors)


def phase_colours(extra: Sequence[str] = ()) -> Dict[str, object]:
    """
    Return a colour for every phase of the core (MOVING_PHASES, TERMINAL_PHASES) and of extra.

    Known phases keep their PREFERRED_COLOURS; the others take unused FALLBACK_COLOURS in
    order, so the same phases always get the same colours.

    """
    names = list(dict.fromkeys(list(MOVING_PHASES) + list(TERMINAL_PHASES) + list(extra)))
    colours, used = {}, set()
    for name in names:
        if name in PREFERRED_COLOURS:
            colours[name] = PREFERRED_COLOURS[name]
            used.add(matplotlib.colors.to_hex(colours[name]))
    spare = (c for c in FALLBACK_COLOURS if matplotlib.colors.to_hex(c) not in used)
    for name in names:
        if name not in colours:
            colours[name] = next(spare, 'gray')
    return colours


def phase_spans(t: np.ndarray, phase: Sequence[str]) -> List[Tuple[float, float, str]]:
    """
    Return the runs of equal phase as (t_start, t_end, phase), times in s.

    A span runs from its first sample to the first sample of the next phase (the last one to
    the last sample), so a phase shorter than the sample spacing may not show; a terminal
    phase held only at the last sample gives a span of zero length.

    """
    t = np.asarray(t, dtype=float)
    phase = np.asarray(phase).astype(str)
    if t.size == 0:
        return []
    starts = np.flatnonzero(np.append(True, phase[1:] != phase[:-1]))
    ends = np.append(t[starts[1:]], t[-1])
    return [(float(t[i]), float(end), str(phase[i])) for i, end in zip(starts, ends)]


def path_on_blade(blade: Blade, columns: Columns) -> Tuple[np.ndarray, np.ndarray]:
    """Return the path on the blade seen from above: X, Y (m) of eq. (1) from u and alpha."""
    # eq. (1) is the absolute position (5) with the blade not turned (phi = 0).
    x, y, _ = geometry.absolute_position(blade, 0.0, np.asarray(columns['u'], dtype=float),
                                         np.asarray(columns['alpha'], dtype=float))
    return np.asarray(x), np.asarray(y)


def plotted_lines(fig: Figure) -> Dict[Tuple[str, str], Tuple[np.ndarray, ...]]:
    """Return the data of every run's line: {(panel label, run label): (x, y) or (x, y, z)}."""
    out = {}
    for ax in fig.axes:
        for line in ax.get_lines():
            gid = line.get_gid()
            if gid is None:
                continue
            if hasattr(line, 'get_data_3d'):
                data = line.get_data_3d()
            else:
                data = line.get_data()
            out[(ax.get_label(), gid)] = tuple(np.asarray(d, dtype=float) for d in data)
    return out


FORMATS = ('png', 'svg', 'pdf')


def figure_bytes(fig: Figure, fmt: str = 'png') -> bytes:
    """Return the figure rendered in fmt (one of FORMATS; PNG at DPI dots per inch)."""
    from io import BytesIO
    if fmt not in FORMATS:
        raise ValueError(f'fmt must be one of {", ".join(FORMATS)}, got {fmt!r}')
    buffer = BytesIO()
    if not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    # No creation date in the metadata, so the same figure gives the same bytes.
    metadata = {'CreationDate': None} if fmt == 'pdf' else {'Date': None} if fmt == 'svg' \
        else None
    fig.savefig(buffer, format=fmt, dpi=DPI, metadata=metadata)
    return buffer.getvalue()


def png_bytes(fig: Figure) -> bytes:
    """Return the figure rendered as PNG (Agg canvas, DPI dots per inch)."""
    return figure_bytes(fig, 'png')


# Figures.

@matplotlib.rc_context(STYLE)
def path_and_height(runs: Runs, blade: Blade, title: str = '', styles: Styles = None) -> Figure:
    """
    Return the paper's Fig. 3 / 4 for runs on one blade: a, path on the blade; b, z(t).

    Panel 'path' (a): the path on the blade seen from above (X, Y of eq. 1, m) with the
    blade's edges; panel 'z' (b): the height z (m) against t (s). ``styles``: line
    properties by run label (colour, line style); default the style's colour cycle.

    """
    fig = _figure(1, 2, title)
    draw_path_on_blade(fig.add_subplot(1, 2, 1, label='path'), runs, blade, styles)
    draw_series(fig.add_subplot(1, 2, 2, label='z'), runs, 'z', 'height z, m', styles)
    fig.axes[0].set_title('a: path on the blade, seen from above')
    fig.axes[1].set_title('b: height z(t)')
    return fig


@matplotlib.rc_context(STYLE)
def absolute_paths(runs: Runs, blade: Blade, title: str = '') -> Figure:
    """
    Return the paper's Fig. 5 for runs: the absolute paths, axonometric and in plan.

    Panel '3d': x, y, z (m) in axonometry; panel 'plan': x, y (m) from above, with the
    circles of the inner radius and R of ``blade`` (the edges are circles about the axis, so
    they hold in the absolute frame however the blade has turned).

    """
    fig = _figure(1, 2, title)
    ax3 = fig.add_subplot(1, 2, 1, projection='3d', label='3d')
    for label, columns in runs.items():
        ax3.plot(_f(columns['x']), _f(columns['y']), _f(columns['z']), label=label, gid=label)
    _draw_circles_3d(ax3, blade)
    ax3.set_xlabel('x, m')
    ax3.set_ylabel('y, m')
    ax3.set_zlabel('z, m')
    ax3.set_aspect('equal')
    ax3.set_title('axonometric view')
    ax3.legend(loc='upper left')
    plan = fig.add_subplot(1, 2, 2, label='plan')
    for label, columns in runs.items():
        plan.plot(_f(columns['x']), _f(columns['y']), label=label, gid=label)
    for radius, style, name in ((blade.inner_radius, ':', 'inner radius'),
                                (blade.outer_radius, '--', 'R')):
        if radius > 0.0:
            plan.add_patch(Circle((0.0, 0.0), radius, facecolor='none', edgecolor='k',
                                  linestyle=style, linewidth=0.8, label=f'{name}, {radius:g} m'))
    plan.legend(loc='best')
    _plan_axes(plan, 'x, m', 'y, m')
    plan.set_title('plan view (absolute path, from above)')
    return fig


@matplotlib.rc_context(STYLE)
def normal_force(runs: Runs, title: str = '', styles: Styles = None) -> Figure:
    """Return N(t): the blade's normal reaction (N) against t (s), panel 'normal_force'."""
    fig = _figure(1, 1, title, width=1.5)
    draw_series(fig.add_subplot(1, 1, 1, label='normal_force'), runs, 'normal_force',
                'normal force N, N', styles)
    return fig


@matplotlib.rc_context(STYLE)
def phase_bands(runs: Runs, title: str = '') -> Figure:
    """Return the phases over time, one band per run (panel 'phases'); see draw_phase_bands."""
    fig = _figure(1, 1, title, width=1.5, height=0.35 + 0.12 * max(len(runs), 2))
    draw_phase_bands(fig.add_subplot(1, 1, 1, label='phases'), runs)
    return fig


@matplotlib.rc_context(STYLE)
def overview(columns: Columns, blade: Blade, label: str = 'run', title: str = '') -> Figure:
    """
    Return one run at a glance: path on the blade, z(t), N(t) and its phases.

    Panels 'path', 'z', 'normal_force', 'phases' (as in the figures above).

    """
    runs = {label: columns}
    fig = _figure(2, 2, title)
    draw_path_on_blade(fig.add_subplot(2, 2, 1, label='path'), runs, blade)
    draw_series(fig.add_subplot(2, 2, 2, label='z'), runs, 'z', 'height z, m')
    draw_series(fig.add_subplot(2, 2, 3, label='normal_force'), runs, 'normal_force',
                'normal force N, N')
    draw_phase_bands(fig.add_subplot(2, 2, 4, label='phases'), runs)
    for ax, name in zip(fig.axes, ('path on the blade, seen from above', 'height z(t)',
                                   'normal force N(t)', 'phases')):
        ax.set_title(name)
    return fig


@matplotlib.rc_context(STYLE)
def heatmap(grid_x: Sequence[float], grid_y: Sequence[float], values: np.ndarray,
            xlabel: str, ylabel: str, value_label: str, title: str = '',
            cmap: str = 'viridis') -> Figure:
    """
    Return a heat map of values over a grid (panel 'heatmap', its QuadMesh has gid 'values').

    grid_x (nx,) and grid_y (ny,) are the centres of the cells, increasing; values has shape
    (ny, nx) (row j at grid_y[j]); NaN cells (no value) are grey. Labels should carry units
    ('omega, rad/s'). Save it with figure_bytes (PNG, SVG or PDF).

    """
    x, y = np.asarray(grid_x, dtype=float), np.asarray(grid_y, dtype=float)
    values = np.asarray(values, dtype=float)
    if values.shape != (y.size, x.size):
        raise ValueError(f'values must have shape (len(grid_y), len(grid_x)) = '
                         f'{(y.size, x.size)}, got {values.shape}')
    fig = _figure(1, 1, title, width=1.2)
    ax = fig.add_subplot(1, 1, 1, label='heatmap')
    # No grid over the cells, and before the mesh: matplotlib 3.5 to 3.7 (Ubuntu 24.04's
    # 3.6.3) warn when pcolormesh has to take the grid away itself.
    ax.grid(False)
    colours = matplotlib.colormaps[cmap].with_extremes(bad='0.75')
    mesh = ax.pcolormesh(_edges(x), _edges(y), np.ma.masked_invalid(values), cmap=colours,
                         shading='flat')
    mesh.set_gid('values')
    fig.colorbar(mesh, ax=ax, label=value_label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    return fig


@matplotlib.rc_context(STYLE)
def steady_lift(params: Params, omega_max: float = 40.0,
                marks: Sequence[float] = (10.0, 20.0)) -> Figure:
    """
    Return the steady lift speed at the casing against omega in [0, omega_max] (rad/s).

    One line per blade type (gids 'closed blade', 'open blade'; design.steady), omega_cr as a
    dashed vertical line (gids 'closed cr', 'open cr'), and dots at the blade speeds ``marks``.

    """
    omegas = np.linspace(0.0, omega_max, 801)
    blade, part = params.blade, params.particle
    fig = _figure(1, 1, f'Steady lift at the casing: R = {blade.outer_radius:g} m, '
                        f'$\\beta$ = {blade.helix_angle_deg:g}°, inner radius '
                        f'{blade.inner_radius:g} m, $f_1$ = {part.friction:g}, '
                        f'$f_2$ = {part.f_casing:g}', width=1.6)
    ax = fig.add_subplot(1, 1, 1, label='steady lift')
    for (kind, (speeds, omega_cr)), colour in zip(
            steady.lift_speed_curves(params, omegas).items(), ('tab:blue', 'tab:orange')):
        ax.plot(omegas, speeds, color=colour, label=f'{kind} blade', gid=f'{kind} blade')
        ax.axvline(omega_cr, color=colour, linestyle='--', linewidth=0.8, gid=f'{kind} cr',
                   label=f'{kind}: $\\omega_{{cr}}$ = {omega_cr:.3f} rad/s')
        typed = params.with_values(helicoid_type=kind)
        ax.plot(marks, [steady.steady_state(typed, w).lift_speed for w in marks], 'o',
                color=colour, markersize=4)
    ax.set_xlabel('blade speed $\\omega$, rad/s')
    ax.set_ylabel('steady lift speed, m/s')
    ax.legend(loc='upper left')
    return fig


@matplotlib.rc_context(STYLE)
def tilt_curves(params: Params, curves: Mapping[str, np.ndarray], omegas: Sequence[float]
                ) -> Figure:
    """
    Return omega_cr and the mean axial speed against the axis tilt (design.periodic).

    ``curves`` is design.periodic.tilt_curves of the blade speeds ``omegas`` (rad/s). Two
    panels (labels 'critical speed', 'axial speed'): omega_cr, below and from the resting
    tilt (gids 'critical speed', 'critical speed resting'), that tilt dotted (gid 'resting
    tilt'), and one line of the periodic state's mean axial speed per blade speed (gids
    'axial w rad/s').

    """
    blade, part = params.blade, params.particle
    fig = _figure(1, 2, f'An inclined screw: {blade.helicoid_type} blade, R = '
                        f'{blade.outer_radius:g} m, $\\beta$ = {blade.helix_angle_deg:g}°, '
                        f'$f_1$ = {part.friction:g}, $f_2$ = {part.f_casing:g}')
    tilts = curves['tilt_deg']
    ax = fig.add_subplot(1, 2, 1, label='critical speed')
    rest = curves['resting_tilt']
    below = ~(tilts >= rest)  # the curve jumps to 0 at the resting tilt: not joined across
    for part, gid in ((below, 'critical speed'), (~below, 'critical speed resting')):
        ax.plot(tilts[part], curves['critical_speed'][part], 'o-', color='tab:blue',
                markersize=3, gid=gid)
    if np.isfinite(rest):
        ax.axvline(rest, color='grey', linestyle=':', gid='resting tilt',
                   label=f'rests at the bottom from {rest:.2f}°')
        ax.legend(loc='upper right')
    ax.set_xlabel('axis tilt from the vertical $\\gamma$, deg')
    ax.set_ylabel('critical speed $\\omega_{cr}$, rad/s')
    ax = fig.add_subplot(1, 2, 2, label='axial speed')
    for omega, speeds in zip(omegas, curves['mean_axial_speed']):
        ax.plot(tilts, speeds, 'o-', markersize=3, gid=f'axial {omega:g} rad/s',
                label=f'$\\omega$ = {omega:g} rad/s')
    ax.set_xlabel('axis tilt from the vertical $\\gamma$, deg')
    ax.set_ylabel('mean axial speed at the casing, m/s')
    ax.legend(loc='upper left')
    return fig


@matplotlib.rc_context(STYLE)
def design_curves(params: Params, curves: Mapping[str, np.ndarray], target: float,
                  target_label: str) -> Figure:
    """
    Return power, efficiency and throughput at the steady state against omega (rad/s).

    On a tilted screw at the periodic state (means over a revolution, design/inclined.py).

    ``curves`` maps 'omega' (rad/s) and names of design.throughput.figures to arrays over it;
    three panels (labels 'power', 'efficiency', 'throughput'), lines with gids of those
    names, and the target speed as a vertical line in each (gid 'target').

    """
    blade, part, bulk = params.blade, params.particle, params.bulk
    state = ('Steady state' if blade.axis_tilt_deg == 0.0 else
             f'Periodic state, axis tilted {blade.axis_tilt_deg:g}°,')
    fig = _figure(3, 1, f'{state} at the casing: {blade.helicoid_type} blade, R = '
                        f'{blade.outer_radius:g} m, $\\beta$ = {blade.helix_angle_deg:g}°, '
                        f'$f_1$ = {part.friction:g}, $f_2$ = {part.f_casing:g}; fill '
                        f'{bulk.fill_factor:g}, {bulk.bulk_density:g} kg/m³',
                  width=1.6, height=2.4)
    omega = curves['omega']
    panels = (('power', 'power per unit mass, W/kg',
               ('blade_power', 'lift_power', 'blade_friction_power', 'casing_friction_power')),
              ('efficiency', 'efficiency', ('lift_efficiency', 'volumetric_efficiency')),
              ('throughput', 'mass flow, t/h', ('mass_flow',)))
    for row, (label, ylabel, names) in enumerate(panels, start=1):
        ax = fig.add_subplot(3, 1, row, label=label)
        for name in names:
            ax.plot(omega, curves[name], label=name.replace('_', ' '), gid=name)
        ax.axvline(target, color='k', linestyle='--', linewidth=0.8, gid='target',
                   label=target_label)
        ax.set_ylabel(ylabel)
        ax.legend(loc='best')
    ax.set_xlabel('blade speed $\\omega$, rad/s')
    return fig


@matplotlib.rc_context(STYLE)
def fit_comparison(panels: Sequence[Mapping[str, object]], title: str = '') -> Figure:
    """
    Return data against the fitted model, one panel per entry of ``panels``.

    Each entry: 'label' (the panel's axes label), 'xlabel', 'ylabel', 'x' and 'data' (the
    measurements, drawn as dots, gid 'data'), 'model_x' and 'model' (the fitted model, a
    line, gid 'model').

    """
    fig = _figure(len(panels), 1, title, width=1.6)
    for row, panel in enumerate(panels, start=1):
        ax = fig.add_subplot(len(panels), 1, row, label=panel['label'])
        ax.plot(panel['x'], panel['data'], 'o', markersize=3, label='data', gid='data')
        ax.plot(panel['model_x'], panel['model'], label='fitted model', gid='model')
        ax.set_xlabel(panel['xlabel'])
        ax.set_ylabel(panel['ylabel'])
        ax.legend(loc='best')
    return fig


# Panels.

def draw_path_on_blade(ax, runs: Runs, blade: Blade, styles: Styles = None) -> None:
    """Draw each run's path on the blade from above (eq. 1, m) and the blade's edges."""
    for label, columns in runs.items():
        ax.plot(*path_on_blade(blade, columns), label=label, gid=label,
                **_style(styles, label))
        ax.plot(*path_on_blade(blade, _first(columns)), 'o', color='k', markersize=3)
    draw_edges(ax, blade)
    _plan_axes(ax, 'X (blade frame), m', 'Y (blade frame), m')


def draw_edges(ax, blade: Blade) -> None:
    """Draw the blade's edges from above: the shaft or the hole, and R (the casing)."""
    inner = blade.inner_radius
    if inner > 0.0 and blade.helicoid_type == 'closed':
        ax.add_patch(Circle((0.0, 0.0), inner, facecolor='lightgray', edgecolor='k',
                            linewidth=0.8, label=f'shaft, {inner:g} m'))
    elif inner > 0.0:
        ax.add_patch(Circle((0.0, 0.0), inner, facecolor='none', edgecolor='k', hatch='///',
                            linewidth=0.8, label=f'hole, r = {inner:g} m'))
    style = '-' if blade.casing else '--'
    name = 'casing' if blade.casing else 'R (no casing)'
    ax.add_patch(Circle((0.0, 0.0), blade.outer_radius, facecolor='none', edgecolor='k',
                        linestyle=style, linewidth=1.0,
                        label=f'{name}, R = {blade.outer_radius:g} m'))
    ax.legend(loc='best')


def draw_series(ax, runs: Runs, column: str, ylabel: str, styles: Styles = None) -> None:
    """Draw one column (see CSV_COLUMNS) of each run against t (s)."""
    for label, columns in runs.items():
        ax.plot(_f(columns['t']), _f(columns[column]), label=label, gid=label,
                **_style(styles, label))
    ax.set_xlabel('time t, s')
    ax.set_ylabel(ylabel)
    ax.legend()


def draw_phase_bands(ax, runs: Runs) -> None:
    """
    Draw the phases of each run as coloured spans over time, one row per run (first on top).

    Each span is a Rectangle with gid ``run/phase``; a phase held only at the end (a terminal
    one, zero length) is a diamond at its time.

    """
    spans = {label: phase_spans(c['t'], c['phase']) for label, c in runs.items()}
    seen = list(dict.fromkeys(s[2] for run in spans.values() for s in run))
    colours = phase_colours(seen)
    for row, (label, run) in enumerate(spans.items()):
        y = len(spans) - 1 - row
        for t0, t1, phase in run:
            if t1 > t0:
                ax.add_patch(Rectangle((t0, y - 0.4), t1 - t0, 0.8, color=colours[phase],
                                       gid=f'{label}/{phase}', linewidth=0))
            else:
                ax.plot([t1], [y], 'D', color=colours[phase], markersize=6,
                        markeredgecolor='k')
    ax.set_yticks(range(len(spans)), list(spans)[::-1])
    ax.set_ylim(-0.6, len(spans) - 0.4)
    starts = [s[0] for run in spans.values() for s in run]
    ends = [s[1] for run in spans.values() for s in run]
    t_max = max(ends, default=1.0)
    ax.set_xlim(min(starts + [0.0]), t_max * 1.02 if t_max > 0.0 else 1.0)
    ax.set_xlabel('time t, s')
    ax.grid(False, axis='y')
    ax.legend(handles=[Patch(color=colours[p], label=p) for p in seen] or
              [Line2D([], [], label='no data')], loc='upper left', bbox_to_anchor=(1.0, 1.0))


# Helpers.

def _figure(rows: int, cols: int, title: str, width: float = 1.0,
            height: Optional[float] = None) -> Figure:
    size = (PANEL_SIZE[0] * cols * width, PANEL_SIZE[1] * (rows if height is None else height))
    fig = Figure(figsize=size, dpi=DPI, layout='constrained')
    FigureCanvasAgg(fig)
    if title:
        fig.suptitle(title)
    return fig


def _plan_axes(ax, xlabel: str, ylabel: str) -> None:
    ax.set_aspect('equal', adjustable='datalim')
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.autoscale_view()


def _draw_circles_3d(ax, blade: Blade) -> None:
    """Draw the inner and outer circles at z = 0, for orientation."""
    angle = np.linspace(0.0, 2.0 * np.pi, 121)
    for radius, style in ((blade.inner_radius, ':'), (blade.outer_radius, '--')):
        if radius > 0.0:
            ax.plot(radius * np.cos(angle), radius * np.sin(angle), np.zeros_like(angle),
                    style, color='k', linewidth=0.8)


def _style(styles: Styles, label: str) -> dict:
    return dict(styles.get(label, {})) if styles else {}


def _first(columns: Columns) -> dict:
    return {name: np.asarray(columns[name])[:1] for name in ('u', 'alpha')}


def _f(values) -> np.ndarray:
    return np.asarray(values, dtype=float)


def _edges(centres: np.ndarray) -> np.ndarray:
    """Return cell edges around increasing centres (half-way between, mirrored at the ends)."""
    if centres.size == 1:
        return np.array([centres[0] - 0.5, centres[0] + 0.5])
    mid = 0.5 * (centres[1:] + centres[:-1])
    return np.concatenate([[2 * centres[0] - mid[0]], mid, [2 * centres[-1] - mid[-1]]])
