"""
A start of sim_node that must compile the engine says so first, at INFO; one that loads it not.

The compiling start runs with NUMBA_CACHE_DIR set to an empty directory of the test's, so
that numba finds no engine there. It is stopped once its line is out, with no pose yet: the
compile itself is the pip test's and the benchmark's to time. The loading start uses the
install's cache, as every other node test does.

"""

from helicoid_sim.core import engine
import node_harness as harness
import pytest


@pytest.mark.slow
def test_a_start_that_compiles_says_so_before_its_first_pose(env, tmp_path):
    tester = harness.Tester('/compile')
    try:
        for compiles in (True, False):
            run_env = {**env, 'NUMBA_CACHE_DIR': str(tmp_path / 'cache')} if compiles else env
            node = harness.NodeProcess(harness.find_executable(run_env), run_env,
                                       ['-p', 'publish_clock:=false', '-r', '__ns:=/compile'],
                                       tmp_path)
            try:
                if compiles:
                    # Spun while waiting, so that a pose before the line would be received.
                    assert tester.spin_until(
                        lambda: engine.one.compile_line in node.output(), timeout=60.0), \
                        node.output()
                    assert tester.received['/compile/pose'] == []
                else:
                    tester.wait_for_messages('/compile/pose', 1, timeout=60.0)
                said = [line for line in node.output().splitlines()
                        if engine.one.compile_line in line]
            finally:
                node.kill()
            assert len(said) == (1 if compiles else 0), said
            assert not compiles or '[INFO]' in said[0]
    finally:
        tester.close()
