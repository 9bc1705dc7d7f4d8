"""
The node's stream of grains (core/stream.py) against the same stream run grain by grain.

The Cloud runs the grains fed together as one Batch member and places each by the
helicoid's screw symmetry (geometry.screw); here every grain is a Batch member of its own,
fed and fed again as the Cloud feeds (the same seeded angles), as the engine runs any
particle. Through every phase: sliding, at rest, flight, on the edge, carried, on the wall;
with a top (conveyor_height), where each grain of a cohort is discharged by the member's
chain of tops, one per grain: lifting at the casing through it, and in flights over it.

"""

import math

from helicoid_sim.core import Params
from helicoid_sim.core.batch import Batch, members_from_values
from helicoid_sim.core.geometry import absolute_position, screw, screw_motion
from helicoid_sim.core.stream import Cloud, SEED
import numpy as np
import pytest

GRAINS = 40
TICKS = np.arange(0.0, 0.605, 0.01)  # s, a node at 100 Hz
POSITION_TOL = 1e-9  # m: the integration's own error (rtol 1e-10) is of this size

CASES = {
    # The node's benchmark (config/unbounded.yaml): sliding out, fed again at end_time.
    'unbounded': {'casing': False, 'omega': 20.0, 'end_time': 0.25},
    # The paper's compartment: to the casing, carried (10 rad/s) or lifting (20 rad/s).
    'carried': {'omega': 10.0, 'end_time': 0.4},
    'lifting': {'omega': 20.0},
    # The paper's open start at rest on the inner edge: lift-off, flight, landing.
    'open': {'helicoid_type': 'open', 'inner_radius': 0.03, 'start_radius': 0.03,
             'omega': 10.0},
    # A stationary blade: thrown outward, friction stops it and it sticks.
    'stuck': {'omega': 0.0, 'helix_angle_deg': 10.0, 'start_radius': 0.08,
              'start_u_dot': 0.2, 'casing': False},
    # Flies off the blade into the casing, onto the wall alone.
    'wall': {'helicoid_type': 'closed', 'inner_radius': 0.03, 'omega': -27.0226050600702,
             'friction': 0.5715806493104763, 'helix_angle_deg': 26.7659257478734,
             'start_radius': 0.05546052553735558, 'start_u_dot': 0.5227800436065253,
             'start_alpha_dot': 6.513718100671969},
    # On the edge with N1 < 0, off onto the casing wall, under the next turn; end_time.
    'under': {'helicoid_type': 'closed', 'inner_radius': 0.02,
              'helix_angle_deg': 28.19003567669405, 'omega': -51.307489796272996,
              'friction': 0.7848456058455751, 'casing_friction': 0.5575349454281405,
              'start_radius': 0.1, 'start_alpha_dot': 16.58625458555207, 'end_time': 0.3},
}
TOPS = {
    # Lifting at the casing through the top (m), each grain at its own time, 5 a tick in
    # GRAINS_MANY; the grains that start above it (z0 = p alpha0 up to 0.168 m) are alone.
    'lifting': {'omega': 25.0, 'conveyor_height': 0.15},
    # As lifting, with end_time: it ends the cohorts whose first grains have left.
    'ended': {'omega': 25.0, 'conveyor_height': 0.15, 'end_time': 0.3},
    # Off the edge onto the wall, under the next turn: the top crossed in flights.
    'flight': {**CASES['under'], 'end_time': 0.0, 'conveyor_height': 0.1},
}
GRAINS_MANY = 400


def per_grain(params: Params, count: int):
    """Yield (positions (3, count) m, phases, grains fed again) at TICKS, grain by grain."""
    rng = np.random.default_rng(SEED)
    members = members_from_values(params, {'start_angle': rng.uniform(0.0, 2 * math.pi, count)})
    batch = Batch(members, keep_events=False)
    refed = 0
    for t in TICKS:
        batch.advance_to(t)
        phases = set(batch.phase_names())
        done = np.flatnonzero(batch.finished)
        if done.size:
            batch.refeed(done, rng.uniform(0.0, 2 * math.pi, done.size))
            refed += done.size
        yield batch.positions(), phases, refed


