"""
Friction coefficients fitted to measurements by least squares, with their standard errors.

f1 (``friction``) and/or f2 (``casing_friction``) are estimated, every other parameter fixed,
from either

- steady lift speeds v_z at several blade speeds omega, against the closed-form steady state
  at the casing (steady.py), on a vertical screw only; or
- a recorded trajectory, positions x, y, z at times t, against Simulator runs, at any tilt.

A lift-speed table of a tilted screw is refused (tilted_table): its model would be the
periodic state (periodic.py), a shooting solve for each point at each of the fit's some 30
model evaluations, with derivatives by differences taken within the shooting's tolerance.

scipy.optimize.least_squares minimises the sum of squared residuals (model - data). The
standard errors are those of the linearised model, sqrt(diag(sigma^2 (J^T J)^-1)) with J the
Jacobian at the estimate and sigma^2 = sum(r^2) / (n - k) from the residuals (n data, k
coefficients). Data that cannot determine a coefficient are refused (FitError) rather than
given a number: too few data, every lift-speed point at or below omega_cr (v_z = 0 whatever
f1 and f2), or a Jacobian whose columns are (nearly) zero or dependent.

Data the model cannot explain are refused too, with the best fit found:

- residuals that overflow;
- residuals whose rms sigma exceeds the model's reach, the rms over the data of the spread
  of model values between the corners of the coefficients' ranges. No choice of the
  coefficients moves the model that far, so such residuals are not scatter about it;
- an estimate on a bound of its range: the data ask for a value outside it;
- a standard error that is not finite or wider than the whole range, which leaves every
  value in the range possible.

"""

from contextlib import contextmanager
from dataclasses import dataclass
import itertools
import math
from typing import Sequence, Tuple
import warnings

import numpy as np
from scipy.optimize import least_squares

from . import steady
from ..core.one_particle import Simulator
from ..core.params import ParameterError, Params, SPECS

FITTABLE = ('friction', 'casing_friction')
# J^T J with a reciprocal condition number below this is taken for singular: the data
# cannot tell the coefficients apart (or one of them changes nothing).
RCOND_MIN = 1e-10
TOLERANCE = 1e-15  # ftol, xtol and gtol of least_squares
# An estimate this close to a bound, relative to the width of the range, is on the bound:
# least_squares ('trf') keeps its iterates strictly inside, so a bound is only approached.
ON_BOUND = 1e-9


class FitError(ValueError):
    """The data cannot determine the coefficients asked for: the message says why."""


@dataclass(frozen=True)
class Fit:
    """
    A least-squares fit.

    Attributes
    ----------
    names : the parameters fitted (of FITTABLE).
    estimates, standard_errors : one per name (dimensionless coefficients).
    residuals : model - data at each datum (m/s for lift speeds, m for positions).
    sigma : the residuals' standard deviation sqrt(sum r^2 / (n - k)), in their unit.
    params : the parameters with the estimates in place.
    correlation : the correlation of the two estimates (from the covariance), nan for one.

    """

    names: Tuple[str, ...]
    estimates: Tuple[float, ...]
    standard_errors: Tuple[float, ...]
    residuals: np.ndarray
    sigma: float
    params: Params
    correlation: float = math.nan

    def as_dict(self) -> dict:
        """Return the fit as a dict for JSON (residuals as a list)."""
        return {'names': list(self.names),
                'estimates': dict(zip(self.names, self.estimates)),
                'standard_errors': dict(zip(self.names, self.standard_errors)),
                'sigma': self.sigma, 'correlation': self.correlation,
                'count': int(self.residuals.size),
                'residuals': self.residuals.tolist()}


def checked_names(names: Sequence[str]) -> Tuple[str, ...]:
    """Return names without repeats, or raise FitError naming those not in FITTABLE."""
    names = tuple(dict.fromkeys(names))
    unknown = [name for name in names if name not in FITTABLE]
    if unknown or not names:
        raise FitError(f'can fit {" and/or ".join(FITTABLE)}, got {", ".join(unknown) or "none"}')
    return names


def _start(params: Params, names) -> np.ndarray:
    """Return the start values: the params' own coefficients in use (f2 = f1 if negative)."""
    used = {'friction': params.particle.friction, 'casing_friction': params.particle.f_casing}
    return np.array([used[name] for name in names])


def _with(params: Params, names, values) -> Params:
    return params.with_values(**{name: float(v) for name, v in zip(names, values)})


def lift_speed_model(params: Params, omegas) -> np.ndarray:
    """Return the steady lift speeds (m/s) at omegas (rad/s); 0 where it does not slide."""
    speeds = [steady.steady_state(params, float(w)).lift_speed for w in omegas]
    return np.nan_to_num(np.array(speeds, dtype=float), nan=0.0)


