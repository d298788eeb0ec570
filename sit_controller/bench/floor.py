"""The middleware floor of the 1 kHz loop: a bare two-process rclpy + Fast DDS ping-pong.

    python -m sit_controller.bench.floor --duration-s 10 --out /tmp/floor.json    # alone
    (sit-bench runs it in the same run as the controller: floor_*, rt_latency_over_floor_*)

Everything the controller/bridge pair has on its 1 kHz path except our work on it:

    ping (the bridge's role)   publishes a serialized sensor_msgs/JointState of the 7 FR3 joints
                               (cdr.JointStateEncoder, the bridge's QoS) every 1 ms of wall clock,
                               waits for the next tick the bridge's way (loop_stats.wait_for_tick:
                               in rcl_wait, then a 30 us poll), takes the commands raw on its own wait
                               set, and measures with the bridge's own code (loop_stats.LoopStatistics:
                               state publish -> first command after it, from accepted command 500 on)
    pong (the controller's role)   the controller's dedicated loop (rt.RawSubscriptionWaiter on the
                               state subscription, the controller's QoS, rt.tune_process, its wait
                               rt.PeriodicTake with the same spin_before_state_us) answering
                               each state taken with a prepared serialized Float64MultiArray of 7
                               doubles: no decoding, judgement, law, telemetry or log

Both processes are started with the same launch prefix (`chrt -f 10` where permitted) and the
same environment (domain, localhost discovery, default Fast DDS transports: SHM + UDP) as the pair.
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from sim_bridge.loop_stats import LoopStatistics, wait_for_tick, write_results_json
from sit_controller import processes
from sit_controller.contract.topics import COMMAND_TOPIC, STATE_TOPIC
from sit_controller.models import HOME_Q, JOINT_NAMES
from sit_controller.ros import node_main
from sit_controller.ros.loop import cdr, rt
from sit_controller.ros.qos import COMMAND_QOS, ROBOT_QOS, STATE_QOS
from sit_controller.stats import percentile_summary

DT_NS = 1_000_000
PEER_WAIT_S = 60.0


class FloorPing(Node):
    """The measuring end (module docstring); `run()` ticks `duration_s` of 1 ms ticks once the
    pong is matched, then writes its statistics to `results_path`."""

    def __init__(self, **node_kwargs):
        super().__init__('sit_floor_ping', **node_kwargs)
        self.duration_s = self.declare_parameter('duration_s', 10.0).value
        self.results_path = self.declare_parameter('results_path', '').value
        self.state = cdr.JointStateEncoder(JOINT_NAMES)
        self.state.position[:] = HOME_Q
        self.state_pub = self.create_publisher(JointState, STATE_TOPIC, ROBOT_QOS)
        self.command_sub = self.create_subscription(Float64MultiArray, COMMAND_TOPIC, lambda msg: None, ROBOT_QOS,
                                                    raw=True, callback_group=rt.DedicatedGroup())
        self.waiter = rt.RawSubscriptionWaiter(self.command_sub, self.context)
        self.stats = LoopStatistics()
        self.answered = False
        self.overruns = 0
        self.stop_requested = False

    def request_stop(self) -> None:
        """Ask run() to return: set stop_requested and wake the command wait."""
        self.stop_requested = True
        self.waiter.wake()

    def _take(self) -> None:
        while (raw := self.waiter.take()) is not None:
            now_ns = time.monotonic_ns()
            if cdr.float64_array_data(raw).size == len(JOINT_NAMES):
                self.stats.command_accepted(now_ns)
                self.answered = True

    def _publish(self, k: int) -> None:
        self.state.set_stamp(*divmod(k * DT_NS, 1_000_000_000))
        now_ns = time.monotonic_ns()
        self.state_pub.publish(self.state.to_bytes())
        self.stats.state_published(now_ns)

    def run(self) -> None:
        """Publish a state every 1 ms for duration_s, count the answers (LoopStatistics), write results_path."""
        tuning = rt.tune_process()
        deadline = time.monotonic() + PEER_WAIT_S
        while not self.stop_requested and time.monotonic() < deadline and (
                self.state_pub.get_subscription_count() < 1 or self.command_sub.get_publisher_count() < 1):
            self.waiter.wait(10_000_000)
        ticks = round(self.duration_s * 1e9 / DT_NS)
        next_tick = time.monotonic_ns()
        self._publish(0)
        for k in range(1, ticks):
            if self.stop_requested:
                break
            next_tick += DT_NS
            wait_for_tick(self.waiter, self._take, next_tick)
            if time.monotonic_ns() - next_tick > 10 * DT_NS:     # fell behind: resynchronise (the bridge's rule)
                self.overruns += 1
                next_tick = time.monotonic_ns()
            if self.stats.accepted:
                self.stats.tick_closed(self.answered)
            self.answered = False
            self._publish(k)
        if self.results_path:
            write_results_json(Path(self.results_path), {'mode': 'floor', **self.stats.summary(),
                                                          'overruns': self.overruns, 'tuning': tuning})


class FloorPong(Node):
    """The answering end (module docstring): the controller's loop shape, no work on the path."""

    def __init__(self, **node_kwargs):
        super().__init__('sit_floor_pong', **node_kwargs)
        self.command_pub = self.create_publisher(Float64MultiArray, COMMAND_TOPIC, COMMAND_QOS)
        self.state_sub = self.create_subscription(JointState, STATE_TOPIC, lambda msg: None, STATE_QOS, raw=True,
                                                  callback_group=rt.DedicatedGroup())
        self.waiter = rt.RawSubscriptionWaiter(self.state_sub, self.context)
        spin_before_us = self.declare_parameter('spin_before_state_us', 0.0).value   # the controller's parameter
        self.states = rt.PeriodicTake(self.waiter, DT_NS, round(spin_before_us * 1e3))
        self.reply = cdr.Float64ArrayEncoder(len(JOINT_NAMES)).to_bytes()
        self.results_path = self.declare_parameter('results_path', '').value
        self.answer_path = rt.SampleRing()    # state taken -> reply published (ns): the node path's counterpart
        self.stop_requested = False

    def request_stop(self) -> None:
        """Ask run() to return: set stop_requested and wake the state wait."""
        self.stop_requested = True
        self.waiter.wake()

    def run(self) -> None:
        """Answer every state with the same command until stopped (the controller loop minus the law),
        timing each answer as the controller's transport times its node path; then write results_path."""
        rt.tune_process()
        states, publish, reply, clock, answer_path = (self.states, self.command_pub.publish, self.reply,
                                                      time.perf_counter_ns, self.answer_path)
        while not self.stop_requested and self.context.ok():
            if states.next(500_000_000) is not None:
                taken_ns = clock()
                publish(reply)
                answer_path.add(clock() - taken_ns)
        if self.results_path:
            values = answer_path.values() / 1e3     # every answer, as Transport.write_results the node path
            write_results_json(Path(self.results_path),
                               {'answer_path_us': percentile_summary(values) if values.size else None})


