"""
design/batch.py against the single-member functions it stands for, over many members.

A seeded random set of members: both blades, below and above omega_cr, at the edges of the
parameter ranges (a flat and a nearly vertical blade, no friction, no casing friction, no
gravity, omega 0 and +-1000 rad/s, omega at omega_cr exactly). Every figure within 1e-12 of
throughput.figures (sums whose terms cancel: of the terms' size), every field of the steady
state within 1e-12 of steady.steady_state.

"""

import math
import sys
import warnings

from helicoid_sim.core.params import Params
from helicoid_sim.design import batch, steady, throughput
import numpy as np
import pytest
from scipy.optimize import brentq

RELATIVE = 1e-12
MEMBERS = 1500


def _random_params(rng):
    """Return one random Params (None where the draw is not a valid blade)."""
    kind = str(rng.choice(['closed', 'open']))
    radius = rng.uniform(0.02, 1.0)
    helix = rng.choice([rng.uniform(1.0, 60.0), 89.9] + ([0.0] if kind == 'closed' else []))
    values = {'helicoid_type': kind, 'outer_radius': radius,
              'inner_radius': rng.choice([0.0, rng.uniform(0.0, 0.7) * radius]),
              'helix_angle_deg': float(helix),
              'friction': float(rng.choice([0.0, rng.uniform(0.01, 1.5), 10.0])),
              'casing_friction': float(rng.choice([-1.0, 0.0, rng.uniform(0.0, 1.5)])),
              'gravity': float(rng.choice([9.81, rng.uniform(0.1, 100.0), 0.0])),
              'mass': rng.uniform(0.01, 10.0), 'fill_factor': rng.uniform(0.0, 1.0),
              'bulk_density': rng.uniform(100.0, 2000.0),
              'shaft_diameter': float(rng.choice([-1.0, 0.5 * rng.uniform(0.0, radius)]))}
    try:
        params = Params.from_flat(values, check_start=False)
    except ValueError:
        return None
    critical = steady.critical_speed(params)
    near = critical if math.isfinite(critical) and critical < 1000.0 else 10.0
    omega = rng.choice([near * rng.uniform(0.5, 1.5), near, rng.uniform(0.0, 60.0),
                        rng.uniform(-10.0, 0.0), 0.0, 1000.0, -1000.0])
    return params.with_values(omega=float(np.clip(omega, -1000.0, 1000.0)))


@pytest.fixture(scope='module')
def members():
    rng = np.random.default_rng(20261223)
    params = []
    while len(params) < MEMBERS:
        drawn = _random_params(rng)
        if drawn is not None:
            params.append(drawn)
    return params


def _close(expected, got):
    expected, got = np.asarray(expected, dtype=float), np.asarray(got, dtype=float)
    same = (expected == got) | (np.isnan(expected) & np.isnan(got))
    with np.errstate(invalid='ignore'):
        near = np.abs(got - expected) <= RELATIVE * np.abs(expected)
    return same | near


def test_the_set_covers_both_blades_every_regime_and_both_sides_of_omega_cr(members):
    kinds = {p.blade.helicoid_type for p in members}
    regimes = {steady.steady_state(p).regime for p in members}
    critical = np.array([steady.critical_speed(p) for p in members])
    omega = np.array([p.omega for p in members])
    assert kinds == {'closed', 'open'}
    assert regimes == {steady.LIFTING, steady.CARRIED, steady.DESCENDING, steady.NONE}
    assert (omega < critical).sum() > 100 and (omega > critical).sum() > 100
    assert (omega == critical).sum() > 10


def test_steady_states_equal_steady_state_member_by_member(members):
    got = batch.steady_states(batch.designs_from_params(members))
    states = [steady.steady_state(p) for p in members]
    assert list(got['regime']) == [s.regime for s in states]
    for name in batch.STATE_FIELDS:
        close = _close([getattr(s, name) for s in states], got[name])
        assert close.all(), (name, np.flatnonzero(~close)[:5])


# The figures that are sums of terms which may cancel: the torque's (N p u / sqrt(p^2 + u^2)
# less the friction's moment: 0 for a grain carried without casing friction), and the
# powers made of it. Where they cancel both sides are rounding, held to the terms' size.
CANCELLING = ('shaft_torque', 'blade_power', 'kinetic_power', 'drive_power_per_height')


