"""
Members: many particles' parameters as arrays, each value checked as Params checks it.

A member is one particle with its own parameters (a Params: blade, friction, speed, start).
``Members.rows()`` gives them to the engine (layout.PARAMS); the Simulator's one member is
built here too, from its Params, so a member means the same in both front ends.

"""

from dataclasses import fields, make_dataclass
from typing import Mapping, Sequence

import numpy as np

from .layout import PARAMS
from .params import ParameterError, Params, SPECS

# Parameters whose validity depends on others (checked by building a Params per distinct
# combination); the rest are checked by range alone, vectorized.
_COUPLED = ('helicoid_type', 'inner_radius', 'outer_radius', 'helix_angle_deg', 'casing',
            'friction', 'static_friction', 'start_radius', 'casing_friction', 'axis_tilt_deg')


class _Rows:
    """What Members adds to its arrays: their length, the engine's rows, a part."""

    def __len__(self) -> int:
        """Return the number of members."""
        return len(self.r)

    def rows(self) -> np.ndarray:
        """Return the parameter rows of the members, shape (n, layout.PARAM_WIDTH)."""
        return np.ascontiguousarray(
            np.column_stack([getattr(self, name) for name in PARAMS]), dtype=float)

    def part(self, start: int, stop: int) -> 'Members':
        """Return the members start .. stop - 1."""
        return Members(**{f.name: getattr(self, f.name)[start:stop] for f in fields(self)})


# One array of length n per field of the parameter row, layout.PARAM_FIELDS, which gives
# each its unit and meaning (SI, as in Params).
Members = make_dataclass('Members', [(name, np.ndarray) for name in PARAMS], bases=(_Rows,),
                         frozen=True)
Members.__doc__ = 'The parameters of n members as arrays of length n (layout.PARAM_FIELDS).'
Members.__module__ = __name__  # where pickle finds it (make_dataclass names 'types')


def members_from_values(base: Params, values: Mapping[str, Sequence] = None) -> Members:
    """
    Return Members: ``base`` with the flat-named ``values`` (each a scalar or length n).

    Every value is checked as Params checks it: the range of each (vectorized), and the
    combinations of the coupled ones (blade, friction pair, start radius) by building one
    Params per distinct combination. Raises ParameterError naming the problem.

    """
    values = dict(values or {})
    flat = base.flat()
    for name in values:
        if name not in flat:
            raise ParameterError(f'unknown parameter {name!r}; known: {", ".join(flat)}')
    n = max([np.size(v) for v in values.values()] + [1])
    cols = {}
    for name in flat:
        raw = values.get(name, flat[name])
        cols[name] = _column(name, raw, n)
    blades = _coupled(base, cols, n)
    return _members(cols, blades, n)


def members_from_params(params: Sequence[Params]) -> Members:
    """Return Members for a sequence of Params, one member each."""
    if not params:
        raise ParameterError('a batch needs at least one member')
    names = params[0].flat().keys()
    flats = [p.flat() for p in params]
    return members_from_values(params[0], {k: [f[k] for f in flats] for k in names})


def _column(name: str, raw, n: int) -> np.ndarray:
    spec = SPECS.get(name)
    if spec is None:
        raise ParameterError(f'unknown parameter {name!r}; known: {", ".join(SPECS)}')
    arr = np.asarray(raw)
    if arr.ndim > 1 or (arr.ndim == 1 and arr.size not in (1, n)):
        raise ParameterError(f'{name} must be a scalar or have one value per member ({n})')
    if spec.type is float:
        if arr.dtype.kind not in 'iuf' or arr.dtype == bool:
            raise ParameterError(f'{name} must be numbers, got {arr.dtype} values')
        arr = arr.astype(float)
        bad = ~np.isfinite(arr) | (arr < spec.low) | (arr > spec.high)
        if bad.any():
            i = int(np.flatnonzero(np.atleast_1d(bad))[0])
            value = float(np.atleast_1d(arr)[i])
            raise ParameterError(f'member {i}: {name} = {value} is outside '
                                 f'[{spec.low}, {spec.high}] {spec.unit}'.strip())
    return np.broadcast_to(arr, (n,)).copy()


def _coupled(base: Params, cols: dict, n: int):
    """Validate each distinct combination of the coupled values; return (Params, index)."""
    codes = np.empty((n, len(_COUPLED)), dtype=np.int64)
    for k, name in enumerate(_COUPLED):
        column = cols[name]
        if n and (column == column[0]).all():  # most are: no sort
            codes[:, k] = 0
        else:
            codes[:, k] = np.unique(column, return_inverse=True)[1].reshape(-1)
    if not codes.any():  # one combination (a sweep of the uncoupled values)
        first, inverse = np.zeros(min(n, 1), dtype=np.int64), np.zeros(n, dtype=np.int64)
    else:
        _, first, inverse = np.unique(codes, axis=0, return_index=True, return_inverse=True)
    params = [None] * len(first)
    for j in np.argsort(first):  # in member order: an error names the first member it has
        i = int(first[j])
        try:
            params[j] = base.with_values(**{name: cols[name][i].tolist() for name in _COUPLED})
        except ParameterError as err:
            raise ParameterError(f'member {i}: {err}') from None
    return params, inverse.reshape(-1)


def _members(cols: dict, blades, n: int) -> Members:
    params, index = blades

    def per_blade(get):
        return np.array([get(p) for p in params], dtype=float)[index]

    r = per_blade(lambda q: q.blade.r)
    p = per_blade(lambda q: q.blade.p)
    rho0 = cols['start_radius']
    tilt = np.radians(cols['axis_tilt_deg'])  # gravity's parts in the screw's frame, §11
    return Members(
        r=r, p=p, inner_radius=cols['inner_radius'], outer_radius=cols['outer_radius'],
        u_inner_edge=per_blade(lambda q: q.blade.u_inner_edge),
        u_max=per_blade(lambda q: q.blade.u_max),
        rho_max=np.where(cols['casing'], cols['outer_radius'], np.inf),
        closed=cols['helicoid_type'] == 'closed', conveyor_height=cols['conveyor_height'],
        friction=cols['friction'], f_static=per_blade(lambda q: q.particle.f_static),
        f_casing=per_blade(lambda q: q.particle.f_casing),
        gravity=cols['gravity'], mass=cols['mass'], omega=cols['omega'],
        omega_accel_limit=cols['omega_accel_limit'], end_time=cols['end_time'],
        rtol=cols['rtol'], atol=cols['atol'],
        u0=np.sqrt(np.maximum(rho0 * rho0 - r * r, 0.0)),  # Blade.u_of_rho
        a0=cols['start_angle'], ud0=cols['start_u_dot'], ad0=cols['start_alpha_dot'],
        z0=p * cols['start_angle'], tilt=tilt, g_axial=cols['gravity'] * np.cos(tilt),
        g_cross=cols['gravity'] * np.sin(tilt))
