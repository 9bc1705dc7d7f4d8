"""
The offline CLI, run as a user runs it: ``helicoid-sim simulate``.

The tests of one behaviour of the code run ``helicoid_sim.cli.main`` in this process
(helpers.run_cli), as a subprocess would run it. Those of the program as a whole (it runs, its
configs, its help and its usage errors) run the installed console script too, in a
subprocess, when there is one (on PATH, or under $HELICOID_SIM_PREFIX as ``make test`` sets
it); the script's runs are skipped otherwise. The entry point ``python -m helicoid_sim.cli``
runs in a subprocess for the smoke test and a usage error of each command, and so do the
tests of signals, exit codes and a reader going away.

"""

import csv
from dataclasses import fields
import glob
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time

from helicoid_sim.cli import COMMANDS, main
from helicoid_sim.cli.simulate import csv_header
from helicoid_sim.core import CSV_COLUMNS, MOVING_PHASES, Sample, TERMINAL_PHASES
from helicoid_sim.parameters.files import load_params_file, NODE_ONLY_PARAMETERS
from helpers import CONFIG, REPO, run_cli, run_cli_process
import node_harness as harness
import pytest

SAMPLE_FIELDS = [f.name for f in fields(Sample)]
UNDEFINED_WHERE_NO_LIFT = ('specific_energy', 'lift_efficiency', 'volumetric_efficiency')


def _installed_script():
    """Return (path, PYTHONPATH) of the installed console script, or None."""
    prefix = os.environ.get('HELICOID_SIM_PREFIX')
    if prefix:
        script = os.path.join(prefix, 'lib', 'helicoid_sim', 'helicoid-sim')
        if os.access(script, os.X_OK):
            site = glob.glob(os.path.join(prefix, 'lib', 'python3*', 'site-packages'))
            return script, os.pathsep.join(site)
    script = shutil.which('helicoid-sim')
    return (script, os.environ.get('PYTHONPATH', '')) if script else None


# The installed script runs the same code as the module: the tests of one behaviour of the
# code run main in this process alone; those of the script as a whole run both.
IN_PROCESS = pytest.mark.parametrize('cli', ['in_process'], indirect=True)


@pytest.fixture(params=['in_process', 'script'])
def cli(request, tmp_path):
    """Return run(*args) -> CompletedProcess, running the CLI in tmp_path."""
    if request.param == 'in_process':
        return lambda *args: run_cli(*args, cwd=tmp_path)
    if request.param == 'module':
        return lambda *args: run_cli_process(*args, cwd=tmp_path, timeout=600)
    installed = _installed_script()
    if installed is None:
        pytest.skip('the helicoid-sim console script is not installed')
    env = dict(os.environ, PYTHONPATH=installed[1])

    def run(*args):
        return subprocess.run([installed[0]] + [str(arg) for arg in args], cwd=tmp_path,
                              env=env, capture_output=True, text=True, timeout=600)
    return run


def read_csv(path):
    with open(path, newline='') as stream:
        rows = list(csv.reader(stream))
    return rows[0], rows[1:]