def _torque_scale(params):
    """Return the size (N m/kg) of the terms of the steady state's torque."""
    state = steady.steady_state(params)
    part = params.particle
    forces = (abs(state.normal_force) + abs(state.casing_force)) / part.mass
    return params.blade.outer_radius * forces * (1.0 + part.f_static + part.f_casing)


def test_figures_equal_design_figures_member_by_member(members):
    with warnings.catch_warnings():
        warnings.simplefilter('error')  # nan and inf where there is no steady state: quietly
        got = batch.figures(batch.designs_from_params(members))
    expected = [throughput.figures(p) for p in members]
    assert list(got['regime']) == [e['regime'] for e in expected]
    torque = np.array([_torque_scale(p) for p in members])
    omega = np.abs([p.omega for p in members])
    height = np.array([throughput.mass_per_height(p) for p in members])
    for name in expected[0]:
        if name == 'regime':
            continue
        want = np.array([e[name] for e in expected])
        close = _close(want, got[name])
        if name in CANCELLING:
            scale = torque * (omega if name != 'shaft_torque' else 1.0) * (
                height if name == 'drive_power_per_height' else 1.0)
            with np.errstate(invalid='ignore'):
                close |= np.abs(got[name] - want) <= RELATIVE * scale
        assert close.all(), (name, np.flatnonzero(~close)[:5])


def test_a_casing_friction_near_zero_has_no_steady_state_and_no_warning():
    # f2 = 3.45e-308 with f1 = 0 puts N2 past the largest float (a fuzz finding: a NaN in
    # brentq); 1e-300 still has a float answer, a descent at 1e149 m/s.
    members = [Params().with_values(helicoid_type=kind, friction=f1, casing_friction=f2,
                                    omega=omega)
               for kind in ('closed', 'open') for f1 in (0.0, 0.3)
               for f2 in (5e-324, 3.45e-308, 1e-300, 1e-30) for omega in (0.0, 10.0, 1000.0)]
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        got = batch.figures(batch.designs_from_params(members))
        expected = [throughput.figures(p) for p in members]
    assert list(got['regime']) == [e['regime'] for e in expected]
    assert steady.steady_state(members[4]).message == steady.TOO_FAST
    for name in expected[0]:
        if name != 'regime':
            want = np.array([e[name] for e in expected])
            assert _close(want, got[name]).all(), name


def test_designs_from_values_equal_designs_from_params():
    base = Params()
    values = {'omega': [1.0, 20.0, 30.0], 'helicoid_type': ['closed', 'open', 'open'],
              'static_friction': [-1.0, 0.5, 0.9], 'shaft_diameter': [-1.0, 0.01, 0.02]}
    params = [base.with_values(**{k: v[i] for k, v in values.items()}) for i in range(3)]
    a, b = batch.designs_from_values(base, values), batch.designs_from_params(params)
    for group in ('blade', 'particle', 'bulk'):
        for name, column in vars(getattr(a, group)).items():
            assert (column == vars(getattr(b, group))[name]).all(), name
    assert (a.omega == b.omega).all() and (a.shaft_radius == b.shaft_radius).all()


def test_brentq_many_takes_brentq_steps():
    targets = np.linspace(-3.0, 7.0, 41)
    cases = [(lambda x, c: x ** 3 - c, -5.0, 5.0),
             (lambda x, c: np.cos(x) - c / 10.0 - x, -20.0, 20.0)]
    for f, low, high in cases:
        roots = batch.brentq_many(lambda x, i: f(x, targets[i]), np.full(targets.size, low),
                                  np.full(targets.size, high), 1e-15,
                                  4 * sys.float_info.epsilon, 200)
        expected = [brentq(lambda x: f(x, c), low, high, xtol=1e-15,
                           rtol=4 * sys.float_info.epsilon, maxiter=200) for c in targets]
        assert roots.tolist() == expected


def test_brentq_many_refuses_what_brentq_refuses():
    with pytest.raises(ValueError):
        batch.brentq_many(lambda x, i: x * x + 1.0, np.array([-1.0]), np.array([1.0]), 1e-12,
                          1e-15, 100)
    with pytest.raises(RuntimeError):
        batch.brentq_many(lambda x, i: x - 0.3, np.array([-1.0]), np.array([1.0]), 1e-300,
                          1e-15, 2)
