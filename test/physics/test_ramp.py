"""
The blade speed ramp (core/ramp.py): its kinematics, and the Euler term of the equations.

- ``Ramp``: omega(t), omega'(t) and the blade angle phi(t) in closed form against their
  definitions (phi' = -omega by quadrature, omega' by differences).
- The extra terms of a non-uniformly turning blade added to the corrected eq. (14) (written
  out in test_equations.corrected_eq14) against the sympy derivation with phi(t) any
  function (reference_models.derive_sliding_equations(ramped=True)) and the Cartesian 3x3
  system with the blade turning at phi(t), at random states.
- A sliding run through a ramp, integrated in blade coordinates with those terms, against
  Newton's law in the absolute frame (reference_models.CartesianModel turning at phi(t)):
  positions to 1e-8 m.
- On the blade's outer edge (stage 2): the edge equations (test_casing_equations' sympy
  derivation) plus core/ramp.py's edge terms against Newton's law in the absolute frame with
  both contacts, the blade's level set turning at phi(t) (as in
  test_casing_cartesian_reference), at random states; carried at rest on the edge, the
  reactions and the holding force (core casing.holding_forces plus the terms) against
  Newton's law for a particle turning with the blade.
- The edge terms at v = 0 (a still blade speeding up) are the limit of starting along s1;
  carried at omega = 0 there are none. The forces of each phase (core/rhs.py, which the
  output also uses) on arrays, rows ramping and not, equal those on each row's floats.

"""

import functools
import math

from helicoid_sim.core import casing, Params, rhs
from helicoid_sim.core.members import members_from_params
from helicoid_sim.core.params import ParameterError
from helicoid_sim.core.ramp import (carried_euler_terms, edge_euler_terms, euler_acceleration,
                                    euler_normal_force_per_mass, Ramp)
import numpy as np
import pytest
from reference_models import CartesianModel, sympy_sliding, sympy_sliding_ramped
from scipy.integrate import quad, solve_ivp
import sympy as sp
from test_casing_equations import derived as edge_equations, Edge
from test_equations import assert_close, constants, corrected_eq14, random_states

POSITION_TOL = 1e-8  # m


# -- The ramp's kinematics -------------------------------------------------------------------


@pytest.mark.parametrize('ramp', [
    Ramp(target=25.0, accel_limit=50.0, t_start=0.1, omega_start=10.0, phi_start=0.3),
    Ramp(target=-5.0, accel_limit=20.0, t_start=0.2, omega_start=10.0, phi_start=-1.0),
], ids=['up', 'down-through-zero'])
def test_the_ramp_is_linear_at_the_limit_and_phi_is_minus_the_integral_of_omega(ramp):
    assert ramp.t_end == pytest.approx(ramp.t_start + abs(ramp.target - ramp.omega_start)
                                       / ramp.accel_limit, abs=1e-15)
    sign = math.copysign(1.0, ramp.target - ramp.omega_start)
    mid = 0.5 * (ramp.t_start + ramp.t_end)
    assert ramp.omega(0.0) == ramp.omega_start and ramp.omega(ramp.t_end + 1.0) == ramp.target
    assert ramp.omega(mid) == pytest.approx(0.5 * (ramp.omega_start + ramp.target), abs=1e-12)
    assert ramp.omega_dot(mid) == sign * ramp.accel_limit
    assert ramp.omega_dot(ramp.t_start - 1e-9) == 0.0 == ramp.omega_dot(ramp.t_end + 1e-9)
    for t in np.linspace(ramp.t_start, ramp.t_end, 7)[1:-1]:
        h = 1e-6  # omega is linear on the ramp: the central difference is exact to rounding
        assert (ramp.omega(t + h) - ramp.omega(t - h)) / (2 * h) == pytest.approx(
            ramp.omega_dot(t), rel=1e-6)
    for t in (0.0, ramp.t_start, mid, ramp.t_end, ramp.t_end + 0.37):
        integral = quad(ramp.omega, ramp.t_start, t, points=[ramp.t_end], limit=200)[0] \
            if t > ramp.t_start else -ramp.omega_start * (ramp.t_start - t)
        assert ramp.phi(t) == pytest.approx(ramp.phi_start - integral, abs=1e-12), t