def check_trajectory(csv_path, summary_path):
    """Check the CSV and the summary against each other; return (header, rows, summary)."""
    header, rows = read_csv(csv_path)
    assert tuple(header) == csv_header() and tuple(header[:len(CSV_COLUMNS)]) == CSV_COLUMNS
    assert rows, 'no data rows'
    phase_at = header.index('phase')
    # The ratios of the power columns are nan where they are undefined (no lift, no power).
    ratios = [header.index(name) for name in UNDEFINED_WHERE_NO_LIFT]
    numbers = [[float(value) for i, value in enumerate(row) if i != phase_at and i not in ratios]
               for row in rows]
    assert all(math.isfinite(value) for row in numbers for value in row)
    times = [row[0] for row in numbers]
    assert times[0] == 0.0
    assert all(later > earlier for earlier, later in zip(times, times[1:]))
    phases = [row[phase_at] for row in rows]
    assert set(phases) <= set(MOVING_PHASES) | set(TERMINAL_PHASES)
    with open(summary_path) as stream:
        summary = json.load(stream)
    assert {'parameters', 'events', 'end_phase', 'status', 'message'} <= set(summary)
    assert summary['end_phase'] == phases[-1]
    assert summary['status'] in (0, 1)
    assert isinstance(summary['message'], str)
    for event in summary['events']:
        assert {'type', 't', 'detail', 'state'} <= set(event)
        assert set(event['state']) == set(SAMPLE_FIELDS)
        assert 0.0 <= event['t'] <= times[-1]
    terminal = [e for e in summary['events'] if e['state']['phase'] in TERMINAL_PHASES]
    if summary['status'] == 1:
        # A terminal event ended the run: the CSV ends with that event's state.
        assert terminal and summary['end_phase'] in TERMINAL_PHASES
        end = terminal[0]
        assert times[-1] == end['t']
        for name, value in zip(CSV_COLUMNS, rows[-1]):
            expected = end['state'][name]
            assert (value == expected) if name == 'phase' else (float(value) == expected)
    return header, rows, summary


def assert_quiet_stderr(result):
    assert result.stderr == '', f'stderr not empty:\n{result.stderr}'


@pytest.mark.slow
@pytest.mark.parametrize('cli', ['in_process', 'module', 'script'], indirect=True)
def test_closed_run_writes_csv_and_summary(cli, tmp_path):
    result = cli('simulate', '--params-file', CONFIG / 'closed.yaml', '--duration', 1,
                 '--output', 'traj.csv', '--summary', 'summary.json')
    assert result.returncode == 0, result.stderr
    assert_quiet_stderr(result)
    assert len(result.stdout.splitlines()) == 1
    assert 'end phase' in result.stdout and 'lift height' in result.stdout
    header, rows, summary = check_trajectory(tmp_path / 'traj.csv', tmp_path / 'summary.json')
    expected = load_params_file(str(CONFIG / 'closed.yaml'))
    for name, value in expected.items():
        assert summary['parameters'][name] == value
    assert float(rows[1][0]) == 0.001  # default --dt, written exactly
    assert sorted(os.listdir(tmp_path)) == ['summary.json', 'traj.csv']  # no temporary left


@pytest.mark.slow
@pytest.mark.parametrize('name', ['open', 'disk', 'unbounded'])
def test_every_config_runs(cli, tmp_path, name):
    result = cli('simulate', '--params-file', CONFIG / f'{name}.yaml', '--duration', 2,
                 '--output', 'traj.csv', '--summary', 'summary.json', '--dt', 0.01)
    assert result.returncode == 0, result.stderr
    assert_quiet_stderr(result)
    _, rows, summary = check_trajectory(tmp_path / 'traj.csv', tmp_path / 'summary.json')
    if name == 'unbounded':  # end_time 1 s ends the run before --duration 2 s
        assert float(rows[-1][0]) <= 1.0
        assert summary['status'] == 1


@IN_PROCESS
def test_full_run_to_duration_ends_at_duration(cli, tmp_path):
    # At rest on the unbounded blade, stationary: the particle slides out and sticks, a run
    # that no terminal event ends; the last row is at --duration even when dt does not divide it.
    result = cli('simulate', '--params-file', CONFIG / 'unbounded.yaml', '-p', 'omega:=0',
                 '-p', 'end_time:=0', '--duration', 0.25, '--dt', 0.1, '--output', 'traj.csv',
                 '--summary', 'summary.json', '--quiet')
    assert result.returncode == 0, result.stderr
    assert_quiet_stderr(result)
    assert result.stdout == ''
    _, rows, summary = check_trajectory(tmp_path / 'traj.csv', tmp_path / 'summary.json')
    if summary['status'] == 0:
        assert [float(row[0]) for row in rows] == [0.0, 0.1, 0.2, 0.25]


