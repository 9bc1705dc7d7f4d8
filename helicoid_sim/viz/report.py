"""
The paper's cases on this model: our versions of its figures, and the comparison report.

The paper (Volina, Pylypaka et al. 2026) studies one compartment: inner radius 0.03 m,
R = 0.1 m, beta = 15 deg, f = 0.3, omega 0, 10, 20 rad/s, the particle at rest on the blade
0.03 m from the axis (closed: at the shaft, u0 = 0.03 m; open: at the hole's edge, u0 = 0).
``PaperRuns.compute()`` runs every case once with the core; ``figures(runs)`` draws Figs.
3-5, N(t) and the phases (matplotlib, imported only there); ``markdown(runs)`` writes the
report, every number of which comes from those runs, never typed in.

"""

from dataclasses import dataclass
import math
from typing import Dict, List, Tuple

from ..core import dynamics, Params, Simulator, Trajectory
from ..core.params import HELICOID_TYPES
from ..design import steady

PAPER = ('Volina, Pylypaka et al. (2026), "Construction of a generalized mathematical model '
         'for particle sliding on the surface of a rotating vertical straight helicoid", '
         'doi:10.15587/1729-4061.2026.352152')
# The paper's compartment (config/closed.yaml and config/open.yaml hold the same values).
COMPARTMENT = {
    'inner_radius': 0.03,     # m: shaft (closed) or hole r (open)
    'outer_radius': 0.1,      # R, m
    'helix_angle_deg': 15.0,  # beta at R
    'friction': 0.3,          # f
    'mass': 1.0,              # kg: forces in N are per kg of particle
    'gravity': 9.81,          # m/s^2
    'start_radius': 0.03,     # m from the axis, at rest relative to the blade
    'start_angle': 0.0,
    'start_u_dot': 0.0,
    'start_alpha_dot': 0.0,
}
OMEGAS = (0.0, 10.0, 20.0)      # rad/s
FIGURE_DURATION = 0.4           # s: Figs. 3 and 4 (the bounded blade; stage 1 ends by 0.33 s)
FIG5_OMEGA = 20.0               # rad/s
FIG5_DURATION = 1.0             # s
TABLE1_TIME = 0.1               # s: the time of the paper's Table 1
TABLE1_PAPER_LIFT = 0.056       # m: Table 1, closed, omega = 10 rad/s, as printed
STATIONARY_DURATION = 1.0       # s: the unbounded stationary blade, long enough to stick
DT = 1e-3                       # s between samples
FIGURE_FILES = ('fig3.png', 'fig4.png', 'fig5.png', 'normal_force.png', 'phases.png')
REPORT_FILE = 'report.md'


def case_params(helicoid_type: str, omega: float, casing: bool = True) -> Params:
    """Return the Params of one of the paper's cases (omega in rad/s)."""
    return Params.from_flat(dict(COMPARTMENT, helicoid_type=helicoid_type, omega=omega,
                                 casing=casing))


def case_label(helicoid_type: str, omega: float) -> str:
    """Return the legend label of a case, e.g. 'closed, ω = 10 rad/s'."""
    return f'{helicoid_type}, ω = {omega:g} rad/s'


def run_case(params: Params, duration: float) -> Trajectory:
    """Run params from t = 0 for duration (s), sampled every DT s (and at duration)."""
    steps = int(round(duration / DT))
    return Simulator(params).run(duration, t_eval=[i * DT for i in range(steps)] + [duration])