def commands(duration_s: float, results_path: Path, launch_prefix: tuple[str, ...] = (),
             spin_before_state_us: float = 0.0) -> dict[str, list[str]]:
    """argv of the two ends (pong, ping) under launch_prefix."""
    module = [*launch_prefix, sys.executable, '-m', 'sit_controller.bench.floor']
    return {'pong': [*module, '--role', 'pong', '--ros-args',
                     '-p', f'spin_before_state_us:={float(spin_before_state_us)}',
                     '-p', f'results_path:={results_path.with_name("pong_results.json")}'],
            'ping': [*module, '--role', 'ping', '--ros-args', '-p', f'duration_s:={float(duration_s)}',
                     '-p', f'results_path:={results_path}']}


def measure(duration_s: float, work_dir: Path, domain_id: int, launch_prefix: tuple[str, ...] = (),
            condition: str = 'idle', label: str = 'floor', spin_before_state_us: float = 0.0) -> dict:
    """The floor over duration_s of ticks in `condition` (bench.pair.Condition): {'ping': statistics,
    'pong': {'answer_path_us': state taken -> reply published}, 'cpu_fraction', ...}."""
    from sit_controller.bench.pair import Condition, run_pair
    results = work_dir / 'ping_results.json'
    argv = commands(duration_s, results, launch_prefix, spin_before_state_us)
    return run_pair(label, ('pong', argv['pong']), ('ping', argv['ping']), results, duration_s, work_dir,
                    processes.ros_environment(domain_id), Condition(condition),
                    answering_results=results.with_name('pong_results.json'))


def main(argv: list[str] | None = None) -> int:
    """Run one end (--role) or, with --out, both ends as processes and write the floor figures."""
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args = argv[argv.index('--ros-args'):] if '--ros-args' in argv else []
    parser = argparse.ArgumentParser(prog='python -m sit_controller.bench.floor', description=__doc__.split('\n\n')[0])
    parser.add_argument('--role', choices=('ping', 'pong'), help='run one end (sit-bench starts both)')
    parser.add_argument('--duration-s', type=float, default=10.0, help='ticks of 1 ms to measure (10 s)')
    parser.add_argument('--out', type=Path, help='result JSON (both ends started here)')
    parser.add_argument('--fifo-priority', type=int, default=None, help='chrt -f PRIORITY where permitted (10)')
    parser.add_argument('--condition', choices=('idle', 'awake', 'loaded'), default='idle',
                        help='what runs beside the two ends (bench/pair.py): nothing, one SCHED_IDLE busy process '
                             'per core, one SCHED_OTHER busy process per core')
    args = parser.parse_args(argv[:len(argv) - len(ros_args)])
    if args.role is not None:
        node = FloorPing if args.role == 'ping' else FloorPong
        return node_main.run_node(node.__name__, node, [sys.argv[0], *ros_args])
    from sit_controller.ros.loop.threads import ROBOT_PC_FIFO_PRIORITY, realtime_launch_prefix
    prefix, scheduler = realtime_launch_prefix(ROBOT_PC_FIFO_PRIORITY if args.fifo_priority is None
                                               else args.fifo_priority)
    domain_id = processes.domain_id('bench')
    with tempfile.TemporaryDirectory(prefix='sit-floor-') as tmp:
        result = measure(args.duration_s, Path(tmp), domain_id, tuple(prefix), args.condition)
    result['scheduler'] = scheduler
    latency = result['ping']['latency_us']
    print(f"floor ({scheduler}, {args.condition}): latency p50 {latency['p50']:.0f} us, p99 {latency['p99']:.0f} us, "
          f"misses {result['ping']['deadline_miss_fraction']:.5f}, rate {result['ping']['command_rate_hz']:.1f} Hz")
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(result, indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
