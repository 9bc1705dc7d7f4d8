"""
The sliding equations, checked independently of the core.

A sympy derivation from first principles (reference_models.derive_sliding_equations) is
compared with the corrected eq. (14) of docs/model.md §3, written out again below; with
the paper's printed eq. (14), which it does not match; with the Cartesian 3x3 formulation;
with eq. (16) in the disk limit; and with the core's right-hand side.

"""

import math

from helicoid_sim.core import dynamics, Params
from helpers import G
import numpy as np
import pytest
from reference_models import CartesianModel, disk_rhs, sympy_sliding

R_OUT = 0.1
BETA = math.radians(15.0)
INNER = 0.03
RTOL = 1e-12


def corrected_eq14(u, ud, ad, *, r, R, beta, omega, f, g):
    """
    Return (u'', alpha'', N/m) of the corrected eq. (14), as printed in docs/model.md §3.

    w = omega - a', B = sqrt(R^2 sin^2 b + u^2 cos^2 b), C = (r^2 + u^2) cos^2 b + R^2 sin^2 b,
    A = u g cos b + R w (2u' - r w) sin b, V = sqrt((u' + r a')^2 + a'^2 (u^2 + R^2 tan^2 b)).

    """
    sb, cb = np.sin(beta), np.cos(beta)
    w = omega - ad
    B = np.sqrt(R ** 2 * sb ** 2 + u ** 2 * cb ** 2)
    C = (r ** 2 + u ** 2) * cb ** 2 + R ** 2 * sb ** 2
    A = u * g * cb + R * w * (2.0 * ud - r * w) * sb
    V = np.sqrt((ud + r * ad) ** 2 + ad ** 2 * (u ** 2 + R ** 2 * np.tan(beta) ** 2))
    k = f * A / (V * B) if f else 0.0       # f = 0: no 0/0 at V = 0
    add = (u * cb ** 2 * w * (2.0 * ud - r * w) - R * g * sb * cb) / B ** 2 - k * ad
    udd = (C * u * w ** 2 - 2.0 * r * u * ud * w * cb ** 2 + R * r * g * sb * cb) / B ** 2 - k * ud
    return udd, add, A / B


def printed_eq14_alpha(u, ud, ad, *, r, R, beta, omega, f, g):
    """
    Return alpha'' as the paper prints it (rad/s^2): a leading minus and an extra 1/B.

    Where exactly the extra 1/B sits does not matter for the test that uses it: at rest on a
    stationary blade only the gravity term is left, and the leading minus turns its sign.

    """
    sb, cb = np.sin(beta), np.cos(beta)
    w = omega - ad
    B = np.sqrt(R ** 2 * sb ** 2 + u ** 2 * cb ** 2)
    A = u * g * cb + R * w * (2.0 * ud - r * w) * sb
    V = np.sqrt((ud + r * ad) ** 2 + ad ** 2 * (u ** 2 + R ** 2 * np.tan(beta) ** 2))
    friction = f * A * ad / (V * B) if f else 0.0
    return -(u * cb ** 2 * w * (2.0 * ud - r * w) - R * g * sb * cb) / B ** 3 - friction


