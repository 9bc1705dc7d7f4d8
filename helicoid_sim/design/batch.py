"""
The steady state and design figures of many members at once: numpy over the members.

The same answers as steady.steady_state and throughput.figures, member by member, for a sweep's
thousands of members without a Python step per member. Those single-member functions stay
the readable reference; a test holds these to them (test/design/test_design_batch.py).

``Designs`` holds the members' parameters as arrays, shaped as Params is (``blade``,
``particle``, ``bulk``, ``omega``, ``shaft_radius``), so that the functions of power.py and
casing.py, which are plain numpy arithmetic, run on all members at once unchanged. What
steady.py decides with branches and brentq is done here with masks over the members and
``brentq_many``, which takes brentq's steps for every member together.

"""

from dataclasses import dataclass
import math
import sys
from types import SimpleNamespace
from typing import Mapping, Sequence

import numpy as np

from . import steady
from .power import add_power_columns, POWER_COLUMNS
from .throughput import SECONDS_PER_HOUR
from ..core import casing
from ..core.params import Params
from ..core.results import CARRIED, LIFTING

# The fields of steady.SteadyState that are numbers, in its order.
STATE_FIELDS = ('angular_velocity', 'alpha_dot', 'lift_speed', 'climb_angle',
                'normal_force', 'casing_force')
# What Designs needs of a member, by flat parameter name.
NAMES = ('helicoid_type', 'inner_radius', 'outer_radius', 'helix_angle_deg', 'omega',
         'friction', 'static_friction', 'casing_friction', 'gravity', 'mass',
         'bulk_density', 'fill_factor', 'shaft_diameter', 'axis_tilt_deg')


@dataclass(frozen=True)
class Designs:
    """
    The parameters of n members as arrays of length n, with the attributes Params has.

    Attributes
    ----------
    blade : outer_radius R (m), r (m), p (m/rad), beta (rad), as Blade has them.
    particle : mass (kg), friction, f_static, f_casing, gravity (m/s^2), as Particle.
    bulk : bulk_density (kg/m^3), fill_factor, as Bulk.
    omega : the blade speed, rad/s.
    shaft_radius : the inner edge of the conveyed annulus, m (Params.shaft_radius).

    """

    blade: SimpleNamespace
    particle: SimpleNamespace
    bulk: SimpleNamespace
    omega: np.ndarray
    shaft_radius: np.ndarray

    def __len__(self) -> int:
        """Return the number of members."""
        return len(self.omega)

    def take(self, index) -> 'Designs':
        """Return the members index (an index array or a boolean mask)."""
        def part(group):
            return SimpleNamespace(**{k: v[index] for k, v in vars(group).items()})
        return Designs(part(self.blade), part(self.particle), part(self.bulk),
                       self.omega[index], self.shaft_radius[index])


def designs_from_values(base: Params, values: Mapping[str, Sequence] = None) -> Designs:
    """
    Return Designs: base with the flat-named values (each a scalar or one per member).

    The values are taken as valid (a sweep has checked them, core.members_from_values);
    the derived ones are computed as Blade, Particle and Params compute them.

    """
    values = dict(values or {})
    flat = base.flat()
    n = max([np.size(v) for v in values.values()] + [1])
    cols = {name: np.broadcast_to(np.asarray(values.get(name, flat[name])), (n,))
            for name in NAMES}
    num = {name: col.astype(float) for name, col in cols.items() if name != 'helicoid_type'}
    outer, inner = num['outer_radius'], num['inner_radius']
    beta = np.radians(num['helix_angle_deg'])
    friction = num['friction']
    blade = SimpleNamespace(outer_radius=outer, beta=beta, p=outer * np.tan(beta),
                            r=np.where(cols['helicoid_type'] == 'open', inner, 0.0),
                            tilt=np.radians(num['axis_tilt_deg']))
    particle = SimpleNamespace(
        mass=num['mass'], friction=friction, gravity=num['gravity'],
        f_static=np.where(num['static_friction'] < 0.0, friction, num['static_friction']),
        f_casing=np.where(num['casing_friction'] < 0.0, friction, num['casing_friction']))
    bulk = SimpleNamespace(bulk_density=num['bulk_density'], fill_factor=num['fill_factor'])
    diameter = num['shaft_diameter']
    return Designs(blade, particle, bulk, num['omega'],
                   np.where(diameter < 0.0, inner, 0.5 * diameter))


