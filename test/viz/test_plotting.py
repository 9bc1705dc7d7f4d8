"""
The drawing functions of helicoid_sim.viz.plotting, against the data they were given.

What a figure shows is read back from its Axes (line data, patches), never from pixels,
and compared with the columns of a Simulator run or with hand-made references; the PNGs are
checked for size and for not being blank.

"""

from io import BytesIO
import math
import subprocess
import sys

from helicoid_sim.core import MOVING_PHASES, Params, Simulator, TERMINAL_PHASES
from helicoid_sim.viz import plotting
from matplotlib.image import imread
import numpy as np
import pytest


@pytest.fixture(scope='module')
def runs():
    """Run the closed blade of the paper at omega 0, 10, 20 rad/s for 0.4 s at most."""
    out = {}
    for omega in (0.0, 10.0, 20.0):
        out[f'omega {omega:g}'] = Simulator(Params.from_flat({'omega': omega})).run(0.4).columns
    return out


def _png_array(fig):
    data = plotting.png_bytes(fig)
    assert data[:8] == b'\x89PNG\r\n\x1a\n'
    return imread(BytesIO(data), format='png')


def _assert_not_blank(image, min_std=0.05):
    grey = image[..., :3].mean(axis=2)
    assert grey.std() > min_std, f'nearly uniform image (std {grey.std():.3g})'


def test_path_on_blade_is_eq1():
    """X = r cos a - u sin a, Y = r sin a + u cos a (eq. 1), for open and closed blades."""
    u = np.linspace(0.0, 0.07, 8)
    a = np.linspace(-1.0, 2.5, 8)
    for kind, r in (('closed', 0.0), ('open', 0.03)):
        blade = Params.from_flat({'helicoid_type': kind, 'start_radius': 0.05}).blade
        x, y = plotting.path_on_blade(blade, {'u': u, 'alpha': a})
        np.testing.assert_allclose(x, r * np.cos(a) - u * np.sin(a), atol=1e-15)
        np.testing.assert_allclose(y, r * np.sin(a) + u * np.cos(a), atol=1e-15)


def test_path_and_height_plots_the_run(runs):
    blade = Params().blade
    fig = plotting.path_and_height(runs, blade, 'closed')
    lines = plotting.plotted_lines(fig)
    assert {panel for panel, _ in lines} == {'path', 'z'}
    for label, columns in runs.items():
        a = columns['alpha']
        x, y = lines[('path', label)]
        np.testing.assert_array_equal(x, -columns['u'] * np.sin(a))  # r = 0
        np.testing.assert_allclose(y, columns['u'] * np.cos(a), rtol=0, atol=1e-15)
        t, z = lines[('z', label)]
        np.testing.assert_array_equal(t, columns['t'])
        np.testing.assert_array_equal(z, columns['z'])
    # Axis labels carry units; the edges are drawn (shaft and casing circles).
    for ax in fig.axes:
        assert ', m' in ax.get_ylabel() and (', m' in ax.get_xlabel() or ', s' in
                                             ax.get_xlabel())
    radii = sorted(p.get_radius() for p in fig.axes[0].patches)
    assert radii == [blade.inner_radius, blade.outer_radius]
    image = _png_array(fig)
    assert image.shape[0] > 300 and image.shape[1] > 600
    _assert_not_blank(image)


