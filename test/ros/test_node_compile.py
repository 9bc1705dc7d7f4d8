"""
A start of sim_node that must compile the engine says so first, at INFO; one that loads it not.

The node runs with NUMBA_CACHE_DIR set to an empty directory of the test's: numba caches the
engine there, not in the install (whose cache the other tests load), so its first start
compiles and the second loads.

"""

from helicoid_sim.core import engine
import node_harness as harness
import pytest


@pytest.mark.slow
def test_a_start_that_compiles_says_so_before_its_first_pose(env, tmp_path):
    env = {**env, 'NUMBA_CACHE_DIR': str(tmp_path / 'cache')}
    tester = harness.Tester('/compile')
    try:
        for compiles in (True, False):
            node = harness.NodeProcess(harness.find_executable(env), env,
                                       ['-p', 'publish_clock:=false', '-r', '__ns:=/compile'],
                                       tmp_path)
            try:
                tester.wait_for_messages('/compile/pose', 1, timeout=900.0)
                said = [line for line in node.output().splitlines()
                        if engine.one.compile_line in line]
            finally:
                node.kill()
            assert len(said) == (1 if compiles else 0), said
            assert not compiles or '[INFO]' in said[0]
    finally:
        tester.close()