@IN_PROCESS
def test_overrides_apply_after_the_file(cli, tmp_path):
    result = cli('simulate', '--params-file', CONFIG / 'closed.yaml', '-p', 'omega:=20',
                 '-p', 'friction:=0', '-p', 'end_time:=0.05', '-p', 'rtol:=1e-9',
                 '--duration', 1, '--output', 'traj.csv', '--summary', 'summary.json')
    assert result.returncode == 0, result.stderr
    _, rows, summary = check_trajectory(tmp_path / 'traj.csv', tmp_path / 'summary.json')
    parameters = summary['parameters']
    assert (parameters['omega'], parameters['friction']) == (20.0, 0.0)
    assert (parameters['end_time'], parameters['rtol']) == (0.05, 1e-9)
    assert parameters['inner_radius'] == 0.03  # from the file
    assert float(rows[-1][0]) <= 0.05


@IN_PROCESS
def test_omega_rpm_is_the_run_at_that_speed_in_rad_s(cli, tmp_path):
    # 191 rpm replaces the file's omega (10 rad/s): the rows are those of -p omega:= typed
    # at the converted speed, byte for byte.
    from helicoid_sim.design.power import rad_per_s
    omega = rad_per_s(191.0)
    assert omega == pytest.approx(191.0 * 2.0 * math.pi / 60.0, rel=1e-15)
    common = ['--params-file', CONFIG / 'closed.yaml', '-p', 'friction:=0.25', '--duration',
              0.3, '--dt', 0.01]
    by_rpm = cli('simulate', *common, '--omega-rpm', 191, '--output', 'rpm.csv',
                 '--summary', 'rpm.json')
    by_rad = cli('simulate', *common, '-p', f'omega:={omega!r}', '--output', 'rad.csv',
                 '--summary', 'rad.json')
    assert by_rpm.returncode == 0 and by_rad.returncode == 0, by_rpm.stderr + by_rad.stderr
    assert_quiet_stderr(by_rpm)
    assert (tmp_path / 'rpm.csv').read_bytes() == (tmp_path / 'rad.csv').read_bytes()
    header, rows, summary = check_trajectory(tmp_path / 'rpm.csv', tmp_path / 'rpm.json')
    assert summary['parameters']['omega'] == omega
    assert (summary['omega_rpm_option'], summary['overrides']) == (191.0, ['friction:=0.25'])
    assert json.loads((tmp_path / 'rad.json').read_text())['omega_rpm_option'] is None
    speeds = {float(row[header.index('omega_rpm')]) for row in rows}
    assert len(speeds) == 1 and speeds.pop() == pytest.approx(191.0, rel=1e-15)
    assert {row[header.index('phase')] for row in rows} >= {'sliding', 'on_edge'}


@IN_PROCESS
def test_later_params_files_win(cli, tmp_path):
    (tmp_path / 'faster.yaml').write_text('/**:\n  ros__parameters:\n    omega: 12.5\n')
    result = cli('simulate', '--params-file', CONFIG / 'open.yaml', '--params-file',
                 'faster.yaml', '--duration', 0.01, '--output', 'traj.csv',
                 '--summary', 'summary.json')
    assert result.returncode == 0, result.stderr
    _, _, summary = check_trajectory(tmp_path / 'traj.csv', tmp_path / 'summary.json')
    assert summary['parameters']['omega'] == 12.5
    assert summary['parameters']['helicoid_type'] == 'open'


