"""
Stage 2 equations (core/casing.py, design/steady.py) against a sympy derivation and closed forms.

The reference: the particle on the blade's outer edge, p(t) = eq. (5) at u = sqrt(R^2 - r^2)
with alpha(t) free, differentiated with sympy; the blade normal from the cross product of
the surface's tangents, the casing's from the position; Newton's law with both reactions
and both Coulomb frictions solved for (alpha'', N1, N2) at each state.

"""

import functools
import math

from helicoid_sim.core import casing, Params
from helicoid_sim.design import steady
from helpers import G
import numpy as np
import pytest
import sympy as sp


@functools.lru_cache(maxsize=None)
def derived():
    """Return a numeric function (state, constants) -> (alpha'', N1/m, N2/m) from sympy."""
    t, om, big_r, r, p = sp.symbols('t omega R r p', real=True)
    uu, a_sym = sp.symbols('u a', real=True)
    alpha = sp.Function('alpha')(t)
    theta = om * t - a_sym
    surface = sp.Matrix([uu * sp.sin(theta) + r * sp.cos(theta),
                         uu * sp.cos(theta) - r * sp.sin(theta), p * a_sym])
    u_c = sp.sqrt(big_r ** 2 - r ** 2)
    normal = surface.diff(uu).cross(surface.diff(a_sym))
    normal = normal * sp.sign(normal[2])  # the upward one
    on_edge = {uu: u_c, a_sym: alpha}
    position = surface.subs(on_edge)
    velocity = position.diff(t)
    accel = velocity.diff(t)
    a1, a2 = sp.symbols('a1 a2', real=True)
    rates = {alpha.diff(t, 2): a2, alpha.diff(t): a1}
    accel, velocity = accel.subs(rates), velocity.subs(rates)
    along = accel.diff(a2)                     # acceleration = along a'' + rest
    rest = accel.subs(a2, 0)
    tangent = surface.diff(a_sym).subs(on_edge)   # P_a: relative velocity = a' P_a
    radial = sp.Matrix([position[0], position[1], 0]) / big_r
    al = sp.Symbol('al')
    exprs = (along, rest, normal.subs(on_edge), tangent, radial, velocity)
    parts = [e.subs(alpha, al) for e in exprs]
    funcs = [sp.lambdify((t, al, a1, om, big_r, r, p), e, 'numpy') for e in parts]

    def solve(t_, a_, a_dot, omega, big_r_, r_, p_, f1, f2, s1):
        vals = [np.array(f(t_, a_, a_dot, omega, big_r_, r_, p_), dtype=float).ravel()
                for f in funcs]
        j, h, n1, tan, rad, vel = vals
        n1 = n1 / np.linalg.norm(n1)
        w_hat = s1 * tan / np.linalg.norm(tan)
        v_hat = vel / np.linalg.norm(vel)
        # m (j a'' + h) = -g e_z + N1 (n1 - f1 w_hat) + N2 (-rad - f2 v_hat)
        matrix = np.column_stack([j, -(n1 - f1 * w_hat), rad + f2 * v_hat])
        return np.linalg.solve(matrix, np.array([0.0, 0.0, -G]) - h)

    return solve


class Edge:
    """A stand-in blade for the core functions: r (m), p (m/rad), outer_radius (m)."""

    def __init__(self, r, p, big_r):
        self.r, self.p, self.outer_radius = r, p, big_r


def random_cases(n, seed=4):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        big_r = rng.uniform(0.05, 0.5)
        r = rng.choice([0.0, rng.uniform(0.0, 0.9) * big_r])
        p = big_r * math.tan(math.radians(rng.uniform(2.0, 60.0)))
        yield (Edge(r, p, big_r), rng.uniform(-40.0, 40.0), rng.uniform(-30.0, 30.0),
               rng.uniform(0.0, 0.8), rng.uniform(0.0, 0.8), rng.choice([-1.0, 1.0]),
               rng.uniform(0, 1.0), rng.uniform(-3.0, 3.0))


def test_edge_equations_match_the_sympy_derivation():
    solve = derived()
    worst = 0.0
    for blade, omega, a_dot, f1, f2, s1, t, a in random_cases(300):
        ref = solve(t, a, a_dot, omega, blade.outer_radius, blade.r, blade.p, f1, f2, s1)
        core = np.array(casing.contact_forces(a_dot, blade, omega, f1, f2, G, s1))
        worst = max(worst, np.max(np.abs(core - ref) / (np.abs(ref) + 1.0)))
    assert worst < 1e-10