def test_a_ramp_with_no_limit_is_the_target_at_once_and_a_new_command_starts_where_it_is():
    at_once = Ramp(target=20.0, accel_limit=0.0, t_start=1.0, omega_start=10.0, phi_start=2.0)
    assert at_once.t_end == 1.0 and at_once.omega(0.999) == 10.0 and at_once.omega(1.0) == 20.0
    assert at_once.omega_dot(1.0) == 0.0
    assert at_once.phi(3.0) == pytest.approx(2.0 - 20.0 * 2.0, abs=1e-12)
    assert at_once.phi(0.5) == pytest.approx(2.0 + 10.0 * 0.5, abs=1e-12)

    ramp = Ramp(target=30.0, accel_limit=10.0, t_start=0.0, omega_start=10.0)
    again = ramp.towards(0.0, 0.5)  # commanded back down half way up
    assert (again.t_start, again.omega_start, again.phi_start) == (
        0.5, ramp.omega(0.5), ramp.phi(0.5))
    assert again.omega(0.5 + 1e-9) < ramp.omega(0.5) and again.t_end == pytest.approx(2.0)


@pytest.mark.parametrize('kwargs, words', [
    ({'target': math.nan}, 'ramp target must be a finite number'),
    ({'target': 1.0, 'accel_limit': -1.0}, 'ramp accel_limit must be >= 0'),
    ({'target': 1.0, 't_start': math.inf}, 'ramp t_start must be a finite number'),
    ({'target': True}, 'ramp target must be a finite number'),
])
def test_a_ramp_is_validated_on_construction(kwargs, words):
    with pytest.raises(ParameterError, match=words):
        Ramp(**kwargs)


# -- The Euler term --------------------------------------------------------------------------


def ramped_eq14(u, ud, ad, *, r, R, beta, omega, omega_dot, f, g):
    """Return (u'', alpha'', N/m): eq. (14) at omega plus core/ramp.py's terms at omega_dot."""
    udd, add, n_per_m = corrected_eq14(u, ud, ad, r=r, R=R, beta=beta, omega=omega, f=f, g=g)
    p = R * np.tan(beta)
    du, da = euler_acceleration(u, r, p, omega_dot)
    dn = euler_normal_force_per_mass(u, p, omega_dot)
    speed = np.sqrt((ud + r * ad) ** 2 + ad ** 2 * (u ** 2 + p ** 2))
    drag = f * dn / speed if f else 0.0  # friction grows with N
    return udd + du - drag * ud, add + da - drag * ad, n_per_m + dn


CASES = [(kind, omega, omega_dot, f) for kind in ('closed', 'open')
         for omega, omega_dot in ((0.0, 40.0), (10.0, -25.0), (20.0, 200.0))
         for f in (0.0, 0.3)]


@pytest.mark.slow
@pytest.mark.parametrize('kind, omega, omega_dot, f', CASES)
def test_the_euler_terms_equal_the_sympy_derivation_with_any_phi_of_t(
        kind, omega, omega_dot, f):
    u, ud, ad = random_states(kind, n=300, seed=4)
    c = constants(kind, omega, f)
    for name, derived, ours in zip(('u_dd', 'alpha_dd', 'N/m'),
                                   sympy_sliding_ramped(u, ud, ad, omega_dot=omega_dot, **c),
                                   ramped_eq14(u, ud, ad, omega_dot=omega_dot, **c)):
        assert_close(ours, derived, f'{name} ({kind}, omega {omega}, omega_dot {omega_dot})')
    # A steady blade is the uniform derivation again.
    for steady, uniform in zip(sympy_sliding_ramped(u, ud, ad, omega_dot=0.0, **c),
                               sympy_sliding(u, ud, ad, **c)):
        assert_close(steady, uniform, 'omega_dot = 0')


