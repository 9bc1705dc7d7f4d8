"""
The paper's open start (u0 = 0 on the vertical inner edge, omega = 10) checked from outside.

At rest on the blade there, N = -m r omega^2 < 0, so the particle flies from t = 0. Computed
here without the core: the ballistic path from the blade's velocity at the start, the time it
meets the turning blade sheet again, the normal part of its relative velocity lost there, the
state it slides on with, and the sliding that follows (the Cartesian model) to the casing.

"""

import math

from helicoid_sim.core import Params, Simulator
from helpers import G, MASS, TIGHT
import numpy as np
import pytest
from reference_models import CartesianModel
from scipy.optimize import brentq

R_HOLE, R_OUT, OMEGA = 0.03, 0.1, 10.0
P_SCREW = R_OUT * math.tan(math.radians(15.0))
FLAT = {'helicoid_type': 'open', 'inner_radius': R_HOLE, 'outer_radius': R_OUT,
        'helix_angle_deg': 15.0, 'friction': 0.3, 'omega': OMEGA, 'gravity': G, 'mass': MASS,
        'start_radius': R_HOLE, 'start_angle': 0.0, **TIGHT}


def rot(phi):
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def ballistic(t):
    """Return the absolute position and velocity in flight from (r, 0, 0), eq. (5) at t = 0."""
    # At rest on the blade at u = 0, alpha = 0: p = (r, 0, 0), velocity = blade's (0, -r w, 0).
    return (np.array([R_HOLE, -R_HOLE * OMEGA * t, -0.5 * G * t * t]),
            np.array([0.0, -R_HOLE * OMEGA, -G * t]))


def on_blade(t, x):
    """Return (u, alpha, height above the blade sheet alpha is on) of point x at time t."""
    X, Y, Z = rot(OMEGA * t) @ x                  # blade axes: undo phi = -omega t
    rho = math.hypot(X, Y)
    u = math.sqrt(max(rho * rho - R_HOLE * R_HOLE, 0.0))
    # X + iY = (r + iu) e^(i alpha), eq. (1); no sheet other than the start's is near here.
    alpha = math.atan2(Y, X) - math.atan2(u, R_HOLE)
    return u, alpha, Z - P_SCREW * alpha


def normal(t, u, alpha):
    n = np.array([P_SCREW * math.cos(alpha), P_SCREW * math.sin(alpha), u])
    return rot(-OMEGA * t) @ (n / np.linalg.norm(n))


@pytest.fixture(scope='module')
def run():
    trajectory = Simulator(Params.from_flat(dict(FLAT, casing=True))).run(
        0.3, t_eval=np.linspace(0.0, 0.3, 3001))
    return trajectory, {name: trajectory.column(name) for name in (
        't', 'phase', 'x', 'y', 'z', 'vx', 'vy', 'vz')}


def test_flight_is_ballistic_until_the_blade_sheet_is_met(run):
    trajectory, c = run
    assert [e.type for e in trajectory.events][:2] == ['lift_off', 'landing']
    assert trajectory.events[0].t == 0.0
    t_land = trajectory.events[1].t
    # Independent landing time: the ballistic point's height above its sheet crosses zero.
    t_ref = brentq(lambda t: on_blade(t, ballistic(t)[0])[2], 1e-3, 0.1, xtol=1e-15)
    assert abs(t_land - t_ref) < 1e-10
    flight = c['t'] < t_land
    assert np.all(c['phase'][flight] == 'flight') and flight.sum() > 100
    for i in np.flatnonzero(flight):
        x, v = ballistic(c['t'][i])
        assert np.max(np.abs([c['x'][i], c['y'][i], c['z'][i]] - x)) < 1e-12
        assert np.max(np.abs([c['vx'][i], c['vy'][i], c['vz'][i]] - v)) < 1e-12
        if c['t'][i] > 1e-3:
            assert on_blade(c['t'][i], x)[2] > 0.0           # above the sheet all along


def test_landing_loses_the_normal_relative_velocity(run):
    trajectory, _ = run
    landing = trajectory.events[1]
    t = landing.t
    x, v = ballistic(t)
    u, alpha, height = on_blade(t, x)
    assert abs(height) < 1e-12
    blade_velocity = np.cross([0.0, 0.0, -OMEGA], x)           # the blade turns by -omega t
    v_rel = v - blade_velocity
    n = normal(t, u, alpha)
    v_n = v_rel @ n
    assert v_n < 0.0                                             # it hits the blade
    assert landing.energy_lost == pytest.approx(0.5 * MASS * v_n ** 2, rel=1e-9)
    s = landing.sample
    assert s.phase == 'sliding'
    np.testing.assert_allclose([s.x, s.y, s.z], x, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose([s.vx, s.vy, s.vz], v - v_n * n, rtol=0.0, atol=1e-9)
    v_t = v_rel - v_n * n
    assert s.relative_speed == pytest.approx(np.linalg.norm(v_t), rel=1e-9)
    # Blade coordinates and rates after landing: S_u u' + S_a a' = v_t in blade axes.
    s_u = np.array([-math.sin(alpha), math.cos(alpha), 0.0])
    s_a = np.array([-R_HOLE * math.sin(alpha) - u * math.cos(alpha),
                    R_HOLE * math.cos(alpha) - u * math.sin(alpha), P_SCREW])
    rates = np.linalg.lstsq(np.column_stack([s_u, s_a]), rot(OMEGA * t) @ v_t, rcond=None)[0]
    np.testing.assert_allclose([s.u, s.alpha], [u, alpha], rtol=0.0, atol=1e-11)
    np.testing.assert_allclose([s.u_dot, s.alpha_dot], rates, rtol=1e-9, atol=1e-9)


def test_sliding_after_landing_follows_the_cartesian_model_to_the_casing(run):
    trajectory, c = run
    landing, casing = trajectory.events[1], trajectory.events[2]
    assert casing.type == 'at_casing'
    model = CartesianModel.from_flat(FLAT)
    s = landing.sample
    u_max = math.sqrt(R_OUT ** 2 - R_HOLE ** 2)
    reference = model.solve([s.u, s.alpha, s.u_dot, s.alpha_dot], 0.3, t0=landing.t,
                            u_min=0.0, u_max=u_max)
    assert len(reference.t_events[2]) == 1                       # u reached u_max first
    assert abs(reference.t_stop - casing.t) < 1e-10
    sliding = (c['t'] > landing.t) & (c['t'] < casing.t)
    assert sliding.sum() > 500
    simulated = np.column_stack([c['x'], c['y'], c['z']])
    errors = [np.linalg.norm(model.position(t, reference.sol(t)) - simulated[i])
              for i, t in zip(np.flatnonzero(sliding), c['t'][sliding])]
    assert max(errors) < 1e-8, f'position differs by {max(errors):.2e} m'
