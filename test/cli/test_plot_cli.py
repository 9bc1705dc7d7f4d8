"""
``helicoid-sim plot`` and ``helicoid-sim figures`` as a user runs them.

The runs go through ``main`` in this process (helpers.run_cli), as a subprocess would run
them; the tests of an interrupt run a process of their own.

The plotted data are read back from the figure (helicoid_sim.viz.plotting.plotted_lines) and
compared with a Simulator run of the same parameters; bad input must give one line on
stderr, exit code 2 and no file at all (not even a temporary one).

"""

from io import BytesIO
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from helicoid_sim.cli.plot import read_csv
from helicoid_sim.core import CSV_COLUMNS, Params, Simulator
from helicoid_sim.parameters.files import load_params_file
from helicoid_sim.viz import plotting, report
from helpers import REPO
from matplotlib.image import imread
import node_harness as harness
import numpy as np
import pytest

OPEN = str(REPO / 'config' / 'open.yaml')


cli = harness.run_cli


def assert_png(path, min_shape=(300, 500)):
    """Check a PNG file: its size in pixels, and that it is not blank."""
    image = imread(BytesIO(Path(path).read_bytes()), format='png')
    assert image.shape[0] >= min_shape[0] and image.shape[1] >= min_shape[1], image.shape
    assert image[..., :3].mean(axis=2).std() > 0.03, f'{path} looks blank'


def assert_usage_error(result, *words):
    assert result.returncode == 2, result
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('helicoid-sim: error: '), result.stderr
    for word in words:
        assert word in lines[0], (word, lines[0])
    assert 'Traceback' not in result.stderr


@pytest.fixture(scope='module')
def open_run(tmp_path_factory):
    """Return (csv path, Simulator columns) of config/open.yaml for 0.3 s via simulate."""
    where = tmp_path_factory.mktemp('open_run')
    result = cli('simulate', '--params-file', OPEN, '--duration', 0.3, '--output', 'run.csv',
                 cwd=where)
    assert result.returncode == 0, result.stderr
    params = Params.from_flat(load_params_file(OPEN))
    t_eval = np.append(np.round(np.arange(300) * 1e-3, 3), 0.3)  # as simulate rounds them
    return where / 'run.csv', Simulator(params).run(0.3, t_eval=t_eval).columns


@pytest.mark.slow
def test_read_csv_gives_the_simulation(open_run):
    path, columns = open_run
    read = read_csv(str(path))
    # simulate writes every float at full precision (repr): the round trip is exact.
    for name in CSV_COLUMNS:
        if name == 'phase':
            assert list(read[name]) == list(columns[name])
        elif name in read:
            np.testing.assert_array_equal(read[name], columns[name], err_msg=name)