@pytest.mark.parametrize('kind, omega, omega_dot, f', CASES[::2])
def test_the_euler_terms_equal_the_cartesian_system_turning_at_phi_of_t(
        kind, omega, omega_dot, f):
    u, ud, ad = random_states(kind, n=80, seed=5)
    c = constants(kind, omega, f)
    rng = np.random.default_rng(6)
    times, alphas, phis = (rng.uniform(0.0, 1.0, u.size), rng.uniform(-10.0, 10.0, u.size),
                           rng.uniform(-7.0, 7.0, u.size))
    got = []
    for t, phi0, ui, ai, udi, adi in zip(times, phis, u, alphas, ud, ad):
        # At t the blade is at phi0, turning at -omega and speeding up at omega_dot.
        model = CartesianModel(**c, turning=lambda s, t=t, phi0=phi0: (
            phi0 - omega * (s - t) - 0.5 * omega_dot * (s - t) ** 2,
            -omega - omega_dot * (s - t), -omega_dot))
        got.append(model.accelerations(t, [ui, ai, udi, adi]))
    for name, a, b in zip(('u_dd', 'alpha_dd', 'N/m'), np.array(got).T,
                          ramped_eq14(u, ud, ad, omega_dot=omega_dot, **c)):
        assert_close(a, b, f'Cartesian {name} ({kind}, omega {omega}, omega_dot {omega_dot})')


# -- A run through a ramp --------------------------------------------------------------------

RUNS = {
    'closed-up': ('closed', Ramp(target=25.0, accel_limit=60.0, t_start=0.1, omega_start=10.0),
                  [0.05, 0.0, 0.05, 2.0]),
    'open-down': ('open', Ramp(target=2.0, accel_limit=40.0, t_start=0.05, omega_start=12.0),
                  [math.sqrt(0.06 ** 2 - 0.03 ** 2), 0.0, 0.05, 2.0]),
}


@pytest.mark.parametrize('name', sorted(RUNS))
def test_a_run_through_a_ramp_matches_newton_in_the_absolute_frame(name):
    kind, ramp, y0 = RUNS[name]
    c = constants(kind, 0.0, 0.3)
    del c['omega']
    t_end = 0.5
    breaks = [0.0, ramp.t_start, ramp.t_end, t_end]

    def blade_rhs(t, y):
        udd, add, _ = ramped_eq14(y[0], y[2], y[3], omega=ramp.omega(t),
                                  omega_dot=ramp.omega_dot(t), **c)
        return [y[2], y[3], udd, add]

    # Piece by piece between the ramp's corners, where omega' jumps.
    times = np.linspace(0.0, t_end, 101)
    blade, y = [], np.array(y0, float)
    for a, b in zip(breaks, breaks[1:]):
        inside = times[(times >= a) & (times < b)] if b < t_end else times[times >= a]
        piece = solve_ivp(blade_rhs, (a, b), y, method='DOP853', rtol=1e-12, atol=1e-14,
                          dense_output=True)
        assert piece.success, piece.message
        blade.extend(piece.sol(t) for t in inside)
        y = piece.y[:, -1]
    blade = np.array(blade)

    model = CartesianModel(**c, omega=0.0, turning=lambda t: (
        ramp.phi(t), -ramp.omega(t), -ramp.omega_dot(t)))
    reference, y = [], np.array(y0, float)
    for a, b in zip(breaks, breaks[1:]):
        inside = times[(times >= a) & (times < b)] if b < t_end else times[times >= a]
        piece = model.solve(y, b, t0=a, u_min=0.03 if kind == 'closed' else 0.0)
        assert piece.status == 0, 'the reference left sliding: pick another start'
        reference.extend(piece.sol(t) for t in inside)
        y = piece.y[:, -1]
    reference = np.array(reference)

    positions = np.array([model.position(t, s) for t, s in zip(times, blade)])
    expected = np.array([model.position(t, s) for t, s in zip(times, reference)])
    assert np.max(np.abs(positions - expected)) < POSITION_TOL
    normal = np.array([ramped_eq14(s[0], s[2], s[3], omega=ramp.omega(t),
                                   omega_dot=ramp.omega_dot(t), **c)[2]
                       for t, s in zip(times, blade)])
    assert normal.min() > 0.0  # sliding on the blade all along
    # The ramp matters: the same start at a constant speed ends elsewhere.
    steady = solve_ivp(lambda t, y: [y[2], y[3], *corrected_eq14(
        y[0], y[2], y[3], omega=ramp.omega_start, **c)[:2]], (0.0, t_end), y0,
        method='DOP853', rtol=1e-12, atol=1e-14)
    assert abs(steady.y[1, -1] - blade[-1, 1]) > 1e-3