def fit_lift_speeds(params: Params, omegas, lift_speeds,
                    names: Sequence[str] = FITTABLE) -> Fit:
    """
    Fit names (of FITTABLE) to steady lift speeds (m/s) measured at blade speeds (rad/s).

    Refused (FitError) when every point lies at or below the critical speed of the start
    and of the fit (v_z = 0 there, whatever the coefficients).

    """
    names, params = checked_names(names), fixed_coefficients(params)
    tilted_table(params)
    omegas = np.asarray(omegas, dtype=float)
    data = np.asarray(lift_speeds, dtype=float)
    _check_data(omegas, data, names)
    if not np.any(data > 0.0):
        raise FitError('every lift speed is 0 or less: every point is at or below omega_cr, '
                       f'where v_z = 0 whatever {" and ".join(names)}, so the data cannot '
                       'determine them')

    def model(values):
        return lift_speed_model(_with(params, names, values), omegas)

    return _least_squares(params, names, model, data, ('lift speeds', 'm/s'))


def tilted_table(params: Params) -> None:
    """Raise FitError on a tilted screw: a lift-speed table is fitted to a vertical one."""
    tilt = params.blade.axis_tilt_deg
    if tilt > 0.0:
        raise FitError(
            f'a lift-speed table is fitted to the steady lift speed of a vertical screw, and '
            f'axis_tilt_deg is {tilt:g}: a tilted screw has a periodic state instead, a '
            'shooting solve of some 0.05 s of CPU a point that a fit takes about 30 times a '
            'point (docs/design.md); fit a trajectory (--trajectory or --bag), which runs at '
            'any tilt')


def trajectory_model(params: Params, t) -> np.ndarray:
    """
    Return the positions x, y, z (m) of a Simulator run at times t (s), stacked (3 n,).

    After a terminal event the particle stays where it ended.

    """
    t = np.asarray(t, dtype=float)
    run = Simulator(params).run(float(t[-1]), t)
    out = np.empty((3, t.size))
    for row, name in enumerate(('x', 'y', 'z')):
        column = run.column(name)
        out[row, :column.size] = column
        out[row, column.size:] = column[-1]
    return out.ravel()


def fit_trajectory(params: Params, t, x, y, z, names: Sequence[str] = FITTABLE) -> Fit:
    """Fit names (of FITTABLE) to positions x, y, z (m) recorded at times t (s, from 0)."""
    names, params = checked_names(names), fixed_coefficients(params)
    t = np.asarray(t, dtype=float)
    data = np.concatenate([np.asarray(c, dtype=float) for c in (x, y, z)])
    _check_data(t, data, names, rows=3)
    if t[0] < 0.0 or np.any(np.diff(t) <= 0.0):
        raise FitError('the times must start at 0 or later and increase')

    def model(values):
        return trajectory_model(_with(params, names, values), t)

    return _least_squares(params, names, model, data, ('positions', 'm'))


def _check_data(x, data, names, rows: int = 1) -> None:
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(data))):
        raise FitError('the data must be finite numbers')
    if data.size <= len(names) or x.size * rows != data.size:
        raise FitError(f'{data.size} data cannot determine {len(names)} coefficient(s) and '
                       'their errors: need more than that')


def fixed_coefficients(params: Params) -> Params:
    """Return params with f2 given as a number: a negative casing_friction would follow f1."""
    return params.with_values(casing_friction=params.particle.f_casing)


def _least_squares(params: Params, names, model, data, what) -> Fit:
    """
    Fit model(values) to data from the params' coefficients; return the Fit or raise FitError.

    what is (the data in words, their unit). Overflow and invalid values met on the way are
    not warned about: the result's finiteness is checked instead (_check_explained).

    """
    bounds = np.array([[max(SPECS[n].low, 0.0) for n in names], [SPECS[n].high for n in names]])
    start = np.clip(_start(params, names), bounds[0], bounds[1])
    with _quiet():
        try:
            result = least_squares(lambda values: model(values) - data, start, bounds=bounds,
                                   method='trf', x_scale='jac', ftol=TOLERANCE,
                                   xtol=TOLERANCE, gtol=TOLERANCE)
        except ParameterError as error:
            raise FitError(f'the fit left the parameters the model takes: {error}') from None
        r, jac = result.fun, np.atleast_2d(result.jac)
        sigma2 = math.fsum(r * r) / (r.size - len(names))  # not r @ r: BLAS threads
        reach = _reach(model, bounds, model(result.x))
    edges = _on_bounds(names, result, bounds)
    found = _describe(names, result.x)
    _check_explained(found + (', on the bound of the range' if edges else ''), data, sigma2,
                     reach, what)
    if edges:
        raise FitError(f'the best fit of the {what[0]} in the range, {found}, is on its '
                       f'bound: the data ask for {" and ".join(edges)}, outside the range the '
                       f'model takes (rms residual {math.sqrt(sigma2):.3g} {what[1]} there)')
    _check_determined(jac, names, what[0])
    with _quiet():
        cov = sigma2 * np.linalg.inv(jac.T @ jac)
        errors = np.sqrt(np.maximum(np.diag(cov), 0.0))
        correlation = float(cov[0, 1] / (errors[0] * errors[1])) if len(names) == 2 \
            else math.nan
    _check_errors(found, names, errors, bounds, what)
    return Fit(names, tuple(float(v) for v in result.x), tuple(float(e) for e in errors),
               r.copy(), math.sqrt(sigma2), _with(params, names, result.x), correlation)


