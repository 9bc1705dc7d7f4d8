"""
SIGINT and SIGTERM at random moments of start-up: sim_node and record exit 0, no traceback.

Also: a node whose parent is gone stops as on SIGTERM; one whose parent lives on does not.

20 trials of each executable (half SIGINT, half SIGTERM) at delays drawn uniformly in the
first 2 s, several at once. A delay is counted from the moment the process runs code of ours:
its interpreter's own start-up (before the script's first line, a few ms alone, longer when
the trials compete for the CPU) is Python's, and no program can catch a signal there. The
test reads /proc/PID/status for when SIGTERM is caught (the script's first lines) and sends
no signal before; how many trials had to wait for that is printed.

"""

from concurrent.futures import ThreadPoolExecutor
import os
import random
import signal
import subprocess
import sys
import time

import node_harness as harness
import pytest

TRIALS = 20  # of each executable
WINDOW = 2.0  # s: the delays are drawn in [0, WINDOW]


def catches_sigterm(pid: int) -> bool:
    """Tell whether the process has a handler for SIGTERM (SigCgt of /proc/PID/status)."""
    try:
        with open(f'/proc/{pid}/status') as status:
            for line in status:
                if line.startswith('SigCgt:'):
                    return bool(int(line.split()[1], 16) >> (signal.SIGTERM - 1) & 1)
    except FileNotFoundError:
        pass
    return False


def trial(args, sig, delay: float, env, cwd):
    """Start args, send sig after delay (s, once our handlers are set); return the outcome."""
    process = subprocess.Popen(args, env=env, cwd=cwd, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, text=True)
    start = time.monotonic()
    assert harness.wait_until(lambda: catches_sigterm(process.pid), timeout=30.0, poll=0.001)
    waited = time.monotonic() - start > delay
    time.sleep(max(0.0, start + delay - time.monotonic()))
    process.send_signal(sig)
    try:
        out, _ = process.communicate(timeout=30.0)
    except subprocess.TimeoutExpired:  # stuck: ask where (the recorder prints its stacks)
        process.send_signal(signal.SIGUSR1)
        try:
            out, _ = process.communicate(timeout=2.0)
        except subprocess.TimeoutExpired:
            process.kill()
            out, _ = process.communicate()
        return None, out, delay, waited
    return process.returncode, out, delay, waited


@pytest.mark.slow
def test_a_signal_at_any_moment_of_start_up_exits_0_without_a_traceback(env, tmp_path):
    rng = random.Random(14)
    node = harness.find_executable(env)
    record = harness.find_executable(env, executable='record')
    jobs = []
    for i in range(TRIALS):
        sig = (signal.SIGINT, signal.SIGTERM)[i % 2]
        jobs.append(([node, '--ros-args', '-p', 'publish_clock:=false',
                      '-r', f'__ns:=/startup{i}'], sig, rng.uniform(0.0, WINDOW)))
        jobs.append(([record, '-o', str(tmp_path / f'bag{i}'), '--namespace', f'/startup{i}'],
                     sig, rng.uniform(0.0, WINDOW)))
    rng.shuffle(jobs)
    with ThreadPoolExecutor(max_workers=8) as pool:
        results = list(pool.map(lambda job: (job, trial(*job, env, tmp_path)), jobs))
    bad = [(job[0][0].rsplit('/', 1)[-1], job[1].name, f'{delay:.3f} s', code,
            out[-400 if code == 0 else -4000:])
           for job, (code, out, delay, _) in results
           if code != 0 or 'Traceback' in out or 'context' in out.lower()]
    waited = sum(w for _, (*_, w) in results)
    print(f'{len(results)} trials; {waited} waited for the interpreter to reach our code')
    assert not bad, bad
    for bag in tmp_path.glob('bag*'):  # a bag begun is a bag finished
        assert (bag / 'metadata.yaml').is_file(), bag


# A parent that starts its child (argv[2:], output to argv[1]) from a thread of its own,
# prints the child's pid, ends that thread when told (a line on stdin), then waits.
PARENT = """
import subprocess, sys, threading
told = threading.Event()
child = []
def start():
    with open(sys.argv[1], 'w') as log:
        child.append(subprocess.Popen(sys.argv[2:], stdout=log, stderr=subprocess.STDOUT,
                                      stdin=subprocess.DEVNULL))
    print(child[0].pid, flush=True)
    told.wait()
thread = threading.Thread(target=start)
thread.start()
sys.stdin.readline()
told.set()
thread.join()
print('thread ended', flush=True)
sys.stdin.readline()
"""


def gone(pid: int) -> bool:
    """Tell whether the process has ended (no longer there, or a zombie nobody reaped yet)."""
    try:
        with open(f'/proc/{pid}/stat') as stat:
            return stat.read().rsplit(')', 1)[1].split()[0] == 'Z'
    except FileNotFoundError:
        return True


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith('linux'), reason='PR_SET_PDEATHSIG is Linux')
def test_the_node_stops_when_its_parent_is_killed_not_when_the_parents_thread_ends(
        env, tmp_path):
    log = tmp_path / 'node.log'
    node = [harness.find_executable(env), '--ros-args', '-p', 'publish_clock:=false',
            '-r', '__ns:=/orphan']
    parent = subprocess.Popen([sys.executable, '-c', PARENT, str(log), *node], env=env,
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    pid = int(parent.stdout.readline())
    tester = harness.Tester(namespace='/orphan')
    try:
        tester.wait_for_messages('/orphan/pose', 10, timeout=60.0)
        # The kernel signals the node when the thread that started it ends: it looks, sees
        # its parent alive, and ticks on.
        parent.stdin.write('end the thread\n')
        parent.stdin.flush()
        assert parent.stdout.readline() == 'thread ended\n'
        tester.wait_for_messages('/orphan/pose', 50, timeout=20.0)
        assert not gone(pid) and 'stopped after' not in log.read_text()
        parent.kill()  # SIGKILL: the parent cannot stop its child
        parent.wait(timeout=10)
        assert harness.wait_until(lambda: gone(pid), timeout=20.0), log.read_text()
    finally:
        if not gone(pid):
            os.kill(pid, signal.SIGKILL)
        parent.kill()
        tester.close()
    out = log.read_text()
    assert '[orphan.helicoid_sim]: stopped after ' in out.splitlines()[-1], out
    assert 'Traceback' not in out