# -- On the blade's outer edge (stage 2) ------------------------------------------------------


@functools.lru_cache(maxsize=None)
def turning_level_set(r, p):
    """
    Return numeric functions of (x, y, z, phi) for the blade turned by phi: G = z - p alpha.

    (grad G, Hessian of G, d(grad G)/dphi, dG/dphi, d^2G/dphi^2): with phi(t) any function,
    dG/dt = G_phi phi' and d^2 G/dt^2 at a fixed point = G_phi phi'' + G_phiphi phi'^2.

    """
    x, y, z, phi = sp.symbols('x y z phi', real=True)
    bx = sp.cos(phi) * x + sp.sin(phi) * y    # the point in blade axes: undo the turn
    by = -sp.sin(phi) * x + sp.cos(phi) * y
    u = sp.sqrt(bx ** 2 + by ** 2 - r ** 2)
    level = z - p * (sp.atan2(by, bx) - sp.atan2(u, r))
    coords = (x, y, z)
    grad = [sp.diff(level, c) for c in coords]
    hess = [[sp.diff(g, c) for c in coords] for g in grad]
    grad_phi = [sp.diff(g, phi) for g in grad]
    exprs = (grad, hess, grad_phi, sp.diff(level, phi), sp.diff(level, phi, 2))
    return tuple(sp.lambdify((x, y, z, phi), e, 'math') for e in exprs)


def two_contacts(pos, vel, phi, dphi, ddphi, r, p, f1, f2):
    """Return (acceleration, N1/m, N2/m) of Newton's law on the edge, absolute frame."""
    grad, hess, grad_phi, level_phi, level_phiphi = (
        np.array(f(*pos, phi), dtype=float) for f in turning_level_set(r, p))
    n1 = grad / np.linalg.norm(grad)                              # upward: dG/dz = 1
    w = vel - dphi * np.array([-pos[1], pos[0], 0.0])             # relative to the blade
    e_r = np.array([pos[0], pos[1], 0.0]) / math.hypot(pos[0], pos[1])
    matrix = np.zeros((5, 5))
    matrix[:3, :3] = np.eye(3)
    matrix[:3, 3] = -(n1 - f1 * w / np.linalg.norm(w))
    matrix[:3, 4] = -(-e_r - f2 * vel / np.linalg.norm(vel))
    matrix[3, :3] = grad                                          # d^2 G / dt^2 = 0
    matrix[4, :3] = [pos[0], pos[1], 0.0]                         # d^2 (rho^2) / dt^2 = 0
    rhs = np.array([0.0, 0.0, -9.81,
                    -(vel @ hess @ vel + 2.0 * dphi * grad_phi @ vel
                      + level_phi * ddphi + level_phiphi * dphi ** 2),
                    -(vel[0] ** 2 + vel[1] ** 2)])
    solution = np.linalg.solve(matrix, rhs)
    return solution[:3], solution[3], solution[4]