@dataclass(frozen=True)
class PaperRuns:
    """
    Every run the figures and the report need, keyed by (helicoid_type, omega rad/s).

    bounded: the blade with its casing, FIGURE_DURATION s (Figs. 3, 4, N(t), phases);
    table1: the unbounded blade to TABLE1_TIME s; fig5: helicoid_type -> the unbounded
    blade at FIG5_OMEGA for FIG5_DURATION s; stationary: the closed unbounded blade at
    omega 0 for STATIONARY_DURATION s.

    """

    bounded: Dict[Tuple[str, float], Trajectory]
    table1: Dict[Tuple[str, float], Trajectory]
    fig5: Dict[str, Trajectory]
    stationary: Trajectory

    @classmethod
    def compute(cls) -> 'PaperRuns':
        """Run every case with the core (a few hundred milliseconds)."""
        cases = [(kind, omega) for kind in HELICOID_TYPES for omega in OMEGAS]
        return cls(
            bounded={c: run_case(case_params(*c), FIGURE_DURATION) for c in cases},
            table1={c: run_case(case_params(*c, casing=False), TABLE1_TIME) for c in cases},
            fig5={kind: run_case(case_params(kind, FIG5_OMEGA, casing=False), FIG5_DURATION)
                  for kind in HELICOID_TYPES},
            stationary=run_case(case_params('closed', 0.0, casing=False),
                                STATIONARY_DURATION))


# Figures.

def figures(runs: PaperRuns) -> Dict[str, object]:
    """Return the figures by file name (FIGURE_FILES): matplotlib Figures."""
    from . import plotting
    blade = case_params('closed', 0.0).blade
    # One colour per omega, solid for closed and dashed for open, in every figure.
    styles = {case_label(kind, w): {'color': f'C{i}', 'linestyle': '-' if kind == 'closed'
                                    else '--'}
              for kind in HELICOID_TYPES for i, w in enumerate(OMEGAS)}
    fig = {}
    for name, kind, paper in (('fig3.png', 'closed', 'Fig. 3'), ('fig4.png', 'open', 'Fig. 4')):
        fig[name] = plotting.path_and_height(
            {case_label(kind, w): runs.bounded[(kind, w)].columns for w in OMEGAS},
            case_params(kind, 0.0).blade,
            f'{paper}: {kind} helicoid, R = {blade.outer_radius:g} m, with its casing', styles)
    fig['fig5.png'] = plotting.absolute_paths(
        {kind: runs.fig5[kind].columns for kind in HELICOID_TYPES},
        case_params('closed', FIG5_OMEGA, casing=False).blade,
        f'Fig. 5: absolute paths, ω = {FIG5_OMEGA:g} rad/s, {FIG5_DURATION:g} s, '
        'unbounded blade')
    bounded = {case_label(*c): run.columns for c, run in runs.bounded.items()}
    fig['normal_force.png'] = plotting.normal_force(
        bounded, 'Normal reaction of the blade, m = 1 kg (0 in flight)', styles)
    fig['phases.png'] = plotting.phase_bands(
        dict(bounded, **{f'{kind}, ω = {FIG5_OMEGA:g} rad/s, unbounded': run.columns
                         for kind, run in runs.fig5.items()}),
        'Phases over time')
    return fig


# The report.

def markdown(runs: PaperRuns) -> str:
    """Return the comparison report (Markdown) for the runs; figures are FIGURE_FILES."""
    parts = [_HEADER.format(paper=PAPER, **_compartment_words()),
             '## The paper against this model\n',
             _table(['the paper', 'this model', 'difference', 'why'], statements(runs)),
             _MODEL_INTRO.format(t=_s(TABLE1_TIME), duration=_s(FIGURE_DURATION)),
             _table(['case'] + [f'ω = {w:g} rad/s' for w in OMEGAS], model_rows(runs)),
             _FIGURES]
    return '\n'.join(parts)


