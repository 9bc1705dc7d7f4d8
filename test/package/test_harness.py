"""The test helpers themselves: the node tests' ROS domain, and the in-process CLI."""

import os
import signal
import subprocess
import sys
import warnings

import helicoid_sim.cli
from helpers import CONFIG, run_cli, run_cli_process
import node_harness as harness
import pytest


def test_the_domain_is_the_environments_when_set_else_one_of_the_pid():
    assert harness.domain_id({'ROS_DOMAIN_ID': '42'}) == 42
    assert harness.domain_id({'ROS_DOMAIN_ID': ' 0 '}) == 0
    assert harness.domain_id({}, pid=250) == 51
    assert harness.domain_id({'ROS_DOMAIN_ID': ''}, pid=250) == 51
    for bad in ('x', '-1', '233', '1.5'):
        with pytest.raises(ValueError, match='ROS_DOMAIN_ID'):
            harness.domain_id({'ROS_DOMAIN_ID': bad})


def test_the_node_environment_carries_that_domain():
    code = ('import node_harness as h; '
            'print(h.DOMAIN_ID, h.ROS_ENV["ROS_DOMAIN_ID"])')
    done = subprocess.run([sys.executable, '-c', code], cwd=harness.REPO / 'test',
                          env={**harness.source_env(), 'ROS_DOMAIN_ID': '77'},
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ['77', '77']


# --- run_cli: main in this process, as a subprocess would run it ---------------------------

def test_run_cli_gives_what_the_process_gives(tmp_path):
    for argv in (['params'], ['simulate', '-p', 'omega:=fast', '--duration', '1', '--output',
                              'x.csv'], ['steady', '--omega', '20', '--json']):
        inside, outside = run_cli(*argv, cwd=tmp_path), run_cli_process(*argv, cwd=tmp_path)
        assert (inside.returncode, inside.stdout, inside.stderr) == (
            outside.returncode, outside.stdout, outside.stderr), argv


def test_the_cli_leaves_the_signal_handlers_as_it_found_them(tmp_path):
    # run_cli puts back any handler a run leaves, so that main itself is checked here.
    numbers = (signal.SIGINT, signal.SIGTERM)
    before = [signal.getsignal(number) for number in numbers]
    for argv in (['simulate', '--params-file', CONFIG / 'closed.yaml', '--duration', '0.05',
                  '--output', tmp_path / 'traj.csv', '--summary', tmp_path / 'summary.json'],
                 ['sweep', '-p', 'casing:=false', '-s', 'omega=1:2:2', '--duration', '0.05',
                  '--output', tmp_path / 'sweep.csv', '-q']):
        assert helicoid_sim.cli.main([str(arg) for arg in argv]) == 0
        assert [signal.getsignal(number) for number in numbers] == before, argv


def test_run_cli_restores_a_signal_handler_and_the_directory(tmp_path, monkeypatch):
    def leaves_a_handler(argv):
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        open('here.txt', 'w').close()
        raise ValueError('boom')
    before, here = signal.getsignal(signal.SIGTERM), os.getcwd()
    monkeypatch.setattr(helicoid_sim.cli, 'main', leaves_a_handler)
    done = run_cli('x', cwd=tmp_path)
    assert signal.getsignal(signal.SIGTERM) == before and os.getcwd() == here
    assert (tmp_path / 'here.txt').exists()
    # An uncaught exception: a traceback on stderr and exit code 1, as from the interpreter.
    assert done.returncode == 1 and done.stdout == ''
    assert done.stderr.startswith('Traceback') and done.stderr.endswith('ValueError: boom\n')


def test_run_cli_shows_each_run_s_warnings_as_a_new_interpreter_would(monkeypatch):
    def warns(argv):
        warnings.warn('overflow', RuntimeWarning)
        warnings.warn('old', DeprecationWarning)  # ignored outside __main__ by default
        return 0
    monkeypatch.setattr(helicoid_sim.cli, 'main', warns)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')  # the caller's filters do not hide them
        for _ in range(2):  # nor does the record of warnings shown once at that place
            done = run_cli('x')
            assert done.returncode == 0
            lines = done.stderr.splitlines()
            assert len(lines) == 2 and lines[0].endswith('RuntimeWarning: overflow'), lines


@pytest.mark.parametrize('code, returncode, stderr', [
    (None, 0, ''), (3, 3, ''), ('a message', 1, 'a message\n')])
def test_run_cli_takes_system_exit_as_the_interpreter_does(monkeypatch, code, returncode,
                                                           stderr):
    def exits(argv):
        sys.exit(code)
    monkeypatch.setattr(helicoid_sim.cli, 'main', exits)
    done = run_cli('x')
    assert (done.returncode, done.stderr) == (returncode, stderr)


def test_run_cli_captures_bytes_as_a_pipe_does(monkeypatch):
    def writes(argv):
        assert not sys.stdout.isatty() and not sys.stderr.isatty()
        print('text,', end='', flush=True)
        sys.stdout.buffer.write('bytes \N{DEGREE SIGN}\r\n'.encode())
        print('\ud800', file=sys.stderr)  # a lone surrogate: escaped, as Python's stderr does
        return 0
    monkeypatch.setattr(helicoid_sim.cli, 'main', writes)
    done = run_cli('x')
    assert (done.returncode, done.stdout) == (0, 'text,bytes \N{DEGREE SIGN}\n')
    assert done.stderr == '\\ud800\n'


def test_an_interrupt_of_the_test_is_not_the_cli_s(monkeypatch):
    # pytest-timeout's failure and pytest's exit derive from BaseException, as this does.
    def interrupted(argv):
        raise KeyboardInterrupt()
    monkeypatch.setattr(helicoid_sim.cli, 'main', interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_cli('x')