@IN_PROCESS
def test_one_file_configures_node_and_cli(cli, tmp_path):
    (tmp_path / 'both.yaml').write_text(
        '/**:\n'
        '  ros__parameters:\n'
        '    use_sim_time: false\n'
        'helicoid_sim:\n'
        '  ros__parameters:\n'
        '    omega: 10\n'           # an integer for a double, as users write it
        '    rate_hz: 50.0\n'
        '    real_time_factor: 1.0\n'
        '    frame_id: world\n'
        '    publish_clock: false\n'
        '    on_end: hold\n')
    result = cli('simulate', '--params-file', 'both.yaml', '-p', 'rate_hz:=100',
                 '--duration', 0.1, '--output', 'traj.csv', '--summary', 'summary.json')
    assert result.returncode == 0, result.stderr
    assert_quiet_stderr(result)
    _, _, summary = check_trajectory(tmp_path / 'traj.csv', tmp_path / 'summary.json')
    assert summary['parameters']['omega'] == 10.0
    assert not set(summary['parameters']) & set(NODE_ONLY_PARAMETERS)
    assert set(summary['ignored_node_parameters']) == {
        'use_sim_time', 'rate_hz', 'real_time_factor', 'frame_id', 'publish_clock', 'on_end'}


@IN_PROCESS
def test_existing_output_is_replaced_whole(cli, tmp_path):
    (tmp_path / 'traj.csv').write_text('old\n' * 100000)
    result = cli('simulate', '--duration', 0.01, '--output', 'traj.csv', '-q')
    assert result.returncode == 0, result.stderr
    header, _ = read_csv(tmp_path / 'traj.csv')
    assert tuple(header) == csv_header()
    assert os.listdir(tmp_path) == ['traj.csv']


BAD_FILES = {
    'malformed.yaml': 'helicoid_sim:\n  ros__parameters:\n    omega: [10\n',
    'shape.yaml': 'omega: 10\n',
    'unknown.yaml': 'helicoid_sim:\n  ros__parameters:\n    omga: 10\n',
    'type.yaml': 'helicoid_sim:\n  ros__parameters:\n    casing: "yes"\n',
    'range.yaml': 'helicoid_sim:\n  ros__parameters:\n    helix_angle_deg: 95.0\n',
    'radii.yaml': 'helicoid_sim:\n  ros__parameters:\n    inner_radius: 0.1\n',
    'bomb.yaml': harness.alias_bomb(),  # nine levels of nine aliases: 9 ** 9 strings
    'typo.yaml': 'helicoid_simm:\n  ros__parameters:\n    omega: 2.0\n',
    'qos.yaml': '/**:\n  ros__parameters:\n    qos_overrides./pose.publisher.depth: bogus\n',
}

