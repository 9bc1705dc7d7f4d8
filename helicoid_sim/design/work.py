"""
The work of each kind over a run, per unit mass, and the energy balance it must close.

Integrating the power columns of design/power.py over time gives the blade's work and where it
went; by the balance of power.py, over a run from t0 to t1

    W_blade + W_impulses = Delta KE + g Delta z + W_blade friction + W_casing friction
                           + impact losses

with the impact losses those the event log reports (Event.energy_lost of the at_casing and
landing events: the kinetic energy of the relative velocity removed there). The blade moves
while it strikes: its impulse m dw (dw the jump of the relative velocity, normal to the
part kept) does the work W_impulses = m v_b . dw on the grain, of which energy_lost is
dissipated and the rest raises the absolute kinetic energy (v+ and v- the velocities after
and before, v = v_b + w: 1/2 |v+|^2 - 1/2 |v-|^2 = v_b . dw - (1/2 |w-|^2 - 1/2 |w+|^2)). With
|dw| = sqrt(2 energy_lost / m) and its direction e, v_b . e is (impulse_work):

- landing on the blade (stage 1): e = n, the upward normal (the grain comes from above):
  omega p u / sqrt(p^2 + u^2) (power.py);
- landing on the edge from the casing wall: e = (p e_psi + R e_z) / L, normal to P_a in the
  wall: omega p R / L;
- at_casing from the blade: dw = -u' (e_u - r P_a / L^2), u' > 0 (casing.entry_alpha_dot):
  omega r p^2 / (L sqrt(L^2 - r^2)); 0 on a closed blade;
- at_casing from a flight, onto the wall alone: 0 (the casing is still).

Within a segment between consecutive events the integrand is smooth, so Gauss-Legendre
quadrature on sub-intervals of each segment reaches the integrator's tolerance; across an
event it would not (the power jumps). The reversals of alpha' on the edge are breaks too
(reversal_times).

A stick is no impact, but the engine stops a relative speed below rhs.STOP_SPEED
(1e-7 m/s) there, which changes the absolute kinetic energy by up to rho omega STOP_SPEED
(J/kg) unreported: the residual of a run with a stick at a turning blade is of that size.

"""

from dataclasses import asdict, dataclass
import math
import sys

import numpy as np
from scipy.optimize import brentq

from .power import add_power_columns
from ..core.one_particle import Simulator
from ..core.params import Params
from ..core.results import CARRIED, LIFTING, ON_CASING, SLIDING

GAUSS_NODES = 8  # per sub-interval: exact for polynomials up to degree 15
MAX_INTERVAL = 1e-3  # s, the longest sub-interval of a segment


@dataclass(frozen=True)
class Work:
    """
    Work and energy over a run, per unit mass of grain, J/kg.

    Attributes
    ----------
    t_start, t_end : the run's first and last time, s (t_end: a terminal event's time if one
        ended it).
    blade : the blade's work, the integral of omega tau.
    lift : the integral of g v_z (equal to potential_change: a check of the quadrature).
    blade_friction, casing_friction : the work dissipated by friction on each surface.
    kinetic_change, potential_change : 1/2 |v|^2 and g z at t_end less those at t_start.
    impact_losses : the energy_lost of the events in (t_start, t_end], over the mass.
    blade_impulses : the work of the blade's impulses at those events (impulse_work).

    """

    t_start: float
    t_end: float
    blade: float
    lift: float
    blade_friction: float
    casing_friction: float
    kinetic_change: float
    potential_change: float
    impact_losses: float
    blade_impulses: float

    @property
    def residual(self) -> float:
        """Return the blade's work less everything it went into, J/kg (0 when it closes)."""
        spent = (self.kinetic_change + self.potential_change + self.blade_friction +
                 self.casing_friction + self.impact_losses)
        return self.blade + self.blade_impulses - spent

    @property
    def scale(self) -> float:
        """Return the sum of the sizes of the terms, J/kg: what the residual is small against."""
        return (abs(self.blade) + abs(self.blade_impulses) + abs(self.kinetic_change) +
                abs(self.potential_change) + self.blade_friction + self.casing_friction +
                self.impact_losses)

    def as_dict(self) -> dict:
        """Return the terms, the residual and the scale as a dict (for JSON)."""
        return dict(asdict(self), residual=self.residual, scale=self.scale)


def quadrature_times(breaks, nodes: int = GAUSS_NODES, max_interval: float = MAX_INTERVAL):
    """
    Return (times, weights) (s, s) of Gauss-Legendre rules on the segments between breaks.

    Each segment [breaks[i], breaks[i + 1]] is cut into equal sub-intervals of at most
    max_interval, each with ``nodes`` nodes strictly inside it.

    """
    x, w = np.polynomial.legendre.leggauss(nodes)
    times, weights = [], []
    for a, b in zip(breaks[:-1], breaks[1:]):
        if b <= a:
            continue
        pieces = max(1, math.ceil((b - a) / max_interval))
        edges = np.linspace(a, b, pieces + 1)
        half = 0.5 * np.diff(edges)[:, None]
        times.append((0.5 * (edges[:-1] + edges[1:])[:, None] + half * x).ravel())
        weights.append((half * w).ravel())
    if not times:
        return np.zeros(0), np.zeros(0)
    return np.concatenate(times), np.concatenate(weights)


