"""
Integrals of the motion along Simulator trajectories, computed from the public samples only.

Per unit mass: the energy 1/2 V^2 + g z (f = 0, omega = 0), the Jacobi integral
1/2 V^2 + g z - 1/2 omega^2 rho^2 (f = 0), its loss to the work of friction f N V / m (f > 0),
and the screw integral K = l_z + p v_z + p g t (f = 0). Runs on the unbounded blade (casing
false), 1 s, tight integrator tolerances, from starts where N stays positive; the comparison
stops at the first event.

"""


from helicoid_sim.core import Params, Simulator
import helpers
from helpers import G, MASS, P_SCREW, TIGHT
import numpy as np
import pytest
from scipy.interpolate import CubicSpline

PAPER = dict(helpers.PAPER, mass=MASS, casing=False, **TIGHT)
START = {'closed': {'start_radius': 0.05, 'start_alpha_dot': -1.0},
         'open': {'start_radius': 0.06, 'start_alpha_dot': -1.0}}
KINDS = ('closed', 'open')


def run(kind, omega, friction, t_end=1.0, n=4001):
    """Run the Simulator; return the columns up to the first event, as a dict of arrays."""
    flat = dict(PAPER, helicoid_type=kind, omega=omega, friction=friction, **START[kind])
    trajectory = Simulator(Params.from_flat(flat)).run(t_end, t_eval=np.linspace(0, t_end, n))
    cols = {name: trajectory.column(name) for name in (
        't', 'x', 'y', 'z', 'vx', 'vy', 'vz', 'rho', 'normal_force', 'friction_force',
        'relative_speed')}
    phase = trajectory.column('phase')
    t_stop = trajectory.events[0].t if trajectory.events else t_end
    keep = (cols['t'] <= t_stop) & (phase == 'sliding')
    assert keep.sum() > n // 10, f'too few sliding samples: events {trajectory.events}'
    assert np.all(cols['normal_force'][keep] > 0.0)
    return {name: col[keep] for name, col in cols.items()}


def drift(values, *terms):
    """Return max |I(t) - I(0)| relative to the largest size of the terms that make I."""
    scale = max(np.max(np.abs(term)) for term in terms)
    return np.max(np.abs(values - values[0])) / scale


@pytest.mark.parametrize('kind', KINDS)
def test_energy_is_conserved_on_a_stationary_frictionless_blade(kind):
    c = run(kind, 0.0, 0.0)
    kinetic, potential = 0.5 * c['relative_speed'] ** 2, G * c['z']
    # On a stationary blade the relative velocity is the absolute one.
    speed = np.sqrt(c['vx'] ** 2 + c['vy'] ** 2 + c['vz'] ** 2)
    assert np.max(np.abs(speed - c['relative_speed'])) < 1e-12
    assert drift(kinetic + potential, kinetic, potential) < 1e-9


@pytest.mark.parametrize('kind', KINDS)
@pytest.mark.parametrize('omega', [10.0, 20.0])
def test_jacobi_integral_is_conserved_without_friction(kind, omega):
    c = run(kind, omega, 0.0)
    kinetic, potential = 0.5 * c['relative_speed'] ** 2, G * c['z']
    centrifugal = -0.5 * omega ** 2 * c['rho'] ** 2
    assert drift(kinetic + potential + centrifugal, kinetic, potential, centrifugal) < 1e-9


@pytest.mark.parametrize('kind', KINDS)
@pytest.mark.parametrize('omega', [0.0, 10.0, 20.0])
def test_jacobi_integral_is_lost_to_the_work_of_friction(kind, omega):
    f = 0.3
    c = run(kind, omega, f)
    jacobi = 0.5 * c['relative_speed'] ** 2 + G * c['z'] - 0.5 * omega ** 2 * c['rho'] ** 2
    np.testing.assert_allclose(c['friction_force'], f * c['normal_force'], rtol=1e-13)
    power = f * c['normal_force'] * c['relative_speed'] / MASS     # W/kg
    # The work from t[0]: the integral of a cubic spline through the power (scipy 1.11 has no
    # cumulative_simpson; the trapezoid rule is off by 1e-8 of the work here, the spline 3e-12).
    work = CubicSpline(c['t'], power).antiderivative()(c['t'])
    loss = jacobi[0] - jacobi
    assert work[-1] > 0.1
    assert np.max(np.abs(loss - work)) < 1e-9 * np.max(work)


@pytest.mark.parametrize('kind', KINDS)
@pytest.mark.parametrize('omega', [0.0, 10.0, 20.0])
def test_screw_integral_is_conserved_without_friction(kind, omega):
    c = run(kind, omega, 0.0)
    l_z = c['x'] * c['vy'] - c['y'] * c['vx']
    lift, fall = P_SCREW * c['vz'], P_SCREW * G * c['t']
    assert drift(l_z + lift + fall, l_z, lift, fall) < 1e-9


def test_screw_integral_is_not_conserved_with_friction():
    """The check above is sensitive: friction (not a screw-symmetric force) breaks K."""
    c = run('closed', 10.0, 0.3)
    l_z = c['x'] * c['vy'] - c['y'] * c['vx']
    lift, fall = P_SCREW * c['vz'], P_SCREW * G * c['t']
    assert drift(l_z + lift + fall, l_z, lift, fall) > 1e-3