BAD_INPUTS = [
    # (what is wrong, extra arguments, changed options, words the one stderr line must hold)
    ('unknown name', ['-p', 'omga:=1'], {}, ["'omga'", 'known:']),
    ('unknown name in a file', ['--params-file', 'unknown.yaml'], {}, ['unknown.yaml', "'omga'"]),
    ('no := in -p', ['-p', 'omega=1'], {}, ['omega=1', 'name:=value']),
    ('wrong type', ['-p', 'omega:=fast'], {}, ['omega', 'number']),
    ('wrong type in a file', ['--params-file', 'type.yaml'], {}, ['type.yaml', 'casing', 'bool']),
    ('out of range', ['-p', 'friction:=-1'], {}, ['friction']),
    ('out of range in a file', ['--params-file', 'range.yaml'], {}, ['helix_angle_deg']),
    ('not finite', ['-p', 'omega:=.nan'], {}, ['omega', 'finite']),
    ('not a choice', ['-p', 'helicoid_type:=conical'], {}, ['helicoid_type', 'closed']),
    ('inner >= outer radius', ['-p', 'inner_radius:=0.2'], {}, ['inner_radius', 'outer_radius']),
    ('inner >= outer in a file', ['--params-file', 'radii.yaml'], {}, ['inner_radius']),
    ('start off the blade', ['-p', 'start_radius:=0.5'], {}, ['start_radius']),
    ('malformed YAML', ['--params-file', 'malformed.yaml'], {}, ['malformed.yaml', 'malformed']),
    ('wrong shape', ['--params-file', 'shape.yaml'], {}, ['shape.yaml', 'ros__parameters']),
    ('an alias bomb', ['--params-file', 'bomb.yaml'], {}, ['bomb.yaml', 'anchors or aliases']),
    ('no section for the node', ['--params-file', 'typo.yaml'], {},
     ["no section for /helicoid_sim (found 'helicoid_simm')"]),
    ('a bad QoS override', ['--params-file', 'qos.yaml'], {}, ['depth must be an integer']),
    ('missing file', ['--params-file', 'missing.yaml'], {}, ['missing.yaml', 'no such']),
    ('negative duration', [], {'--duration': '-1'}, ['--duration']),
    ('NaN duration', [], {'--duration': 'nan'}, ['--duration']),
    ('zero duration', [], {'--duration': '0'}, ['--duration']),
    ('a duration that would not end', ['--dt', '1e300'], {'--duration': '1e300'},
     ['--duration must be a number of seconds from 1e-09 to 1e+09', 'got 1e+300']),
    ('a duration below a nanosecond', [], {'--duration': '5e-324'},
     ['--duration must be a number of seconds from 1e-09', 'got 5e-324']),
    ('duration not a number', [], {'--duration': 'long'}, ['--duration', 'long']),
    ('no duration', [], {'--duration': None}, ['--duration']),
    ('negative dt', ['--dt', '-0.1'], {}, ['--dt']),
    ('rows beyond the guard', ['--dt', '1e-7'], {},
     ['up to 10000002 rows', 'about 4.6 GB of memory', 'and 4 GB of CSV',
      'more than --max-rows 2000000', '--max-rows 10000002 to run it anyway']),
    ('rows beyond a given guard', ['--max-rows', '100'], {},
     ['up to 1002 rows', 'more than --max-rows 100']),
    ('no rows allowed', ['--max-rows', '0'], {}, ['--max-rows must be a positive']),
    ('output in a missing directory', [], {'--output': 'nowhere/traj.csv'},
     ['--output', 'nowhere/traj.csv']),
    ('output is a directory', [], {'--output': 'adir'}, ['--output', 'adir', 'directory']),
    ('summary in a missing directory', [], {'--summary': 'nowhere/summary.json'},
     ['--summary', 'nowhere/summary.json']),
    ('output and summary the same', [], {'--summary': 'traj.csv'}, ['--summary', '--output']),
    ('unknown option', ['--bogus'], {}, ['--bogus']),
    ('--omega-rpm and -p omega', ['--omega-rpm', '100', '-p', 'omega:=3'], {},
     ['--omega-rpm 100 and -p omega:=3 both set the blade speed']),
    ('--omega-rpm out of range', ['--omega-rpm', '-10000'], {},
     ['--omega-rpm -10000: omega = -1047.19', 'outside [-1000.0, 1000.0] rad/s']),
    ('--omega-rpm not finite', ['--omega-rpm', 'inf'], {}, ['--omega-rpm inf', 'finite']),
    ('--omega-rpm not a number', ['--omega-rpm', 'fast'], {}, ['--omega-rpm', 'fast']),
]


@IN_PROCESS
@pytest.mark.parametrize('what, extra, changed, words', BAD_INPUTS,
                         ids=[case[0] for case in BAD_INPUTS])
def test_bad_input_exits_2_with_one_line(cli, tmp_path, what, extra, changed, words):
    for name, text in BAD_FILES.items():
        (tmp_path / name).write_text(text)
    (tmp_path / 'adir').mkdir()
    before = sorted(os.listdir(tmp_path))
    options = {'--duration': '1', '--output': 'traj.csv', '--summary': 'summary.json'}
    options.update(changed)
    argv = ['simulate'] + extra
    for option, value in options.items():
        if value is not None:
            argv += [option, value]
    result = cli(*argv)
    assert result.returncode == 2, (what, result.stderr)
    lines = result.stderr.splitlines()
    assert len(lines) == 1, f'{what}: expected one line on stderr, got:\n{result.stderr}'
    assert lines[0].startswith('helicoid-sim: error: ')
    for word in words:
        assert word in lines[0], (what, lines[0])
    assert result.stdout == ''
    assert sorted(os.listdir(tmp_path)) == before, f'{what}: an output file was left'


