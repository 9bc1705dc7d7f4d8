"""
One DOP853 step with dense output, for one member of the compiled engine.

Dormand and Prince's order 8(5,3) with scipy's tables, step-size control and 7th-order
interpolant (scipy.integrate.DOP853; Hairer, Norsett, Wanner, Solving ODEs I, Sec. II.10),
the stages summed in scipy's order: its steps to rounding. On the member's row (layout.S):
tau from the segment's start, y, f = y', the next step size, the last step's interpolant.
Steps are taken on several members at once (lanes, below).

"""

import importlib.util
import math
import pathlib
import sys

import numpy as np
import scipy

from .jit import jitable
from .layout import P, S
from .rhs import rhs


def _scipy_tables():
    """
    Return scipy's module of DOP853 coefficients, scipy.integrate._ivp.dop853_coefficients.

    Loaded from its file unless scipy.integrate is imported already. Importing it as a
    module runs scipy.integrate's __init__ first, which imports scipy.special and most of
    scipy.integrate: 0.5 to 0.7 s of every start of the CLI or the node, for 12 tables. The
    file itself imports numpy alone.

    """
    name = 'scipy.integrate._ivp.dop853_coefficients'
    if name in sys.modules:
        return sys.modules[name]
    path = pathlib.Path(scipy.__file__).parent / 'integrate' / '_ivp' / 'dop853_coefficients.py'
    spec = importlib.util.spec_from_file_location(f'{__name__}._scipy_tables', path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


_c = _scipy_tables()
N_STAGES = _c.N_STAGES                 # 12; stage 12 is f(y_new)
N_ALL = _c.N_STAGES_EXTENDED           # 16, with the interpolant's 3 extra stages
A = np.array(_c.A, dtype=float)
C = np.array(_c.C, dtype=float)  # the stages' times, as fractions of the step
B = np.array(_c.B, dtype=float)
E3 = np.array(_c.E3, dtype=float)
E5 = np.array(_c.E5, dtype=float)
D = np.array(_c.D, dtype=float)
SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
ERROR_EXPONENT = -1.0 / 8.0  # -1 / (error estimator order 7 + 1)


def _nonzero(table):
    """Return (the columns of each row's non-zero entries, padded, and their counts)."""
    table = np.atleast_2d(table)
    cols = np.zeros(table.shape, dtype=np.int64)
    counts = np.zeros(table.shape[0], dtype=np.int64)
    for i, row in enumerate(table):
        nz = np.flatnonzero(row)
        cols[i, :nz.size], counts[i] = nz, nz.size
    return cols, counts


# The non-zero coefficients of each sum, listed once: no test of zero in the loop.
A_COLS, A_COUNT = _nonzero(A[:, :N_ALL])
B_COLS, B_COUNT = _nonzero(B)
E3_COLS, E3_COUNT = _nonzero(E3)
E5_COLS, E5_COUNT = _nonzero(E5)


@jitable
def _combine(y, h, row, cols, count, K):
    """Return y + h sum_j row[j] K[j] over the non-zero row[j] (columns cols[:count])."""
    a0 = a1 = a2 = a3 = 0.0
    for m in range(count):
        j = cols[m]
        c = row[j]
        a0 += c * K[j, 0]
        a1 += c * K[j, 1]
        a2 += c * K[j, 2]
        a3 += c * K[j, 3]
    return (y[0] + h * a0, y[1] + h * a1, y[2] + h * a2, y[3] + h * a3)


@jitable
def _put(K, s, d):
    K[s, 0], K[s, 1], K[s, 2], K[s, 3] = d


@jitable
def _row(st, at):
    return (st[at], st[at + 1], st[at + 2], st[at + 3])


@jitable
def _rms(v, scale):
    acc = 0.0
    for i in range(4):
        acc += (v[i] / scale[i]) ** 2
    return math.sqrt(acc / 4.0)


@jitable
def initial_step(prm, st):
    """Set the first step size (s): Hairer's rule, as scipy's select_initial_step."""
    y, f = _row(st, S.Y), _row(st, S.F)
    interval = st[S.TAU_BOUND] - st[S.TAU]
    if interval <= 0.0:
        st[S.H] = 0.0
        return
    rtol, atol = prm[P.RTOL], prm[P.ATOL]
    scale = (atol + abs(y[0]) * rtol, atol + abs(y[1]) * rtol, atol + abs(y[2]) * rtol,
             atol + abs(y[3]) * rtol)
    d0, d1 = _rms(y, scale), _rms(f, scale)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, interval)
    f1 = rhs(prm, st, st[S.TAU] + h0, (y[0] + h0 * f[0], y[1] + h0 * f[1],
                                       y[2] + h0 * f[2], y[3] + h0 * f[3]))
    d2 = _rms((f1[0] - f[0], f1[1] - f[1], f1[2] - f[2], f1[3] - f[3]), scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    st[S.H] = min(min(100.0 * h0, h1), interval)


# Lanes: members whose steps are taken together, their stages interleaved. One member's
# stages are a chain (each needs the last), 25 ns of latency each; the lanes' chains are
# independent, and the core runs them side by side. K[lane] holds a lane's stages (rows
# 0..15) and y_new (row Y_NEW); W[lane] its scalars at the W_* offsets.
LANES = 4
Y_NEW = N_ALL
WORK_ROWS = N_ALL + 1
W_MIN, W_H_ABS, W_H, W_T_NEW, W_REJECTED, W_TRYING, W_ERR, W_FLOOR = range(8)
W_WIDTH = 8


@jitable
def _attempts(prm, st, idx, n, K, W):
    """Try the step W[lane, W_H] (s) on each trying lane < n: its stages, its error norm."""
    for lane in range(n):
        if W[lane, W_TRYING] != 0.0:
            _put(K[lane], 0, _row(st[idx[lane]], S.F))
    for s in range(1, N_STAGES):
        for lane in range(n):  # the lanes' stage s: independent of one another
            if W[lane, W_TRYING] != 0.0:
                i, h = idx[lane], W[lane, W_H]
                y = _combine(_row(st[i], S.Y), h, A[s], A_COLS[s], A_COUNT[s], K[lane])
                _put(K[lane], s, rhs(prm[i], st[i], st[i, S.TAU] + C[s] * h, y))
    for lane in range(n):
        if W[lane, W_TRYING] != 0.0:
            i, h = idx[lane], W[lane, W_H]
            y_new = _combine(_row(st[i], S.Y), h, B, B_COLS[0], B_COUNT[0], K[lane])
            _put(K[lane], Y_NEW, y_new)
            _put(K[lane], N_STAGES, rhs(prm[i], st[i], st[i, S.TAU] + h, y_new))
            W[lane, W_ERR] = _error(prm[i], _row(st[i], S.Y), y_new, h, K[lane])


@jitable
def _error(prm, y, y_new, h, K):
    """Return the error norm of a step h (s) from y to y_new, its stages in K."""
    err5 = _combine((0.0, 0.0, 0.0, 0.0), 1.0, E5, E5_COLS[0], E5_COUNT[0], K)
    err3 = _combine((0.0, 0.0, 0.0, 0.0), 1.0, E3, E3_COLS[0], E3_COUNT[0], K)
    e5 = 0.0
    e3 = 0.0
    for i in range(4):
        scale = prm[P.ATOL] + max(abs(y[i]), abs(y_new[i])) * prm[P.RTOL]
        e5 += (err5[i] / scale) ** 2
        e3 += (err3[i] / scale) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * 4.0)