@pytest.mark.slow
def test_plot_draws_the_run(open_run, tmp_path):
    path, columns = open_run
    result = cli('plot', path, '--params-file', OPEN, '--output', 'run.png', cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert 'run.png' in result.stdout
    assert_png(tmp_path / 'run.png')
    assert sorted(os.listdir(tmp_path)) == ['run.png']
    # The figure plot draws from what it read: its lines are the simulation's columns.
    blade = Params.from_flat(load_params_file(OPEN)).blade
    lines = plotting.plotted_lines(plotting.overview(read_csv(str(path)), blade, 'run'))
    np.testing.assert_array_equal(lines[('z', 'run')][1], columns['z'])
    np.testing.assert_array_equal(lines[('normal_force', 'run')][1], columns['normal_force'])
    x, y = lines[('path', 'run')]
    a, u, r = columns['alpha'], columns['u'], blade.r
    np.testing.assert_allclose(x, r * np.cos(a) - u * np.sin(a), rtol=0, atol=1e-15)
    np.testing.assert_allclose(y, r * np.sin(a) + u * np.cos(a), rtol=0, atol=1e-15)


@pytest.mark.slow
def test_a_title_is_drawn_as_typed_or_refused_in_one_line(open_run, tmp_path):
    # A $ is a character, not mathtext; a glyph the font lacks is refused before anything
    # is drawn (matplotlib drew a box and warned once per use, on stderr).
    path, _ = open_run
    common = [path, '--params-file', OPEN, '--output']
    done = cli('plot', *common, tmp_path / 'a.png', '--title', 'cost $5 or $x$', '-q')
    assert done.returncode == 0 and done.stderr == '', done
    assert_png(tmp_path / 'a.png')
    refused = cli('plot', *common, tmp_path / 'b.png', '--title', '\U0005e146x')
    assert_usage_error(refused, "--title '\\U0005e146x'", "has no '\\U0005e146'")
    blank = cli('plot', *common, tmp_path / 'b.png', '--title', ' ')
    assert_usage_error(blank, "--title ' ': give a title that is not blank")
    assert not (tmp_path / 'b.png').exists()
    # A label that starts with _ is in the legend too, with no warning.
    underscore = cli('plot', *common, tmp_path / 'c.png', '--title', '_run', '-q')
    assert underscore.returncode == 0 and underscore.stderr == '', underscore


def _write(path, text):
    path.write_text(text, encoding='utf-8')
    return path


@pytest.mark.parametrize('case', ['missing', 'png', 'no_column', 'short_row', 'not_number',
                                  'empty', 'wrong_blade', 'beyond_casing', 'pdf',
                                  'bad_param', 'directory'])
def test_plot_bad_input(case, open_run, tmp_path, monkeypatch):
    good, _ = open_run
    lines = good.read_text(encoding='utf-8').splitlines()
    header = lines[0]
    inputs = {
        'missing': (tmp_path / 'nothing.csv', ('no such file',)),
        'png': (tmp_path / 'x.png', ('not a trajectory CSV',)),
        'no_column': (_write(tmp_path / 'c.csv', 't,x\n0,1\n'), ('no column', 'alpha')),
        'short_row': (_write(tmp_path / 's.csv', '\n'.join(lines[:3] + ['0.5,1']) + '\n'),
                      ('line 4', 'fields')),
        'not_number': (_write(tmp_path / 'n.csv', '\n'.join(
            [header, lines[1].replace(lines[1].split(',')[3], 'abc', 1)]) + '\n'),
            ('line 2', 'not a number')),
        'empty': (_write(tmp_path / 'e.csv', header + '\n'), ('no rows',)),
        'wrong_blade': (good, ('open blade', 'closed')),
        'beyond_casing': (good, ('beyond R',)),
        'pdf': (good, ('.png',)),
        'bad_param': (good, ('omega',)),
        'directory': (tmp_path / 'adir', ('adir',)),
    }
    source, words = inputs[case]
    if case == 'png':
        (tmp_path / 'x.png').write_bytes(b'\x89PNG\r\n\x1a\n' + bytes(range(256)))
    if case == 'directory':
        source.mkdir()
    params = {'wrong_blade': [], 'beyond_casing': ['-p', 'outer_radius:=0.05', '-p',
                                                   'helicoid_type:=open', '-p',
                                                   'inner_radius:=0.03'],
              'bad_param': ['--params-file', OPEN, '-p', 'omega:=fast']}.get(
        case, ['--params-file', OPEN])
    output = 'fig.pdf' if case == 'pdf' else 'fig.png'
    before = set(os.listdir(tmp_path))
    monkeypatch.chdir(tmp_path)
    result = cli('plot', source, *params, '--output', output)
    assert_usage_error(result, *words)
    assert set(os.listdir(tmp_path)) == before, 'plot left a file behind'


@pytest.mark.slow
def test_figures_writes_every_png(tmp_path):
    result = cli('figures', '--output', 'figs', cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    print(result.stdout.strip())  # the wall time, for the record (not asserted)
    assert sorted(os.listdir(tmp_path / 'figs')) == sorted(report.FIGURE_FILES)
    for name in report.FIGURE_FILES:
        assert_png(tmp_path / 'figs' / name)


def test_figures_bad_output_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _write(tmp_path / 'afile', 'x')
    assert_usage_error(cli('figures', '--output', 'afile'), 'not a directory')
    assert_usage_error(cli('report', '--output', 'no/such/dir'),
                       'cannot create')
    # One target that cannot be written: nothing else may be written either.
    (tmp_path / 'figs' / 'fig4.png').mkdir(parents=True)
    assert_usage_error(cli('figures', '--output', 'figs'), 'fig4.png',
                       'directory')
    assert os.listdir(tmp_path / 'figs') == ['fig4.png']
    assert sorted(os.listdir(tmp_path)) == ['afile', 'figs']


# figures with the paper's runs held until a signal comes: the temporary files exist then,
# and the run cannot end before the signal arrives, however fast or loaded the machine.
HELD_FIGURES = """
import sys, time
from helicoid_sim.cli import main
from helicoid_sim.viz import report
report.PaperRuns.compute = classmethod(lambda cls: time.sleep(3600))
sys.exit(main(['figures', '--output', 'figs']))
"""


@pytest.mark.parametrize('signum, code', [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_figures_interrupted_leaves_nothing(tmp_path, signum, code):
    """Stopped while computing: exit 143 / 130, no figure, no temporary file, no new directory."""
    process = subprocess.Popen([sys.executable, '-c', HELD_FIGURES], cwd=tmp_path,
                               env=harness.source_env(), stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    figs = tmp_path / 'figs'
    deadline = time.monotonic() + harness.deadline(60.0)
    # The temporary files exist from before the runs until the renames at the end.
    while not (figs.is_dir() and len(os.listdir(figs)) == len(report.FIGURE_FILES)):
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, 'no temporary files within the deadline'
        time.sleep(0.005)
    assert all(name.endswith('.tmp') for name in os.listdir(figs)), os.listdir(figs)
    process.send_signal(signum)
    _, err = process.communicate(timeout=harness.deadline(60.0))
    assert process.returncode == code, err
    assert 'Traceback' not in err
    assert not figs.exists(), os.listdir(figs)


def test_a_signal_while_the_temporary_files_are_made_leaves_none(tmp_path, monkeypatch):
    # SIGTERM right after the last temporary file is made, before Outputs has listed it:
    # held until the list is whole, then raised, and every file is removed.
    import tempfile
    from helicoid_sim.cli.common import Outputs, sigterm_unwinds, Terminated
    made = []

    def mkstemp(**kwargs):
        made.append(real_mkstemp(**kwargs))
        if len(made) == 3:
            os.kill(os.getpid(), signal.SIGTERM)
        return made[-1]

    real_mkstemp = tempfile.mkstemp
    monkeypatch.setattr(tempfile, 'mkstemp', mkstemp)
    with pytest.raises(Terminated), sigterm_unwinds():
        Outputs([('--output', str(tmp_path / f'{name}.png')) for name in 'abc'])
    assert len(made) == 3 and os.listdir(tmp_path) == []
