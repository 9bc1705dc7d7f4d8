"""
Stage 2 against an independent Cartesian formulation with two contact forces.

The reference knows nothing of the core's alpha coordinate: the state is the absolute
position and velocity (x, y, z, vx, vy, vz); the blade is the level set G(x, y, z, t) = 0 of
G = z - p alpha(x, y, t), alpha from undoing the blade's turn (sympy gives the derivatives),
the casing the level set x^2 + y^2 = R^2. At each step a 5x5 linear system gives the
acceleration and both normal forces from m a = F and the second time derivatives of both
constraints; scipy's DOP853 integrates it. Started from the core's state at the casing entry,
the two agree over 1 s to 1e-8 m.

"""

import functools
import math

from helicoid_sim.core import Params, Simulator
import helpers
from helpers import G, TIGHT
import numpy as np
import pytest
from scipy.integrate import solve_ivp
import sympy as sp

PAPER = dict(helpers.PAPER, **TIGHT)


@functools.lru_cache(maxsize=None)
def blade_level_set(r, p, omega):
    """Return numeric (grad G, Hessian of G, d(grad G)/dt, G_tt) for the turning blade."""
    x, y, z, t = sp.symbols('x y z t', real=True)
    phi = -omega * t
    bx = sp.cos(phi) * x + sp.sin(phi) * y
    by = -sp.sin(phi) * x + sp.cos(phi) * y
    u = sp.sqrt(bx ** 2 + by ** 2 - r ** 2)
    alpha = sp.atan2(by, bx) - sp.atan2(u, r)
    level = z - p * alpha
    coords = (x, y, z)
    grad = [sp.diff(level, c) for c in coords]
    hess = [[sp.diff(g, c) for c in coords] for g in grad]
    grad_t = [sp.diff(g, t) for g in grad]
    level_tt = sp.diff(level, t, 2)
    args = (x, y, z, t)
    return tuple(sp.lambdify(args, e, 'math') for e in (grad, hess, grad_t, level_tt))


class TwoContactModel:
    """Newton's law with the blade and the casing as constraints, in the absolute frame."""

    def __init__(self, r, p, big_r, omega, f1, f2):
        self.big_r, self.omega, self.f1, self.f2 = big_r, omega, f1, f2
        self.funcs = blade_level_set(r, p, omega)

    def rhs(self, t, state):
        pos, vel = np.array(state[:3]), np.array(state[3:])
        grad, hess, grad_t, level_tt = (f(*pos, t) for f in self.funcs)
        grad, hess, grad_t = np.array(grad), np.array(hess), np.array(grad_t)
        n1 = grad / np.linalg.norm(grad)                      # upward: dG/dz = 1
        w = vel - np.array([self.omega * pos[1], -self.omega * pos[0], 0.0])
        e_r = np.array([pos[0], pos[1], 0.0]) / math.hypot(pos[0], pos[1])
        blade = n1 - self.f1 * w / np.linalg.norm(w)          # per unit N1
        wall = -e_r - self.f2 * vel / np.linalg.norm(vel)      # per unit N2
        matrix = np.zeros((5, 5))
        rhs = np.zeros(5)
        matrix[:3, :3] = np.eye(3)
        matrix[:3, 3], matrix[:3, 4] = -blade, -wall
        rhs[:3] = [0.0, 0.0, -G]
        matrix[3, :3] = grad                                  # d^2 G / dt^2 = 0
        rhs[3] = -(vel @ hess @ vel + 2.0 * grad_t @ vel + level_tt)
        matrix[4, :3] = [pos[0], pos[1], 0.0]                 # d^2 (rho^2) / dt^2 = 0
        rhs[4] = -(vel[0] ** 2 + vel[1] ** 2)
        solution = np.linalg.solve(matrix, rhs)
        return np.concatenate([vel, solution[:3]])


@pytest.mark.parametrize('kind', ['closed', 'open'])
@pytest.mark.parametrize('omega,f2', [(20.0, 0.3), (30.0, 0.5)])
def test_stage2_matches_the_cartesian_two_contact_model(kind, omega, f2):
    params = Params.from_flat(dict(PAPER, helicoid_type=kind, omega=omega,
                                   casing_friction=f2))
    sim = Simulator(params)
    first = sim.run(0.5)
    entry = next(e for e in first.events if e.type == 'at_casing')
    times = entry.t + np.linspace(0.0, 1.0, 201)
    core = Simulator(params).run(times[-1], np.append(0.0, times))
    phase = core.column('phase')[2:]      # at entry.t itself: the sliding state's end
    assert set(phase) == {'on_edge'}, set(phase)
    s = entry.sample
    blade = params.blade
    model = TwoContactModel(blade.r, blade.p, blade.outer_radius, omega, 0.3, f2)
    reference = solve_ivp(model.rhs, (times[0], times[-1]),
                          [s.x, s.y, s.z, s.vx, s.vy, s.vz], method='DOP853', t_eval=times,
                          rtol=1e-12, atol=1e-14)
    assert reference.success
    simulated = np.column_stack([core.column(n)[1:] for n in ('x', 'y', 'z')])
    error = np.max(np.linalg.norm(reference.y[:3].T - simulated, axis=1))
    assert error < 1e-8, f'positions differ by {error:.2e} m'
    assert core.column('z')[-1] - s.z > 0.05        # it did climb
