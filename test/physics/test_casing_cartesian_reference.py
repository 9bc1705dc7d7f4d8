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

from helicoid_sim.core import Params, Simulator
import helpers
from helpers import G, TIGHT
import numpy as np
import pytest
from reference_models import TwoContactModel
from scipy.integrate import solve_ivp

PAPER = dict(helpers.PAPER, **TIGHT)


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
    model = TwoContactModel(blade.r, blade.p, blade.outer_radius, omega, 0.3, f2,
                            (0.0, 0.0, -G))
    reference = solve_ivp(model.rhs, (times[0], times[-1]),
                          [s.x, s.y, s.z, s.vx, s.vy, s.vz], method='DOP853', t_eval=times,
                          rtol=1e-12, atol=1e-14)
    assert reference.success
    simulated = np.column_stack([core.column(n)[1:] for n in ('x', 'y', 'z')])
    error = np.max(np.linalg.norm(reference.y[:3].T - simulated, axis=1))
    assert error < 1e-8, f'positions differ by {error:.2e} m'
    assert core.column('z')[-1] - s.z > 0.05        # it did climb
