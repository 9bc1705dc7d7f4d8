"""
The many-member front end (Batch) against the single-particle Simulator, member by member.

Both run the one engine; what is checked is what the Batch adds: members run in a parallel
loop, events taken from small per-member buffers, states held after a terminal event, a
common time. Through both stages: on the blade (stage 1) and at the casing (stage 2:
on_edge, carried, on_casing, discharge at the top), every position, event, event time and
end phase.

"""

from helicoid_sim.core import ParameterError, Params, Simulator
from helicoid_sim.core.batch import Batch, members_from_params, members_from_values
import numpy as np
import pytest

T_END = 0.6
T_EVAL = np.linspace(0.0, T_END, 13)
POSITION_TOL = 1e-9  # m
TIME_TOL = 1e-9  # s

# Members chosen (from a seeded search with the Simulator) to meet the rarer events.
SPECIAL = [
    # At rest on the vertical inner edge of an open blade: lift-off, flight, landing.
    {'helicoid_type': 'open', 'inner_radius': 0.03, 'helix_angle_deg': 32.5,
     'omega': 6.07, 'friction': 0.143, 'start_radius': 0.0338, 'start_u_dot': -0.233,
     'start_alpha_dot': -5.49},
    {'helicoid_type': 'closed', 'inner_radius': 0.03, 'helix_angle_deg': 33.9,
     'omega': -2.53, 'friction': 0.247, 'start_radius': 0.0774, 'start_u_dot': -0.878,
     'start_alpha_dot': 3.34},
    {'helicoid_type': 'open', 'inner_radius': 0.01, 'helix_angle_deg': 39.5,
     'omega': -9.02, 'friction': 0.128, 'start_radius': 0.0165, 'start_u_dot': -0.375,
     'start_alpha_dot': 3.63},
    # A hop under the next turn of a flat blade.
    {'helicoid_type': 'open', 'inner_radius': 0.01, 'helix_angle_deg': 2.196284317504552,
     'omega': -12.206932838475531, 'friction': 0.06087352566405486,
     'start_radius': 0.019309844698142994, 'casing': False,
     'start_u_dot': -1.7225508301479648, 'start_alpha_dot': 83.09287942478164},
    # A stationary blade: slides down, stops and sticks.
    {'omega': 0.0, 'start_radius': 0.05, 'helix_angle_deg': 20.0, 'casing': False},
    # Flies off the blade into the casing, onto the wall alone.
    {'helicoid_type': 'closed', 'inner_radius': 0.03, 'omega': -27.0226050600702,
     'friction': 0.5715806493104763, 'helix_angle_deg': 26.7659257478734,
     'start_radius': 0.05546052553735558, 'start_u_dot': 0.5227800436065253,
     'start_alpha_dot': 6.513718100671969},
    # The paper's open start at rest on the inner edge.
    {'helicoid_type': 'open', 'inner_radius': 0.03, 'start_radius': 0.03, 'omega': 10.0},
    # Stage 2: on the edge with N1 < 0, off onto the casing wall, under the next turn.
    {'helicoid_type': 'closed', 'inner_radius': 0.02, 'helix_angle_deg': 28.19003567669405,
     'omega': -51.307489796272996, 'friction': 0.7848456058455751,
     'casing_friction': 0.5575349454281405, 'start_radius': 0.1,
     'start_alpha_dot': 16.58625458555207, 'end_time': 0.3},
    # Stage 2: entering the casing carried at once (stick on the edge).
    {'helicoid_type': 'closed', 'inner_radius': 0.02, 'helix_angle_deg': 20.687476600715776,
     'omega': 6.384720713909857, 'friction': 0.08500964095900576,
     'casing_friction': 0.8643755631011325, 'start_radius': 0.1,
     'start_alpha_dot': -35.40858895451008, 'end_time': 0.3},
    # Lifting with a frictionless casing: alpha'' is constant, the error estimate is rounding
    # alone and sets the step sizes; the top is met between the samples of a longer step.
    {'helicoid_type': 'open', 'inner_radius': 0.03, 'helix_angle_deg': 11.819967593715393,
     'omega': 12.014264400818156, 'friction': 0.6273562074727244,
     'static_friction': 1.1214285179089054, 'casing_friction': 0.0,
     'start_angle': -0.40855303284879874, 'start_radius': 0.1,
     'start_alpha_dot': 12.00002786857636, 'conveyor_height': 0.009928435418433232},
]
STAGE_2_KINDS = {  # (phase before, event, phase after) met in stage 2
    ('sliding', 'at_casing', 'on_edge'), ('flight', 'at_casing', 'on_casing'),
    ('on_casing', 'landing', 'on_edge'), ('on_edge', 'stick', 'carried'),
    ('on_edge', 'discharge', 'discharged'), ('on_casing', 'discharge', 'discharged'),
    ('on_casing', 'under_blade', 'under_blade'), ('on_edge', 'end_time', 'ended'),
    ('carried', 'end_time', 'ended'), (None, 'lift_off', 'on_casing'),
}


