"""
Every ``helicoid-sim`` subcommand fuzzed: generated argument lists and input files.

The property (issue 21): exit 0 with valid output, or exit 2 with one line on stderr and
nothing written; never a traceback, a hang, a partial file or a warning. The cases and the
check are in fuzz_cases.py; each case runs ``helicoid_sim.cli.main`` in this process, in a
directory of its own, and a few run as a user runs them, in a subprocess.

In the suite the cases are fixed (derandomized) and few, so that the module takes well under
a minute. ``make fuzz`` sets HELICOID_SIM_FUZZ to the number of random cases per test and
repeats the module for FUZZ_MINUTES; HELICOID_SIM_FUZZ_COUNTS names a file that gets one JSON
line per test and round with the number of cases run and their exit codes.

"""

import collections
import json
import os
import pathlib
import sys
import tempfile

import fuzz_cases as cases
from helpers import REPO
from hypothesis import given, HealthCheck, Phase, settings, strategies as st
import node_harness as harness
import pytest

FUZZ = int(os.environ.get('HELICOID_SIM_FUZZ', '0') or 0)
COUNTS = os.environ.get('HELICOID_SIM_FUZZ_COUNTS')
LIMIT = 60.0  # s on an idle machine: the longest one case may take before it is a hang
MAX_LIMIT = 300.0  # s: however loaded the machine


def limit() -> float:
    """Return the time one case may take here before it counts as a hang, s."""
    return min(harness.deadline(LIMIT), MAX_LIMIT)


def profile(examples: int, share: float = 1.0):
    """
    Return the settings of a test: examples fixed cases in the suite, else random ones.

    Under make fuzz, FUZZ times share random cases (at least 2): a share below 1 for the
    commands whose runs take a minute.

    """
    # No shrinking: a case takes up to seconds, and the case as drawn names the problem.
    common = {'deadline': None, 'database': None, 'print_blob': True,
              'suppress_health_check': list(HealthCheck),
              'phases': [Phase.explicit, Phase.reuse, Phase.generate]}
    if FUZZ:
        return settings(max_examples=max(2, round(FUZZ * share)), derandomize=False, **common)
    return settings(max_examples=examples, derandomize=True, **common)


TALLY = collections.defaultdict(collections.Counter)


@pytest.fixture(scope='module', autouse=True)
def tally():
    """Count the cases of each test and their exit codes; write them to COUNTS if given."""
    yield TALLY
    if COUNTS:
        with open(COUNTS, 'a') as stream:
            for test, counter in sorted(TALLY.items()):
                stream.write(json.dumps({'test': test, **counter}) + '\n')


@pytest.fixture(scope='module')
def inputs(tmp_path_factory):
    """Return a real trajectory CSV and a real bag directory (None without rclpy)."""
    work = tmp_path_factory.mktemp('fuzz_inputs')
    trajectory, bag = work / 'traj.csv', work / 'bag'
    base = ['simulate', '--params-file', str(REPO / 'config' / 'closed.yaml'), '-p',
            'omega:=20.0', '--duration', '0.3', '--dt', '0.01', '-q']
    assert cases.run_main(base + ['--output', str(trajectory)], work, 600).code == 0
    made = cases.run_main(base + ['--output', str(work / 'b.csv'), '--bag', str(bag)], work,
                          600)
    return trajectory, bag if made.code == 0 else None


def run_case(name: str, build, check=cases.check):
    """Make a case directory, draw argv from build(directory), run it and check it."""
    def run(data):
        with tempfile.TemporaryDirectory(prefix='fuzz_') as tmp:
            directory = pathlib.Path(tmp)
            argv = data.draw(build(directory), label='argv')
            result = cases.run_main(argv, directory, limit())
            TALLY[name]['cases'] += 1
            finding = cases.known(result)
            if finding:
                TALLY[name][f'known: {finding}'] += 1
                return
            TALLY[name][f'exit {result.code}'] += 1
            check(result, directory)
    return run


@pytest.mark.slow
@profile(8)
@given(st.data())
def test_simulate(data):
    run_case('simulate', cases.simulate_args)(data)


