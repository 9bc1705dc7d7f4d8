"""
A restart after a long run behaves as at t = 0: time in the engine counts from each segment.

The step-size floor is 10 ulp of the time inside the segment, not of the absolute time; the
blade angle is kept within one turn at each segment's start. So a reset at 1e3 s or 1e6 s of
simulated time gives the run from t = 0 again, up to the resolution of the absolute time
itself (1.2e-10 s at 1e6 s).

"""

from helicoid_sim.core import Params, Simulator
from helicoid_sim.core.batch import Batch, members_from_values
import numpy as np
import pytest

CASES = {
    # Issue 10: advanced to 32 s and reset, the old engine ended in error ("step size fell
    # below 7.11e-14 s"): the particle sticks, and starts again from rest after the reset.
    'slow': {'helix_angle_deg': 5.0, 'omega': 5.0},
    # Off the blade into the casing, along the wall, back on the edge (stage 2), ended at
    # end_time (so that the long run before the reset costs nothing).
    'flight': {'helicoid_type': 'closed', 'inner_radius': 0.03, 'omega': -27.0226050600702,
               'friction': 0.5715806493104763, 'helix_angle_deg': 26.7659257478734,
               'start_radius': 0.05546052553735558, 'start_u_dot': 0.5227800436065253,
               'start_alpha_dot': 6.513718100671969, 'end_time': 0.6},
}
TIMES = np.linspace(0.0, 0.6, 25)  # s after the (re)start
BLADE_COLUMNS = ('u', 'alpha', 'u_dot', 'alpha_dot', 'lift_height', 'rho', 'normal_force',
                 'casing_force', 'relative_speed')


def run_after(params: Params, t_reset: float):
    """Return the run of 0.6 s after a reset at t_reset (s); none before at t_reset 0."""
    sim = Simulator(params)
    if t_reset > 0.0:
        sim.advance_to(t_reset)
        sim.reset()
    return sim.run(t_reset + TIMES[-1], t_reset + TIMES)


@pytest.mark.parametrize('name', CASES)
@pytest.mark.parametrize('t_reset', [32.0, 1e3, 1e6])
def test_a_reset_after_a_long_run_is_a_run_from_zero(name, t_reset):
    params = Params.from_flat(CASES[name])
    fresh, late = run_after(params, 0.0), run_after(params, t_reset)
    # The output times themselves are known to 1 ulp of t (1.2e-10 s at 1e6 s): with
    # accelerations up to 1e3 (rad/s^2, m/s^2) the rates then agree to 1e-7.
    tol = 1e-9 if t_reset < 1e4 else 1e-7
    assert late.phase == fresh.phase != 'error'
    events = [e for e in late.events if e.type != 'restart']
    assert [e.type for e in events] == [e.type for e in fresh.events]
    assert np.allclose([e.t - t_reset for e in events], [e.t for e in fresh.events],
                       rtol=0.0, atol=1e-9)
    assert late.column('phase').tolist() == fresh.column('phase').tolist()
    for name in BLADE_COLUMNS:
        assert np.allclose(late.column(name), fresh.column(name), rtol=tol, atol=tol), name
    assert np.allclose(np.hypot(late.column('x'), late.column('y')),
                       np.hypot(fresh.column('x'), fresh.column('y')), rtol=0.0, atol=tol)


def test_the_batch_refed_after_a_long_run_runs_as_from_zero():
    base = Params.from_flat(CASES['slow'])
    batch = Batch(members_from_values(base, {'start_angle': np.zeros(2)}))
    batch.advance_to(1e6)
    batch.refeed(np.array([1]), np.array([0.0]))
    batch.advance_to(1e6 + 2.0)
    fresh = Simulator(base).advance_to(2.0)
    assert abs(batch.positions()[2, 1] - fresh.z) < 1e-9
    assert abs(np.hypot(*batch.positions()[:2, 1]) - fresh.rho) < 1e-9