def statements(runs: PaperRuns) -> List[List[str]]:
    """Return the rows [paper, model, difference, why] of the comparison table."""
    t = TABLE1_TIME
    closed10 = _lift(runs.table1[('closed', 10.0)])
    bound10 = _bound('closed', 10.0, t)
    rows = [[
        f'Table 1, closed, ω = 10 rad/s: lift {_m(TABLE1_PAPER_LIFT)} after {_s(t)}',
        f'{_m(closed10)}',
        f'{_m(closed10 - TABLE1_PAPER_LIFT)}',
        f'kinematic bound: from rest relative to the blade the lift after {_s(t)} is at most '
        f'p ω t = {_m(bound10)} (p = R tan β); the printed value is above it, so no particle '
        'of this model, which starts at rest on the blade, can reach it']]
    still = [_lift(runs.table1[(kind, 0.0)]) for kind in HELICOID_TYPES]
    rows.append([
        f'Table 1, ω = 0: a positive height after {_s(t)}',
        ', '.join(f'{kind} {_m(v)}' for kind, v in zip(HELICOID_TYPES, still)),
        'opposite sign',
        'on a stationary blade the energy ½V² + g z only falls (friction), so a particle '
        'starting at rest can only go down'])
    for omega in OMEGAS[1:]:
        run = runs.table1[('open', omega)]
        off, landing = _first_event(run, 'lift_off'), _first_event(run, 'landing')
        rows.append([
            f'Table 1, row 2 (printed "closed"; the open helicoid), ω = {omega:g} rad/s: '
            'integrated from u0 = 0 as if the blade could pull',
            f'N(0) = {_n(_start_normal_force("open", omega))} (m = 1 kg): '
            + (f'leaves the blade at t = {_s(off.t)}, ' if off else 'stays on the blade, ')
            + (f'lands at {_s(landing.t)}; ' if landing else '')
            + f'lift {_m(_lift(run))} after {_s(t)}',
            'a flight the paper does not have',
            'lift-off: the open blade is vertical along its inner edge, so at rest there '
            'N(0) = −m r ω² < 0; the particle flies (gravity only) and lands inelastically'])
    lift = {kind: _lift(runs.fig5[kind]) for kind in HELICOID_TYPES}
    low = {kind: _lowest(runs.fig5[kind]) for kind in HELICOID_TYPES}
    rows.append([
        f'Fig. 5 (ω = {FIG5_OMEGA:g} rad/s, {_s(FIG5_DURATION)}, unbounded): the closed '
        'helicoid lifts slightly slower than the open one',
        f'lift after {_s(FIG5_DURATION)}: closed {_m(lift["closed"])}, open '
        f'{_m(lift["open"])}',
        f'closed − open = {_m(lift["closed"] - lift["open"])}: '
        + ('the opposite order' if lift['closed'] > lift['open'] else 'the same order'),
        f'the open particle first flies off its vertical inner edge and falls (lowest '
        f'{_m(low["open"][1])} at {_s(low["open"][0])}, against {_m(low["closed"][1])} for '
        'the closed one): the paper integrates through that flight'
        if low['open'][1] < low['closed'][1] else
        f'the lowest points: open {_m(low["open"][1])}, closed {_m(low["closed"][1])}'])
    rows.append(_stationary_row(runs))
    rows.append(_casing_row())
    return rows


def _casing_row() -> List[str]:
    lifts = [(kind, w, steady.steady_state(case_params(kind, w))) for kind in HELICOID_TYPES
             for w in OMEGAS[1:]]
    critical = ', '.join(f'{kind} {_rad_s(steady.critical_speed(case_params(kind, 0.0)))}'
                         for kind in HELICOID_TYPES)
    return [
        'the paper stops where the particle meets the casing: the main lift comes after, '
        '"which requires separate studies"',
        'steady lift speed on the edge and the casing (stage 2, closed form): ' + '; '.join(
            f'{kind}, ω = {w:g} rad/s: {_speed(state.lift_speed)} ({state.regime})'
            for kind, w, state in lifts) + f'; critical speed ω_cr: {critical}',
        'not in the paper',
        'stage 2: the particle slides on the edge of the blade and on the casing at once; above '
        'ω_cr it tends to a steady lift, below it the blade carries it round without lift']


