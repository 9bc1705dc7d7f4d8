"""
Stage 2 on a tilted screw against the independent Cartesian two-contact model.

reference_models.TwoContactModel (Newton's law in the screw's frame with the blade and the
casing as constraints, gravity (g sin gamma, 0, -g cos gamma) there) starts from the
Simulator's state at the casing entry, turned from frame_id into the screw's frame, and its
positions, turned back into frame_id, agree with the Simulator's over 1 s to 1e-8 m on the
edge, at gamma 30, 60 and 90 degrees for both blades. A horizontal screw's grain that rides
round the casing at low speed is pulled off the top of it by gravity (leave_casing), the way
Newton's law of the wall alone says. The energy balance closes at gamma 45 through the
casing.

"""

import math

from helicoid_sim.core import Params, Simulator
import helpers
from helpers import G, TIGHT
import numpy as np
import pytest
from reference_models import TwoContactModel
from scipy.integrate import solve_ivp

PAPER = dict(helpers.PAPER, **TIGHT)


def turned(gamma, v):
    """Return the vector v (3, ...) of frame_id in the screw's frame: R_y(-gamma) v."""
    c, s = math.cos(gamma), math.sin(gamma)
    return np.array([c * v[0] - s * v[2], v[1], s * v[0] + c * v[2]])


def unturned(gamma, v):
    """Return the vector v (3, ...) of the screw's frame in frame_id: R_y(gamma) v."""
    return turned(-gamma, v)


@pytest.mark.slow
@pytest.mark.parametrize('gamma_deg', [30.0, 60.0, 90.0])
@pytest.mark.parametrize('kind', ['closed', 'open'])
def test_stage2_on_a_tilted_screw_matches_the_cartesian_two_contact_model(kind, gamma_deg):
    params = Params.from_flat(dict(PAPER, helicoid_type=kind, omega=20.0, casing_friction=0.3,
                                   axis_tilt_deg=gamma_deg))
    gamma = math.radians(gamma_deg)
    entry = next(e for e in Simulator(params).run(0.5).events if e.type == 'at_casing')
    times = entry.t + np.linspace(0.0, 1.0, 201)
    core = Simulator(params).run(times[-1], np.append(0.0, times))
    assert set(core.column('phase')[2:]) == {'on_edge'}
    s = entry.sample
    blade = params.blade
    gravity = (G * math.sin(gamma), 0.0, -G * math.cos(gamma))
    model = TwoContactModel(blade.r, blade.p, blade.outer_radius, 20.0, 0.3, 0.3, gravity)
    start = np.concatenate([turned(gamma, (s.x, s.y, s.z)), turned(gamma, (s.vx, s.vy, s.vz))])
    reference = solve_ivp(model.rhs, (times[0], times[-1]), start, method='DOP853',
                          t_eval=times, rtol=1e-12, atol=1e-14)
    assert reference.success
    simulated = np.column_stack([core.column(n)[1:] for n in ('x', 'y', 'z')])
    error = np.max(np.linalg.norm(unturned(gamma, reference.y[:3]).T - simulated, axis=1))
    assert error < 1e-8, f'positions differ by {error:.2e} m'
    assert core.column('axial_advance')[-1] - s.axial_advance > 0.05   # it did climb


@pytest.mark.slow
@pytest.mark.parametrize('kind', ['closed', 'open'])
def test_gravity_pulls_a_grain_off_the_top_of_a_horizontal_casing(kind):
    """
    Flung round a slow horizontal screw, the grain leaves the casing near its top.

    On the edge N2 = R Omega^2 + k N1 + g_r, and gravity's radial part g_r is -g at the top:
    N2 falls through 0 there. The Newton reference's N2 at the Simulator's state of the event
    is 0 (to 1e-6 of g), the grain is above the axis, and it goes on on the blade alone.

    """
    params = Params.from_flat(dict(PAPER, helicoid_type=kind, omega=3.0, casing_friction=0.3,
                                   axis_tilt_deg=90.0, start_radius=0.1,
                                   start_alpha_dot=-40.0))
    events = Simulator(params).run(0.3).events
    assert [e.type for e in events][:3] == ['lift_off', 'landing', 'leave_casing']
    leave = events[2]
    s = leave.sample
    assert s.phase == 'sliding'
    blade = params.blade
    model = TwoContactModel(blade.r, blade.p, blade.outer_radius, 3.0, 0.3, 0.3, (G, 0.0, 0.0))
    gamma = math.pi / 2
    state = np.concatenate([turned(gamma, (s.x, s.y, s.z)), turned(gamma, (s.vx, s.vy, s.vz))])
    n1, n2 = model.normal_forces(leave.t, state)
    assert n1 > 0.0 and abs(n2) < 1e-6 * G
    assert turned(gamma, (s.x, s.y, s.z))[0] < 0.0    # screw x < 0: above the axis


@pytest.mark.slow
@pytest.mark.parametrize('kind', ['closed', 'open'])
def test_energy_balance_closes_at_gamma_45_through_the_casing(kind):
    """The work of the blade and its impulses is the kinetic, potential and friction change."""
    from helicoid_sim.design.work import run_work
    params = Params.from_flat(dict(PAPER, helicoid_type=kind, omega=20.0, casing_friction=0.3,
                                   axis_tilt_deg=45.0))
    events = [e.type for e in Simulator(params).run(0.5).events]
    assert 'at_casing' in events
    work = run_work(params, 0.5)
    assert work.blade > 0.0
    assert abs(work.residual) < 1e-8 * work.scale, (work.residual, work.scale)
