"""
docs/engine.md against the engine's own lists: the contract it states cannot drift.

The phase diagram against events.TABLE and the runs of seeded members, the rows' fields
against layout's declared lists, the operations and statuses against engine.OP and
engine.STATUS, the files table against the core's files.

"""

import pathlib

from helicoid_sim.core import engine, events, layout, ParameterError, Params, Simulator
from helicoid_sim.core.results import MOVING_PHASES, TERMINAL_PHASES
import numpy as np
import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
DOC = (REPO / 'docs' / 'engine.md').read_text()
BOUNDS = {'end', 'ramp_end'}  # the segment's bounds: pended at the bound, crossing nothing


def table(header: str, after: str = None) -> list:
    """
    Return the rows (lists of cells, backticks dropped) of the doc's table with header.

    The first such table, or the first after the line ``after``.

    """
    lines = DOC.splitlines()
    first = 0 if after is None else lines.index(after)
    start = lines.index(header, first) + 2  # the header, then its rule
    rows = []
    for line in lines[start:]:
        if not line.startswith('|'):
            break
        rows.append([cell.strip().strip('`') for cell in line.strip('|').split('|')])
    return rows


def fields_table(caption: str) -> list:
    """Return the (name, width, unit) rows of the fields table after a caption line."""
    rows = table('| field | width | unit | meaning |', after=caption)
    return [(name, int(width), unit) for name, width, unit, _ in rows]


def diagram() -> dict:
    """Return {(phase, event): set of phases it leads to} from the doc's phase diagram."""
    out = {}
    for phase, event, leads in table('| phase | event | leads to |'):
        phases = MOVING_PHASES if phase == 'every phase' else (phase,)
        for name in phases:
            out[(name, event)] = {p.strip() for p in leads.split(',')}
    return out


def test_the_state_and_snapshot_tables_are_the_declared_fields():
    for caption, fields in (('The state row `S`:', layout.STATE_FIELDS),
                            ('The snapshot row `Q`:', layout.SNAP_FIELDS)):
        assert fields_table(caption) == [(f.name, f.width, f.unit) for f in fields], caption


def test_the_diagram_lists_every_phase_with_its_events_and_nothing_else():
    listed = diagram()
    table_pairs = {(MOVING_PHASES[row], events.PENDING[code].name)
                   for row in range(len(MOVING_PHASES)) for code in events.TABLE[row]
                   if code != events.NO_EVENT}
    bounds = {(phase, name) for phase in MOVING_PHASES for name in BOUNDS}
    assert set(listed) == table_pairs | bounds
    assert BOUNDS | {name for _, name in table_pairs} == {e.name for e in events.PENDING}
    for leads in listed.values():
        assert leads <= set(MOVING_PHASES + TERMINAL_PHASES), leads


def test_the_events_table_is_events_pending():
    rows = table('| event | crosses | strict | meaning |')
    declared = [(e.name, 'rising' if e.rising else 'falling', 'yes' if e.strict else 'no')
                for e in events.PENDING]
    bounds = [(name, '-', '-') if name in BOUNDS else (name, c, s) for name, c, s in declared]
    assert [(name, crosses, strict) for name, crosses, strict, _ in rows] == bounds


def test_the_operations_and_statuses_are_the_engines():
    operations = table('| operation | what it does | the status it leaves |')
    assert [row[0] for row in operations] == list(engine.OP._fields)
    statuses = table('| status | meaning |')
    assert [row[0] for row in statuses] == list(engine.STATUS._fields)
    for row in operations:
        left = {s.strip().strip('`') for s in row[2].replace(' or ', ', ').split(',')}
        assert left <= set(engine.STATUS._fields), row


def test_the_files_table_covers_every_core_file():
    listed = {row[0] for row in table('| file | what it does |')}
    core = {f'core/{path.name}' for path in (REPO / 'helicoid_sim' / 'core').glob('*.py')}
    assert listed == core


def seeded_members(seed: int, count: int) -> list:
    """Return seeded flat parameters that meet both stages, a top and holes."""
    rng = np.random.default_rng(seed)
    return [{
        'helicoid_type': str(rng.choice(['closed', 'open'])),
        'inner_radius': float(rng.choice([0.0, 0.02, 0.03])),
        'helix_angle_deg': float(rng.uniform(3, 35)), 'omega': float(rng.uniform(-40, 40)),
        'friction': float(rng.uniform(0.05, 0.8)),
        'casing_friction': float(rng.uniform(0.0, 0.8)),
        'casing': bool(rng.random() < 0.8),
        'start_radius': float(rng.uniform(0.03, 0.1)),
        'start_u_dot': float(rng.uniform(-1, 2)),
        'start_alpha_dot': float(rng.uniform(-30, 30)),
        'conveyor_height': float(rng.choice([0.0, 0.02, 0.2])),
        'end_time': float(rng.choice([0.0, 0.4]))} for _ in range(count)]


def transitions(params: Params) -> set:
    """
    Return the (phase before, phase after) pairs of a run's events that change phase.

    The step-size underflow is left out: it is no event of a phase, and it ends any phase.

    """
    sim = Simulator(params)
    before = sim.phase
    sim.run(0.6)
    pairs = set()
    for event in sim.events:
        after = event.sample.phase
        underflow = event.detail.startswith('integration failed')
        if event.t > 0.0 and after != before and not underflow:
            pairs.add((before, after))
        before = after
    return pairs


# Runs that meet the phases at rest, which random starts seldom do.
AT_REST = [
    # Thrown outward on a turning blade: friction stops the particle, and it sticks.
    {'omega': 5.0, 'start_radius': 0.05, 'helix_angle_deg': 10.0, 'casing': False,
     'friction': 0.6, 'start_alpha_dot': 3.0},
    # Onto the casing carried at once, on the edge.
    {'helicoid_type': 'closed', 'inner_radius': 0.02, 'helix_angle_deg': 20.687476600715776,
     'omega': 6.384720713909857, 'friction': 0.08500964095900576,
     'casing_friction': 0.8643755631011325, 'start_radius': 0.1,
     'start_alpha_dot': -35.40858895451008, 'end_time': 0.3},
]


@pytest.mark.parametrize('seed', [1, 2])
def test_every_change_of_phase_in_seeded_runs_is_in_the_diagram(seed):
    allowed = {}
    for (phase, event), leads in diagram().items():
        if event != 'ramp_end':  # a fresh Simulator starts at its target speed: no ramp
            allowed.setdefault(phase, set()).update(leads)
    seen = set()
    for flat in AT_REST + seeded_members(seed, 60):
        try:
            params = Params.from_flat(flat)
        except ParameterError:  # a combination Params refuses
            continue
        seen |= transitions(params)
    assert len(seen) >= 10  # the runs change phase, in both stages
    for before, after in seen:
        assert after in allowed[before], (before, after)
