"""
Constants and helpers shared by the test folders (the node's own are in node_harness.py).

The paper's conveyor is spelled out here once. Its values are also the defaults of Params:
the tests name them so that a change of a default does not silently change what they check.

"""

import math
import os
import pathlib
import subprocess
import sys

REPO = pathlib.Path(__file__).resolve().parents[1]
CONFIG = REPO / 'config'

G = 9.81  # m/s^2
# The paper's blade (m, deg), its friction with the grain and gravity (m/s^2).
PAPER = {'inner_radius': 0.03, 'outer_radius': 0.1, 'helix_angle_deg': 15.0, 'friction': 0.3,
         'gravity': G}
# m/rad: the blade's screw parameter p = R tan(beta) at the outer edge.
P_SCREW = PAPER['outer_radius'] * math.tan(math.radians(PAPER['helix_angle_deg']))
# kg: not the default 1, so that a force per unit mass taken for a force shows.
MASS = 2.0
# The integrator's tolerances for comparisons with references to 1e-9 and better.
TIGHT = {'rtol': 1e-12, 'atol': 1e-14}


def source_env() -> dict:
    """Return this environment with the source tree first on PYTHONPATH."""
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join(
        [str(REPO)] + [p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p])
    return env


def run_cli(*args, cwd=None, timeout: float = 300.0):
    """
    Run ``python -m helicoid_sim.cli`` from the source tree in cwd; return the CompletedProcess.

    The timeout (s) only stops a hang: it is no measure of speed.

    """
    return subprocess.run([sys.executable, '-m', 'helicoid_sim.cli', *map(str, args)],
                          cwd=cwd, env=source_env(), capture_output=True, text=True,
                          timeout=timeout)
