"""The controller node's tick in one process, timed as a whole and step by step: where the node
path's time goes (docs/realtime.md).

    python -m sit_controller.bench.node_tick --ticks 5000 --gap-us 800 --out /tmp/node_tick.json

Two rclpy contexts on one domain in this process: the controller node (`executor: fast`, the
pair's parameter file) and a peer in the bridge's role (the MuJoCo plant of case a closed through
the node: serialized JointState states of the 7 joints out, commands taken raw on its own wait set,
so that the command publish is a matched write as in the pair). One thread drives both in turn, so
that nothing else competes for the GIL: the peer publishes a state, the node's waiter takes it, the
node's tick runs (`Transport.deliver`, timed as a whole), the peer takes the command and steps
the plant with it, then the thread sleeps gap_us (0: back to back) as the loop sleeps between two
states.

Rounds alternate: the tick as it is (`whole`), then with each step wrapped in a
timer (`steps`: the per-step medians; the wrappers add ~0.3 us a step, so their sum exceeds the
whole), for --rounds pairs of rounds. Figures are wall time and the thread's CPU time
(time.thread_time_ns: preemption does not inflate it), medians and p99 in us.

The `whole` rounds also give the node's own samples of the same ticks (`node_path_us`: state taken
-> command published, `node_tick_us`: the whole tick; ros.loop.transport), so that their ratio is
measured in one process, under one load. (Instruction counts under callgrind are not a way out of
a loaded machine here: numba does not find its cache for valgrind's CPU and compiles the kernels
again, for tens of minutes.)
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from sit_controller import processes
from sit_controller.contract.topics import COMMAND_TOPIC, STATE_TOPIC
from sit_controller.models import JOINT_NAMES
from sit_controller.paths import config_dir
from sit_controller.ros.loop import cdr, rt
from sit_controller.ros.qos import ROBOT_QOS
from sit_controller.stats import percentile_summary

MATCH_WAIT_S = 30.0
WAIT_NS = 1_000_000_000


class StepTimers:
    """Wall-time samples (ns) of named calls: `wrap(owner, attribute, name)` replaces a bound
    method or function attribute by a timed one; `restore()` puts the originals back."""

    def __init__(self, ticks: int):
        self.samples: dict[str, np.ndarray] = {}
        self.count: dict[str, int] = {}
        self._ticks = ticks
        self._wrapped: list[tuple[object, str]] = []

    def wrap(self, owner, attribute: str, name: str) -> None:
        """Time every call of owner.attribute (a class method) under `name`."""
        if attribute in vars(owner):
            raise ValueError(f'{attribute} is set on the instance already: only class methods are wrapped')
        original: Callable = getattr(owner, attribute)
        samples = self.samples[name] = np.zeros(self._ticks * 2, dtype=np.int64)
        self.count[name] = 0
        clock, count = time.perf_counter_ns, self.count

        def timed(*args, **kwargs):
            started = clock()
            result = original(*args, **kwargs)
            i = count[name]
            if i < samples.size:
                samples[i] = clock() - started
            count[name] = i + 1
            return result
        self._wrapped.append((owner, attribute))
        setattr(owner, attribute, timed)

    def restore(self) -> None:
        """Put the class methods back."""
        for owner, attribute in self._wrapped:
            delattr(owner, attribute)        # the class's method again
        self._wrapped.clear()

    def medians_us(self) -> dict[str, float]:
        """The median time of each timed step (us)."""
        return {name: float(np.median(s[:min(self.count[name], s.size)]) / 1e3)
                for name, s in self.samples.items() if self.count[name]}


class Peer(Node):
    """The bridge's role: the plant's states out (serialized), commands in (raw, own wait set)."""

    def __init__(self, context: Context):
        from sit_controller.experiment.runner import build_plant
        from sit_controller.experiment.scenario import load_scenario
        super().__init__('sit_node_tick_peer', context=context)
        self.plant = build_plant(load_scenario(config_dir() / 'experiments' / 'joint_space.yaml'))
        self.state = cdr.JointStateEncoder(JOINT_NAMES)
        self.state_pub = self.create_publisher(JointState, STATE_TOPIC, ROBOT_QOS)
        self.command_sub = self.create_subscription(Float64MultiArray, COMMAND_TOPIC, lambda msg: None, ROBOT_QOS,
                                                    raw=True, callback_group=rt.DedicatedGroup())
        self.commands = rt.RawSubscriptionWaiter(self.command_sub, context)

    def publish_state(self) -> None:
        """Publish the plant's state as the bridge does."""
        t_s, q, dq, tau = self.plant.observe()
        state = self.state
        state.position[:], state.velocity[:], state.effort[:] = q, dq, tau
        state.set_stamp(*divmod(round(t_s * 1e9), 1_000_000_000))
        self.state_pub.publish(state.to_bytes())

    def take_commands(self) -> int:
        """The commands taken; the plant stepped with the last one."""
        taken, last = 0, None
        while (raw := self.commands.take()) is not None:
            taken, last = taken + 1, raw
        if last is not None:
            self.plant.step(cdr.float64_array_data(last))
        return taken