@IN_PROCESS
def test_bad_input_leaves_an_existing_output_alone(cli, tmp_path):
    (tmp_path / 'traj.csv').write_text('old\n')
    result = cli('simulate', '-p', 'omega:=fast', '--duration', 1, '--output', 'traj.csv')
    assert result.returncode == 2
    assert (tmp_path / 'traj.csv').read_text() == 'old\n'
    assert os.listdir(tmp_path) == ['traj.csv']


@pytest.mark.slow
def test_params_lists_every_name(cli):
    result = cli('params')
    assert result.returncode == 0
    assert_quiet_stderr(result)
    listed = {line.split()[0] for line in result.stdout.splitlines()}
    assert set(load_params_file(str(CONFIG / 'closed.yaml'))) <= listed
    assert set(NODE_ONLY_PARAMETERS) <= listed


@pytest.mark.slow
def test_help(cli):
    for argv in (['--help'], ['simulate', '--help']):
        result = cli(*argv)
        assert result.returncode == 0
        assert_quiet_stderr(result)
        assert 'usage: helicoid-sim' in result.stdout
    assert '(default: 0.001)' in cli('simulate', '--help').stdout


def test_no_command_is_a_usage_error(cli):
    result = cli()
    assert result.returncode == 2
    assert len(result.stderr.splitlines()) == 1


@pytest.mark.parametrize('command', [name.replace('_', '-') for name in COMMANDS])
def test_a_usage_error_of_each_command_through_the_entry_point(command):
    # The other tests of the commands run main in this process: here the module runs.
    result = run_cli_process(command, '--no-such-option')
    assert result.returncode == 2 and result.stdout == ''
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith('helicoid-sim: error: '), result.stderr


# --- In process: main(argv) returns the exit code, and the module imports light -----------

def test_main_returns_exit_codes(tmp_path, capsys):
    assert main(['simulate', '-p', 'omga:=1', '--duration', '1',
                 '--output', str(tmp_path / 'traj.csv')]) == 2
    assert main(['--help']) == 0
    captured = capsys.readouterr()
    assert captured.err.startswith('helicoid-sim: error: ')
    assert not (tmp_path / 'traj.csv').exists()


def test_cli_module_imports_no_numpy_or_core():
    code = ('import sys, helicoid_sim.cli; '
            'print(sorted(m for m in ("numpy", "scipy", "yaml", "helicoid_sim.core", "rclpy") '
            'if m in sys.modules))')
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                            env=dict(os.environ, PYTHONPATH=str(REPO)), check=True)
    assert result.stdout.strip() == '[]'


@IN_PROCESS
def test_special_and_linked_targets(cli, tmp_path):
    # /dev/null is written, not replaced; a symbolic link is followed, not replaced.
    (tmp_path / 'real.csv').write_text('old\n')
    (tmp_path / 'link.csv').symlink_to('real.csv')
    result = cli('simulate', '--duration', 0.01, '--output', 'link.csv', '--summary',
                 os.devnull, '-q')
    assert result.returncode == 0, result.stderr
    assert (tmp_path / 'link.csv').is_symlink()
    assert tuple(read_csv(tmp_path / 'real.csv')[0]) == csv_header()
    assert os.path.exists(os.devnull) and not os.path.isfile(os.devnull)
    assert sorted(os.listdir(tmp_path)) == ['link.csv', 'real.csv']


