"""
A vertical screw (axis_tilt_deg 0) gives today's outputs byte for byte.

The README's example commands (and ``simulate`` of every config file) were run once before
the inclined screw was added, and the SHA-256 of each of their outputs was kept in
data/vertical_outputs.json: of every CSV column by name (the new ``axial_advance`` column
aside), of the summary JSON (its values, each float as its shortest repr, which gives it back
to the bit; the new entries ``axial_advance`` and the echoed parameter ``axis_tilt_deg``
aside, and the params files' paths, which name the checkout) and of what each command
printed. The test runs them again and compares, so the
vertical model is unchanged by the terms for gamma > 0. (The steady table's digest is of the
code this was merged with, which prints '-' where it printed nan. The simulate summary's
digest was taken again when its work block became a correctly rounded sum, which moved two of
its values by one ulp and no other value.)

"""

import csv
import hashlib
import json
from pathlib import Path

from helpers import run_cli
import pytest

REPO = Path(__file__).resolve().parents[2]
CONFIG = REPO / 'config'
GOLDEN = Path(__file__).resolve().parent / 'data' / 'vertical_outputs.json'
NEW_COLUMNS = ('axial_advance',)
NEW_ENTRIES = NEW_COLUMNS + ('axis_tilt_deg',)  # in a JSON summary: the parameters echoed
# In a JSON summary, what names where the run was: the params files' absolute paths.
LOCAL_ENTRIES = ('params_files',)
# name: (arguments, the files it writes). Run in a temporary directory.
COMMANDS = {
    'simulate': (['simulate', '--params-file', str(CONFIG / 'closed.yaml'), '-p', 'omega:=20',
                  '--duration', '2', '--output', 'traj.csv', '--summary', 'summary.json'],
                 ('traj.csv', 'summary.json')),
    'steady': (['steady', '--params-file', str(CONFIG / 'closed.yaml'), '--omega', '10',
                '--omega', '20'], ()),
    'sweep': (['sweep', '--params-file', str(CONFIG / 'closed.yaml'), '-s', 'omega=0:30:61',
               '-s', 'helix_angle_deg=5:30:26', '--duration', '1', '--output', 'sweep.csv'],
              ('sweep.csv',)),
    'design': (['design', '--params-file', str(CONFIG / 'closed.yaml'), '--throughput', '5'],
               ()),
}
for _name in ('open', 'unbounded', 'disk'):
    COMMANDS[f'simulate_{_name}'] = (
        ['simulate', '--params-file', str(CONFIG / f'{_name}.yaml'), '--duration', '1',
         '--output', f'traj_{_name}.csv'], (f'traj_{_name}.csv',))


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _without_new(value):
    """Return a JSON value with the entries named in NEW_ENTRIES left out, at any depth."""
    if isinstance(value, dict):
        return {k: _without_new(v) for k, v in value.items()
                if k not in NEW_ENTRIES + LOCAL_ENTRIES}
    if isinstance(value, list):
        return [_without_new(v) for v in value]
    return value


def digest(path: Path) -> dict:
    """
    Return the SHA-256 of a file's content: by CSV column, or of JSON values (new ones aside).

    A column is hashed as its cells joined by newlines, as the CSV holds them; a JSON file as
    the compact dump of its values, in their order.

    """
    if path.suffix == '.json':
        return {'values': _sha(json.dumps(_without_new(json.loads(path.read_text()))).encode())}
    if path.suffix != '.csv':
        return {'file': _sha(path.read_bytes())}
    with open(path, newline='') as stream:
        rows = list(csv.reader(stream))
    header, body = rows[0], rows[1:]
    return {name: _sha('\n'.join(row[j] for row in body).encode())
            for j, name in enumerate(header) if name not in NEW_COLUMNS}


def run_command(name: str, where: Path) -> dict:
    """Run one example command in ``where``; return the digests of what it printed and wrote."""
    args, files = COMMANDS[name]
    done = run_cli(*args, cwd=where)
    assert done.returncode == 0, done.stderr
    out = {'stdout': _sha(done.stdout.encode())}
    out.update({f: digest(where / f) for f in files})
    return out


# The versions the digests were taken with, requirements.txt's. Another numba (its LLVM) or
# numpy may round differently in the last bit: make test-noble's Ubuntu 24.04 versions do.
DIGESTS_MADE_WITH = {'numba': '0.68.1', 'llvmlite': '0.50.0', 'numpy': '2.4.6',
                     'scipy': '1.17.1'}


def _other_versions() -> dict:
    import importlib
    found = {name: importlib.import_module(name).__version__ for name in DIGESTS_MADE_WITH}
    return {name: version for name, version in found.items()
            if version != DIGESTS_MADE_WITH[name]}


@pytest.mark.slow
@pytest.mark.parametrize('name', sorted(COMMANDS))
def test_vertical_outputs_are_todays_byte_for_byte(name, tmp_path):
    other = _other_versions()
    if other:
        pytest.skip(f'the digests are of {DIGESTS_MADE_WITH}; this has {other}')
    golden = json.loads(GOLDEN.read_text())[name]
    assert run_command(name, tmp_path) == golden


def write_golden(where: Path) -> None:
    """Write data/vertical_outputs.json from the outputs of the commands run in ``where``."""
    GOLDEN.write_text(json.dumps({name: run_command(name, where) for name in sorted(COMMANDS)},
                                 indent=1, sort_keys=True) + '\n')
