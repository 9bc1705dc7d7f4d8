"""The engine's DOP853 step against scipy's DOP853: same steps, states and dense output."""

from helicoid_sim.core import dop853, dynamics, layout, Params
from helicoid_sim.core.members import members_from_params
from helicoid_sim.core.rhs import rhs
import numpy as np
import pytest
from scipy.integrate import DOP853

Y0 = (0.04, 0.2, 0.3, -2.0)  # m, rad, m/s, rad/s: sliding on a blade without a casing
T_BOUND = 0.5


def step(prm, st):
    """Take one step on the member alone (one lane); return its floor (0.0: taken)."""
    K, W = np.empty((1, dop853.WORK_ROWS, 4)), np.empty((1, dop853.W_WIDTH))
    dop853.steps(prm[None], st[None], np.array([0]), 1, K, W)
    return W[0, dop853.W_FLOOR]


def both():
    """Return (the engine's state row, its parameter row, scipy's solver) at the start."""
    params = Params().with_values(casing=False, rtol=1e-10, atol=1e-12)
    prm = members_from_params([params]).rows()[0]
    st = np.zeros(layout.STATE_WIDTH)
    st[layout.S.PHASE], st[layout.S.OMEGA] = layout.PHASE.SLIDING, params.omega
    st[layout.S.TARGET] = params.omega  # no ramp
    st[layout.S.TAU_BOUND] = T_BOUND
    st[layout.S.Y:layout.S.Y + 4] = Y0
    st[layout.S.F:layout.S.F + 4] = rhs(prm, st, 0.0, Y0)
    dop853.initial_step(prm, st)  # the compiled code's source, run by Python here
    blade, part = params.blade, params.particle
    ref = DOP853(lambda t, y: np.array(dynamics.sliding_rhs(
        t, y, blade, params.omega, part.friction, part.gravity)), 0.0, np.array(Y0),
        T_BOUND, rtol=1e-10, atol=1e-12)
    return st, prm, ref


def test_first_step_and_its_interpolant_equal_scipys():
    # To rounding: scipy's norms are numpy's (np.linalg.norm), summed in another order.
    st, prm, ref = both()
    assert st[layout.S.H] == pytest.approx(ref.h_abs, rel=1e-15)
    # That step is rejected, and the next size depends on the rounding of the error norm:
    # start both from a step that is accepted.
    st[layout.S.H] = ref.h_abs = 1e-3
    assert step(prm, st) == 0.0
    ref.step()
    assert st[layout.S.TAU_NEW] == ref.t
    assert np.allclose(st[layout.S.Y:layout.S.Y + 4], ref.y, rtol=1e-12, atol=1e-16)
    dense = ref.dense_output()
    for t in np.linspace(st[layout.S.TAU_OLD], st[layout.S.TAU_NEW], 7):
        assert np.allclose(dop853.evaluate(st, t), dense(t), rtol=1e-11, atol=1e-16)


def test_whole_run_takes_the_same_steps_to_rounding():
    # The error estimate cancels heavily, so summation order moves step sizes by ~1e-9
    # relative; the step count and the solution must not move beyond that.
    st, prm, ref = both()
    count = 0
    while st[layout.S.TAU] < T_BOUND:
        assert step(prm, st) == 0.0
        st[layout.S.TAU] = st[layout.S.TAU_NEW]
        count += 1
    ref_count = 0
    while ref.status == 'running':
        ref.step()
        ref_count += 1
    assert abs(count - ref_count) <= 1
    assert np.allclose(st[layout.S.Y:layout.S.Y + 4], ref.y, rtol=0.0, atol=1e-9)
    assert count > 15


def test_the_step_floor_is_relative_to_the_segments_start():
    # Time inside the engine counts from the segment's start: the floor (10 ulp of tau) is
    # that of t = 0 however long the run has been, not 10 ulp of the absolute time.
    st, prm, _ = both()
    st[layout.S.H] = 1e-15  # below 10 ulp of 32 s (7.1e-14 s), far above 10 ulp of 0
    assert step(prm, st) == 0.0
