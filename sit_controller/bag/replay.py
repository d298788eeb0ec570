"""`sit-replay BAG`: publish a bag's topics with their recorded timing, like `ros2 bag play`;
`sit-replay BAG --offline --out DIR`: re-run the control core on a controller log's recorded states.

Online: messages go out serialized (rclpy publishes bytes directly) in log-time order, message k at
wall time start + (log_k - log_first - start_offset) / rate. `--clock` also publishes
rosgraph_msgs/Clock with the bag time (at --clock-hz and before every message); for a controller
log recorded under sim time, the recorded node (sim) time (custom_data sit_controller.log_time_offset_ns).
Reads our bags and bags written by rosbag2 (storage mcap).

Offline (see `offline_replay`): every recorded telemetry tick is recomputed by SitController from
the recorded JointStates judged as the node judges them (ros.decisions.state_input.StateInput.check on the
header stamp: validity, names, stamp order, safe set, fault latch; see `recorded_states`), arming
where the recorded controller armed; DIR/replay.npz holds recorded and recomputed commands,
DIR/replay.json `max_abs_diff_nm`, `ticks_compared` and `states_judged` (the judgement's counts).
"""
from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

from sit_controller.bag.reader import BagError, BagReader, message_class
from sit_controller.contract.topics import CLOCK_TOPIC


# ---------------------------------------------------------------------------------------- online
def _sleep_until(deadline_s: float, stop: list) -> None:
    while not stop:
        remaining = deadline_s - time.monotonic()
        if remaining <= 0.0:
            return
        time.sleep(min(remaining, 0.05))


def play(reader: BagReader, *, rate: float = 1.0, start_offset_s: float = 0.0, loop: bool = False,
         clock_hz: float | None = None, topics: list[str] | None = None, wait_for_subscribers_s: float = 0.0,
         stop: list | None = None) -> dict[str, int]:
    """Publish the bag (rclpy must be initialized); returns messages published per topic."""
    from rclpy.duration import Duration
    from rclpy.node import Node

    from sit_controller.bag.qos import playback_qos

    if rate <= 0.0:
        raise ValueError(f'--rate must be positive, got {rate}')
    stop = [] if stop is None else stop
    wanted = topics or list(reader.topics)
    node = Node('sit_replay')
    publishers = {name: node.create_publisher(message_class(reader.topics[name].type), name,
                                              playback_qos(reader.topics[name].offered_qos_profiles))
                  for name in wanted}
    clock = _BagClock(node, reader, clock_hz, rate) if clock_hz is not None else None
    deadline = time.monotonic() + wait_for_subscribers_s
    while time.monotonic() < deadline and not stop and \
            any(p.get_subscription_count() == 0 for p in publishers.values()):
        time.sleep(0.02)
    published = {name: 0 for name in wanted}
    first_ns = min((m.log_time_ns for m in reader.messages(wanted)), default=None)
    if first_ns is None:
        node.destroy_node()
        return published
    begin_ns = first_ns + int(start_offset_s * 1e9)
    try:
        while not stop:
            _play_pass(reader, wanted, publishers, begin_ns, rate, clock, stop, published)
            if not loop:
                break
        for publisher in publishers.values():
            publisher.wait_for_all_acked(Duration(seconds=2.0))
    finally:
        node.destroy_node()
    return published


def _play_pass(reader: BagReader, wanted: list[str], publishers: dict, begin_ns: int, rate: float,
               clock: _BagClock | None, stop: list, published: dict[str, int]) -> None:
    """One pass over the bag from begin_ns: message k at start + (log_k - begin) / rate (counted in
    published), /clock before each one and at the clock's rate in between."""
    start_wall = time.monotonic()
    if clock is not None:
        clock.start_pass(start_wall, begin_ns)
    for message in reader.messages(wanted):
        if stop:
            break
        if message.log_time_ns < begin_ns:
            continue
        due = start_wall + (message.log_time_ns - begin_ns) * 1e-9 / rate
        if clock is not None:
            clock.publish_until(due, stop)
        _sleep_until(due, stop)
        if clock is not None:
            clock.publish(message.log_time_ns)
        publishers[message.topic].publish(message.data)
        published[message.topic] += 1