@jitable
def steps(prm, st, idx, n, K, W):
    """
    Take one accepted step from TAU, never past TAU_BOUND, on members idx[:n] (lanes).

    Each keeps its step as its last. W[lane, W_FLOOR] is 0.0, or the step-size floor (s, 10
    ulp of tau) when that lane's step fell below it (its state is then unchanged).

    """
    for lane in range(n):
        tau = st[idx[lane], S.TAU]
        W[lane, W_MIN] = 10.0 * abs(np.nextafter(tau, np.inf) - tau)
        W[lane, W_H_ABS] = max(st[idx[lane], S.H], W[lane, W_MIN])
        W[lane, W_REJECTED], W[lane, W_TRYING], W[lane, W_FLOOR] = 0.0, 1.0, 0.0
    trying = n
    while trying > 0:
        for lane in range(n):
            if W[lane, W_TRYING] != 0.0:
                _size(st[idx[lane]], W[lane])
        _attempts(prm, st, idx, n, K, W)
        trying = 0
        for lane in range(n):
            if W[lane, W_TRYING] != 0.0:
                _control(st[idx[lane]], W[lane])
                trying += W[lane, W_TRYING] != 0.0
    _keeps(prm, st, idx, n, K, W)


@jitable
def _size(st, w):
    """Set the lane's step w[W_H] (s) to try, or stop it at the floor."""
    if w[W_H_ABS] < w[W_MIN]:
        w[W_FLOOR], w[W_TRYING] = w[W_MIN], 0.0
        return
    tau = st[S.TAU]
    w[W_T_NEW] = min(tau + w[W_H_ABS], st[S.TAU_BOUND])
    w[W_H] = w[W_T_NEW] - tau