def compare(values: dict, grains: int = GRAINS, watch=None):
    """Return (largest position difference m, phases met, refed, the Cloud) over TICKS."""
    params = Params.from_flat(values)
    cloud = Cloud(params, grains)
    worst, phases = 0.0, set()
    for t, (expected, met, refed) in zip(TICKS, per_grain(params, grains)):
        before = cloud._member.copy(), cloud._start_angle.copy()
        got = cloud.advance_to(t)
        assert cloud.refed == refed, t
        worst = max(worst, float(np.abs(got - expected).max()))
        phases |= met
        if watch is not None:
            watch(cloud, *before)
    return worst, phases, cloud.refed, cloud


@pytest.fixture(scope='module')
def runs():
    return {name: compare(values) for name, values in CASES.items()}


@pytest.mark.parametrize('name', CASES)
def test_every_grain_moves_as_its_own_run_would(runs, name):
    worst, _, _, cloud = runs[name]
    assert worst <= POSITION_TOL
    assert cloud.batch.n == cloud.members == 1  # the grains fed together: one member


def test_the_cases_meet_every_phase_and_feed_again(runs):
    phases = set().union(*(met for _, met, _, _ in runs.values()))
    assert {'sliding', 'stuck', 'flight', 'on_edge', 'carried', 'on_casing', 'ended',
            'under_blade'} <= phases
    assert runs['unbounded'][2] == runs['under'][2] == 2 * GRAINS  # fed together again


@pytest.fixture(scope='module')
def went_on():
    """Return the lifting case's run with, per tick, grains discharged from a cohort going on."""
    ticks = []

    def watch(cloud, member, angle):
        refed = cloud._start_angle != angle
        # Discharged from a member that still moves grains not fed again: its chain went on.
        chained = refed & np.isin(member, member[~refed])
        ticks.append(np.bincount(member[chained], minlength=cloud.batch.n))

    return compare(TOPS['lifting'], GRAINS_MANY, watch), ticks


@pytest.mark.parametrize('name', TOPS)
def test_with_a_top_every_grain_moves_and_is_fed_again_as_its_own_run_would(name):
    worst, phases, refed, cloud = compare(TOPS[name])
    assert 'discharged' in phases and refed > 0
    assert ('ended' in phases) == (name == 'ended')
    assert worst <= POSITION_TOL
    assert cloud.members < GRAINS  # the grains fed together: one member, but those above


def test_grains_of_a_cohort_discharged_within_a_tick_are_fed_again_at_its_end(went_on):
    (worst, phases, refed, cloud), ticks = went_on
    assert worst <= POSITION_TOL and 'discharged' in phases
    most = max(counts.max(initial=0) for counts in ticks)
    assert most >= 2  # several grains of one member in one tick, the member going on
    assert sum(counts.sum() for counts in ticks) > GRAINS_MANY // 2
    assert cloud.members < GRAINS_MANY // 2  # one a tick, and the grains above the top


def test_the_flight_case_crosses_the_top_in_flight():
    params = Params.from_flat(TOPS['flight'])
    angles = np.random.default_rng(SEED).uniform(0.0, 2 * math.pi, GRAINS)
    run = Batch(members_from_values(params, {'start_angle': angles})).run(TICKS[-1])
    in_flight = 0
    for i in range(GRAINS):
        types = [kind for kind, _ in run.member_events(i)]
        if 'discharge' in types:
            before = [kind for kind in types[:types.index('discharge')]
                      if kind in ('lift_off', 'landing', 'at_casing')]
            in_flight += bool(before) and before[-1] == 'lift_off'
    assert in_flight >= 3