class _BagClock:
    """/clock from the bag time (for a controller log recorded under sim time, the recorded node time:
    custom_data sit_controller.log_time_offset_ns), at clock_hz in wall time (0: only before messages)."""

    def __init__(self, node, reader: BagReader, clock_hz: float, rate: float):
        from rosgraph_msgs.msg import Clock

        from sit_controller.bag.controller_log import LOG_TIME_OFFSET_KEY

        self.publisher = node.create_publisher(Clock, CLOCK_TOPIC, 10)
        self.msg = Clock()
        self.period_s = 1.0 / clock_hz if clock_hz else None
        self.rate = rate
        self.node_minus_bag_ns = -int(reader.custom_data.get(LOG_TIME_OFFSET_KEY, 0))
        self.start_wall = self.next_wall = 0.0
        self.begin_ns = 0

    def start_pass(self, start_wall: float, begin_ns: int) -> None:
        """A pass starts: bag time begin_ns at wall time start_wall (monotonic, s)."""
        self.start_wall = self.next_wall = start_wall
        self.begin_ns = begin_ns

    def publish(self, bag_ns: int) -> None:
        self.msg.clock.sec, self.msg.clock.nanosec = divmod(bag_ns + self.node_minus_bag_ns, 1_000_000_000)
        self.publisher.publish(self.msg)

    def publish_until(self, due_wall: float, stop: list) -> None:
        """The periodic clock messages due before wall time due_wall, each at its time."""
        while self.period_s and self.next_wall < due_wall and not stop:
            _sleep_until(self.next_wall, stop)
            self.publish(self.begin_ns + int((self.next_wall - self.start_wall) * self.rate * 1e9))
            self.next_wall += self.period_s


# ---------------------------------------------------------------------------------------- offline
def offline_replay(bag: str | Path, out_dir: str | Path, params_file: str | Path | None = None) -> dict:
    """Recompute every recorded tick; writes DIR/replay.npz and DIR/replay.json, returns the latter.

    Parameters: `params_file` (ROS params-file form, node `sit_controller`) for the whole run, else
    the recorded ones: the first parameters message, then each recorded change applied before the
    first tick logged after it. Arming: wherever the recorded t_since_arming_s is 0 or drops (a
    re-arm), on the recorded state at t_s - t_since_arming_s, by the node's rules
    (ros.decisions.arming.ArmingTracker.arm_as_recorded: the limiter from zero after unanswered states or at
    the start of the log, else u continuous); ticks before the first arming cannot be reproduced and
    are skipped (counted).
    """
    replay = OfflineReplay(BagReader(bag), params_file)
    replay.run()
    return replay.write(Path(out_dir))