def _stationary_row(runs: PaperRuns) -> List[str]:
    stick = _first_event(runs.stationary, 'stick')
    casing = _first_event(runs.bounded[('closed', 0.0)], 'at_casing')
    blade = case_params('closed', 0.0).blade
    friction = COMPARTMENT['friction']
    where = (f'sticks at {_s(stick.t)}, ρ = {_m(stick.sample.rho)} (slope '
             f'{_deg(math.atan(blade.p / stick.sample.rho))} < friction angle '
             f'{_deg(math.atan(friction))})' if stick else
             f'does not stop within {_s(STATIONARY_DURATION)}')
    met = (f'; with the casing it reaches R first, at {_s(casing.t)}' if casing else
           f'; with the casing it does not reach R within {_s(FIGURE_DURATION)}')
    return [
        'stationary blade (ω = 0): the particle "stops after inertial motion" once the slope '
        'is below the friction angle',
        f'unbounded closed blade: {where}{met}',
        'agrees' + ('; it would stop beyond R' if stick and stick.sample.rho >
                    blade.outer_radius else ''),
        f'from rest at ρ = {_m(COMPARTMENT["start_radius"])} it overshoots ρ = p/f = '
        f'{_m(blade.p / friction)}, where the slope falls below the friction angle, before '
        'friction stops it']


def model_rows(runs: PaperRuns) -> List[List[str]]:
    """Return this model's values for every case: lift at TABLE1_TIME, bound, casing, end."""
    rows = []
    t = TABLE1_TIME
    for kind in HELICOID_TYPES:
        free = [runs.table1[(kind, w)] for w in OMEGAS]
        rows.append([f'{kind}, lift after {_s(t)} (unbounded)'] + [
            f'{_m(_lift(run))} (ρ = {_m(_last(run, "rho"))})' for run in free])
        rows.append([f'{kind}, bound p ω t at {_s(t)}'] + [
            _m(_bound(kind, w, t)) for w in OMEGAS])
        rows.append([f'{kind}, reaches the casing (event at_casing)'] + [
            _casing_words(runs.bounded[(kind, w)]) for w in OMEGAS])
        rows.append([f'{kind}, at {_s(FIGURE_DURATION)} with the casing'] + [
            _end_words(runs.bounded[(kind, w)]) for w in OMEGAS])
        params = case_params(kind, 0.0)
        rows.append([f'{kind}, steady state at the casing (ω_cr = '
                     f'{_rad_s(steady.critical_speed(params))})'] + [
            _steady_words(steady.steady_state(params, w)) for w in OMEGAS])
    return rows


def _steady_words(state) -> str:
    if math.isnan(state.lift_speed):
        return state.regime
    return f'{state.regime}, lift speed {_speed(state.lift_speed)}'


def _casing_words(run: Trajectory) -> str:
    event = _first_event(run, 'at_casing')
    if event is None:
        return f'not within {_s(FIGURE_DURATION)}'
    return f'at {_s(event.t)}, lift {_m(event.sample.lift_height)}'


def _end_words(run: Trajectory) -> str:
    phase = str(run.columns['phase'][-1])
    t_end = _last(run, 't')
    held = f' (held since {_s(t_end)})' if t_end < FIGURE_DURATION else ''
    return f'{phase}{held}, lift {_m(_last(run, "lift_height"))}'


# Values.

def _lift(run: Trajectory) -> float:
    return _last(run, 'lift_height')


def _last(run: Trajectory, name: str) -> float:
    return float(run.columns[name][-1])


def _lowest(run: Trajectory) -> Tuple[float, float]:
    """Return (t s, lift m) of the lowest sample."""
    i = int(run.columns['lift_height'].argmin())
    return float(run.columns['t'][i]), float(run.columns['lift_height'][i])


def _bound(kind: str, omega: float, t: float) -> float:
    """Return p omega t (m): the most a particle from rest relative to the blade rises in t."""
    return case_params(kind, omega).blade.p * omega * t


def _first_event(run: Trajectory, event_type: str):
    return next((e for e in run.events if e.type == event_type), None)


def _start_normal_force(kind: str, omega: float) -> float:
    """Return N (N) the blade must give at the start, at rest on it (eq. 14), mass included."""
    params = case_params(kind, omega)
    blade, start = params.blade, params.start
    y0 = (blade.u_of_rho(start.start_radius), start.start_angle, start.start_u_dot,
          start.start_alpha_dot)
    per_mass = dynamics.normal_force_per_mass(y0, blade, omega, params.particle.gravity)
    return params.particle.mass * per_mass