@pytest.mark.parametrize('kind, inner', [('closed', 0.03), ('open', 0.02)])
def test_screw_moves_a_blade_point_to_the_point_at_alpha_plus_delta(kind, inner):
    blade = Params.from_flat({'helicoid_type': kind, 'inner_radius': inner}).blade
    rng = np.random.default_rng(7)
    u, a, phi, delta = rng.uniform(0.0, 0.1, 50), *rng.uniform(-7.0, 7.0, (3, 50))
    moved = screw(screw_motion(blade, delta), *absolute_position(blade, phi, u, a))
    np.testing.assert_allclose(moved, absolute_position(blade, phi, u, a + delta),
                               rtol=0.0, atol=1e-15)


# -- A cloud on a ramping blade (omega_accel_limit): one blade, one motor ---------------------

RAMPS = {
    # Sliding out, every grain fed again at end_time, mid-ramp (the ramp: 10 to 30 rad/s at
    # 40 rad/s^2, from 0.05 s to 0.55 s; fed at 0.1 s, again at 0.35 s).
    'unbounded': {'casing': False, 'omega': 10.0, 'end_time': 0.25},
    # Lifting to a top: the grains of a cohort discharged one by one (a chain of tops) and
    # fed again alone, mid-ramp.
    'top': {'omega': 10.0, 'conveyor_height': 0.17},
}
RAMP = {'omega_accel_limit': 40.0}
T_COMMAND, T_FEED, TARGET = 0.05, 0.1, 30.0


def commanded_simulator(values: dict):
    """Return a Simulator commanded at T_COMMAND to TARGET (a ramp), advanced to T_FEED."""
    from helicoid_sim.core import Simulator
    sim = Simulator(Params.from_flat({**values, **RAMP}))
    sim.advance_to(T_COMMAND)
    sim.set_params(sim.params.with_values(omega=TARGET))
    sim.advance_to(T_FEED)
    return sim


@pytest.mark.parametrize('name', RAMPS)
def test_a_cloud_fed_mid_ramp_rides_particle_0s_blade_grain_by_grain(name):
    # Particle 0 (a Simulator) commanded to TARGET; the cloud fed mid-ramp on its blade as
    # the node feeds it. Each grain is a Simulator of its own with the same command,
    # restarted at the grain's start angle when the cloud feeds it (a restart keeps the
    # blade's motion, checked against Newton's law in test_ramp_engine.py).
    sim = commanded_simulator(RAMPS[name])
    assert 10.0 < sim.blade_speed < TARGET
    cloud = Cloud(sim.params, GRAINS, T_FEED, sim.blade_angle, sim.blade_speed)
    angle = cloud._start_angle.copy()
    grains = []
    for g in range(GRAINS):
        grain = commanded_simulator(RAMPS[name])
        grain.set_params(grain.params.with_values(start_angle=float(angle[g])))
        grains.append(grain)
    worst = refed_mid_ramp = 0
    for t in TICKS[TICKS >= T_FEED]:
        sim.advance_to(t)
        got = cloud.advance_to(t)
        refed = np.flatnonzero(cloud._start_angle != angle)
        angle = cloud._start_angle.copy()
        for g in refed:
            grains[g].advance_to(t)
            assert grains[g].finished, (t, g)
            grains[g].set_params(grains[g].params.with_values(start_angle=float(angle[g])))
        refed_mid_ramp += refed.size if sim.blade_speed < TARGET else 0
        expected = np.array([[s.x, s.y, s.z] for s in (grain.advance_to(t) for grain in grains)])
        worst = max(worst, float(np.abs(got - expected.T).max()))
        # One blade: the members' blades are particle 0's.
        phi, omega = cloud.batch.blades(np.arange(cloud.batch.n))
        assert np.all(np.abs(np.remainder(phi - sim.blade_angle + math.pi, 2 * math.pi)
                             - math.pi) < 1e-12), t
        assert np.all(np.abs(omega - sim.blade_speed) < 1e-12), t
    assert sim.blade_speed == TARGET and refed_mid_ramp > 0
    assert worst <= POSITION_TOL
    assert cloud.members < GRAINS  # the cohorts still run as one member
