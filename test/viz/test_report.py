"""
The paper's cases, the figures drawn from them and the comparison report.

The figures' data and the report's numbers are checked against Simulator runs built here from
the shipped params files (config/), independently of helicoid_sim.viz.report's own case table;
the committed docs/report/report.md is checked to hold the numbers the core gives now.

"""

from io import BytesIO
import re

from helicoid_sim.core import Params, Simulator
from helicoid_sim.design import steady
from helicoid_sim.parameters.files import load_params_file
from helicoid_sim.viz import plotting, report
from helpers import REPO, run_cli
from matplotlib.image import imread
import numpy as np
import pytest

DOCS = REPO / 'docs' / 'report'
NUMBER = re.compile(r'[−-]?\d+(?:\.\d+)?')


def config_params(name, **changes):
    """Return the Params of config/NAME.yaml with changes (flat names)."""
    values = load_params_file(str(REPO / 'config' / f'{name}.yaml'))
    values.update(changes)
    return Params.from_flat(values)


@pytest.fixture(scope='module')
def runs():
    """Run the paper's cases once for the module."""
    return report.PaperRuns.compute()


@pytest.fixture(scope='module')
def figures(runs):
    """Return the figures of the paper's cases by file name."""
    return report.figures(runs)


def table_numbers(markdown):
    """Return [(value, decimals)] of every number in the table rows of a Markdown text."""
    out = []
    for line in markdown.splitlines():
        if line.startswith('|') and not line.startswith('|---'):
            for token in NUMBER.findall(line):
                decimals = len(token.partition('.')[2])
                out.append((float(token.replace('−', '-')), decimals))
    return out


def table_rows(markdown):
    """Return the cells of every table row, by its first cell."""
    rows = {}
    for line in markdown.splitlines():
        if line.startswith('| ') and not line.startswith('|---'):
            cells = [c.strip() for c in line.strip().strip('|').split(' | ')]
            rows[cells[0]] = cells[1:]
    return rows


def number(text):
    """Return the first number of a cell, in SI as printed."""
    return float(NUMBER.search(text).group().replace('−', '-'))


def test_cases_are_the_shipped_params_files():
    for kind in report.HELICOID_TYPES:
        for omega in report.OMEGAS:
            assert report.case_params(kind, omega) == config_params(kind, omega=omega)
    assert report.case_params('closed', report.FIG5_OMEGA, casing=False) == \
        config_params('unbounded', end_time=0.0)


def test_figure_data_is_the_simulation(figures):
    """Every line of Figs. 3-5 and N(t) equals a Simulator run of the same case from config/."""
    t_fig = np.append(np.arange(400) * 1e-3, report.FIGURE_DURATION)
    for name, kind in (('fig3.png', 'closed'), ('fig4.png', 'open')):
        lines = plotting.plotted_lines(figures[name])
        for omega in report.OMEGAS:
            run = Simulator(config_params(kind, omega=omega)).run(
                report.FIGURE_DURATION, t_eval=t_fig).columns
            label = report.case_label(kind, omega)
            t, z = lines[('z', label)]
            np.testing.assert_allclose(t, run['t'], rtol=0, atol=1e-12)
            np.testing.assert_allclose(z, run['z'], rtol=0, atol=1e-12)
            r = 0.0 if kind == 'closed' else 0.03
            x, y = lines[('path', label)]
            a, u = run['alpha'], run['u']
            np.testing.assert_allclose(x, r * np.cos(a) - u * np.sin(a), rtol=0, atol=1e-12)
            np.testing.assert_allclose(y, r * np.sin(a) + u * np.cos(a), rtol=0, atol=1e-12)
            forces = plotting.plotted_lines(figures['normal_force.png'])
            np.testing.assert_allclose(forces[('normal_force', label)][1],
                                       run['normal_force'], rtol=0, atol=1e-9)
    lines = plotting.plotted_lines(figures['fig5.png'])
    t5 = np.append(np.arange(1000) * 1e-3, 1.0)
    for kind in report.HELICOID_TYPES:
        run = Simulator(config_params('unbounded', helicoid_type=kind, end_time=0.0)).run(
            1.0, t_eval=t5).columns
        for axis, name in enumerate('xyz'):
            np.testing.assert_allclose(lines[('3d', kind)][axis], run[name], rtol=0,
                                       atol=1e-12)
        np.testing.assert_allclose(lines[('plan', kind)][1], run['y'], rtol=0, atol=1e-12)


@pytest.mark.slow
def test_figures_render(figures):
    assert sorted(figures) == sorted(report.FIGURE_FILES)
    for name, fig in figures.items():
        image = imread(BytesIO(plotting.png_bytes(fig)), format='png')
        assert image.shape[0] >= 300 and image.shape[1] >= 500, name
        assert image[..., :3].mean(axis=2).std() > 0.03, f'{name} looks blank'