@pytest.mark.parametrize('kind', ['closed', 'open'])
def test_the_edge_terms_equal_newton_with_both_contacts_turning_at_phi_of_t(kind):
    rng = np.random.default_rng(7)
    big_r, p = 0.1, 0.1 * math.tan(math.radians(15.0))
    r = 0.03 if kind == 'open' else 0.0
    u_c = math.sqrt(big_r ** 2 - r ** 2)
    edge = edge_equations()
    worst = 0.0
    for _ in range(60):
        omega, omega_dot = rng.uniform(-30.0, 30.0), rng.uniform(-300.0, 300.0)
        alpha, alpha_dot = rng.uniform(-3.0, 3.0), rng.uniform(-20.0, 20.0)
        f1, f2 = rng.uniform(0.0, 0.8), rng.uniform(0.0, 0.8)
        s1 = math.copysign(1.0, alpha_dot)
        # At this instant the blade is at phi = 0, turning at -omega, speeding up at omega'.
        c, s = math.cos(alpha), math.sin(alpha)
        point = np.array([r * c - u_c * s, r * s + u_c * c, p * alpha])
        tangent = np.array([-r * s - u_c * c, r * c - u_c * s, p])
        spin = np.array([-point[1], point[0], 0.0])                 # e_z x S
        vel = alpha_dot * tangent - omega * spin
        accel, n1, n2 = two_contacts(point, vel, 0.0, -omega, -omega_dot, r, p, f1, f2)
        # The edge equations at omega (theta = omega t - alpha at t = 0), plus the terms.
        a_dd, n1_0, n2_0 = edge(0.0, alpha, alpha_dot, omega, big_r, r, p, f1, f2, s1)
        da, dn1, dn2 = edge_euler_terms(alpha_dot, r, p, big_r, omega, omega_dot, f1, f2, s1)
        second = np.array([-r * c + u_c * s, -r * s - u_c * c, 0.0])  # S_aa
        # p'' = S_a a'' + S_aa a'^2 + 2 phi' (e_z x S_a) a' + phi'^2 e_z x (e_z x S)
        #       + phi'' e_z x S, at phi = 0 with phi' = -omega, phi'' = -omega'
        predicted = (tangent * (a_dd + da) + second * alpha_dot ** 2
                     - 2.0 * omega * alpha_dot * np.array([-tangent[1], tangent[0], 0.0])
                     - omega ** 2 * np.array([point[0], point[1], 0.0]) - omega_dot * spin)
        scale = 1.0 + np.max(np.abs(accel))
        worst = max(worst, np.max(np.abs(predicted - accel)) / scale,
                    abs(n1_0 + dn1 - n1) / (1.0 + abs(n1)), abs(n2_0 + dn2 - n2) / (1.0 + abs(n2)))
    assert worst < 1e-10
    if kind == 'closed':  # the casing's reaction does not feel the Euler force there
        assert edge_euler_terms(3.0, 0.0, p, big_r, 10.0, 50.0, 0.3, 0.3, 1.0)[2] == 0.0


@pytest.mark.parametrize('kind', ['closed', 'open'])
def test_carried_on_the_edge_the_holding_force_and_reactions_follow_the_blade(kind):
    # At rest on the edge the particle turns with the blade: its acceleration is known, and
    # Newton's law gives N1, N2 and the blade's holding force F along T / L (a 3x3 solve).
    rng = np.random.default_rng(8)
    big_r, p, g = 0.1, 0.1 * math.tan(math.radians(15.0)), 9.81
    r = 0.03 if kind == 'open' else 0.0
    u_c = math.sqrt(big_r ** 2 - r ** 2)
    worst = 0.0
    for _ in range(60):
        omega = rng.choice([-1.0, 1.0]) * rng.uniform(1.0, 30.0)
        omega_dot, f2 = rng.uniform(-300.0, 300.0), rng.uniform(0.0, 0.8)
        alpha = rng.uniform(-3.0, 3.0)
        c, s = math.cos(alpha), math.sin(alpha)
        point = np.array([r * c - u_c * s, r * s + u_c * c, p * alpha])
        tangent = np.array([-r * s - u_c * c, r * c - u_c * s, p])
        normal = np.array([p * c, p * s, u_c]) / math.hypot(p, u_c)
        spin = np.array([-point[1], point[0], 0.0])                 # e_z x S
        e_r = np.array([point[0], point[1], 0.0]) / big_r
        v_hat = -math.copysign(1.0, omega) * spin / big_r             # v = -omega e_z x S
        accel = -omega_dot * spin - omega ** 2 * np.array([point[0], point[1], 0.0])
        matrix = np.column_stack([normal, -(e_r + f2 * v_hat), tangent / np.linalg.norm(tangent)])
        n1, n2, hold = np.linalg.solve(matrix, accel + np.array([0.0, 0.0, g]))
        n1_0, n2_0, hold_0 = casing.holding_forces(Edge(r, p, big_r), omega, f2, g)
        dn1, dn2, dhold = carried_euler_terms(r, p, big_r, omega, omega_dot, f2)
        worst = max(worst, *(abs(a + b - ref) / (1.0 + abs(ref)) for a, b, ref in (
            (n1_0, dn1, n1), (n2_0, dn2, n2), (hold_0, dhold, hold))))
    assert worst < 1e-10