@jitable
def _control(st, w):
    """Accept the lane's step (the next size in st) or shrink it after a rejection."""
    h, err = w[W_H], w[W_ERR]
    grow = SAFETY * err ** ERROR_EXPONENT
    if err < 1.0:
        factor = MAX_FACTOR
        if err != 0.0 and grow < MAX_FACTOR:
            factor = grow
        if w[W_REJECTED] != 0.0 and factor > 1.0:
            factor = 1.0
        st[S.H] = h * factor
        w[W_TRYING] = 0.0
        return
    # A NaN error (a state no longer finite) shrinks the step to the floor.
    w[W_H_ABS] = h * (grow if grow > MIN_FACTOR else MIN_FACTOR)
    w[W_REJECTED] = 1.0


@jitable
def _keeps(prm, st, idx, n, K, W):
    """Store each accepted step (stages in K[lane]) as the lane's last, its interpolant."""
    for s in range(N_STAGES + 1, N_ALL):  # the extra stages, at 3 evaluations
        for lane in range(n):
            if W[lane, W_FLOOR] == 0.0:
                i, h = idx[lane], W[lane, W_H]
                y = _combine(_row(st[i], S.Y), h, A[s], A_COLS[s], A_COUNT[s], K[lane])
                _put(K[lane], s, rhs(prm[i], st[i], st[i, S.TAU] + C[s] * h, y))
    for lane in range(n):
        if W[lane, W_FLOOR] == 0.0:
            _keep(st[idx[lane]], K[lane], W[lane, W_H], W[lane, W_T_NEW])


@jitable
def _keep(st, K, h, t_new):
    """Store the accepted step h to t_new (s; its stages in K) as the last, its interpolant."""
    tau = st[S.TAU]
    y_old, y_new = _row(st, S.Y), _row(K[Y_NEW], 0)
    c = S.COEFFS + 12  # the rows 3..6: h D K, summed over the stages in order
    for j in range(16):
        st[c + j] = 0.0
    for s in range(N_ALL):  # the stage outermost: 16 independent sums in flight at once
        for k in range(4):
            d = D[k, s]
            for i in range(4):
                st[c + 4 * k + i] += d * K[s, i]
    for j in range(16):
        st[c + j] *= h
    for i in range(4):
        f_old, f_new = K[0, i], K[N_STAGES, i]
        dy = y_new[i] - y_old[i]
        st[S.COEFFS + i] = dy
        st[S.COEFFS + 4 + i] = h * f_old - dy
        st[S.COEFFS + 8 + i] = 2.0 * dy - h * (f_new + f_old)
        st[S.Y_OLD + i] = y_old[i]
        st[S.Y + i] = y_new[i]
        st[S.F + i] = f_new
    st[S.TAU_OLD], st[S.TAU_NEW], st[S.HAS_STEP] = tau, t_new, 1.0


@jitable
def evaluate(st, tau):
    """Return the state (4-tuple) at tau (s from T0) on the last step's interpolant."""
    if st[S.HAS_STEP] == 0.0 or tau == st[S.TAU_NEW]:
        return (st[S.Y], st[S.Y + 1], st[S.Y + 2], st[S.Y + 3])
    if tau == st[S.TAU_OLD]:
        return (st[S.Y_OLD], st[S.Y_OLD + 1], st[S.Y_OLD + 2], st[S.Y_OLD + 3])
    x = (tau - st[S.TAU_OLD]) / (st[S.TAU_NEW] - st[S.TAU_OLD])
    return (_interpolate(st, x, 0), _interpolate(st, x, 1), _interpolate(st, x, 2),
            _interpolate(st, x, 3))


@jitable
def _interpolate(st, x, i):
    """Return component i at x in [0, 1] of the last step: y_old + sum_k F_k b_k(x)."""
    acc = 0.0
    for k in range(6, -1, -1):  # b_k = x (1-x) x (1-x) ... (k + 1 factors, the last x)
        factor = x if (6 - k) % 2 == 0 else 1.0 - x
        acc = (acc + st[S.COEFFS + 4 * k + i]) * factor
    return acc + st[S.Y_OLD + i]