@contextmanager
def _quiet():
    """Within it numpy's overflow and invalid values raise no warning (checked after)."""
    with np.errstate(all='ignore'), warnings.catch_warnings():
        warnings.simplefilter('ignore', RuntimeWarning)
        yield


def _reach(model, bounds: np.ndarray, fitted: np.ndarray):
    """
    Return (low, high): per datum, the least and most the model gives over the ranges.

    Taken over the corners of the box of ranges and the estimate's own values (a lower
    estimate of the reach where the model is not monotonic in a coefficient).

    """
    values = [model(np.array(corner)) for corner in itertools.product(*bounds.T)]
    values = np.array(values + [fitted])
    values = np.where(np.isfinite(values), values, fitted)
    return values.min(axis=0), values.max(axis=0)


def _describe(names, values) -> str:
    return ' and '.join(f'{name} = {value:.3g}' for name, value in zip(names, values))


def _check_explained(found: str, data, sigma2: float, reach, what) -> None:
    """Raise FitError when no coefficients in their ranges give the data (sigma > reach)."""
    words, unit = what
    low, high = reach
    gives = f'the model gives {np.min(low):.3g} to {np.max(high):.3g} {unit} here'
    if not math.isfinite(sigma2):
        raise FitError(f'the {words} are far beyond the model: their squared residuals '
                       f'overflow (data up to {np.max(np.abs(data)):.3g} {unit}, {gives})')
    spread = float(np.sqrt(np.mean((high - low) ** 2)))
    sigma = math.sqrt(sigma2)
    if 0.0 < spread < sigma:  # a model that does not move at all: _check_determined
        raise FitError(f'no friction in the range gives these {words}: the best fit, '
                       f'{found}, leaves residuals of rms {sigma:.3g} {unit}, more than the '
                       f'{spread:.3g} {unit} rms by which the coefficients can move the model '
                       f'over their whole ranges ({gives})')


def _on_bounds(names, result, bounds: np.ndarray) -> list:
    """Return, for each estimate on a bound of its range, where the data push it, in words."""
    near = ON_BOUND * (bounds[1] - bounds[0])
    low = (result.active_mask < 0) | (result.x - bounds[0] <= near)
    high = (result.active_mask > 0) | (bounds[1] - result.x <= near)
    return [f'{name} below {lo:g}' if at_low else f'{name} above {hi:g}'
            for name, at_low, at_high, lo, hi in zip(names, low, high, *bounds)
            if at_low or at_high]


def _check_errors(found: str, names, errors, bounds: np.ndarray, what) -> None:
    """Raise FitError for a standard error not finite or wider than the coefficient's range."""
    wide = [f'{name} (+/- {error:.3g} on [{low:g}, {high:g}])'
            for name, error, low, high in zip(names, errors, *bounds)
            if not error <= high - low]
    if wide:
        raise FitError(f'the {what[0]} cannot determine {" or ".join(wide)}: a standard '
                       'error not finite or wider than the whole range leaves every value '
                       f'in it possible (the best fit, {found})')


def _check_determined(jac: np.ndarray, names, what: str) -> None:
    """Raise FitError when J^T J is (nearly) singular: a coefficient the data do not fix."""
    norms = np.linalg.norm(jac, axis=0)
    flat = [name for name, norm in zip(names, norms) if not norm > 0.0]
    if flat:
        raise FitError(f'the {what} do not change with {" or ".join(flat)} near the '
                       f'estimate: the data cannot determine {"it" if len(flat) == 1 else "them"}')
    scaled = jac / norms
    singular = np.linalg.svd(scaled, compute_uv=False)
    if singular[-1] ** 2 < RCOND_MIN * singular[0] ** 2:
        raise FitError(f'the {what} cannot tell {" and ".join(names)} apart (J^T J is '
                       'singular): fit one of them, the other fixed')