def designs_from_params(params: Sequence[Params]) -> Designs:
    """Return Designs for a sequence of Params, one member each."""
    flats = [p.flat() for p in params]
    return designs_from_values(params[0], {name: [f[name] for f in flats] for name in NAMES})


def brentq_many(f, a, b, xtol: float, rtol: float, maxiter: int):
    """
    Return the roots in [a, b] of f for many members: scipy.optimize.brentq, step for step.

    f(x, index) returns the function's values at x for the members index. a and b are arrays
    with f of opposite signs at the ends. The steps are those of scipy's brentq (its C code,
    Charles Harris's brentq.c), member by member, so that the roots are brentq's. A member not
    converged in maxiter steps raises RuntimeError, a nan value ValueError, as brentq does.

    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    index = np.arange(a.size)
    xpre, xcur = a.copy(), b.copy()
    fpre, fcur = _finite(f(xpre, index)), _finite(f(xcur, index))
    if (fpre * fcur > 0.0).any():
        raise ValueError('f(a) and f(b) must have different signs')
    root = np.where(fpre == 0.0, xpre, np.where(fcur == 0.0, xcur, np.nan))
    keep = np.isnan(root)
    index, xpre, xcur, fpre, fcur = (v[keep] for v in (index, xpre, xcur, fpre, fcur))
    xblk, fblk, spre, scur = (np.zeros(index.size) for _ in range(4))
    for _ in range(maxiter):
        if not index.size:
            return root
        flip = (fpre != 0.0) & (fcur != 0.0) & (np.signbit(fpre) != np.signbit(fcur))
        xblk, fblk = np.where(flip, xpre, xblk), np.where(flip, fpre, fblk)
        spre, scur = np.where(flip, xcur - xpre, spre), np.where(flip, xcur - xpre, scur)
        swap = np.abs(fblk) < np.abs(fcur)
        xpre, fpre = np.where(swap, xcur, xpre), np.where(swap, fcur, fpre)
        xcur, fcur = np.where(swap, xblk, xcur), np.where(swap, fblk, fcur)
        xblk, fblk = np.where(swap, xpre, xblk), np.where(swap, fpre, fblk)
        delta = (xtol + rtol * np.abs(xcur)) / 2
        sbis = (xblk - xcur) / 2
        done = (fcur == 0.0) | (np.abs(sbis) < delta)
        root[index[done]] = xcur[done]
        go = ~done
        index, xpre, xcur, xblk, fpre, fcur, fblk, spre, scur, delta, sbis = (
            v[go] for v in (index, xpre, xcur, xblk, fpre, fcur, fblk, spre, scur, delta,
                            sbis))
        spre, scur = _brent_step(xpre, xcur, xblk, fpre, fcur, fblk, spre, scur, delta, sbis)
        xpre, fpre = xcur, fcur
        xcur = xcur + np.where(np.abs(scur) > delta, scur, np.where(sbis > 0, delta, -delta))
        if index.size:
            fcur = _finite(f(xcur, index))
    if index.size:
        raise RuntimeError(f'brentq_many: {index.size} roots not converged in {maxiter} '
                           'iterations')
    return root


def _brent_step(xpre, xcur, xblk, fpre, fcur, fblk, spre, scur, delta, sbis):
    """Return the new (spre, scur) of brentq's step: interpolation, or else bisection."""
    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
        interpolated = -fcur * (xcur - xpre) / (fcur - fpre)
        dpre = (fpre - fcur) / (xpre - xcur)
        dblk = (fblk - fcur) / (xblk - xcur)
        extrapolated = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
    stry = np.where(xpre == xblk, interpolated, extrapolated)
    tried = (np.abs(spre) > delta) & (np.abs(fcur) < np.abs(fpre))
    limit = 3 * np.abs(sbis) - delta
    short = tried & (2 * np.abs(stry) < np.where(np.abs(spre) < limit, np.abs(spre), limit))
    return np.where(short, scur, sbis), np.where(short, stry, sbis)


def _finite(values):
    if np.isnan(values).any():
        raise ValueError('the function value is NaN; failing to solve')
    return values