def wrap_steps(timers: StepTimers, node) -> None:
    """Each step of the node's tick (module docstring), by the attribute the tick calls it through."""
    transport = node.transport
    timers.wrap(node.good_path, 'tick', 'good path (decode, judge, law, encode: one compiled call)')
    timers.wrap(transport, 'publish_command_buffer', 'command publish (good path)')
    timers.wrap(transport, 'judge', 'decode + judge')
    timers.wrap(node.supervisor, 'state', 'supervise')
    timers.wrap(node.controller, 'tick', 'law')
    timers.wrap(transport, 'publish_command', 'command (encode + publish)')
    timers.wrap(transport.command_pub, 'publish', 'command publish call')
    timers.wrap(transport, 'publish_telemetry', 'telemetry (pack + publish)')


class Harness:
    """The node and the peer, matched; `round(ticks, gap_ns, timers)` runs ticks in turn."""

    def __init__(self, domain_id: int, params_file: Path, extra_args: list[str]):
        from sit_controller.ros.controller_node import ControllerNode
        self.contexts = [Context(), Context()]
        args = ['--ros-args', '--params-file', str(params_file), '-p', 'executor:=fast',
                '-p', 'state_timeout_s:=10.0', *extra_args]
        rclpy.init(context=self.contexts[0], domain_id=domain_id, args=args)
        rclpy.init(context=self.contexts[1], domain_id=domain_id)
        self.node = ControllerNode(context=self.contexts[0])
        self.peer = Peer(self.contexts[1])
        deadline = time.monotonic() + MATCH_WAIT_S
        while (self.node.transport.state_publishers() < 1 or self.peer.command_sub.get_publisher_count() < 1
               or self.peer.state_pub.get_subscription_count() < 1):
            if time.monotonic() > deadline:
                raise RuntimeError('the node and the peer did not match')
            time.sleep(0.05)

    def round(self, ticks: int, gap_ns: int, wall_ns: np.ndarray, cpu_ns: np.ndarray) -> int:
        """ticks states in turn; the node's tick time (wall, thread CPU) into the arrays; returns the
        commands the peer took."""
        transport, peer = self.node.transport, self.peer
        waiter, deliver = transport.state_waiter, transport.deliver
        wall, cpu = time.perf_counter_ns, time.thread_time_ns
        taken = 0
        for i in range(ticks):
            peer.publish_state()
            waiter.wait(WAIT_NS)
            raw = waiter.take()
            if raw is None:
                raise RuntimeError('the node took no state in 1 s')
            started_wall, started_cpu = wall(), cpu()
            deliver(raw)
            wall_ns[i], cpu_ns[i] = wall() - started_wall, cpu() - started_cpu
            peer.commands.wait(WAIT_NS)
            taken += peer.take_commands()
            if gap_ns:
                time.sleep(gap_ns * 1e-9)
        return taken

    def close(self) -> None:
        """Destroy both nodes."""
        self.peer.destroy_node()
        self.node.destroy_node()
        for context in self.contexts:
            context.try_shutdown()