def run_work(params: Params, t_end: float, nodes: int = GAUSS_NODES,
             max_interval: float = MAX_INTERVAL) -> Work:
    """
    Return the Work of a run of params from 0 to t_end (s) (or to a terminal event).

    Runs the Simulator, which is deterministic, more than once: first for the event times
    and the reversals (reversal_times), then with output times at the quadrature nodes of
    the segments between them, and 0 and the end.

    """
    coarse = np.append(np.arange(0.0, t_end, max_interval), t_end)
    first = Simulator(params).run(t_end, coarse)
    t_stop = float(first.column('t')[-1])
    inside = {e.t for e in first.events if 0.0 < e.t < t_stop}
    breaks = sorted({0.0, t_stop} | inside | set(reversal_times(params, first)))
    times, weights = quadrature_times(breaks, nodes, max_interval)
    t_eval = np.concatenate(([0.0], times, [t_stop]))
    run = Simulator(params).run(t_end, t_eval)
    if len(run) != len(t_eval) or [e.t for e in run.events] != [e.t for e in first.events]:
        raise RuntimeError('the second run differs from the first: the engine is expected '
                           'to be deterministic')
    return _work(params, run, weights)


def reversal_times(params: Params, run) -> list:
    """
    Return the times (s) at which alpha' changes sign while sliding, between run's samples.

    Where it slides through alpha' = 0 on the edge the blade's friction reverses, and the
    power jumps, with no event in the log (the engine starts a new segment of the same
    phase). Found by root finding on alpha'(t) over fresh runs. A sign change of alpha'
    while the relative speed stays positive (stage 1) is a harmless extra break. Not found:
    a stage-1 stop that slides on from rest without a stick (no event either); the kink of
    the power there limits the quadrature's accuracy in that sub-interval.

    """
    t, phase = run.column('t'), run.column('phase')
    a_dot = run.column('alpha_dot')
    sliding = np.isin(phase, (SLIDING, LIFTING))
    change = (np.sign(a_dot[:-1]) * np.sign(a_dot[1:]) < 0.0) & sliding[:-1] & sliding[1:]

    def a_dot_at(time):
        return _alpha_dot_at(params, time)

    return [brentq(a_dot_at, t[i], t[i + 1], xtol=1e-15, rtol=4.0 * sys.float_info.epsilon)
            for i in np.nonzero(change)[0]]


def _alpha_dot_at(params: Params, t: float) -> float:
    """Return alpha' (rad/s) at time t (s) of a fresh run of params."""
    return float(Simulator(params).run(t, [t]).column('alpha_dot')[-1])


def quadrature_sum(weights, values) -> float:
    """
    Return sum(weights * values), correctly rounded.

    Not weights @ values: BLAS splits a long dot product between its threads, so its last bit
    depends on how many it has, and a summary would differ from one machine to the next.

    """
    return math.fsum(np.asarray(weights) * np.asarray(values))


def _work(params: Params, run, weights) -> Work:
    """Return the Work of run, whose rows are t0, the quadrature nodes (weights, s), t1."""
    inner = add_power_columns({name: column[1:-1] for name, column in run.columns.items()},
                              params)
    cols = run.columns
    speed2 = cols['vx'] ** 2 + cols['vy'] ** 2 + cols['vz'] ** 2
    t0, t1 = float(cols['t'][0]), float(cols['t'][-1])
    impacts = [e for e in run.events if t0 < e.t <= t1]
    mass = params.particle.mass
    return Work(
        t_start=t0, t_end=t1,
        blade=quadrature_sum(weights, inner['blade_power']),
        lift=quadrature_sum(weights, inner['lift_power']),
        blade_friction=quadrature_sum(weights, inner['blade_friction_power']),
        casing_friction=quadrature_sum(weights, inner['casing_friction_power']),
        kinetic_change=float(0.5 * (speed2[-1] - speed2[0])),
        potential_change=float(params.particle.gravity * (cols['z'][-1] - cols['z'][0])),
        impact_losses=sum(e.energy_lost for e in impacts) / mass,
        blade_impulses=sum(impulse_work(e, params) for e in impacts))


def impulse_work(event, params: Params) -> float:
    """
    Return the work (J/kg) of the blade's impulse at an event: |dw| v_b . e (module docstring).

    0 for events without an impact (energy_lost 0).

    """
    if event.energy_lost <= 0.0:
        return 0.0
    blade, omega = params.blade, params.omega
    jump = math.sqrt(2.0 * event.energy_lost / params.particle.mass)
    p, r, u = blade.p, blade.r, event.sample.u
    length = math.hypot(blade.outer_radius, p)
    if event.type == 'at_casing' and event.sample.phase == ON_CASING:
        return 0.0
    if event.type == 'at_casing':
        return jump * omega * r * p * p / (length * math.sqrt(length * length - r * r))
    if event.sample.phase in (LIFTING, CARRIED):  # onto the edge, from the casing wall
        return jump * omega * p * blade.outer_radius / length
    return jump * omega * p * u / math.hypot(p, u)
