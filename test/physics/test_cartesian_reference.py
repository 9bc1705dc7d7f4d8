"""
Simulator trajectories against independent formulations integrated here with solve_ivp.

- The Cartesian model (Newton in the absolute frame, 3x3 solve for u'', alpha'', N at each
  step; reference_models.CartesianModel) on the paper's closed and open blades, unbounded,
  omega 0, 10 and 20, with and without friction: positions agree to 1e-8 m over 1 s, or
  until the particle stops sliding.
- The default integrator accuracy: within 1e-9 m of the reference at rtol 1e-12.
- The disk limit (beta = 0, r = 0, no shaft): the trajectory of eq. (16) and N = m g.

"""

import math

from helicoid_sim.core import Params, Simulator
import helpers
from helpers import G, MASS, TIGHT
import numpy as np
import pytest
from reference_models import CartesianModel, disk_rhs
from scipy.integrate import solve_ivp

PAPER = dict(helpers.PAPER, mass=MASS, casing=False, **TIGHT)
# Starts where N stays positive all along (checked on the reference path below).
START = {'closed': {'start_radius': 0.05, 'start_u_dot': 0.05, 'start_alpha_dot': 2.0},
         'open': {'start_radius': 0.06, 'start_u_dot': 0.05, 'start_alpha_dot': 2.0}}
POSITION_TOL = 1e-8       # m


def simulate(flat, t_end, n):
    trajectory = Simulator(Params.from_flat(flat)).run(t_end, t_eval=np.linspace(0, t_end, n))
    return trajectory, {name: trajectory.column(name) for name in (
        't', 'x', 'y', 'z', 'vx', 'vy', 'vz', 'u', 'alpha', 'normal_force')}


def compare_with_cartesian(flat):
    """
    Run flat parameters in the Simulator and the Cartesian model; return max |dp| (m).

    Checks on the way that N stays positive on the reference path, that the velocity and N
    agree, and that the runs stop sliding together.

    """
    kind = flat['helicoid_type']
    model = CartesianModel.from_flat(flat)
    y0 = [math.sqrt(flat['start_radius'] ** 2 - model.r ** 2), 0.0, flat['start_u_dot'],
          flat['start_alpha_dot']]
    t_end = 1.0
    reference = model.solve(y0, t_end, u_min=0.03 if kind == 'closed' else 0.0)
    trajectory, sim = simulate(flat, t_end, 1001)

    # The first event comes where the reference stops sliding (V = 1e-9 m/s there); the
    # simulator calls a particle at rest a little earlier, at V <= 1e-7 m/s (its STOP_SPEED).
    t_stop = trajectory.events[0].t if trajectory.events else t_end
    if reference.status == 1:
        assert [e.type for e in trajectory.events[:1]] == ['stick']
        assert len(reference.t_events[-1]) == 1           # the V -> 0 event, not N or an edge
        assert 0.0 <= reference.t_stop - t_stop < 1e-6
        assert np.linalg.norm(model.relative_velocity(t_stop, reference.sol(t_stop))) < 2e-7
    else:
        assert trajectory.events == ()
    keep = sim['t'] <= min(t_stop, reference.t_stop)
    assert keep.sum() > 500

    errors = []
    for i in np.flatnonzero(keep):
        t = sim['t'][i]
        y = reference.sol(t)
        simulated = [sim['x'][i], sim['y'][i], sim['z'][i]]
        errors.append(np.linalg.norm(model.position(t, y) - simulated))
        velocity = model.velocity(t, y)
        assert np.allclose(velocity, [sim['vx'][i], sim['vy'][i], sim['vz'][i]],
                           rtol=0.0, atol=1e-7)
        n_per_m = model.accelerations(t, y)[2]
        assert n_per_m > 0.0
        assert abs(sim['normal_force'][i] - MASS * n_per_m) < 1e-7 * MASS * G
    return max(errors)


@pytest.mark.parametrize('friction', [0.0, 0.3])
@pytest.mark.parametrize('omega', [0.0, 10.0, 20.0])
@pytest.mark.parametrize('kind', ['closed', 'open'])
def test_cartesian_formulation_agrees_with_simulator(kind, omega, friction):
    flat = dict(PAPER, helicoid_type=kind, omega=omega, friction=friction, **START[kind])
    error = compare_with_cartesian(flat)
    assert error < POSITION_TOL, f'position differs by {error:.2e} m'


@pytest.mark.parametrize('omega', [0.0, 20.0])
@pytest.mark.parametrize('kind', ['closed', 'open'])
def test_default_accuracy_is_within_1e9_m_of_a_tight_reference(kind, omega):
    flat = dict(PAPER, helicoid_type=kind, omega=omega, friction=0.3, **START[kind])
    del flat['rtol'], flat['atol']
    error = compare_with_cartesian(flat)
    assert error < 1e-9, f'position differs by {error:.2e} m'


def solve_disk(y0, t_end, omega, f, g):
    """Integrate eq. (16) from y0 = [rho, alpha, rho', alpha'] until V = 1e-9 m/s or t_end."""
    def stop(t, y):
        return math.hypot(y[2], y[0] * y[3]) - 1e-9
    stop.terminal, stop.direction = True, -1
    return solve_ivp(lambda t, y: disk_rhs(t, y, omega=omega, f=f, g=g), (0.0, t_end), y0,
                     method='DOP853', dense_output=True, events=[stop] if f else None,
                     rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize('omega, friction', [(0.0, 0.0), (0.0, 0.3), (10.0, 0.3),
                                             (20.0, 0.0), (20.0, 0.3)])
def test_disk_limit_follows_eq16_with_n_equal_mg(omega, friction):
    flat = {'helicoid_type': 'closed', 'inner_radius': 0.0, 'outer_radius': 0.1,
            'helix_angle_deg': 0.0, 'casing': False, 'omega': omega, 'friction': friction,
            'gravity': G, 'mass': MASS, 'start_radius': 0.05, 'start_u_dot': 0.5,
            'start_alpha_dot': 3.0, **TIGHT}
    t_end = 1.0
    reference = solve_disk([0.05, 0.0, 0.5, 3.0], t_end, omega, friction, G)
    trajectory, sim = simulate(flat, t_end, 1001)
    t_stop = trajectory.events[0].t if trajectory.events else t_end
    if reference.status == 1:                  # stopped: V = 1e-9 m/s here, 1e-7 m/s in the core
        assert 0.0 <= reference.t_events[0][0] - t_stop < 1e-6
    keep = sim['t'] <= min(t_stop, reference.t[-1])
    assert keep.sum() > 100
    rho, alpha = reference.sol(sim['t'][keep])[:2]
    assert np.max(np.abs(sim['u'][keep] - rho)) < POSITION_TOL
    assert np.max(np.abs(sim['alpha'][keep] - alpha)) * np.max(rho) < POSITION_TOL
    assert np.max(np.abs(sim['z'][keep])) == 0.0
    np.testing.assert_allclose(sim['normal_force'][keep], MASS * G, rtol=1e-14)