def test_frictionless_edge_falls_at_g_p_over_l_squared_whatever_omega():
    for blade, omega, a_dot, _, _, s1, _, _ in random_cases(50, seed=5):
        a_dd, _, n2 = casing.contact_forces(a_dot, blade, omega, 0.0, 0.0, G, s1)
        length2 = blade.outer_radius ** 2 + blade.p ** 2
        assert a_dd == pytest.approx(-G * blade.p / length2, rel=1e-12)
        assert n2 >= 0.0 or casing.contact_forces(a_dot, blade, omega, 0.0, 0.0, G, s1)[1] < 0


def test_closed_blade_terms_reduce():
    blade = Edge(0.0, 0.1 * math.tan(0.3), 0.1)
    u_c, d, length, k = casing.edge_terms(blade)
    assert (u_c, k) == (0.1, 0.0) and d == pytest.approx(length, rel=1e-15)


@pytest.mark.parametrize('r', [0.0, 0.03, 0.08])
def test_entry_impact_keeps_the_part_along_the_edge_with_pushing_impulses(r):
    rng = np.random.default_rng(7)
    big_r, p = 0.1, 0.1 * math.tan(math.radians(15.0))
    blade = Edge(r, p, big_r)
    u_c = math.sqrt(big_r ** 2 - r ** 2)
    # Local frame (e_r, e_psi, e_z) at the edge: eps with u_c = R cos eps, r = R sin eps.
    eps = math.atan2(r, u_c)
    e_u = np.array([math.cos(eps), -math.sin(eps), 0.0])
    p_a = np.array([0.0, -big_r, p])
    n1 = np.array([p * r / big_r, p * u_c / big_r, u_c]) / math.hypot(p, u_c)
    assert abs(n1 @ e_u) < 1e-15 and abs(n1 @ p_a) < 1e-15
    for _ in range(100):
        u_dot, a_dot = rng.uniform(0.0, 3.0), rng.uniform(-30.0, 30.0)
        w = e_u * u_dot + p_a * a_dot
        after = casing.entry_alpha_dot(blade, u_dot, a_dot)
        change = p_a * after - w
        (j1, j2), *_ = np.linalg.lstsq(np.column_stack([n1, -np.array([1.0, 0, 0])]), change,
                                       rcond=None)
        assert np.linalg.norm(j1 * n1 - j2 * np.array([1.0, 0, 0]) - change) < 1e-12
        assert j1 >= -1e-15 and j2 >= -1e-15  # the blade pushes up, the casing inwards
        lost = 0.5 * (w @ w - (p_a * after) @ (p_a * after))
        assert casing.entry_energy_lost(blade, u_dot) == pytest.approx(lost, rel=1e-12)


def params_of(**flat):
    return Params.from_flat(dict({'inner_radius': 0.03, 'outer_radius': 0.1,
                                  'helix_angle_deg': 15.0, 'friction': 0.3}, **flat))


@pytest.mark.parametrize('beta', [5.0, 15.0, 40.0])
@pytest.mark.parametrize('f1,f2', [(0.3, 0.3), (0.2, 0.5), (0.6, 0.25)])
def test_closed_critical_speed_is_the_textbook_formula(beta, f1, f2):
    params = params_of(helix_angle_deg=beta, friction=f1, casing_friction=f2)
    expected = math.sqrt(G * math.tan(math.radians(beta) + math.atan(f1)) / (f2 * 0.1))
    if math.radians(beta) + math.atan(f1) >= 0.5 * math.pi:
        expected = math.inf
    assert steady.critical_speed(params) == pytest.approx(expected, rel=1e-13)


@pytest.mark.parametrize('kind', ['closed', 'open'])
@pytest.mark.parametrize('beta', [15.0, 30.0])
def test_band_edges_are_where_static_friction_runs_out(kind, beta):
    params = params_of(helicoid_type=kind, helix_angle_deg=beta)
    blade, f = params.blade, 0.3
    low, high = steady.co_rotation_band(params)
    n1, _, hold = casing.holding_forces(blade, high, f, G)
    assert hold == pytest.approx(-f * n1, rel=1e-12)      # casing friction pushes it up
    assert casing.carried(blade, high * (1 - 1e-9), f, G, f)
    assert not casing.carried(blade, high * (1 + 1e-9), f, G, f)
    if low > 0.0:                                          # tan(beta) > f: it slides down
        n1, _, hold = casing.holding_forces(blade, low, f, G)
        assert hold == pytest.approx(f * n1, rel=1e-12)
        assert not casing.carried(blade, low * (1 - 1e-9), f, G, f)
    else:
        assert casing.carried(blade, 0.0, f, G, f) and beta == 15.0