def measure(ticks: int, gap_us: float, rounds: int, domain_id: int, extra_args: list[str] = ()) -> dict:
    """rounds x (ticks of the tick as it is, ticks with the steps timed): the node path (wall, CPU)
    summaries and the per-step medians."""
    harness = Harness(domain_id, config_dir() / 'controller_joint_space.yaml', list(extra_args))
    tuning = rt.tune_process()
    gap_ns = round(gap_us * 1e3)
    wall_ns, cpu_ns = np.zeros((rounds, ticks), np.int64), np.zeros((rounds, ticks), np.int64)
    scratch = np.zeros((2, ticks), np.int64)
    timers = StepTimers(ticks * rounds)
    transport = harness.node.transport
    rings: dict[str, list[np.ndarray]] = {'node_path': [], 'node_tick': []}     # the node's own samples
    taken = 0
    try:
        harness.round(min(ticks, 500), gap_ns, scratch[0], scratch[1])       # arming, caches
        for r in range(rounds):
            transport.node_path.clear()
            transport.node_tick.clear()
            taken += harness.round(ticks, gap_ns, wall_ns[r], cpu_ns[r])
            rings['node_path'].append(transport.node_path.values())
            rings['node_tick'].append(transport.node_tick.values())
            wrap_steps(timers, harness.node)
            try:
                harness.round(ticks, gap_ns, scratch[0], scratch[1])
            finally:
                timers.restore()
        counts = dict(harness.node.counts)
    finally:
        harness.close()
    return {'ticks': ticks, 'rounds': rounds, 'gap_us': gap_us, 'commands_taken': taken, 'tuning': tuning,
            'tick_wall_us': percentile_summary(wall_ns.ravel() / 1e3, rounds),
            'tick_cpu_us': percentile_summary(cpu_ns.ravel() / 1e3, rounds),
            **{f'{name}_us': percentile_summary(np.concatenate(samples) / 1e3, rounds)
               for name, samples in rings.items()},
            'steps_us_p50': timers.medians_us(), 'counts': counts}


def main(argv: list[str] | None = None) -> int:
    """Run the node-tick probe and print its figures; returns the exit code."""
    parser = argparse.ArgumentParser(prog='python -m sit_controller.bench.node_tick',
                                     description=__doc__.split('\n\n')[0])
    parser.add_argument('--ticks', type=int, default=3000, help='ticks per round (3000)')
    parser.add_argument('--rounds', type=int, default=3, help='pairs of rounds, whole and step by step (3)')
    parser.add_argument('--gap-us', type=float, default=0.0, help='sleep between two ticks, us (0: back to back)')
    parser.add_argument('--out', type=Path, help='result JSON')
    parser.add_argument('--param', action='append', default=[], metavar='NAME:=VALUE',
                        help='a node parameter over the pair\'s file (repeatable)')
    args = parser.parse_args(argv)
    extra = [arg for param in args.param for arg in ('-p', param)]
    result = measure(args.ticks, args.gap_us, args.rounds, processes.domain_id('bench'), extra)
    wall, cpu = result['tick_wall_us'], result['tick_cpu_us']
    print(f"tick (gap {args.gap_us:g} us): wall p50 {wall['p50']:.1f} us, p99 {wall['p99']:.1f} us "
          f"[p50 {wall['p50_spread'][0]:.1f}-{wall['p50_spread'][1]:.1f}]; CPU p50 {cpu['p50']:.1f} us")
    for name in ('node_path_us', 'node_tick_us'):
        print(f"  {name} (the node's own samples) p50 {result[name]['p50']:.1f} us")
    for name, value in result['steps_us_p50'].items():
        print(f'  {name:40s} {value:7.2f} us')
    if args.out:
        args.out.write_text(json.dumps(result, indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