@pytest.mark.slow
@profile(5)
@given(st.data())
def test_sweep(data):
    run_case('sweep', cases.sweep_args)(data)


@profile(10)
@given(st.data())
def test_steady(data):
    run_case('steady', cases.steady_args)(data)


@profile(10)
@given(st.data())
def test_design(data):
    run_case('design', cases.design_args)(data)


@profile(6)
@given(data=st.data())
def test_fit(inputs, data):
    trajectory, bag = inputs
    run_case('fit', lambda d: cases.fit_args(d, trajectory, bag))(data)


@pytest.mark.slow
@profile(6)
@given(data=st.data())
def test_plot(inputs, data):
    trajectory, bag = inputs
    run_case('plot', lambda d: cases.plot_args(d, trajectory, bag))(data)


def check_repair(result, directory):
    """Check the property, and after exit 0 that rosbags reads the bag whole."""
    cases.check(result, directory)
    target = pathlib.Path(next(a for a in result.argv[1:] if not a.startswith('-')))
    if result.code == 0 and not cases.asks_for_help(result.argv):
        cases.check_bag(target, result)


@pytest.mark.slow
@profile(6)
@given(data=st.data())
def test_bag_repair(inputs, data):
    _, bag = inputs
    if bag is None:
        pytest.skip('no bag: simulate --bag needs rclpy')
    run_case('bag-repair', lambda d: cases.bag_repair_args(d, bag), check_repair)(data)


@profile(6)
@given(st.data())
def test_params(data):
    run_case('params', lambda d: cases.params_args())(data)


@pytest.mark.parametrize('command', ['figures', 'report'])
def test_figures_and_report(command):
    # Their runs take a minute each here: the suite fuzzes what they refuse, make fuzz all.
    @profile(4, share=0.1)
    @given(st.data())
    def fuzz(data):
        run_case(command, lambda d: cases.directory_args(command, d, bool(FUZZ)))(data)
    fuzz()


@pytest.mark.slow
@pytest.mark.parametrize('argv', [
    ['simulate', '--duration', 'nan', '--output', 'out.csv'],
    ['design', '--lift-speed', '1e-17'],
    ['sweep', '-s', 'omega=1:2:2', '--duration', '0.05', '--output', 'out.csv', '--scheduler',
     'notaurl'],
    ['fit', '--lift-speeds', 'lift.csv'],
])
def test_a_few_as_subprocesses(argv, tmp_path):
    # What only a process shows: output at interpreter exit (a __del__'s "Exception ignored").
    (tmp_path / 'lift.csv').write_text('omega,v_z\n20,50\n25,60\n30,80\n40,100\n')
    before = cases.snapshot(tmp_path)
    done = harness.run_cli_process(*argv, cwd=tmp_path, timeout=limit())
    result = cases.Result(argv, done.returncode, done.stdout, done.stderr, [], before,
                          cases.snapshot(tmp_path))
    cases.check(result, tmp_path)


def test_the_check_catches_what_it_must(tmp_path):
    # A traceback, a warning, a second line and a partial file each fail the property.
    import warnings
    from helicoid_sim import cli

    def fails(argv, behaviour):
        original = cli.main

        def fake(args):
            return behaviour()
        cli.main = fake
        try:
            result = cases.run_main(argv, tmp_path, 10)
        finally:
            cli.main = original
        with pytest.raises(AssertionError):
            cases.check(result, tmp_path)

    def traceback():
        raise ValueError('boom')

    def warning():
        warnings.warn('overflow', RuntimeWarning)
        return 0

    def two_lines():
        print('helicoid-sim: error: a\nb', file=sys.stderr)
        return 2

    def partial():
        (tmp_path / 'out.csv').write_text('a,b\n1\n')
        return 0

    def hang():
        import time
        time.sleep(30)

    for behaviour in (traceback, warning, two_lines, partial):
        fails(['simulate'], behaviour)
    original = cli.main
    cli.main = lambda args: hang()
    try:
        assert cases.run_main(['x'], tmp_path, 0.2).code.startswith('hang')
    finally:
        cli.main = original