@pytest.mark.parametrize('kind', ['closed', 'open'])
def test_at_rest_on_a_still_edge_the_edge_terms_are_the_limit_of_starting_along_s1(kind):
    # v = 0 (alpha' = omega = 0) while the blade speeds up: the casing's friction is taken
    # along the way the particle starts, s1 T, as casing.contact_forces takes it.
    big_r, p = 0.1, 0.1 * math.tan(math.radians(15.0))
    r = 0.03 if kind == 'open' else 0.0
    for s1 in (1.0, -1.0):
        at_rest = edge_euler_terms(0.0, r, p, big_r, 0.0, 50.0, 0.3, 0.4, s1)
        starting = edge_euler_terms(s1 * 1e-9, r, p, big_r, 0.0, 50.0, 0.3, 0.4, s1)
        assert np.all(np.isfinite(at_rest))
        assert np.allclose(at_rest, starting, rtol=1e-12, atol=0.0)
    # Carried on a still blade both contacts are static: casing.holding_forces's rule alone.
    assert carried_euler_terms(r, p, big_r, 0.0, 50.0, 0.4) == (0.0, 0.0, 0.0)
    assert carried_euler_terms(r, p, big_r, 1e-3, 50.0, 0.4)[0] != 0.0


@pytest.mark.parametrize('kind, tilt', [('closed', 0.0), ('open', 0.0), ('open', 30.0)])
def test_the_forces_of_each_phase_on_arrays_are_those_on_each_rows_floats(kind, tilt):
    # rhs.py's rules serve the engine (floats) and output.forces (columns of snapshots, some
    # rows ramping, some not, some at rest on a still blade; on a tilted screw at any angle).
    params = Params().with_values(helicoid_type=kind, casing_friction=0.4,
                                  axis_tilt_deg=tilt, casing=tilt == 0.0)
    prm = members_from_params([params]).rows()[0]
    rng = np.random.default_rng(11)
    n = 40
    omega = rng.uniform(-30.0, 30.0, n)
    omega_dot = np.where(rng.uniform(size=n) < 0.5, rng.uniform(-300.0, 300.0, n), 0.0)
    y = np.array([rng.uniform(0.0, 0.07, n), rng.uniform(-3.0, 3.0, n),
                  rng.uniform(-1.0, 1.0, n), rng.uniform(-20.0, 20.0, n)])
    s1 = np.copysign(1.0, y[3])
    phi = rng.uniform(-7.0, 7.0, n)
    omega[:4], y[3, :4] = 0.0, 0.0                # v = 0 on the edge, ramping or not
    omega_dot[:2], omega_dot[2:4] = 50.0, 0.0
    rules = {
        'sliding': (rhs.sliding_forces,
                    lambda i: (prm, y[:, i], phi[i], omega[i], omega_dot[i]),
                    (prm, y, phi, omega, omega_dot)),
        'at rest': (rhs.rest_forces,
                    lambda i: (prm, y[0, i], y[1, i], phi[i], omega[i], omega_dot[i]),
                    (prm, y[0], y[1], phi, omega, omega_dot)),
        'edge': (rhs.edge_forces, lambda i: (prm, y[3, i], s1[i], omega[i], omega_dot[i]),
                 (prm, y[3], s1, omega, omega_dot)),
        'carried': (rhs.edge_holding, lambda i: (prm, omega[i], omega_dot[i]),
                    (prm, omega, omega_dot)),
    }
    for name, (rule, one, every) in rules.items():
        together = np.array(rule(*every))
        alone = np.array([[float(x) for x in rule(*one(i))] for i in range(n)]).T
        assert np.all(np.isfinite(together)), name
        assert np.allclose(together, alone, rtol=1e-14, atol=0.0), name
