"""How the controller node's states come in and its commands and telemetry go out: one interface,
two paths (parameter `executor`, docs/realtime.md).

    FastTransport    the dedicated loop: waits (GIL released) on the state subscription alone, takes
                     the serialized bytes, decodes them in place (sit_controller.ros.loop.cdr) and publishes
                     serialized commands; the node's other entities spin in an executor thread
    StockTransport   rclpy's executor: the subscription callback gets the serialized bytes,
                     deserialized by rclpy's serializer in `contents`

Both call the node's handlers with the node lock held:
    on_state(message)   one received state, serialized bytes on both paths (`contents(message)` reads
                        it, the node's bag takes it as it is)
    check_timeout()     the periodic stale check, every `check_period_s()`
and publish the same values bit for bit (test_ros_fast_path). For the ticks that published a
command, `node_path` samples state taken -> command published (ns: what the command's latency
holds of the node), `node_tick` state taken -> tick done (the telemetry, published after the
command, and the bag's enqueue included).
"""
from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from sit_controller.contract.topics import TELEMETRY_TOPIC
from sit_controller.ros.decisions.state_input import stamp_s
from sit_controller.ros.decisions.state_verdicts import StateVerdict
from sit_controller.ros.loop import cdr, rt, telemetry
from sit_controller.ros.loop.good_path import GoodPath
from sit_controller.ros.loop.raw_state import RawStateJudge
from sit_controller.stats import percentile_summary

MIN_CHECK_PERIOD_S = 0.005


class Transport:
    """The shared part: publishers, the publishing calls' contract, the handler wiring."""

    executor_name = ''

    def __init__(self, node, state_topic: str, command_topic: str, n_joints: int,
                 qos: dict[str, QoSProfile], bag=None):
        self.node = node
        self.bag = bag                    # the node's ControllerLog (or None): what goes out is logged
        self.lock = threading.RLock()     # the loop vs. the executor's other callbacks
        self.node_path, self.node_tick = rt.SampleRing(), rt.SampleRing()
        self.commands_published = 0
        self._command_published_ns = 0    # perf_counter_ns just after the last command publish
        self.tuning: dict = {}
        self.command_pub = node.create_publisher(Float64MultiArray, command_topic, qos['command'])
        self.telemetry_pub = node.create_publisher(Float64MultiArray, TELEMETRY_TOPIC, qos['telemetry'])
        self._state_topic, self._state_qos, self._n = state_topic, qos['state'], n_joints
        self._on_state: Callable = lambda message: None
        self._check_timeout: Callable = lambda: None
        self._check_period_s: Callable[[], float] = lambda: MIN_CHECK_PERIOD_S
        self.state_period_ns, self.spin_before_state_ns = 1_000_000, 0      # expect_states
        self.state_subscription = None    # set by start()

    def start(self, on_state: Callable, check_timeout: Callable, check_period_s: Callable[[], float]) -> None:
        """Subscribe; the handlers are called with the lock held from then on."""
        self._on_state, self._check_timeout, self._check_period_s = on_state, check_timeout, check_period_s
        self._subscribe()

    def expect_states(self, period_s: float, spin_before_us: float) -> None:
        """States come every period_s; the fast loop polls for each from spin_before_us before it is
        due instead of sleeping in rcl_wait (rt.PeriodicTake; 0: it sleeps; the stock path ignores it)."""
        self.state_period_ns, self.spin_before_state_ns = round(period_s * 1e9), round(spin_before_us * 1e3)

    def state_publishers(self) -> int:
        """State publishers matched with the subscription (0 before start()): is a driver there?"""
        return self.state_subscription.get_publisher_count() if self.state_subscription else 0

    def locked(self, callback: Callable) -> Callable:
        """callback run under the node lock (parameters, services, timers vs. the loop)."""
        def run(*args):
            with self.lock:
                return callback(*args)
        return run

    def deliver(self, message) -> None:
        """One received state to the node's on_state handler under the lock; the node path timed."""
        started = time.perf_counter_ns()
        published = self.commands_published
        with self.lock:
            self._on_state(message)
        if self.commands_published != published:
            self.node_tick.add(time.perf_counter_ns() - started)
            self.node_path.add(self._command_published_ns - started)

    def _command_sent(self) -> None:
        """Bookkeeping right after a command publish: counted, its time taken for `node_path`."""
        self._command_published_ns = time.perf_counter_ns()
        self.commands_published += 1

    def write_results(self, path: str, counts: dict) -> None:
        """path (if set): the node path and node tick timings (us), the loop's tuning and the node's
        counters, as JSON."""
        if not path:
            return
        result = {'executor': self.executor_name, 'tuning': self.tuning, 'counts': dict(counts)}
        for key, ring in (('node_path_us', self.node_path), ('node_tick_us', self.node_tick)):
            values = ring.values() / 1e3
            result[key] = percentile_summary(values) if values.size else None
        Path(path).write_text(json.dumps(result, indent=1))

    def check_period_s(self) -> float:
        """The stale-state check period (s): the node's, at least MIN_CHECK_PERIOD_S."""
        return max(self._check_period_s(), MIN_CHECK_PERIOD_S)

    # implemented by each path
    def _subscribe(self) -> None:
        raise NotImplementedError

    def contents(self, message) -> tuple:
        """(names, stamp_s, position, velocity) of a received state; raises cdr.CdrError if malformed."""
        raise NotImplementedError

    def judge(self, message, state_input) -> StateVerdict:
        """state_input's verdict on a received state (check of its contents); cdr.CdrError if malformed."""
        return state_input.check(*self.contents(message))

    def good_path(self, state_input, controller) -> GoodPath | None:
        """The usual tick in one compiled call (ros.loop.good_path, then publish_command_buffer), or None."""
        return None

    def publish_command(self, u: np.ndarray) -> None:
        """Publish the torque command u (Nm) (and log it to the bag)."""
        raise NotImplementedError

    def publish_zero(self) -> None:
        """Publish a zero torque command (and log it to the bag)."""
        raise NotImplementedError

    def publish_telemetry(self, controller, t_s: float, q: np.ndarray, dq: np.ndarray) -> None:
        """Publish the tick's telemetry vector (telemetry.pack) (and log it to the bag)."""
        raise NotImplementedError

    def spin(self, stop_requested: Callable[[], bool]) -> None:
        """Run until stop_requested() or the context is shut down."""
        raise NotImplementedError


