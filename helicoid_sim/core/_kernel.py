"""
A compiled DOP853 step for many members (numba), the batch engine's hot loop.

Optional: used by core/batch.py when numba is importable. It compiles the core's own
right-hand side (dynamics.sliding_rhs and the functions it calls, registered as jitable: the
equations are not copied) and scipy's tableau, and sums the stages in the order of
integrator._combine, so a step is the scalar Dop853's step, member by member.

"""

from collections import namedtuple

import numba
from numba.extending import register_jitable
import numpy as np  # noqa: I100 (numba and its extending module first)

from . import dynamics

# No checks for division by zero (IEEE results, as numpy gives); x ** 0.5 may become sqrt.
# No reassociation: sums keep the order of integrator._combine.
_OPTIONS = {'error_model': 'numpy', 'fastmath': {'afn', 'nsz', 'ninf'}}

for _name in ('relative_speed', 'normal_force_per_mass', 'free_acceleration', 'metric_norm',
              'sliding_rhs'):
    register_jitable(**_OPTIONS)(getattr(dynamics, _name))

_Blade = namedtuple('_Blade', 'r p')  # what dynamics reads of a blade: r (m), p (m/rad)


@numba.njit(cache=True, **_OPTIONS)
def _stages(y, h, r, p, omega, friction, gravity, row, s, K, y_out):
    """
    Fill K[s] = rhs(y + h sum_j row[j] K[j]) for every member; the argument into y_out.

    Stage by stage over all members (the inner loop vectorizes), summing the non-zero
    row[j] in the order of integrator._combine.

    """
    for i in range(y.shape[1]):
        a0 = a1 = a2 = a3 = 0.0
        for j in range(s):
            c = row[j]
            if c != 0.0:
                a0 += c * K[j, 0, i]
                a1 += c * K[j, 1, i]
                a2 += c * K[j, 2, i]
                a3 += c * K[j, 3, i]
        hi = h[i]
        ys = (y[0, i] + hi * a0, y[1, i] + hi * a1, y[2, i] + hi * a2, y[3, i] + hi * a3)
        d = dynamics.sliding_rhs(0.0, ys, _Blade(r[i], p[i]), omega[i], friction[i],
                                 gravity[i])
        K[s, 0, i], K[s, 1, i], K[s, 2, i], K[s, 3, i] = d
        y_out[0, i], y_out[1, i], y_out[2, i], y_out[3, i] = ys


@numba.njit(cache=True, **_OPTIONS)
def attempt(y, f, h, r, p, omega, friction, gravity, rtol, atol, A, B, E3, E5, K, y_new,
            err):
    """
    Try one DOP853 step h (s) for every member: fill K[:13], y_new (4, n) and err (n,).

    As integrator.Dop853._try and _error_norm.

    """
    stages = B.shape[0]  # 12; stage 12 is f(y_new)
    K[0] = f
    for s in range(1, stages):
        _stages(y, h, r, p, omega, friction, gravity, A[s], s, K, y_new)
    _stages(y, h, r, p, omega, friction, gravity, B, stages, K, y_new)
    for i in range(y.shape[1]):
        e5 = 0.0
        e3 = 0.0
        for c in range(4):
            scale = atol[i] + max(abs(y[c, i]), abs(y_new[c, i])) * rtol[i]
            s5 = 0.0
            s3 = 0.0
            for j in range(stages + 1):
                if E5[j] != 0.0:
                    s5 += E5[j] * K[j, c, i]
                if E3[j] != 0.0:
                    s3 += E3[j] * K[j, c, i]
            e5 += (s5 / scale) ** 2
            e3 += (s3 / scale) ** 2
        if e5 == 0.0 and e3 == 0.0:
            err[i] = 0.0
        else:
            err[i] = abs(h[i]) * e5 / np.sqrt((e5 + 0.01 * e3) * 4)


@numba.njit(cache=True, **_OPTIONS)
def extra_stages(y, h, r, p, omega, friction, gravity, A, K, first):
    """Fill K[first:] (the interpolant's extra stages) for every member (DenseStep._build)."""
    scratch = np.empty_like(y)
    for s in range(first, K.shape[0]):
        _stages(y, h, r, p, omega, friction, gravity, A[s], s, K, scratch)


@numba.njit(cache=True, **_OPTIONS)
def interpolant(y_old, y_new, f_old, f_new, h, K, D, coeffs):
    """Fill coeffs (7, 4, n), the 7th-order interpolant of each step (DenseStep._build)."""
    n = y_old.shape[1]
    for c in range(4):
        for i in range(n):
            dy = y_new[c, i] - y_old[c, i]
            coeffs[0, c, i] = dy
            coeffs[1, c, i] = h[i] * f_old[c, i] - dy
            coeffs[2, c, i] = 2.0 * dy - h[i] * (f_new[c, i] + f_old[c, i])
    acc = np.empty(n)
    for k in range(D.shape[0]):
        for c in range(4):
            acc[:] = 0.0
            for s in range(D.shape[1]):
                d = D[k, s]
                if d != 0.0:
                    for i in range(n):
                        acc[i] += d * K[s, c, i]
            for i in range(n):
                coeffs[3 + k, c, i] = h[i] * acc[i]


@numba.njit(cache=True, **_OPTIONS)
def sliding_events(y_old, y_new, coeffs, W, r, p, omega, gravity, u_low, u_high, stop_speed,
                   g):
    """
    Fill g (4, k + 1, n): the sliding events' values at the k interior points and the end.

    The events of phases.Sliding: N/m (lift_off), V - stop_speed (stop), u - u_low (the
    inner edge), u - u_high (the casing); the states from the interpolant, weights W (k, 7).

    """
    m = W.shape[0]
    for k in range(m + 1):
        for i in range(y_old.shape[1]):
            if k < m:
                s0 = s1 = s2 = s3 = 0.0
                for j in range(W.shape[1]):
                    w = W[k, j]
                    s0 += w * coeffs[j, 0, i]
                    s1 += w * coeffs[j, 1, i]
                    s2 += w * coeffs[j, 2, i]
                    s3 += w * coeffs[j, 3, i]
                ys = (s0 + y_old[0, i], s1 + y_old[1, i], s2 + y_old[2, i], s3 + y_old[3, i])
            else:
                ys = (y_new[0, i], y_new[1, i], y_new[2, i], y_new[3, i])
            blade = _Blade(r[i], p[i])
            g[0, k, i] = dynamics.normal_force_per_mass(ys, blade, omega[i], gravity[i])
            g[1, k, i] = dynamics.relative_speed(blade, ys) - stop_speed
            g[2, k, i] = ys[0] - u_low[i]
            g[3, k, i] = ys[0] - u_high[i]
