"""
Benchmark the node: achieved publish rate, simulated-time tracking and CPU use.

For each rate (default 100 and 1000 Hz) it starts the colcon-built sim_node on a domain of
its own, subscribes to ``pose`` and, with ``--subscribe all`` (the default), to every other
topic of the node's table as ``ros2 bag record -a`` would. The node sends a volatile topic
only while something subscribes to it, so ``--subscribe pose`` measures a node that sends
little more than ``pose``. Over a window of ``--seconds`` (default 10 s) after the first
message, it measures:

- the publish rate: poses received in the window / window length (target: within 2 %);
- the tracking of simulated time: for each pose, |sim - sim0 - (wall - wall0) * rtf|
  with wall the steady time at which the node stamped it, estimated from the receive time
  (reported: max and 99th percentile, target: within 1 ms; receive latency is included, so
  the figure is an upper bound);
- the CPU share of one core used by the node process (user + system time from /proc).

Run it after ``make build`` (``make bench`` does both)::

    .venv/bin/python benchmarks/bench_node.py [--rates 100 1000] [--seconds 10]
        [--particles 10000] [-p end_time:=1.0] [--subscribe pose]

"""

import argparse
import os
import pathlib
import re
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'test'))
import node_harness as harness  # noqa: E402, I100 (the test helpers: build, env, process)

from geometry_msgs.msg import PoseStamped  # noqa: E402, I100
from helicoid_sim.ros.topics import message_class, qos_profile, TOPICS  # noqa: E402, I100
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402, I100


def cpu_seconds(pid: int) -> float:
    """Return the user + system CPU time of a process so far, s."""
    fields = pathlib.Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def measure(rate_hz: float, seconds: float, rtf: float, params_file: str,
            overrides=(), subscribe: str = 'all') -> dict:
    """Run one node at ``rate_hz`` and return the figures of a ``seconds`` window."""
    env = harness.sourced_environment(harness.install_base())
    args = ['--params-file', params_file, '-p', f'rate_hz:={rate_hz}',
            '-p', f'real_time_factor:={rtf}']
    for override in overrides:
        args += ['-p', override]
    node = harness.NodeProcess(harness.find_executable(env), env, args)
    tester = harness.Tester(watch=False)
    if subscribe == 'all':  # kept as bytes, not decoded: the tester must keep up at 1 kHz
        for topic in TOPICS:
            if topic.name != 'pose':
                tester.node.create_subscription(message_class(topic.type), topic.name,
                                                lambda m: None, qos_profile(topic.qos),
                                                raw=True)
    received = []  # (steady receive time, ns; pose stamp = simulated time, ns)
    tester.node.create_subscription(
        PoseStamped, 'pose',
        lambda m: received.append((time.monotonic_ns(), harness.stamp_ns(m.header.stamp))),
        QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    try:
        assert tester.spin_until(lambda: len(received) > 10, 30.0), node.output()
        tester.spin_until(lambda: False, 1.0)  # settle: discovery, first ticks
        start = len(received)
        cpu0, wall0 = cpu_seconds(node.process.pid), time.monotonic()
        tester.spin_until(lambda: False, seconds)
        cpu1, wall1 = cpu_seconds(node.process.pid), time.monotonic()
        window = received[start:]
    finally:
        tester.close()
        code, _ = node.stop()
        node.kill()
    n = len(window)
    stamps = [s for _, s in window]
    rate = (n - 1) / ((window[-1][0] - window[0][0]) / 1e9)  # received per wall second
    per_sim_second = (n - 1) / ((stamps[-1] - stamps[0]) / 1e9 / rtf)
    # Late ticks: more than 1.5 periods after the one before (the next one catches up).
    late = sum(1 for a, b in zip(stamps, stamps[1:]) if (b - a) / rtf > 1.5e9 / rate_hz)
    # Simulated time against the steady clock: receive time - stamp / rtf is the latency
    # plus any tracking error. Its floor (the least-delayed message) over the first and the
    # last second of the window tells the drift; its spread above the floor bounds the
    # tracking error (it includes latency jitter).
    lag = [(w - s / rtf) / 1e6 for w, s in window]  # ms, up to a constant
    k = max(1, int(rate_hz))
    drift_ms = min(lag[-k:]) - min(lag[:k])
    floor = min(lag)
    spread = sorted(x - floor for x in lag)
    ticks = [int(t) for t in re.findall(r'stopped after (\d+) ticks', node.output())]
    skipped = [int(t) for t in re.findall(r'(\d+) of \d+ ticks skipped', node.output())]
    return {
        'rate_hz': rate_hz, 'received_rate_hz': rate, 'sim_rate_hz': per_sim_second,
        'rate_error_pct': 100.0 * (rate - rate_hz) / rate_hz, 'late': late,
        'count': n, 'window_s': wall1 - wall0, 'drift_ms': drift_ms,
        'spread_p99_ms': spread[int(0.99 * (n - 1))], 'spread_max_ms': spread[-1],
        'cpu_pct': 100.0 * (cpu1 - cpu0) / (wall1 - wall0), 'exit_code': code,
        'node_ticks': ticks[0] if ticks else None,
        'skipped': skipped[0] if skipped else 0,
    }


def main(argv=None) -> int:
    """Measure every rate asked for and print one line of figures per rate."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--rates', type=float, nargs='+', default=[100.0, 1000.0],
                        help='rate_hz values to run, Hz')
    parser.add_argument('--seconds', type=float, default=10.0, help='measuring window, s')
    parser.add_argument('--real-time-factor', type=float, default=1.0)
    parser.add_argument('--params-file', default='config/unbounded.yaml',
                        help='params file (a particle that keeps moving costs the most)')
    parser.add_argument('--particles', type=int, default=1,
                        help='particles (the grains on cloud: particle 0 and a stream)')
    parser.add_argument('-p', dest='overrides', action='append', default=None,
                        metavar='NAME:=VALUE',
                        help='parameter overrides (default: end_time:=0.0, so that the '
                             'particle slides for the whole window)')
    parser.add_argument('--subscribe', choices=('all', 'pose'), default='all',
                        help="the topics subscribed to: every one of the node's, or pose")
    args = parser.parse_args(argv)
    overrides = args.overrides if args.overrides is not None else ['end_time:=0.0']
    overrides = overrides + [f'particles:={args.particles}']
    ok = True
    for rate in args.rates:
        r = measure(rate, args.seconds, args.real_time_factor, args.params_file, overrides,
                    args.subscribe)
        passed = abs(r['rate_error_pct']) <= 2.0 and abs(r['drift_ms']) <= 1.0
        ok = ok and passed
        print(f"rate_hz {r['rate_hz']:g}, particles {args.particles}, subscribed "
              f"{args.subscribe}: {r['count']} poses "
              f"received in {r['window_s']:.2f} s = {r['received_rate_hz']:.2f} Hz "
              f"({r['rate_error_pct']:+.2f} %), {r['sim_rate_hz']:.2f} per simulated s, "
              f"{r['late']} late ticks, {r['skipped']} skipped; sim time vs steady clock: "
              f"drift {r['drift_ms']:+.3f} ms over the window, latency spread p99 "
              f"{r['spread_p99_ms']:.3f} ms max {r['spread_max_ms']:.3f} ms; node CPU "
              f"{r['cpu_pct']:.1f} % of one core; exit {r['exit_code']}"
              f"{'' if passed else '  <-- outside target'}", flush=True)
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
