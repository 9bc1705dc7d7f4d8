"""
``simulate --bag`` output plots identically to its CSV output: the same data arrays.

One run is written both ways by ``helicoid-sim simulate --output run.csv --bag run_bag``;
``helicoid-sim plot`` reads each (the bag through helicoid_sim.ros.bag.read_columns), and the
columns it reads and the lines it draws from them must be equal: exactly, except the times,
which a bag holds as integer nanoseconds (header stamps), so a time that is not on that grid
(a terminal event's) is within half a nanosecond, and rho, which a bag does not hold (read
back as hypot(x, y), to the last bits of the core's value; no figure draws it).

"""


from helicoid_sim.cli.plot import NEEDED, read_input
from helicoid_sim.core import Params
from helicoid_sim.parameters.files import load_params_file
from helicoid_sim.viz import plotting
from helpers import REPO
import node_harness as harness
import numpy as np
import pytest

OPEN = str(REPO / 'config' / 'open.yaml')
STAMP_ROUNDING = 0.5e-9 * (1.0 + 1e-6)  # s: a stamp is the time to the nearest nanosecond

cli = harness.run_cli


@pytest.fixture(scope='module')
def both(tmp_path_factory):
    """Write one run (config/open.yaml, 0.3 s) as CSV and as a bag; return the directory."""
    where = tmp_path_factory.mktemp('bag_and_csv')
    result = cli('simulate', '--params-file', OPEN, '--duration', 0.3, '--output', 'run.csv',
                 '--bag', 'run_bag', cwd=where)
    assert result.returncode == 0, result.stderr
    return where


@pytest.mark.slow
def test_bag_reads_as_the_csv(both):
    from_csv = read_input(str(both / 'run.csv'))
    from_bag = read_input(str(both / 'run_bag'))
    for name in NEEDED:
        if name == 'phase':
            assert list(from_bag[name]) == list(from_csv[name])
        elif name == 't':
            np.testing.assert_allclose(from_bag[name], from_csv[name], rtol=0,
                                       atol=STAMP_ROUNDING)
        elif name == 'rho':
            np.testing.assert_allclose(from_bag[name], from_csv[name], rtol=1e-15, atol=0)
        else:
            np.testing.assert_array_equal(from_bag[name], from_csv[name], err_msg=name)


@pytest.mark.slow
def test_bag_plots_as_the_csv(both, tmp_path):
    blade = Params.from_flat(load_params_file(OPEN)).blade
    drawn = [plotting.plotted_lines(plotting.overview(read_input(str(both / source)), blade))
             for source in ('run.csv', 'run_bag')]
    assert drawn[0].keys() == drawn[1].keys()
    for key, data in drawn[0].items():
        for axis, (a, b) in enumerate(zip(data, drawn[1][key])):
            if axis == 0 and key[0] != 'path':  # t along x
                np.testing.assert_allclose(a, b, rtol=0, atol=STAMP_ROUNDING)
            else:
                np.testing.assert_array_equal(a, b, err_msg=str(key))
    result = cli('plot', both / 'run_bag', '--params-file', OPEN, '--output', 'bag.png',
                 cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / 'bag.png').stat().st_size > 10_000