class FastTransport(Transport):
    """Serialized states in a dedicated loop, serialized commands and telemetry written in place."""

    executor_name = 'fast'

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._raw = RawStateJudge()
        self._command = cdr.Float64ArrayEncoder(self._n)
        self._zero = self._command.to_bytes()
        self._telemetry = cdr.Float64ArrayEncoder(telemetry.SIZE, telemetry.layout_dims())

    def _subscribe(self) -> None:
        self.state_subscription = self.node.create_subscription(
            JointState, self._state_topic, lambda msg: None, self._state_qos, raw=True,
            callback_group=rt.DedicatedGroup())
        self.state_waiter = rt.RawSubscriptionWaiter(self.state_subscription, self.node.context)

    def contents(self, raw: bytes) -> tuple:
        """Decode the serialized state in place (cdr.JointStateDecoder): (names, stamp_s, position, velocity)."""
        return self._raw.contents(raw)

    def judge(self, raw: bytes, state_input) -> StateVerdict:
        """The usual state in one compiled call (raw_state.RawStateJudge), the same verdict as check()."""
        return self._raw.judge(raw, state_input)

    def good_path(self, state_input, controller) -> GoodPath | None:
        """The good path writing into the serialized command (a joint-space controller with a quintic), else None."""
        if controller.table_arguments() is None:
            return None
        return GoodPath(self._raw, state_input, controller, self._command.data)

    def publish_command(self, u: np.ndarray) -> None:
        """Write u into the serialized command and publish those bytes."""
        np.copyto(self._command.data, u)
        self.publish_command_buffer()

    def publish_command_buffer(self) -> None:
        """Publish the serialized command as it stands (the good path wrote it)."""
        command = self._command.to_bytes()
        self.command_pub.publish(command)
        self._command_sent()
        if self.bag:
            self.bag.command(command)

    def publish_zero(self) -> None:
        """Publish the serialized zero command."""
        self.command_pub.publish(self._zero)
        if self.bag:
            self.bag.command(self._zero)

    def publish_telemetry(self, controller, t_s: float, q: np.ndarray, dq: np.ndarray) -> None:
        """Pack the telemetry into the serialized message and publish those bytes."""
        telemetry.pack(controller, t_s, q, dq, self._telemetry.data)
        row = self._telemetry.to_bytes()
        self.telemetry_pub.publish(row)
        if self.bag:
            self.bag.telemetry(row)

    def spin(self, stop_requested: Callable[[], bool]) -> None:
        """Wait on the state subscription, take, deliver; the stale check every check_period_s.
        Parameters, services, diagnostics and /clock spin in an executor thread."""
        spinner = rt.ExecutorThread(self.node).start()
        self.tuning = rt.tune_process()
        context = self.node.context
        states = rt.PeriodicTake(self.state_waiter, self.state_period_ns, self.spin_before_state_ns)
        next_check_ns = 0
        try:
            while not stop_requested() and context.ok():
                period_ns = int(self.check_period_s() * 1e9)
                raw = states.next(period_ns)
                if raw is not None:
                    self.deliver(raw)
                now_ns = time.monotonic_ns()
                if now_ns >= next_check_ns:
                    next_check_ns = now_ns + period_ns
                    with self.lock:
                        self._check_timeout()
        finally:
            spinner.stop()


