"""
Stage 2 review: regression tests of the defects found in review, against references.

Each test compares the core with something independent of it: a Cartesian integration of
the motion on the casing wall written here, the timer path (advance_to) against one run,
closed forms.

"""

import math

from helicoid_sim.core import Params, Simulator
import numpy as np
from scipy.integrate import solve_ivp

G = 9.81


def wall_reference(sample, big_r, f2, t0, times):
    """
    Integrate the particle on the casing wall alone in Cartesian coordinates from a sample.

    m a = -N2 e_r - f2 N2 v / |v| - m g e_z with N2 / m = |v_horizontal|^2 / R, the force
    that keeps it on the cylinder x^2 + y^2 = R^2. Return x, y, z (m) at the times (s).

    """
    def rhs(t, s):
        pos, vel = s[:3], s[3:]
        e_r = np.array([pos[0], pos[1], 0.0]) / math.hypot(pos[0], pos[1])
        n2 = (vel[0] ** 2 + vel[1] ** 2) / big_r
        acc = -n2 * e_r - f2 * n2 * vel / np.linalg.norm(vel) - np.array([0.0, 0.0, G])
        return np.concatenate([vel, acc])

    start = [sample.x, sample.y, sample.z, sample.vx, sample.vy, sample.vz]
    sol = solve_ivp(rhs, (t0, times[-1]), start, method='DOP853', t_eval=times,
                    rtol=1e-12, atol=1e-14)
    return sol.y[:3].T


def test_on_casing_output_of_one_run_is_the_wall_motion():
    # A blade turning backwards fast lifts a particle at rest on the edge off the blade:
    # it slides on the wall alone. One run() used to evaluate its output times on the
    # interpolant of the segment's last step, extrapolated (mm wrong); advance_to did not.
    params = Params.from_flat({'omega': -40.0, 'start_radius': 0.1})
    trajectory = Simulator(params).run(0.5)
    lift_off, landing = trajectory.events[0], trajectory.events[1]
    assert (lift_off.type, landing.type) == ('lift_off', 'landing')
    t = trajectory.column('t')
    wall = (trajectory.column('phase') == 'on_casing') & (t < landing.t)
    assert wall.sum() > 50
    got = np.column_stack([trajectory.column(c)[wall] for c in ('x', 'y', 'z')])
    ref = wall_reference(lift_off.sample, 0.1, 0.3, lift_off.t, t[wall])
    assert np.abs(got - ref).max() < 1e-9
    # The timer path gives the same trajectory.
    sim = Simulator(params)
    timer = np.array([[getattr(sim.advance_to(float(s)), c) for c in ('x', 'y', 'z')]
                      for s in t])
    run = np.column_stack([trajectory.column(c) for c in ('x', 'y', 'z')])
    assert np.abs(timer - run).max() < 1e-9