# Formatting: fixed decimals, so that a test can compare regenerated numbers to the
# committed ones within the rounding (one unit of the last decimal).

def _number(value: float, decimals: int) -> str:
    text = f'{value:.{decimals}f}'
    if text.startswith('-'):
        text = '−' + text[1:] if float(text) != 0.0 else text[1:]
    return text


def _m(value: float) -> str:
    return f'{_number(value, 4)} m'


def _s(value: float) -> str:
    return f'{_number(value, 3)} s'


def _n(value: float) -> str:
    return f'{_number(value, 2)} N'


def _speed(value: float) -> str:
    return f'{_number(value, 4)} m/s'


def _rad_s(value: float) -> str:
    return f'{_number(value, 3)} rad/s'


def _deg(radians: float) -> str:
    return f'{_number(math.degrees(radians), 1)}°'


def _table(header: List[str], rows: List[List[str]]) -> str:
    lines = ['| ' + ' | '.join(header) + ' |', '|' + '---|' * len(header)]
    lines += ['| ' + ' | '.join(cell.replace('|', '\\|') for cell in row) + ' |'
              for row in rows]
    return '\n'.join(lines) + '\n'


def _compartment_words() -> dict:
    c = COMPARTMENT
    return {'inner': f'{c["inner_radius"]:g} m', 'outer': f'{c["outer_radius"]:g} m',
            'beta': f'{c["helix_angle_deg"]:g}°', 'f': f'{c["friction"]:g}',
            'start': f'{c["start_radius"]:g} m', 'omegas': ', '.join(f'{w:g}' for w in OMEGAS)}


_HEADER = """# helicoid_sim against the paper

Generated by `helicoid-sim report --output docs/report` (`make docs`) from the physics core:
every value of this model below is computed when the report is made, none is typed in (the
paper's are quoted). A change of the physics changes them, and `test/viz/test_report.py` fails
until the report is made again.

The paper: {paper}.

Its compartment, used for every case here: inner radius {inner} (the shaft of the closed
helicoid, the hole of the open one), R = {outer}, β = {beta}, f = {f}, ω = {omegas} rad/s,
the particle starting at rest on the blade {start} from the axis (closed: at the shaft;
open: at the hole's edge, u0 = 0), m = 1 kg (forces in N are per kg). Where the paper's
printed statements and this model part, the reasons are misprints in the paper (its eq. 14
for α″, eqs. 3, 9 and 12, which this model corrects; Table 1's second row is labelled
"closed" but is the open helicoid), the kinematic bound p ω t on the lift, and lift-off
(N < 0), which the paper integrates through as if the blade could pull. docs/model.md gives
the corrected equations, and docs/validation.md the checks that back them.
"""

_MODEL_INTRO = """
## This model, the paper's cases

Lift is z − z0 (m). "Unbounded": no casing, the blade runs on past R (as in Fig. 5); the
bound p ω t (p = R tan β) is the most a particle starting at rest relative to the blade can
rise in t = {t}. With the casing: when the particle reaches R, then its state at {duration}
(a terminal phase is held from its time on), and the steady state it tends to on the edge and
the casing (stage 2, in closed form: `helicoid-sim steady`).
"""

_FIGURES = """
## Figures

Fig. 3, closed helicoid: a, the path on the blade seen from above with its edges (the shaft,
the casing); b, the height z(t).

![Fig. 3](fig3.png)

Fig. 4, open helicoid (the hole hatched): the particle first flies off the vertical inner
edge at ω > 0.

![Fig. 4](fig4.png)

Fig. 5, ω = 20 rad/s for 1 s on the unbounded blade, closed against open: the absolute
paths, axonometric and in plan.

![Fig. 5](fig5.png)

The normal reaction N(t) and the phases over time, which the paper does not show:

![N(t)](normal_force.png)

![phases](phases.png)
"""