def _edge_speed(d: Designs, s1: float, f1) -> np.ndarray:
    """Return steady._edge_speed of each member (rad/s): inf, nan, 0 or the root of omega^2."""
    a1, a2, k = steady.edge_coefficients(d, s1, f1)
    f2, g = d.particle.f_casing, d.particle.gravity
    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):  # inf as in Python
        square = g * (a1 - f2 * k) / (d.blade.outer_radius * a2) / f2
        root = np.sqrt(np.where(square > 0.0, square, 0.0))
    below = 0.0 if s1 > 0.0 else math.nan
    never = math.inf if s1 > 0.0 else math.nan
    return np.where((f2 <= 0.0) | (a2 <= 0.0), never, np.where(square > 0.0, root, below))


def critical_speed(d: Designs) -> np.ndarray:
    """Return omega_cr (rad/s) of each member (steady.critical_speed)."""
    return _edge_speed(d, 1.0, d.particle.friction)


def _carried(d: Designs, omega, f2):
    """Return casing.carried of each member at omega (rad/s) with casing friction f2."""
    n1, _, hold = casing.holding_forces(d.blade, omega, f2, d.particle.gravity)
    return (n1 > 0.0) & (np.abs(hold) <= d.particle.f_static * n1)


def co_rotation_band(d: Designs):
    """Return (low, high) (rad/s) of each member (steady.co_rotation_band)."""
    part, n = d.particle, len(d)
    f_s, f2 = part.f_static, part.f_casing
    ones, zeros = np.ones(n), np.zeros(n)
    inconsistent = casing.painleve_margin(zeros, d.blade, ones, f2) <= 0.0
    low, high = _edge_speed(d, -1.0, f_s), _edge_speed(d, 1.0, f_s)
    held_free = _carried(d, ones, zeros)  # without casing friction
    held_still = _carried(d, zeros, f2)
    nan, inf = math.nan, math.inf
    band = [(inconsistent, nan, nan),
            ((f2 <= 0.0) & held_free, 0.0, inf), (f2 <= 0.0, nan, nan),
            ((high == 0.0) & held_still, 0.0, 0.0), (high == 0.0, nan, nan),
            (True, np.where(np.isnan(low), 0.0, low), high)]
    return (np.select([c for c, _, _ in band], [np.broadcast_to(lo, n) for _, lo, _ in band]),
            np.select([c for c, _, _ in band], [np.broadcast_to(hi, n) for _, _, hi in band]))


def _state_of_gamma(d: Designs, gamma, s1: float):
    """Return (omega, Omega, N1/m, N2/m) of each member at climb angle gamma (rad)."""
    a1, a2, k = steady.edge_coefficients(d, s1, d.particle.friction)
    g, f2 = d.particle.gravity, d.particle.f_casing
    big_r, p = d.blade.outer_radius, d.blade.p
    cos = np.cos(gamma)
    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
        n1 = g * cos / (a2 * cos - a1 * np.sin(gamma))
        n2 = n1 * a1 / (f2 * cos)
        square = n2 - k * n1
        big_omega = np.sqrt(np.where(0.0 > square, 0.0, square) / big_r)  # Python's max
        return big_omega * (1.0 + big_r * np.tan(gamma) / p), big_omega, n1, n2


def climb_range(d: Designs, s1: float):
    """Return the arrays (lo, hi) of steady.climb_range of each member (rad)."""
    if s1 < 0.0:
        return -d.blade.beta, np.zeros(len(d))
    a1, a2, _ = steady.edge_coefficients(d, 1.0, d.particle.friction)
    return np.zeros(len(d)), np.where(a1 > 0.0, np.arctan2(a2, a1), 0.5 * math.pi)