class OfflineReplay:
    """One offline replay: the law (built at the first tick, from the parameters known then), the
    recorded states it steps on, the compared commands and the counts of the report."""

    def __init__(self, reader: BagReader, params_file: str | Path | None = None):
        from sit_controller.bag.controller_log import controller_topics, parameters_file

        self.reader = reader
        self.roles = controller_topics(reader)
        if params_file is not None:
            self.base = parameters_file(params_file)
            self.source = str(params_file)
        else:
            self.base, self.source = None, 'recorded'
        self.controller = self.arming = None
        self.pending_changes: dict = {}          # recorded parameter changes, applied before the next tick
        self.states: dict[float, tuple[np.ndarray, np.ndarray, int]] = {}
        self.judged: dict[str, int] = {}
        self.rows_t, self.rows_recorded, self.rows_replayed = [], [], []
        self.ticks_without_state = self.ticks_before_first_arming = 0
        self.previous_index = self.previous_u = self.previous_t_since_s = None

    def run(self) -> None:
        """Every recorded parameters message and telemetry tick, in log order."""
        from sit_controller.ros.loop import telemetry

        tick_topics = [self.roles[r] for r in ('telemetry', 'parameters') if r in self.roles]
        for message, msg in self.reader.decoded(tick_topics):
            if message.topic == self.roles.get('parameters'):
                self._on_parameters(msg.data)
            else:
                self._on_tick(telemetry.unpack(msg.data))
        if not self.rows_t:
            raise BagError(f'{self.reader.path}: no recorded tick to compare (no arming tick with t_since_arming_s '
                           f'== 0 matched to a recorded state; {self.ticks_without_state} ticks had no state)')

    def _on_parameters(self, data: str) -> None:
        """The first recorded set is the base (unless params_file); later ones are pending changes."""
        from sit_controller.bag.controller_log import recorded_parameters

        recorded = recorded_parameters(data)
        if self.controller is None:
            self.base = recorded if self.base is None else self.base
        elif self.source == 'recorded':
            current = self.controller.config.parameters
            self.pending_changes.update({k: v for k, v in recorded.items()
                                         if not np.array_equal(np.asarray(current[k], dtype=object),
                                                               np.asarray(v, dtype=object))})

    def _start(self) -> None:
        """The law of the base parameters, and the recorded states judged as the node judged them."""
        from sit_controller.core.config import ControllerConfig
        from sit_controller.core.law import SitController
        from sit_controller.ros.decisions.arming import ArmingTracker
        from sit_controller.ros.loop import telemetry

        if self.base is None:
            raise BagError(f'{self.reader.path}: no recorded parameters topic; give --params-file')
        self.controller = SitController(ControllerConfig.from_parameters(self.base))
        self.arming = ArmingTracker(self.controller)
        tick_stamps = {telemetry.unpack(m.data)['t_s'] for _, m in self.reader.decoded([self.roles['telemetry']])}
        self.states, self.judged = recorded_states(self.reader, self.roles['state'], self.controller.config,
                                                   tick_stamps)

    def _on_tick(self, row: dict) -> None:
        """One recorded tick: on its state, arm where the node armed, then step and keep both commands."""
        if self.controller is None:
            self._start()
        t_s = row['t_s']
        if t_s not in self.states:
            self.ticks_without_state += 1
            return
        q, dq, index = self.states[t_s]
        if self.pending_changes:
            self.controller.apply_parameters(self.pending_changes)
            self.pending_changes = {}
        t_since_s = row['t_since_arming_s']
        if t_since_s == 0.0 or (self.previous_t_since_s is not None and t_since_s < self.previous_t_since_s):
            t_armed_s = _arming_state_time(self.states, t_s - t_since_s)
            q_armed, dq_armed, _ = self.states[t_armed_s]
            unanswered = self.previous_index is not None and index > self.previous_index + 1
            self.arming.arm_as_recorded(t_armed_s, q_armed, dq_armed, disarmed_before=unanswered,
                                        u_before=self.previous_u)
        self.previous_t_since_s = t_since_s
        self.previous_index, self.previous_u = index, row['u']
        if not self.controller.armed:
            self.ticks_before_first_arming += 1
            return
        u = self.controller.step(t_s, q, dq)
        self.rows_t.append(t_s)
        self.rows_recorded.append(row['u'])
        self.rows_replayed.append(u.copy())

    def write(self, out_dir: Path) -> dict:
        """OUT/replay.npz (t_s, u_recorded_nm, u_replayed_nm) and OUT/replay.json (the report, returned)."""
        u_recorded, u_replayed = np.array(self.rows_recorded), np.array(self.rows_replayed)
        out_dir.mkdir(parents=True, exist_ok=True)
        np.savez(out_dir / 'replay.npz', t_s=np.array(self.rows_t), u_recorded_nm=u_recorded,
                 u_replayed_nm=u_replayed)
        report = {
            'bag': str(self.reader.path),
            'parameters': self.source,
            'max_abs_diff_nm': float(np.max(np.abs(u_replayed - u_recorded))),
            'ticks_compared': len(self.rows_t),
            'ticks_without_state': self.ticks_without_state,
            'ticks_before_first_arming': self.ticks_before_first_arming,
            'arming_ticks': self.arming.armings,
            'states_judged': self.judged,
            'state_topic': self.roles['state'],
            'telemetry_topic': self.roles['telemetry'],
        }
        (out_dir / 'replay.json').write_text(json.dumps(report, indent=2) + '\n')
        return report


