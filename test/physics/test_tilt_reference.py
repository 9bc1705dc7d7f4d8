"""
The Simulator on a tilted screw against the independent reference, in frame_id.

reference_models.HybridReference (the Cartesian 3x3 system with the blade at R_y(gamma)
Rz(phi(t)), gravity (0, 0, -g), flights as parabolas, landings that lose the normal relative
velocity, stick and slip by the holding force of Newton's law) runs the same start as the
Simulator, casing false, and the positions the Simulator reports (frame_id) agree to 1e-8 m
at every output time, its events at the same times, for both blades at gamma 30, 60 and 90
degrees; and a grain that sticks and slips within a revolution (gamma 10, and four times
in turn at gamma 30, the holding margin checked at each stick).

"""

import math

from helicoid_sim.core import Params, Simulator
import numpy as np
import pytest
from reference_models import CartesianModel, HybridReference

G = 9.81
POSITION_TOL = 1e-8   # m
TIME_TOL = 1e-9       # s
BASE = {'inner_radius': 0.03, 'outer_radius': 0.1, 'helix_angle_deg': 15.0, 'casing': False,
        'gravity': G, 'mass': 2.0, 'rtol': 1e-12, 'atol': 1e-14}


def compare(flat, t_end, n=2001):
    """
    Run flat parameters in the Simulator and the reference; return (max |dp| m, events).

    The events of both agree in type and time (to TIME_TOL) up to where the reference ends;
    positions are compared at the output times inside the reference's segments.

    """
    params = Params.from_flat(flat)
    trajectory = Simulator(params).run(t_end, t_eval=np.linspace(0.0, t_end, n))
    blade = params.blade
    model = CartesianModel.from_flat(flat)
    reference = HybridReference(model, u_min=blade.u_min)
    y0 = (params.start.start_radius if blade.r == 0.0 else
          math.sqrt(params.start.start_radius ** 2 - blade.r ** 2), params.start.start_angle,
          params.start.start_u_dot, params.start.start_alpha_dot)
    segments, ref_events = reference.run(y0, t_end)
    t_ref_end = segments[-1][2]
    sim_events = [(e.type, e.t) for e in trajectory.events if e.t <= t_ref_end + TIME_TOL]
    assert [k for k, _ in sim_events][:len(ref_events)] == [k for k, _ in ref_events]
    for (_, t_sim), (_, t_ref) in zip(sim_events, ref_events):
        assert abs(t_sim - t_ref) < TIME_TOL
    t, pos = trajectory.column('t'), np.column_stack(
        [trajectory.column(name) for name in ('x', 'y', 'z')])
    errors = []
    for segment in segments:
        inside = np.flatnonzero((t > segment[1] + TIME_TOL) & (t < segment[2] - TIME_TOL))
        errors += [np.linalg.norm(reference.position(segment, t[i]) - pos[i]) for i in inside]
    assert len(errors) > n // 4
    return max(errors), ref_events


# The paper's starts at rest: closed at the shaft, open on the hole's edge (N < 0: it flies).
STARTS = {'closed': {'start_radius': 0.03}, 'open': {'start_radius': 0.03}}


@pytest.mark.slow
@pytest.mark.parametrize('gamma', [30.0, 60.0, 90.0])
@pytest.mark.parametrize('kind', ['closed', 'open'])
def test_tilted_screw_follows_the_reference(kind, gamma):
    flat = dict(BASE, helicoid_type=kind, omega=20.0, friction=0.3, axis_tilt_deg=gamma,
                **STARTS[kind])
    error, _ = compare(flat, 1.0)
    assert error < POSITION_TOL, f'position differs by {error:.2e} m'


@pytest.mark.slow
def test_a_grain_sticks_and_slips_within_a_revolution():
    """
    At gamma 10 the holding force turns with the blade: stuck, slipping, stuck again.

    Where the grain is held, Newton's law in frame_id (CartesianModel.at_rest) gives the
    holding margin f_s N - |F|: positive while the Simulator says stuck, 0 where it slips.

    """
    flat = dict(BASE, helicoid_type='closed', omega=3.0, friction=0.6, axis_tilt_deg=10.0,
                start_radius=0.06)
    events = Simulator(Params.from_flat(flat)).run(3.0).events
    assert [e.type for e in events][:3] == ['stick', 'slip', 'stick']
    stick, slip = events[0], events[1]
    assert events[2].t - stick.t < 2.0 * math.pi / 3.0          # within one revolution
    model = CartesianModel.from_flat(flat)

    def margin(t):
        normal, hold = model.at_rest(t, stick.sample.u, stick.sample.alpha)
        return 0.6 * normal - hold

    held = np.linspace(stick.t, slip.t, 2001)[:-1]
    assert min(margin(t) for t in held) > 0.0
    assert abs(margin(slip.t)) < 1e-9                            # m/s^2
    assert margin(slip.t + 1e-3) < 0.0
    np.testing.assert_allclose([slip.sample.u, slip.sample.alpha],
                               [stick.sample.u, stick.sample.alpha], rtol=0.0, atol=0.0)


@pytest.mark.slow
@pytest.mark.parametrize('kind', ['closed', 'open'])
def test_energy_balance_closes_at_gamma_45_through_flight_and_landing(kind):
    """The work of the blade and its impulses is the kinetic, potential and friction change."""
    from helicoid_sim.design.work import run_work
    params = Params.from_flat(dict(BASE, helicoid_type=kind, omega=20.0, friction=0.3,
                                   axis_tilt_deg=45.0, **STARTS[kind]))
    work = run_work(params, 0.5)
    events = [e.type for e in Simulator(params).run(0.5).events]
    if kind == 'open':
        assert events[:2] == ['lift_off', 'landing'] and work.impact_losses > 0.0
    assert work.blade > 0.0
    assert abs(work.residual) < 1e-8 * work.scale


@pytest.mark.slow
def test_at_30_degrees_the_grain_sticks_and_slips_in_turn_each_revolution():
    """
    At gamma 30 a grain on a slow blade sticks and slips in turn, four times in 6 s.

    At each stick Newton's law in frame_id gives a positive holding margin f_s N - |F| at the
    stuck place while the Simulator says stuck, 0 where it slips, negative just after; each
    stick and the slip after it are within one revolution.

    """
    omega, friction = 5.0, 1.0
    flat = dict(BASE, helicoid_type='closed', omega=omega, friction=friction,
                axis_tilt_deg=30.0, start_radius=0.06)
    events = Simulator(Params.from_flat(flat)).run(6.0).events
    assert [e.type for e in events][:8] == ['stick', 'slip'] * 4
    model = CartesianModel.from_flat(flat)
    for stick, slip in zip(events[0:8:2], events[1:8:2]):
        assert slip.t - stick.t < 2.0 * math.pi / omega

        def margin(t, stick=stick):
            normal, hold = model.at_rest(t, stick.sample.u, stick.sample.alpha)
            return friction * normal - hold

        held = np.linspace(stick.t, slip.t, 501)[:-1]
        assert min(margin(t) for t in held) > 0.0
        assert abs(margin(slip.t)) < 1e-9                        # m/s^2
        assert margin(slip.t + 1e-3) < 0.0
        assert (slip.sample.u, slip.sample.alpha) == (stick.sample.u, stick.sample.alpha)
