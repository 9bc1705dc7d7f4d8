"""The test helpers themselves: which ROS domain the node tests use."""

import subprocess
import sys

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