def random_states(helicoid_type, n=400, seed=0):
    """Random sliding states (u, u', a') on the paper's blade and past its edge (m, m/s, rad/s)."""
    rng = np.random.default_rng(seed)
    u_lo = INNER if helicoid_type == 'closed' else 0.0
    u = rng.uniform(u_lo, 1.5, n)
    u[: n // 2] = rng.uniform(u_lo, R_OUT, n // 2)        # half on the bounded blade
    ud = rng.uniform(-2.0, 2.0, n)
    ad = rng.uniform(-30.0, 30.0, n)
    return u, ud, ad


CASES = [(kind, omega, f) for kind in ('closed', 'open') for omega in (0.0, 10.0, 20.0)
         for f in (0.0, 0.3)]


def constants(kind, omega, f):
    return {'r': INNER if kind == 'open' else 0.0, 'R': R_OUT, 'beta': BETA, 'omega': omega,
            'f': f, 'g': G}


def assert_close(actual, desired, what):
    """Agreement to RTOL relative, with the scale of the largest value as the floor."""
    actual, desired = np.asarray(actual, float), np.asarray(desired, float)
    scale = np.max(np.abs(desired))
    err = np.max(np.abs(actual - desired) / np.maximum(np.abs(desired), 1e-3 * scale))
    assert err < RTOL, f'{what}: relative difference {err:.2e}'


@pytest.mark.slow
@pytest.mark.parametrize('kind, omega, f', CASES)
def test_sympy_derivation_equals_corrected_eq14(kind, omega, f):
    u, ud, ad = random_states(kind)
    c = constants(kind, omega, f)
    for name, derived, printed in zip(('u_dd', 'alpha_dd', 'N/m'),
                                      sympy_sliding(u, ud, ad, **c),
                                      corrected_eq14(u, ud, ad, **c)):
        assert_close(derived, printed, f'{name} ({kind}, omega {omega}, f {f})')


@pytest.mark.parametrize('kind, omega, f', CASES)
def test_cartesian_3x3_system_equals_sympy_derivation(kind, omega, f):
    u, ud, ad = random_states(kind, n=100, seed=1)
    c = constants(kind, omega, f)
    model = CartesianModel(**c)
    rng = np.random.default_rng(2)
    times, alphas = rng.uniform(0.0, 1.0, u.size), rng.uniform(-10.0, 10.0, u.size)
    cartesian = np.array([model.accelerations(t, [ui, ai, udi, adi])
                          for t, ui, ai, udi, adi in zip(times, u, alphas, ud, ad)]).T
    for name, a, b in zip(('u_dd', 'alpha_dd', 'N/m'), cartesian, sympy_sliding(u, ud, ad, **c)):
        assert_close(a, b, f'Cartesian {name} ({kind}, omega {omega}, f {f})')


def test_printed_eq14_differs_and_climbs_a_stationary_blade():
    c = constants('closed', 0.0, 0.0)
    u, ud, ad = random_states('closed', n=50, seed=3)
    derived = sympy_sliding(u, ud, ad, **dict(c, omega=10.0))[1]
    printed = printed_eq14_alpha(u, ud, ad, **dict(c, omega=10.0))
    assert np.min(np.abs(printed - derived) / np.abs(derived)) > 1e-2

    # At rest on a stationary blade, rho = 0.05 m: gravity pulls the particle down the slope
    # (alpha'' < 0, so z'' = p alpha'' < 0); the printed form pushes it up.
    assert sympy_sliding(0.05, 0.0, 0.0, **c)[1] < 0.0
    assert printed_eq14_alpha(0.05, 0.0, 0.0, **c) > 0.0
    p = R_OUT * math.tan(BETA)

    def lift(alpha_dd):
        y = np.array([0.05, 0.0, 0.0, 0.0])
        dt = 1e-5
        for _ in range(2000):                 # 20 ms, semi-implicit Euler is plenty here
            udd = corrected_eq14(y[0], y[2], y[3], **c)[0]
            y[2:] += dt * np.array([udd, alpha_dd(y[0], y[2], y[3], **c)])
            y[:2] += dt * y[2:]
        return p * y[1]

    assert lift(lambda *a, **k: corrected_eq14(*a, **k)[1]) < -1e-4
    assert lift(printed_eq14_alpha) > 1e-4


@pytest.mark.parametrize('omega, f', [(0.0, 0.0), (0.0, 0.3), (10.0, 0.3), (20.0, 0.0)])
def test_disk_limit_is_eq16_with_n_equal_mg(omega, f):
    u, ud, ad = random_states('closed', n=200, seed=4)
    c = {'r': 0.0, 'R': R_OUT, 'beta': 0.0, 'omega': omega, 'f': f, 'g': G}
    udd, add, n_per_m = sympy_sliding(u, ud, ad, **c)
    eq16 = np.array([disk_rhs(0.0, [ui, 0.0, udi, adi], omega=omega, f=f, g=G)
                     for ui, udi, adi in zip(u, ud, ad)]).T
    assert_close(udd, eq16[2], 'rho_dd')
    assert_close(add, eq16[3], 'alpha_dd')
    assert np.max(np.abs(n_per_m - G)) < 1e-13 * G
    assert_close(corrected_eq14(u, ud, ad, **c)[0], eq16[2], 'eq. 14 rho_dd')


@pytest.mark.parametrize('kind, omega, f', CASES)
def test_core_rhs_equals_sympy_derivation(kind, omega, f):
    blade = Params.from_flat({'helicoid_type': kind, 'inner_radius': INNER,
                              'outer_radius': R_OUT, 'helix_angle_deg': 15.0,
                              'casing': False}).blade
    u, ud, ad = random_states(kind, n=200, seed=5)
    alphas = np.random.default_rng(6).uniform(-10.0, 10.0, u.size)
    core = np.array([dynamics.sliding_rhs(0.3, [ui, ai, udi, adi], blade, omega, f, G)
                     for ui, ai, udi, adi in zip(u, alphas, ud, ad)]).T
    n_core = np.array([dynamics.normal_force_per_mass([ui, ai, udi, adi], blade, omega, G)
                       for ui, ai, udi, adi in zip(u, alphas, ud, ad)])
    udd, add, n_per_m = sympy_sliding(u, ud, ad, **constants(kind, omega, f))
    np.testing.assert_array_equal(core[0], ud)
    np.testing.assert_array_equal(core[1], ad)
    assert_close(core[2], udd, 'core u_dd')
    assert_close(core[3], add, 'core alpha_dd')
    assert_close(n_core, n_per_m, 'core N/m')