def test_sigterm_leaves_no_temporary_file(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    process = subprocess.Popen(
        [sys.executable, '-m', 'helicoid_sim.cli', 'simulate', '--duration', '100',
         '-p', 'casing:=false', '-p', 'omega:=0', '--dt', '1e-4', '--output', 'traj.csv'],
        cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while not os.listdir(tmp_path) and time.monotonic() < deadline:
            time.sleep(0.01)  # the temporary file is made once the input is checked
        assert os.listdir(tmp_path), 'no temporary file appeared'
        process.send_signal(signal.SIGTERM)
        _, stderr = process.communicate(timeout=60)
    finally:
        process.kill()
    assert process.returncode == 143, stderr
    assert stderr.strip() == 'helicoid-sim: terminated'
    assert os.listdir(tmp_path) == []


@pytest.mark.slow
def test_a_reader_going_away_is_a_quiet_exit():
    # `helicoid-sim steady --json | head`: the pipe closes while the command still writes.
    env = harness.source_env()
    omegas = [word for w in range(1, 800) for word in ('--omega', str(w))]
    proc = subprocess.Popen([sys.executable, '-m', 'helicoid_sim.cli', 'steady', '--json',
                             *omegas], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    proc.stdout.read(10)
    proc.stdout.close()  # the reader is gone before the output is all written
    assert proc.wait(timeout=120) == 141
    assert proc.stderr.read() == b''


# --- Size guard and progress: the rows are the core's, however they are cut -----------------

@IN_PROCESS
def test_the_size_guard_is_refused_at_once_and_its_flag_lets_a_run_through(cli, tmp_path):
    start = time.monotonic()
    refused = cli('simulate', '--duration', 10, '--dt', '1e-6', '--output', 'traj.csv')
    assert refused.returncode == 2 and time.monotonic() - start < 30.0
    assert '--max-rows 10000002 to run it anyway' in refused.stderr
    assert os.listdir(tmp_path) == []
    allowed = cli('simulate', '--duration', 0.01, '--dt', '1e-5', '--max-rows', 1002,
                  '--output', 'traj.csv', '-q')
    assert allowed.returncode == 0, allowed.stderr
    assert len(read_csv(tmp_path / 'traj.csv')[1]) == 1001


@pytest.mark.slow
@pytest.mark.parametrize('name, duration', [('closed', 1.0), ('open', 0.5)])
def test_rows_run_in_chunks_are_those_of_one_core_call(monkeypatch, name, duration):
    # The closed blade reaches the casing and the open one its hole within the run: events
    # inside chunks and a terminal one; chunks of 37 rows put boundaries everywhere.
    import numpy as np
    from helicoid_sim.cli import simulate
    from helicoid_sim.core import Params, Simulator
    params = Params.from_flat(load_params_file(str(CONFIG / f'{name}.yaml')))
    t_eval = simulate._output_times(duration, 1e-3)
    reference = Simulator(params).run(duration, t_eval=t_eval)
    monkeypatch.setattr(simulate, 'CHUNK_ROWS', 37)
    chunked, rows = simulate._run(params, t_eval)
    assert len(chunked) == len(reference) and chunked.phase == reference.phase
    assert (chunked.status, chunked.message) == (reference.status, reference.message)
    assert chunked.events == reference.events
    for field_name in SAMPLE_FIELDS:
        assert np.array_equal(rows[field_name], reference.column(field_name)), field_name


def test_the_progress_bar_draws_on_a_terminal_only(capsys):
    from helicoid_sim.cli.progress import Progress
    bar = Progress(200, 'rows', enabled=True)
    assert bar.line(50, 2.0) == '[#######.......................] 50/200 rows, 25/s, 6 s left   '
    bar.update(200)
    bar.close()
    err = capsys.readouterr().err
    assert err.startswith('\r[' + '#' * 30 + '] 200/200 rows, ') and err.endswith('\n')
    quiet = Progress(200, 'rows', enabled=False)
    quiet.update(100)
    quiet.close()
    assert capsys.readouterr().err == ''


def test_an_error_quoting_a_line_break_stays_one_line(capsys):
    # A fuzz finding: an unknown argument with a form feed in it split the message in two.
    from helicoid_sim.cli import main
    assert main(['steady', 'a\x0cb\nc']) == 2
    err = capsys.readouterr().err
    assert err.splitlines() == [err[:-1]] and 'a\\x0cb\\nc' in err