def test_report_numbers_are_the_core(runs):
    """The report's values equal Simulator runs of config/ cases (to the printed digits)."""
    rows = table_rows(report.markdown(runs))
    for kind in report.HELICOID_TYPES:
        lifts = rows[f'{kind}, lift after 0.100 s (unbounded)']
        casings = rows[f'{kind}, reaches the casing (event at_casing)']
        for omega, lift, casing in zip(report.OMEGAS, lifts, casings):
            free = Simulator(config_params(kind, omega=omega, casing=False)).run(0.1)
            assert abs(number(lift) - free.column('lift_height')[-1]) <= 0.5e-4 + 1e-12
            bounded = Simulator(config_params(kind, omega=omega)).run(1.0)
            event = [e for e in bounded.events if e.type == 'at_casing'][0]
            assert abs(number(casing) - event.t) <= 0.5e-3 + 1e-12
            shown = float(NUMBER.findall(casing)[1].replace('−', '-'))
            assert abs(shown - event.sample.lift_height) <= 0.5e-4 + 1e-12
        params = config_params(kind)
        critical = steady.critical_speed(params)
        cells = rows[f'{kind}, steady state at the casing (ω_cr = {critical:.3f} rad/s)']
        for omega, cell in zip(report.OMEGAS, cells):
            state = steady.steady_state(params, omega)
            assert cell.startswith(state.regime)
            assert abs(float(NUMBER.findall(cell)[-1]) - state.lift_speed) <= 0.5e-4 + 1e-12
        bounds = rows[f'{kind}, bound p ω t at 0.100 s']
        p = config_params(kind).blade.p
        for omega, bound in zip(report.OMEGAS, bounds):
            assert abs(number(bound) - p * omega * 0.1) <= 0.5e-4
    # The paper's statement: the closed blade at 10 rad/s, against 0.056 m.
    paper = [cells for first, cells in rows.items() if first.startswith('Table 1, closed')][0]
    free = Simulator(config_params('closed', casing=False)).run(0.1).column('lift_height')[-1]
    assert abs(number(paper[0]) - free) <= 0.5e-4
    assert abs(number(paper[1]) - (free - 0.056)) <= 0.5e-4


@pytest.mark.slow
def test_regenerated_report_has_the_committed_numbers(tmp_path):
    """`helicoid-sim report` into a temp dir gives the numbers of docs/report/report.md."""
    result = run_cli('report', '--output', tmp_path / 'report')
    assert result.returncode == 0, result.stderr
    print(result.stdout.strip())  # the wall time, for the record (not asserted)
    fresh = (tmp_path / 'report' / report.REPORT_FILE).read_text(encoding='utf-8')
    committed = (DOCS / report.REPORT_FILE).read_text(encoding='utf-8')
    new, old = table_numbers(fresh), table_numbers(committed)
    assert len(new) == len(old), 'the tables changed shape: run make docs'
    for (value, _), (was, decimals) in zip(new, old):
        assert abs(value - was) <= 10.0 ** -decimals + 1e-12, \
            f'{was} in docs/report/report.md is now {value}: run make docs'
    for name in report.FIGURE_FILES:
        image = imread(BytesIO((tmp_path / 'report' / name).read_bytes()), format='png')
        assert image.shape[0] >= 300 and image.shape[1] >= 500, name
        assert image[..., :3].mean(axis=2).std() > 0.03, f'{name} looks blank'
        assert f']({name})' in fresh and f']({name})' in committed
        assert (DOCS / name).stat().st_size > 10_000, name


def test_number_check_catches_a_change():
    text = '| a | −0.0070 m | 0.216 s |\n'
    assert table_numbers(text) == [(-0.007, 4), (0.216, 3)]
    moved = table_numbers(text.replace('0.216', '0.218'))
    assert abs(moved[1][0] - 0.216) > 10.0 ** -3


def test_every_axis_has_a_label_with_its_unit(figures):
    units = (', m', ', s', ', N')
    for name, fig in figures.items():
        for ax in fig.axes:
            labels = [ax.get_xlabel(), ax.get_ylabel()]
            if hasattr(ax, 'get_zlabel'):
                labels.append(ax.get_zlabel())
            if ax.get_label() == 'phases':  # y: one band per run, named by its ticks
                labels = labels[:1]
                assert [t.get_text() for t in ax.get_yticklabels()]
            for label in labels:
                assert label.endswith(units), (name, ax.get_label(), label)
            assert ax.get_legend() is not None, (name, ax.get_label())