def random_members(seed: int, count: int) -> list:
    """Return a seeded, varied set of flat parameter dicts."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        kind = str(rng.choice(['closed', 'open']))
        inner = float(rng.choice([0.0, 0.02, 0.03] if kind == 'closed' else [0.02, 0.03]))
        out.append({
            'helicoid_type': kind, 'inner_radius': inner,
            'helix_angle_deg': float(rng.uniform(3, 35)), 'omega': float(rng.uniform(-5, 30)),
            'friction': float(rng.uniform(0.05, 0.8)), 'start_angle': float(rng.uniform(-3, 3)),
            'start_radius': float(rng.uniform(max(inner, 0.001), 0.1)),
            'casing': bool(rng.random() < 0.8), 'end_time': float(rng.choice([0.0, 0.3])),
            'start_u_dot': float(rng.choice([0.0, rng.uniform(-0.3, 0.3)]))})
    return out


def stage_2_members(seed: int, count: int) -> list:
    """Return a seeded set of members that mostly reach the casing, some with a top."""
    rng = np.random.default_rng(seed)
    return [{
        'helicoid_type': str(rng.choice(['closed', 'open'])), 'inner_radius': 0.02,
        'helix_angle_deg': float(rng.uniform(5, 35)), 'omega': float(rng.uniform(-40, 40)),
        'friction': float(rng.uniform(0.05, 0.8)),
        'casing_friction': float(rng.uniform(0.0, 0.8)),
        'start_radius': float(rng.uniform(0.02, 0.1)), 'start_u_dot': float(rng.uniform(0, 2)),
        'start_alpha_dot': float(rng.uniform(-30, 30)),
        'conveyor_height': float(rng.choice([0.0, 0.005, 0.02, 0.05, 0.2])),
        'end_time': float(rng.choice([0.0, 0.4]))} for _ in range(count)]


@pytest.fixture(scope='module')
def runs():
    values = SPECIAL + random_members(3, 60) + stage_2_members(11, 80)
    params = [Params.from_flat(v) for v in values]
    batch = Batch(members_from_params(params)).run(T_END, T_EVAL)
    singles = []
    for p in params:
        sim = Simulator(p)
        singles.append([sim.advance_to(t) for t in T_EVAL] + [sim])
        sim.run(T_END, [T_END])  # handles an event at T_END exactly, as Batch.run does
    return params, batch, singles


def test_the_members_meet_every_kind_of_phase_and_event(runs):
    _, batch, _ = runs
    kinds = set(batch.events['type'].tolist()) | set(batch.phase.tolist())
    needed = {'lift_off', 'landing', 'stick', 'stuck', 'sliding', 'at_casing', 'in_hole',
              'at_shaft', 'under_blade', 'end_time', 'ended', 'discharge', 'discharged',
              'on_edge', 'carried'}
    assert needed <= kinds, needed - kinds


def test_the_members_meet_every_kind_of_stage_2_transition(runs):
    _, _, singles = runs
    met = set()
    for samples in singles:
        sim = samples[-1]
        before = None
        for event in sim.events:
            met.add((before, event.type, event.sample.phase))
            before = event.sample.phase
    assert STAGE_2_KINDS <= met, STAGE_2_KINDS - met


def test_positions_equal_the_simulator_member_by_member(runs):
    params, batch, singles = runs
    for i, samples in enumerate(singles):
        for k, sample in enumerate(samples[:-1]):
            got = (batch.x[k, i], batch.y[k, i], batch.z[k, i])
            assert np.allclose(got, (sample.x, sample.y, sample.z), rtol=0.0,
                               atol=POSITION_TOL), (i, T_EVAL[k], params[i].flat())


def test_events_and_end_phases_equal_the_simulator(runs):
    params, batch, singles = runs
    for i, samples in enumerate(singles):
        sim = samples[-1]
        expected = [(e.type, e.t) for e in sim.events]
        got = batch.member_events(i)
        assert [k for k, _ in got] == [k for k, _ in expected], (i, got, expected)
        assert np.allclose([t for _, t in got], [t for _, t in expected], rtol=0.0,
                           atol=TIME_TOL), i
        assert batch.phase[i] == sim.phase, i


def test_impact_energies_equal_the_simulator(runs):
    _, batch, singles = runs
    ev = batch.events
    for i, samples in enumerate(singles):
        impacts = [e.energy_lost for e in samples[-1].events
                   if e.type in ('at_casing', 'landing')]
        pick = (ev['member'] == i) & np.isin(ev['type'], ['at_casing', 'landing'])
        assert np.allclose(ev['energy_lost'][pick], impacts, rtol=1e-9, atol=1e-15), i


def test_advance_to_in_small_steps_gives_the_same_run():
    params = [Params.from_flat(v) for v in SPECIAL]
    batch = Batch(members_from_params(params))
    for t in np.linspace(0.0, 0.3, 31):
        batch.advance_to(t)
    whole = Batch(members_from_params(params)).run(0.3)
    assert np.allclose(batch.positions(), np.array([whole.x[-1], whole.y[-1], whole.z[-1]]),
                       rtol=0.0, atol=POSITION_TOL)


def test_refeed_restarts_a_member_like_a_fresh_simulator_later():
    base = Params.from_flat({'omega': 10.0, 'casing': True})
    batch = Batch(members_from_values(base, {'start_angle': np.zeros(3)}))
    batch.advance_to(0.1)
    batch.refeed(np.array([1]), np.array([0.7]))
    batch.advance_to(0.3)
    # The refed member started at t = 0.1 with start_angle 0.7 on a blade turned by then;
    # its blade coordinates are those of a fresh run of 0.2 s, so its lift is the same.
    fresh = Simulator(base.with_values(start_angle=0.7)).advance_to(0.2)
    z = batch.positions()[2, 1]
    assert abs((z - base.blade.p * 0.7) - fresh.lift_height) < POSITION_TOL
    assert np.isclose(np.hypot(*batch.positions()[:2, 1]), fresh.rho, rtol=0, atol=1e-9)


@pytest.mark.slow
def test_ticks_fed_again_are_the_simulators_positions_exactly():
    # As the node's cloud uses a Batch: advance_to a tick, feed the ended runs again at new
    # angles, positions(); each member as a Simulator restarted with that angle at the tick.
    params = [Params.from_flat(dict(v, end_time=0.2)) for v in SPECIAL[:-1]] + \
        [Params.from_flat(v) for v in random_members(3, 30)]
    batch = Batch(members_from_params(params), keep_events=False)
    sims = [Simulator(p) for p in params]
    rng = np.random.default_rng(1)
    refed = 0
    for t in np.arange(0.0, 0.605, 0.01):
        batch.advance_to(t)
        for sim in sims:
            sim.advance_to(t)
        done = np.flatnonzero(batch.finished)
        angles = rng.uniform(0.0, 2 * np.pi, done.size)
        batch.refeed(done, angles)
        for i, angle in zip(done, angles):
            params[i] = params[i].with_values(start_angle=float(angle))
            sims[i].set_params(params[i])
        refed += done.size
        samples = [sim.advance_to(t) for sim in sims]
        expected = np.array([[s.x for s in samples], [s.y for s in samples],
                             [s.z for s in samples]])
        assert np.array_equal(batch.positions(), expected), t
    assert refed > len(SPECIAL)


def test_values_are_checked_like_params():
    base = Params()
    with pytest.raises(ParameterError, match='member 2: omega'):
        members_from_values(base, {'omega': [1.0, 2.0, 5000.0]})
    with pytest.raises(ParameterError, match='member 1: inner_radius'):
        members_from_values(base, {'inner_radius': [0.03, 0.2]})
    # Of two bad combinations, the one of the first member is named (not the first sorted).
    with pytest.raises(ParameterError, match=r'member 1: inner_radius \(0.3 m\)'):
        members_from_values(base, {'inner_radius': [0.03, 0.3, 0.2, 0.03]})
    many = members_from_values(base, {'inner_radius': [0.03, 0.0, 0.03, 0.02],
                                      'friction': [0.3, 0.3, 0.3, 0.5]})
    assert many.u_inner_edge[0] == many.u_inner_edge[2] != many.u_inner_edge[3]
    with pytest.raises(ParameterError, match='unknown parameter'):
        members_from_values(base, {'omegaa': [1.0]})


def test_threads_and_event_buffers_change_nothing(runs, monkeypatch):
    # One core instead of all, and event buffers that fill at every other event (the
    # engine stops a member, the front end empties its buffer and calls again).
    import numba
    from helicoid_sim.core import batch as batch_module
    params, whole, _ = runs
    monkeypatch.setattr(batch_module, 'EVENT_BUFFER', 4)
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        alone = Batch(members_from_params(params)).run(T_END, T_EVAL)
    finally:
        numba.set_num_threads(threads)
    assert np.array_equal(alone.z, whole.z) and np.array_equal(alone.x, whole.x)
    assert alone.phase.tolist() == whole.phase.tolist()
    assert alone.events['type'].tolist() == whole.events['type'].tolist()
    assert np.array_equal(alone.events['t'], whole.events['t'])


def test_the_top_is_not_passed_while_a_member_stops_at_its_highest_point():
    # The Simulator's case of the same name (test_stage2_review), with its neighbours in
    # tolerance: both engines look at every event again at the root they found.
    values = [{'helicoid_type': 'open', 'start_radius': 0.03, 'omega': 30.0,
               'helix_angle_deg': 3.0, 'casing_friction': 0.0, 'conveyor_height': 0.05,
               'rtol': rtol} for rtol in (1e-10, 1e-9, 1e-8, 1e-7)]
    params = [Params.from_flat(v) for v in values]
    result = Batch(members_from_params(params)).run(1.5)
    for i, p in enumerate(params):
        single = Simulator(p).run(1.5)
        assert result.phase[i] == single.phase == 'discharged'
        assert abs(result.first_event_time('discharge')[i] - single.events[-1].t) < 1e-9


def test_members_pickle_for_worker_processes():
    import pickle
    members = members_from_values(Params(), {'omega': [10.0, 20.0]})
    again = pickle.loads(pickle.dumps(members))
    assert type(again) is type(members)
    assert np.array_equal(again.rows(), members.rows())