@pytest.mark.parametrize('kind', ['closed', 'open'])
@pytest.mark.parametrize('beta', [15.0, 30.0])
def test_steady_states_balance_the_edge_equations(kind, beta):
    params = params_of(helicoid_type=kind, helix_angle_deg=beta, casing_friction=0.4)
    blade, mass = params.blade, params.particle.mass
    low, high = steady.co_rotation_band(params)
    omegas = [0.0, 0.5 * low, 1.01 * high, 1.5 * high, 3.0 * high] if low > 0 else \
        [1.01 * high, 1.5 * high, 3.0 * high]
    for omega in omegas:
        state = steady.steady_state(params, omega)
        s1 = 1.0 if state.regime == 'lifting' else -1.0
        assert state.regime == ('lifting' if omega > high else 'descending')
        a_dd, n1, n2 = casing.contact_forces(state.alpha_dot, blade, omega, 0.3, 0.4, G, s1)
        assert abs(a_dd) < 1e-12 * G / blade.p
        assert mass * n1 == pytest.approx(state.normal_force, rel=1e-12)
        assert mass * n2 == pytest.approx(state.casing_force, rel=1e-12)
        assert state.angular_velocity == pytest.approx(omega - state.alpha_dot, rel=1e-14)
        assert state.lift_speed == pytest.approx(blade.p * state.alpha_dot, rel=1e-14)
        assert math.tan(state.climb_angle) == pytest.approx(
            blade.p * state.alpha_dot / (blade.outer_radius * state.angular_velocity),
            rel=1e-9, abs=1e-15)


@pytest.mark.parametrize('kind', ['closed', 'open'])
def test_blade_speed_grows_monotonically_with_the_climb_angle(kind):
    params = params_of(helicoid_type=kind, helix_angle_deg=30.0)
    for s1 in (1.0, -1.0):
        lo, hi = steady.climb_range(params, s1)
        gammas = np.linspace(lo, hi, 2001)[1:-1]
        omegas = np.array([steady.blade_speed_of_climb(params, g) for g in gammas])
        assert np.all(np.diff(omegas) > 0.0)


def test_below_the_band_it_descends_and_inside_it_is_carried():
    params = params_of(helix_angle_deg=30.0)
    low, high = steady.co_rotation_band(params)
    assert 0.0 < low < high
    assert steady.steady_state(params, 0.5 * low).lift_speed < 0.0
    middle = steady.steady_state(params, 0.5 * (low + high))
    assert middle.regime == 'carried' and middle.lift_speed == 0.0
    still = steady.steady_state(params, 0.0)
    assert still.climb_angle == pytest.approx(-math.radians(30.0), rel=1e-15)


def test_edge_functions_run_element_wise_on_arrays():
    # A vectorized engine calls them on arrays of states: same numbers as one by one.
    blade = Edge(0.03, 0.1 * math.tan(math.radians(15.0)), 0.1)
    rng = np.random.default_rng(11)
    a_dot, omega = rng.uniform(-20, 20, 50), rng.uniform(-30, 30, 50)
    a_dot[0] = omega[0] = 0.0     # the start from rest on a still blade
    s1 = np.where(rng.uniform(size=50) < 0.5, -1.0, 1.0)
    together = casing.contact_forces(a_dot, blade, omega, 0.3, 0.4, G, s1)
    for i in range(50):
        alone = casing.contact_forces(float(a_dot[i]), blade, float(omega[i]), 0.3, 0.4, G,
                                      float(s1[i]))
        assert [float(x[i]) for x in together] == pytest.approx(alone, rel=1e-15, abs=0.0)
    held = casing.holding_forces(blade, omega, 0.4, G)
    assert [float(x[3]) for x in held] == pytest.approx(
        [float(x) for x in casing.holding_forces(blade, float(omega[3]), 0.4, G)], rel=1e-15)
    wall = casing.wall_rhs(0.0, np.array([np.zeros(50), np.zeros(50), omega, a_dot]), 0.1,
                           0.4, G)
    assert np.all(np.isfinite(np.array(wall[2:])))