class StockTransport(Transport):
    """rclpy's executor: callbacks with the serialized state (deserialized by rclpy's serializer in
    `contents`), message objects published."""

    executor_name = 'stock'

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._command = Float64MultiArray()
        self._zero = [0.0] * self._n
        self._telemetry_msg = Float64MultiArray()
        self._telemetry_msg.layout.dim = [MultiArrayDimension(label=label, size=size, stride=stride)
                                          for label, size, stride in telemetry.layout_dims()]
        self._telemetry = np.zeros(telemetry.SIZE)

    def _subscribe(self) -> None:
        # the serialized bytes, deserialized in contents(): bytes rclpy refuses are a malformed state, counted
        # (an rclpy subscription of message objects drops them in rmw without a word)
        self.state_subscription = self.node.create_subscription(JointState, self._state_topic, self.deliver,
                                                                self._state_qos, raw=True)
        self.node.create_timer(self.check_period_s(), self.locked(lambda: self._check_timeout()))

    def contents(self, raw: bytes) -> tuple:
        """Deserialize with rclpy's serializer: (names, stamp_s, position, velocity); CdrError if refused."""
        try:
            msg = deserialize_message(raw, JointState)
        except RuntimeError as err:        # rclpy's RMWError: Fast CDR refused the bytes
            raise cdr.CdrError(f'not a JointState for rclpy ({err})') from err
        return msg.name, stamp_s(msg.header.stamp), msg.position, msg.velocity

    def publish_command(self, u: np.ndarray) -> None:
        """Publish u (Nm) as a Float64MultiArray message."""
        self._command.data = u.tolist()
        self.command_pub.publish(self._command)
        self._command_sent()
        if self.bag:
            self.bag.command(u)

    def publish_zero(self) -> None:
        """Publish zeros as a Float64MultiArray message."""
        self._command.data = self._zero
        self.command_pub.publish(self._command)
        if self.bag:
            self.bag.command(self._command)

    def publish_telemetry(self, controller, t_s: float, q: np.ndarray, dq: np.ndarray) -> None:
        """Pack the telemetry and publish it as a Float64MultiArray message."""
        telemetry.pack(controller, t_s, q, dq, self._telemetry)
        self._telemetry_msg.data = self._telemetry.tolist()
        self.telemetry_pub.publish(self._telemetry_msg)
        if self.bag:
            self.bag.telemetry(self._telemetry)

    def spin(self, stop_requested: Callable[[], bool]) -> None:
        """Spin rclpy's SingleThreadedExecutor (the state callback and the check timer) until stopped."""
        executor = SingleThreadedExecutor(context=self.node.context)
        executor.add_node(self.node)
        try:
            while not stop_requested() and self.node.context.ok():
                executor.spin_once(timeout_sec=0.05)
        finally:
            executor.remove_node(self.node)


TRANSPORTS = {cls.executor_name: cls for cls in (FastTransport, StockTransport)}
