"""
The sliding equations on a tilted screw (docs/model.md §11), checked independently.

The sympy derivation with gravity (g sin gamma, 0, -g cos gamma) in the screw's frame
(reference_models.derive_sliding_equations(tilted=True)) is compared with §11's equations
written out again below (with the ramp's Euler terms of §10), and with Newton's law in
frame_id (the Cartesian 3x3 system with the blade at R_y(gamma) Rz(phi(t)), gravity (0, 0,
-g)), at random states; at gamma = 0 it is the vertical derivation.

"""

import math

import numpy as np
import pytest
from reference_models import CartesianModel, sympy_sliding_ramped, sympy_sliding_tilted

G = 9.81
R_OUT = 0.1
BETA = math.radians(15.0)
INNER = 0.03
RTOL = 1e-11


def tilted_eq(u, a, ud, ad, *, r, R, beta, omega, omega_dot, phi, gamma, f, g):
    """
    Return (u'', alpha'', N/m) of docs/model.md §11 with the Euler terms of §10.

    h = g sin gamma, g_a = g cos gamma, chi = alpha + phi, w = omega - alpha', p = R tan beta.

    """
    p = R * np.tan(beta)
    h, g_a, chi = g * np.sin(gamma), g * np.cos(gamma), a + phi
    w = omega - ad
    d = p * p + u * u
    n = (u * g_a - h * p * np.cos(chi) + p * w * (2.0 * ud - r * w) + omega_dot * p * u) \
        / np.sqrt(d)
    add = (u * w * (2.0 * ud - r * w) - g_a * p - h * u * np.cos(chi) + omega_dot * u * u) / d
    udd = ((r * r + u * u + p * p) * u * w * w - 2.0 * r * u * ud * w + r * g_a * p
           + h * r * u * np.cos(chi) + omega_dot * r * p * p) / d - h * np.sin(chi)
    V = np.sqrt((ud + r * ad) ** 2 + ad ** 2 * (u * u + p * p))
    k = f * n / V if f else 0.0
    return udd - k * ud, add - k * ad, n


def random_states(n=300, seed=3):
    """Random sliding states (u, alpha, u', alpha') and blade angles phi on and past the blade."""
    rng = np.random.default_rng(seed)
    return (rng.uniform(0.0, 0.3, n), rng.uniform(-7.0, 7.0, n), rng.uniform(-2.0, 2.0, n),
            rng.uniform(-30.0, 30.0, n), rng.uniform(-math.pi, math.pi, n))


CASES = [(kind, gamma, f) for kind in ('closed', 'open') for gamma in (0.0, 30.0, 60.0, 90.0)
         for f in (0.0, 0.3)]


def constants(kind, gamma, f, omega=15.0, omega_dot=-40.0):
    return {'r': INNER if kind == 'open' else 0.0, 'R': R_OUT, 'beta': BETA, 'omega': omega,
            'omega_dot': omega_dot, 'gamma': math.radians(gamma), 'f': f, 'g': G}


@pytest.mark.slow
@pytest.mark.parametrize('kind, gamma, f', CASES)
def test_sympy_derivation_is_the_equations_of_section_11(kind, gamma, f):
    u, a, ud, ad, phi = random_states()
    c = constants(kind, gamma, f)
    for derived, written in zip(sympy_sliding_tilted(u, a, ud, ad, phi=phi, **c),
                                tilted_eq(u, a, ud, ad, phi=phi, **c)):
        np.testing.assert_allclose(derived, written, rtol=RTOL, atol=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize('kind', ['closed', 'open'])
def test_no_tilt_is_the_vertical_derivation(kind):
    u, a, ud, ad, phi = random_states()
    c = constants(kind, 0.0, 0.3)
    del c['gamma']
    for tilted, vertical in zip(sympy_sliding_tilted(u, a, ud, ad, phi=phi, gamma=0.0, **c),
                                sympy_sliding_ramped(u, ud, ad, **c)):
        np.testing.assert_allclose(tilted, vertical, rtol=RTOL, atol=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize('kind, gamma, f', CASES)
def test_newton_in_frame_id_is_the_sympy_derivation(kind, gamma, f):
    """The 3x3 system in frame_id, the blade at R_y(gamma) Rz(phi(t)), phi ramping."""
    c = constants(kind, gamma, f)
    phi0, omega0, accel = 0.4, c['omega'], c['omega_dot']
    model = CartesianModel(r=c['r'], R=R_OUT, beta=BETA, omega=0.0, f=f, g=G,
                           tilt=c['gamma'], turning=lambda t: (
                               phi0 - omega0 * t - 0.5 * accel * t * t, -omega0 - accel * t,
                               -accel))
    u, a, ud, ad, _ = random_states(60)
    for i, t in enumerate(np.linspace(0.0, 0.2, len(u))):
        phi, dphi, _ = model.turning(t)
        cartesian = model.accelerations(t, (u[i], a[i], ud[i], ad[i]))
        derived = sympy_sliding_tilted(u[i], a[i], ud[i], ad[i], **dict(
            c, omega=-dphi, phi=phi))
        np.testing.assert_allclose(cartesian, np.array(derived, float), rtol=1e-9, atol=1e-9)


def test_frame_id_reference_puts_the_axis_and_gravity_as_the_issue_says():
    """R_y(gamma) takes z to (sin g, 0, cos g); gravity there is (g sin g, 0, -g cos g)."""
    from reference_models import tilt_rotation
    gamma = math.radians(35.0)
    rot = tilt_rotation(gamma)
    np.testing.assert_allclose(rot @ [0.0, 0.0, 1.0], [math.sin(gamma), 0.0, math.cos(gamma)])
    np.testing.assert_allclose(rot.T @ [0.0, 0.0, -G],
                               [G * math.sin(gamma), 0.0, -G * math.cos(gamma)])