def recorded_states(reader: BagReader, topic: str, config, tick_stamps: set[float]
                    ) -> tuple[dict[float, tuple[np.ndarray, np.ndarray, int]], dict[str, int]]:
    """(t_s -> (q, dq, index), verdict counts) of the recorded JointStates, judged as the node judges
    them: StateInput.check of sit_controller.ros.decisions.state_input (validity, names, stamp order, the safe
    set and its fault latch) with the node's limits and the recorded arm prefix, on the header stamp.

    Kept: the states the judgement takes q, dq from (every verdict but IGNORE), indexed in order, so
    that a gap in the indices of two answered states means states left unanswered in between (a
    stale or faulted stretch). A latched fault is cleared (~/rearm: not in the bag) before the first
    state the node answered after it (its stamp is in tick_stamps, the recorded telemetry's). max_gap_s
    is left infinite (the node's state_timeout_s is not in the bag): a stamp jump (RESTART) takes
    q, dq like an accepted state, and the re-arming it causes is read from the recorded telemetry.
    The counts are keyed like the node's /diagnostics counters.
    """
    from sit_controller.ros.decisions.state_input import StateInput, stamp_s
    from sit_controller.ros.decisions.state_verdicts import Action

    prefix = reader.custom_data.get('sit_controller.arm_prefix', '')
    lim = config.limits
    judge = StateInput(tuple(prefix + name for name in config.joint_names), lim.q_min_rad, lim.q_max_rad,
                       lim.dq_max_rad_s)
    states: dict[float, tuple[np.ndarray, np.ndarray, int]] = {}
    judged: Counter[str] = Counter()
    for _, msg in reader.decoded([topic]):
        t_s = stamp_s(msg.header.stamp)
        if judge.fault is not None and t_s in tick_stamps and judge.clear_fault() is None:
            judged['faults_cleared'] += 1
        verdict = judge.check(msg.name, t_s, msg.position, msg.velocity)
        judged[verdict.counter] += 1
        if verdict.action != Action.IGNORE:
            states[judge.t_s] = (judge.q.copy(), judge.dq.copy(), len(states))
    return states, dict(judged)


def _arming_state_time(states: dict, t_armed_estimate_s: float) -> float:
    """The recorded state stamp the controller armed on (t_s - t_since_arming_s, up to rounding)."""
    return min(states, key=lambda t_s: abs(t_s - t_armed_estimate_s))


# ---------------------------------------------------------------------------------------- CLI
def main(argv: list[str] | None = None) -> int:
    """`sit-replay BAG`: publish a bag at its pace (or re-run the core on it, --offline); returns the exit
    status."""
    parser = argparse.ArgumentParser(prog='sit-replay', description=__doc__.split('\n\n')[0])
    parser.add_argument('bag', help='bag directory (ours or rosbag2 mcap) or .mcap file')
    parser.add_argument('--rate', type=float, default=1.0, help='playback rate factor (2 = twice as fast)')
    parser.add_argument('--start-offset', type=float, default=0.0, metavar='S',
                        help='skip the first S seconds of the bag')
    parser.add_argument('--loop', action='store_true', help='play again from the start until interrupted')
    parser.add_argument('--clock', type=float, nargs='?', const=100.0, default=None, metavar='HZ',
                        help='publish /clock from the bag time (at HZ, default 100, and before every message)')
    parser.add_argument('--topics', nargs='+', help='only these topics')
    parser.add_argument('--wait-for-subscribers', type=float, default=0.0, metavar='S',
                        help='wait up to S seconds for every topic to have a subscriber before playing')
    parser.add_argument('--offline', action='store_true', help='re-run the control core instead of publishing')
    parser.add_argument('--params-file', help='offline: parameters (ROS params-file YAML); default: the recorded ones')
    parser.add_argument('--out', help='offline: output directory (replay.json, replay.npz)')
    args, ros_args = parser.parse_known_args(argv)
    try:
        if args.offline:
            if not args.out:
                parser.error('--offline needs --out DIR')
            report = offline_replay(args.bag, args.out, args.params_file)
            print(json.dumps(report, indent=2))
            return 0
        reader = BagReader(args.bag)
        import rclpy
        from rclpy.signals import SignalHandlerOptions
        stop: list = []
        rclpy.init(args=ros_args, signal_handler_options=SignalHandlerOptions.NO)
        signal.signal(signal.SIGINT, lambda *_: stop.append('SIGINT'))
        signal.signal(signal.SIGTERM, lambda *_: stop.append('SIGTERM'))
        try:
            published = play(reader, rate=args.rate, start_offset_s=args.start_offset, loop=args.loop,
                             clock_hz=args.clock, topics=args.topics,
                             wait_for_subscribers_s=args.wait_for_subscribers, stop=stop)
        finally:
            if rclpy.ok():
                rclpy.shutdown()
        print(f'sit-replay: published {sum(published.values())} messages: {published}')
        return 0
    except (BagError, ValueError, OSError) as err:
        print(f'sit-replay: {err}', file=sys.stderr)
        return 1


if __name__ == '__main__':
    sys.exit(main())