def steady_states(d: Designs) -> dict:
    """
    Return the steady state of each member at its omega, as steady.steady_state gives it.

    {'regime': object array of the regime names, then each of STATE_FIELDS: an array}.

    """
    n = len(d)
    out = {name: np.full(n, math.nan) for name in STATE_FIELDS}
    regime = np.full(n, steady.NONE, dtype=object)
    part, omega = d.particle, d.omega
    f2 = part.f_casing
    low_s, high_s = co_rotation_band(d)
    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
        n1, n2, _ = casing.holding_forces(d.blade, omega, f2, part.gravity)
        held = (omega >= 0.0) & (_carried(d, omega, f2) | (
            (omega > 0.0) & (low_s <= omega) & (omega <= high_s)))
        _put(out, regime, held, steady.CARRIED,
             (omega, 0.0, 0.0, 0.0, part.mass * n1, part.mass * n2))
        free = (omega >= 0.0) & ~held & (f2 > 0.0)
        high, low = critical_speed(d), _edge_speed(d, -1.0, part.friction)
        lifting = free & (omega >= high)
        flat = lifting & (d.blade.p == 0.0)
        with np.errstate(invalid='ignore', over='ignore'):  # used where high is finite
            _, n1, n2 = casing.contact_forces(omega - high, d.blade, omega, part.friction, f2,
                                              part.gravity, 1.0)
        _put(out, regime, flat, steady.LIFTING,
             (high, omega - high, 0.0, 0.0, part.mass * n1, part.mass * n2))
    weightless = lifting & ~flat & (part.gravity == 0.0)
    _weightless(d, weightless, out, regime)
    _sliding(d, lifting & ~flat & ~weightless, 1.0, steady.LIFTING, out, regime)
    descending = free & ~lifting & ~np.isnan(low) & (omega <= low)
    _sliding(d, descending, -1.0, steady.DESCENDING, out, regime)
    out['regime'] = regime
    return out


def _put(out, regime, where, name, values):
    """Set the members where (a mask) to regime name, with the STATE_FIELDS values there."""
    regime[where] = name
    for field, value in zip(STATE_FIELDS, values):
        out[field][where] = np.broadcast_to(value, where.shape)[where]


def _weightless(d: Designs, where, out, regime):
    """Put the steady lift without gravity of the members where (steady._weightless)."""
    part, blade, omega = d.particle, d.blade, d.omega
    a1, _, k = steady.edge_coefficients(d, 1.0, part.friction)
    gamma, f2 = climb_range(d, 1.0)[1], part.f_casing
    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
        grip = a1 / (f2 * np.cos(gamma)) - k  # R Omega^2 / N1
        big_omega = omega / (1.0 + blade.outer_radius * np.tan(gamma) / blade.p)
        n1 = blade.outer_radius * big_omega ** 2 / grip
        values = (big_omega, omega - big_omega, blade.p * (omega - big_omega), gamma,
                  part.mass * n1, part.mass * n1 * a1 / (f2 * np.cos(gamma)))
    _put(out, regime, where & (grip > 0.0) & (a1 > 0.0), steady.LIFTING, values)


def _sliding(d: Designs, where, s1: float, name: str, out, regime):
    """Put the steady sliding with sign s1 of the members where (steady._sliding)."""
    index = np.flatnonzero(where)
    if not index.size:
        return
    m = d.take(index)
    lo, hi = climb_range(m, s1)
    hi = hi - 1e-12 * (hi - lo) if s1 > 0.0 else hi

    def mismatch(gamma, which):
        part = m.take(which)
        return _state_of_gamma(part, gamma, s1)[0] - part.omega

    still = (m.omega == 0.0) & (s1 < 0.0)
    every = np.arange(index.size)
    with np.errstate(invalid='ignore', over='ignore'):
        at_lo, at_hi = mismatch(lo, every), mismatch(hi, every)
    unbounded = ~still & ~(np.isfinite(at_lo) & np.isfinite(at_hi))  # steady.TOO_FAST
    apart = ~still & ~unbounded & (np.sign(at_lo) * np.sign(at_hi) > 0.0)
    solve = np.flatnonzero(~still & ~apart & ~unbounded)
    gamma = np.where(still, lo, math.nan)
    gamma[solve] = brentq_many(lambda x, i: mismatch(x, solve[i]), lo[solve], hi[solve],
                               xtol=1e-15, rtol=4 * sys.float_info.epsilon, maxiter=200)
    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
        _, big_omega, n1, n2 = _state_of_gamma(m, gamma, s1)
    a_dot = m.omega - big_omega
    mass = m.particle.mass
    found = np.zeros(len(d), dtype=bool)
    floats = np.isfinite(big_omega) & np.isfinite(n1) & np.isfinite(n2)
    found[index] = ~apart & ~unbounded & floats
    values = (big_omega, a_dot, m.blade.p * a_dot, gamma, mass * n1, mass * n2)
    full = [np.zeros(len(d)) for _ in values]
    for column, value in zip(full, values):
        column[index] = value
    _put(out, regime, found, name, full)