def test_phase_spans_reference():
    t = np.array([0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    phase = ['flight', 'flight', 'sliding', 'stuck', 'stuck', 'at_casing']
    assert plotting.phase_spans(t, phase) == [
        (0.0, 0.2, 'flight'), (0.2, 0.3, 'sliding'), (0.3, 0.5, 'stuck'),
        (0.5, 0.5, 'at_casing')]
    assert plotting.phase_spans(np.zeros(0), []) == []


def test_every_phase_has_its_own_colour():
    extra = ('on_edge', 'carried', 'on_casing', 'a_phase_nobody_knows_yet')
    colours = plotting.phase_colours(extra)
    names = set(MOVING_PHASES) | set(TERMINAL_PHASES) | set(extra)
    assert set(colours) == names
    from matplotlib.colors import to_hex
    hexes = [to_hex(c) for c in colours.values()]
    assert len(set(hexes)) == len(hexes), colours


def test_phase_bands_cover_time_with_the_phases(runs):
    # A phase the core does not know yet must not break the figure.
    t = np.linspace(0.0, 1.0, 11)
    made_up = {'t': t, 'phase': np.array(['sliding'] * 4 + ['on_edge'] * 6 + ['at_casing'])}
    all_runs = dict(runs, made_up=made_up)
    fig = plotting.phase_bands(all_runs)
    rects = [p for p in fig.axes[0].patches if isinstance(p, plotting.Rectangle)]
    for label, columns in all_runs.items():
        mine = sorted((r.get_x(), r.get_x() + r.get_width(), r.get_gid().split('/', 1)[1])
                      for r in rects if r.get_gid().startswith(label + '/'))
        # Independently: each sample's phase is the phase of the span holding its time.
        for ti, phase in zip(columns['t'][:-1], columns['phase'][:-1]):
            holding = [p for t0, t1, p in mine if t0 <= ti < t1]
            assert holding == [phase], (label, ti)
        covered = sum(t1 - t0 for t0, t1, _ in mine)
        assert math.isclose(covered, columns['t'][-1] - columns['t'][0], rel_tol=1e-12)
    _assert_not_blank(_png_array(fig), min_std=0.02)


def test_normal_force_and_overview(runs):
    fig = plotting.normal_force(runs)
    lines = plotting.plotted_lines(fig)
    for label, columns in runs.items():
        np.testing.assert_array_equal(lines[('normal_force', label)][1],
                                      columns['normal_force'])
    assert fig.axes[0].get_ylabel() == 'normal force N, N'
    columns = runs['omega 10']
    fig = plotting.overview(columns, Params().blade, 'omega 10')
    assert [ax.get_label() for ax in fig.axes] == ['path', 'z', 'normal_force', 'phases']
    _assert_not_blank(_png_array(fig))


def test_absolute_paths_are_xyz():
    run = Simulator(Params.from_flat({'omega': 20.0, 'casing': False})).run(0.3).columns
    fig = plotting.absolute_paths({'closed': run}, Params().blade)
    lines = plotting.plotted_lines(fig)
    for axis, name in enumerate('xyz'):
        np.testing.assert_array_equal(lines[('3d', 'closed')][axis], run[name])
    np.testing.assert_array_equal(lines[('plan', 'closed')][0], run['x'])
    np.testing.assert_array_equal(lines[('plan', 'closed')][1], run['y'])
    _assert_not_blank(_png_array(fig))


def test_heatmap_holds_the_values():
    x = np.array([0.0, 10.0, 20.0])
    y = np.array([0.1, 0.3])
    values = np.array([[1.0, 2.0, np.nan], [4.0, 5.0, 6.0]])
    fig = plotting.heatmap(x, y, values, 'omega, rad/s', 'friction f', 'lift, m')
    mesh = [c for c in fig.axes[0].collections if c.get_gid() == 'values'][0]
    shown = np.ma.masked_invalid(values)
    np.testing.assert_array_equal(np.ma.getmaskarray(mesh.get_array()).ravel(),
                                  np.ma.getmaskarray(shown).ravel())
    np.testing.assert_array_equal(mesh.get_array().compressed(), shown.compressed())
    edges = mesh.get_coordinates()[0, :, 0]
    np.testing.assert_allclose(edges, [-5.0, 5.0, 15.0, 25.0])
    _assert_not_blank(_png_array(fig))
    with pytest.raises(ValueError, match='shape'):
        plotting.heatmap(x, y, values.T, 'x', 'y', 'v')


def test_a_heatmap_draws_without_a_warning():
    # With matplotlib 3.6.3, Ubuntu 24.04's, pcolormesh warned that it took the grid away.
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        fig = plotting.heatmap([0.0, 1.0], [0.0, 1.0], np.ones((2, 2)), 'x', 'y', 'v')
        plotting.figure_bytes(fig, 'png')
    assert not fig.axes[0].xaxis.get_gridlines()[0].get_visible()


def test_core_and_cli_do_not_load_matplotlib():
    code = ('import sys, helicoid_sim.core, helicoid_sim.cli; '
            'print(any(m.startswith("matplotlib") for m in sys.modules))')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == 'False'


def test_styles_apply_to_the_runs_named(runs):
    label = 'omega 10'
    fig = plotting.path_and_height(runs, Params().blade,
                                   styles={label: {'color': 'red', 'linestyle': '--'}})
    for ax in fig.axes:
        line = [line for line in ax.get_lines() if line.get_gid() == label][0]
        assert line.get_color() == 'red' and line.get_linestyle() == '--'
        other = [line for line in ax.get_lines() if line.get_gid() == 'omega 0'][0]
        assert other.get_linestyle() == '-'


def test_figure_bytes_formats():
    fig = plotting.heatmap([0.0, 1.0], [0.0], [[1.0, 2.0]], 'x, m', 'y, m', 'v')
    assert plotting.figure_bytes(fig, 'pdf').startswith(b'%PDF')
    assert b'<svg' in plotting.figure_bytes(fig, 'svg')
    assert plotting.figure_bytes(fig, 'png') == plotting.png_bytes(fig)
    with pytest.raises(ValueError, match='fmt'):
        plotting.figure_bytes(fig, 'gif')