def steady_columns(d: Designs, states: dict) -> dict:
    """Return the steady states as sample columns, one row a member (design.steady_columns)."""
    blade, part = d.blade, d.particle
    u_c, _, length, _ = casing.edge_terms(blade)
    n = len(d)
    carried = states['regime'] == steady.CARRIED
    with np.errstate(invalid='ignore'):
        hold = casing.holding_forces(blade, d.omega, part.f_casing, part.gravity)[2]
        friction = np.where(carried, part.mass * np.abs(hold),
                            part.friction * states['normal_force'])
    zeros, radius = np.zeros(n), blade.outer_radius
    columns = {'t': zeros, 'x': zeros, 'y': radius, 'z': zeros,
               'vx': radius * states['angular_velocity'], 'vy': zeros,
               'vz': states['lift_speed'], 'u': np.broadcast_to(u_c, n), 'alpha': zeros,
               'u_dot': zeros, 'alpha_dot': states['alpha_dot'], 'rho': radius,
               'lift_height': zeros, 'normal_force': states['normal_force'],
               'friction_force': friction,
               'relative_speed': np.abs(states['alpha_dot']) * length,
               'casing_force': states['casing_force'], 'axial_advance': zeros}
    columns = {name: np.asarray(value, dtype=float) for name, value in columns.items()}
    columns['phase'] = np.where(carried, CARRIED, LIFTING).astype(object)
    return columns


def figures(d: Designs) -> dict:
    """
    Return the design figures of each member at its steady state (throughput.figures), as arrays.

    omega, regime, the POWER_COLUMNS and FLOW_COLUMNS: nan without a steady state. A member
    with axis_tilt_deg > 0 has none (regime 'none'): its answers are the periodic state's,
    a shooting solve of some 0.05 s of CPU a member (docs/performance.md), which a sweep
    does not take; throughput.figures gives them one member at a time.

    """
    states = steady_states(d)
    states['regime'] = np.where(d.blade.tilt > 0.0, steady.NONE, states['regime'])
    with np.errstate(divide='ignore', invalid='ignore'):
        columns = add_power_columns(steady_columns(d, states), d)
    none = states['regime'] == steady.NONE
    out = {'omega': d.omega, 'regime': states['regime']}
    for name in POWER_COLUMNS:
        out[name] = columns[name] if name in ('omega_rpm', 'froude') else \
            np.where(none, math.nan, columns[name])
    lift = np.where(none, math.nan, states['lift_speed'])
    area = math.pi * (d.blade.outer_radius ** 2 - d.shaft_radius ** 2)  # annulus_area
    finite = np.isfinite(lift)
    flow = area * d.bulk.fill_factor * np.where(0.0 > lift, 0.0, lift) * SECONDS_PER_HOUR
    out.update(lift_speed=lift, volume_flow=np.where(finite, flow, math.nan),
               mass_flow=np.where(finite, flow * d.bulk.bulk_density / 1000.0, math.nan),
               drive_power_per_height=out['blade_power'] * (
                   d.bulk.bulk_density * d.bulk.fill_factor * area))
    return out


def sweep_figures(d: Designs, columns) -> dict:
    """
    Return the figures named by columns ('steady_' prefix allowed), as arrays, for a sweep.

    Members of the same parameters (to the bit) have the same figures: each is computed once
    (a sweep over the start, or over omega and anything the steady state does not depend on,
    repeats them).

    """
    arrays = [*vars(d.blade).values(), *vars(d.particle).values(), *vars(d.bulk).values(),
              d.omega, d.shaft_radius]
    rows = np.ascontiguousarray(np.column_stack(arrays), dtype=float)
    keys = rows.view(np.dtype((np.void, rows.itemsize * rows.shape[1]))).ravel()
    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    found = figures(d.take(first))
    return {name: found[name.replace('steady_', '', 1)][inverse] for name in columns}
