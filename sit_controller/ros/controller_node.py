"""ROS 2 controller node `sit_controller`: a thin rclpy adapter over core.law.SitController.

    sub  state_topic    sensor_msgs/JointState (default /franka/joint_states), matched by name
    pub  command_topic  std_msgs/Float64MultiArray efforts (Nm) in joint_names order, reliable
                        (default /effort_controller/commands: the ros2_control forwarder)
    pub  ~/telemetry    std_msgs/Float64MultiArray, one per tick (layout: sit_controller.ros.telemetry)
    pub  /diagnostics   diagnostic_msgs/DiagnosticArray every diagnostics_period_s
    srv  ~/rearm        std_srvs/Trigger: restart the generators from the current state

Arming: the first valid state arms the law (t = 0 of the generators = that state's header stamp).
Zero torque is published in answer to states while not armed, on a stale state (no valid state
for state_timeout_s on the node clock: zero, disarm, error in diagnostics; the next fresh valid
state re-arms with fresh generators and is counted), and on shutdown (SIGINT / SIGTERM).
A state whose stamp is not newer than the last one used is not answered (a repeated state).
Parameters: every core.config.PARAMETERS entry plus params.CONTROLLER_NODE_PARAMETERS; a set
is validated as a whole by SitController.apply_parameters and takes effect at the next tick.
"""
from __future__ import annotations

import json
import math
import sys
import threading
import time
from collections import Counter
from pathlib import Path

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from std_srvs.srv import Trigger

from sit_controller.ros import cdr, params, rt, telemetry
from sit_controller.bag.controller_log import ControllerLog
from sit_controller.bench.stats import percentile_summary
from sit_controller.core.config import PARAMETERS, SPECS, ConfigError, ControllerConfig
from sit_controller.core.law import SitController
from sit_controller.ros.state_input import (  # noqa: F401  (StateReader, stamp_s: used by bag.replay)
    COUNTERS as STATE_COUNTERS, IGNORE, RESTART, Reporter, StateInput, StateReader, stamp_s)

NODE_NAME = 'sit_controller'
NODE_SPECS = {spec.name: spec for spec in params.CONTROLLER_NODE_PARAMETERS}
COMMAND_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)   # SystemDefaults-compatible
STATE_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)    # keep last 1: no stale queue
TELEMETRY_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


class ControllerNode(Node):
    """The node; `run` runs it to its safe stop, `publish_zero` is the safe output."""

    def __init__(self, **node_kwargs):
        super().__init__(NODE_NAME, **node_kwargs)
        params.declare(self, PARAMETERS)
        params.declare(self, params.CONTROLLER_NODE_PARAMETERS)
        params.check_no_unknown_parameters(self)   # a typo in a parameter file is refused, not ignored
        # validate the full set once: ConfigError -> the node refuses to start
        config = ControllerConfig.from_parameters(params.read(self, PARAMETERS))
        wiring = params.read(self, params.CONTROLLER_NODE_PARAMETERS)
        self.controller = SitController(config)
        self.controller.warm_up()          # the compiled kernels loaded now, not on the first tick
        self.state_timeout_s = wiring['state_timeout_s']
        self.loop_mode = wiring['loop_mode']
        prefixed = tuple(wiring['arm_prefix'] + name for name in config.joint_names)
        lim = config.limits
        self.reader = StateInput(prefixed, lim.q_min_rad, lim.q_max_rad, lim.dq_max_rad_s,
                                 max_gap_s=self.state_timeout_s)   # all state judgement: state_input.py
        self._reporter = Reporter(period_s=1.0)                      # one log line per reason per second
        n = len(config.joint_names)

        self._command = Float64MultiArray()
        self._zero = [0.0] * n
        self._telemetry_msg = Float64MultiArray()
        self._telemetry_msg.layout.dim = [MultiArrayDimension(label=label, size=size, stride=stride)
                                          for label, size, stride in telemetry.layout_dims()]
        self._telemetry = np.zeros(telemetry.SIZE)
        self.command_pub = self.create_publisher(Float64MultiArray, wiring['command_topic'], COMMAND_QOS)
        self.telemetry_pub = self.create_publisher(Float64MultiArray, '~/telemetry', TELEMETRY_QOS)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        # executor fast: the dedicated loop of spin_until_stopped takes the serialized states and
        # publishes serialized commands; stock: rclpy executor callbacks (docs/realtime.md)
        self.fast = wiring['executor'] == 'fast'
        self._lock = threading.RLock()    # the loop vs. the executor thread's callbacks (fast path)
        self.node_path = rt.SampleRing()  # state taken (fast) / callback entered (stock) -> command published
        self._results_path = wiring['results_path']
        self.tuning: dict = {}
        if self.fast:
            self._state_cdr = cdr.JointStateDecoder()
            self._command_cdr = cdr.Float64ArrayEncoder(n)
            self._zero_cdr = self._command_cdr.to_bytes()
            self._telemetry_cdr = cdr.Float64ArrayEncoder(telemetry.SIZE, telemetry.layout_dims())
            self.state_sub = self.create_subscription(JointState, wiring['state_topic'], lambda msg: None, STATE_QOS,
                                                      raw=True, callback_group=rt.DedicatedGroup())
            self._waiter = rt.RawSubscriptionWaiter(self.state_sub, self.context)
        else:
            self.state_sub = self.create_subscription(JointState, wiring['state_topic'], self._on_state, STATE_QOS)
        self.create_service(Trigger, '~/rearm', self._locked(self._on_rearm))
        self.add_on_set_parameters_callback(self._locked(self._on_set_parameters))

        # state and counters
        self.stop_requested = False
        self._have_state = False          # a valid state is held in reader.q/dq, stamped _t_state_s
        self._t_state_s = -math.inf
        self._rx_time_ns = 0
        self._arm_pending = True          # the next valid state arms the law
        self.counts = Counter()           # invalid_<reason>, not_newer, stale_events, rearms_after_stale,
        self._was_stale = False           # rearms_service, arm_failures, ticks, saturated_ticks, rate_limited_ticks
        self._diag_ticks = 0
        self._diag_wall = time.monotonic()
        self._log_open_error, self._log_error_reported = '', False
        self.log = self._open_log(wiring) if wiring['log.enabled'] else None

        period = config.control_period_s
        if self.loop_mode == 'timer':
            self.create_timer(period, self._locked(self._tick))
        if not self.fast:                 # the fast loop checks staleness itself
            self.create_timer(max(self.state_timeout_s / 2.0, 0.005), self._check_stale)
        self.create_timer(wiring['diagnostics_period_s'], self._locked(self._publish_diagnostics),
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f"armed on the first valid state on '{wiring['state_topic']}' (joints {prefixed[0]}..), commanding "
            f"'{wiring['command_topic']}', loop_mode={self.loop_mode}, state_timeout_s={self.state_timeout_s}")

    def _open_log(self, wiring) -> ControllerLog | None:
        """The node's bag; a log that cannot be opened is reported and control goes on without it."""
        path = wiring['log.path'] or time.strftime('sit_controller_%Y%m%d_%H%M%S', time.gmtime())
        try:
            log = ControllerLog(path, node_name=NODE_NAME, fully_qualified_name=self.get_fully_qualified_name(),
                                state_topic=wiring['state_topic'], command_topic=wiring['command_topic'],
                                arm_prefix=wiring['arm_prefix'],
                                qos={'state': STATE_QOS, 'command': COMMAND_QOS, 'telemetry': TELEMETRY_QOS},
                                clock_ns=lambda: self.get_clock().now().nanoseconds,
                                sim_time=self.get_parameter('use_sim_time').value)
        except OSError as err:
            self.counts['log_open_failures'] += 1
            self._log_open_error = f"cannot open the bag at '{path}': {type(err).__name__}: {err}"
            self.get_logger().error(f'logging disabled: {self._log_open_error}; control goes on without a log')
            return None
        log.parameters(self.controller.config.parameters)
        self.get_logger().info(f"logging to bag '{path}'")
        return log

    def _locked(self, callback):
        """callback run under the node lock (parameters, ~/rearm, timers vs. the fast loop)."""
        def run(*args):
            with self._lock:
                return callback(*args)
        return run

    def _rx_now_ns(self, t_s: float) -> int:
        """Reception time of a state on the node clock. Under sim time the /clock that goes with a
        state is handled by the executor (on the fast path: another thread) and can lag it; the state's
        own stamp is sim time too, so the later of the two is when it was received."""
        clock = self.get_clock()
        if clock.ros_time_is_active:
            return max(clock.now().nanoseconds, int(t_s * 1e9))
        return time.time_ns()

    # ---------------------------------------------------------------- loop
    def _on_state(self, msg: JointState) -> None:
        """Stock path: the executor's callback with the deserialized message."""
        started = time.perf_counter_ns()
        ticks = self.counts['ticks']
        if self.log:
            self.log.state(msg)
        self._on_state_values(msg.name, stamp_s(msg.header.stamp), msg.position, msg.velocity)
        if self.counts['ticks'] != ticks:
            self.node_path.add(time.perf_counter_ns() - started)

    def _on_raw_state(self, raw: bytes) -> None:
        """Fast path: the serialized JointState, decoded into views (sit_controller.ros.cdr)."""
        if self.log:
            self.log.state(raw)
        decoder = self._state_cdr
        try:
            decoder.decode(raw)
        except cdr.CdrError:
            self.counts['invalid_malformed'] += 1
            if not self.controller.armed:
                self.publish_zero()
            return
        self._on_state_values(decoder.names, decoder.sec + decoder.nanosec * 1e-9, decoder.position,
                              decoder.velocity)

    def _on_state_values(self, names, t_s: float, position, velocity) -> None:
        """Both paths: the one judgement (state_input.StateInput.check), then the tick."""
        verdict = self.reader.check(names, t_s, position, velocity)
        if verdict.reason is not None and not self._react(verdict):
            return
        self._t_state_s = self.reader.t_s
        self._rx_time_ns = self._rx_now_ns(self._t_state_s)
        self._have_state = True
        if self.loop_mode == 'on_state':
            self._tick()

    def _react(self, verdict) -> bool:
        """The reaction to a verdict other than accepted (table in state_input.py and docs/safety.md):
        count it, log it (throttled per reason), act; True: the state is used (re-armed from)."""
        self.counts[verdict.counter] += 1
        line = self._reporter.line(verdict, self.reader.detail, time.monotonic())
        action = verdict.action
        if action == IGNORE:
            if line:
                self.get_logger().warn(line)
            if not self.controller.armed:
                self.publish_zero()
            return False
        if line:
            self.get_logger().error(line)
        if action == RESTART:          # a stamp gap: like a stale state, zero then re-arm from this one
            self.disarm()
            return True
        # FAULT (outside the safe set) or ZERO (a fault is latched): zero torque until ~/rearm
        self.disarm()
        self._rx_time_ns = self.get_clock().now().nanoseconds   # the state is fresh: ~/rearm may use it
        return False

    def _tick(self) -> None:
        if not self._have_state:
            if self.loop_mode == 'timer':
                self.publish_zero()
            return
        controller, q, dq, t_s = self.controller, self.reader.q, self.reader.dq, self._t_state_s
        if self._arm_pending:
            if not self._arm(t_s):
                return
        u = controller.step(t_s, q, dq)
        if self.fast:                     # CDR bytes written from the arrays, published as they are
            np.copyto(self._command_cdr.data, u)
            command = self._command_cdr.to_bytes()
            self.command_pub.publish(command)
        else:
            self._command.data = u.tolist()
            self.command_pub.publish(self._command)
        counts = self.counts
        counts['ticks'] += 1
        counts['saturated_ticks'] += controller.limiter.saturated_any
        counts['rate_limited_ticks'] += controller.limiter.rate_limited_any
        if self.fast:
            telemetry.pack(controller, t_s, q, dq, self._telemetry_cdr.data)
            tele = self._telemetry_cdr.to_bytes()
            self.telemetry_pub.publish(tele)
            if self.log:
                self.log.command(command)
                self.log.telemetry(tele)
            return
        telemetry.pack(controller, t_s, q, dq, self._telemetry)
        self._telemetry_msg.data = self._telemetry.tolist()
        self.telemetry_pub.publish(self._telemetry_msg)
        if self.log:
            self.log.command(u)
            self.log.telemetry(self._telemetry)

    def _arm(self, t_s: float) -> bool:
        try:
            self.controller.arm(t_s, self.reader.q, self.reader.dq)
        except ConfigError as err:
            self.counts['arm_failures'] += 1
            self.get_logger().error(f'cannot arm: {err}', throttle_duration_sec=1.0)
            self._have_state = False
            self.publish_zero()
            return False
        self._arm_pending = False
        if self._was_stale:
            self.counts['rearms_after_stale'] += 1
            self._was_stale = False
            self.get_logger().warn(f'fresh states again: re-armed at t = {t_s:.3f} s')
        return True

    def _check_stale(self) -> None:
        if not self._have_state:
            return
        age_s = (self.get_clock().now().nanoseconds - self._rx_time_ns) * 1e-9
        if age_s > self.state_timeout_s:
            self.counts['stale_events'] += 1
            self.get_logger().error(f'state stale ({age_s * 1e3:.1f} ms > {self.state_timeout_s * 1e3:.1f} ms): '
                                    'zero torque, disarmed; re-arming on the next fresh state')
            self.disarm()
            self.reader.forget_time()
            self._was_stale = True

    def disarm(self) -> None:
        """Zero torque now; the next fresh valid state re-arms with fresh generators."""
        self.controller.disarm()
        self._have_state = False
        self._arm_pending = True
        self._t_state_s = -math.inf
        self.publish_zero()

    def publish_zero(self) -> None:
        """The safe command (the real arm floats, gravity compensated); logged and counted."""
        self.counts['zero_commands'] += 1
        if self.fast:
            self.command_pub.publish(self._zero_cdr)
            if self.log:
                self.log.command(self._zero_cdr)
            return
        self._command.data = self._zero
        self.command_pub.publish(self._command)
        if self.log:
            self.log.command(self._command)

    # ---------------------------------------------------------------- services and parameters
    def _on_rearm(self, request, response):
        if self.reader.fault is not None:
            fault = self.reader.fault
            age_s = (self.get_clock().now().nanoseconds - self._rx_time_ns) * 1e-9
            why = 'no fresh state' if age_s > self.state_timeout_s else self.reader.clear_fault()
            if why is not None:
                response.success, response.message = False, f'fault {fault} not cleared: {why}'
                self.get_logger().warn(f'~/rearm refused: {response.message}')
                return response
            self.counts['faults_cleared'] += 1
            self.get_logger().warn(f'fault {fault} cleared by ~/rearm: re-arming from the current state')
            self._have_state, self._t_state_s = True, self.reader.t_s
        if not self._have_state:
            response.success, response.message = False, 'no fresh valid state to re-arm from'
            return response
        self._arm_pending = True   # re-arm without resetting the limiter: u stays continuous (zeta(0) = 0)
        response.success = self._arm(self._t_state_s)
        if response.success:
            self.counts['rearms_service'] += 1
            # the arming state is answered again at t = 0 (its command is 0 + rate limit)
            response.message = f're-armed at t = {self._t_state_s:.6f} s'
        else:
            response.message = 'arming refused (see the log)'
        return response

    def _on_set_parameters(self, parameters) -> SetParametersResult:
        core, node = {}, {}
        try:
            for parameter in parameters:
                name = parameter.name
                if name in SPECS:
                    core[name] = params.from_ros(SPECS[name], parameter.value)
                elif name in NODE_SPECS:
                    spec = NODE_SPECS[name]
                    if spec.read_only:
                        raise ConfigError(name, parameter.value, f'no live change ({spec.read_only_reason})')
                    node[name] = spec.coerce(params.from_ros(spec, parameter.value))
            if core:
                self.controller.apply_parameters(core)   # all or nothing
        except ConfigError as err:
            return SetParametersResult(successful=False, reason=str(err))
        if 'state_timeout_s' in node:
            self.state_timeout_s = self.reader.max_gap_s = node['state_timeout_s']
        if core and self.log:
            self.log.parameters(self.controller.config.parameters)
        if core or node:
            self.get_logger().info(f'parameters set: {sorted(core) + sorted(node)}')
        return SetParametersResult(successful=True)

    # ---------------------------------------------------------------- diagnostics
    def _publish_diagnostics(self) -> None:
        c, now_wall = self.controller, time.monotonic()
        rate_hz = (self.counts['ticks'] - self._diag_ticks) / max(now_wall - self._diag_wall, 1e-9)
        self._diag_ticks, self._diag_wall = self.counts['ticks'], now_wall
        age_s = ((self.get_clock().now().nanoseconds - self._rx_time_ns) * 1e-9 if self._rx_time_ns else math.inf)
        lim = c.config.limits
        q, dq = self.reader.q, self.reader.dq
        status = DiagnosticStatus(name=f'{self.get_name()}: control loop', hardware_id='sit_controller')
        values = {
            'armed': c.armed, 'loop_rate_hz': rate_hz, 'state_age_s': age_s,
            't_since_arming_s': (self._t_state_s - c.t_armed_s) if c.armed else 0.0,
            'barrier_margin': c.barrier_margin, 'zeta_over_omega': c.zeta_norm / c.omega,
            'breach_ticks': c.breach_ticks, 'breach_events': c.breach_events, 'xi_norm': c.constraints.xi_norm,
            'min_position_margin_rad': float(np.min(np.minimum(q - lim.q_min_rad, lim.q_max_rad - q))),
            'min_velocity_margin_rad_s': float(np.min(lim.dq_max_rad_s - np.abs(dq))),
        }
        values['log_enabled'] = self.log is not None
        if self.log:
            values['log_dropped_messages'] = self.log.dropped
        log_error = self._log_error()
        values['log_error'] = log_error
        values['fault'] = self.reader.fault or ''
        values['unknown_joint_names_ignored'] = self.reader.messages_with_unknown_names
        values['unknown_joint_names'] = ','.join(self.reader.unknown_names)
        values.update(sorted(self.counts.items()))
        for key in STATE_COUNTERS:                 # every state-judgement counter, 0 if it never fired
            values.setdefault(key, self.counts[key])
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        if self.reader.fault is not None:
            status.level = DiagnosticStatus.ERROR
            status.message = f'safety fault {self.reader.fault}: zero torque until ~/rearm ({self.reader.fault_detail})'
        elif self._was_stale:
            status.level, status.message = DiagnosticStatus.ERROR, 'state stale: zero torque, disarmed'
        elif not c.armed:
            status.level, status.message = DiagnosticStatus.WARN, 'not armed: zero torque (waiting for a valid state)'
        elif c.in_breach:
            status.level, status.message = DiagnosticStatus.WARN, 'barrier breach: |zeta| at the margin floor'
        else:
            status.level, status.message = DiagnosticStatus.OK, 'armed'
        if log_error and status.level == DiagnosticStatus.OK:
            status.level, status.message = DiagnosticStatus.WARN, f'armed; logging failed: {log_error}'
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self.diagnostics_pub.publish(array)

    def _log_error(self) -> str:
        """'' or why the bag is not being written (cannot open it; the writer thread failed, e.g. ENOSPC)."""
        if self._log_open_error:
            return self._log_open_error
        error = self.log.writer.error if self.log else None
        if error is None:
            return ''
        text = f'bag writer failed: {type(error).__name__}: {error}; control goes on, messages since are dropped'
        if not self._log_error_reported:
            self._log_error_reported = True
            self.counts['log_write_failures'] += 1
            self.get_logger().error(f'logging failed: {text}')
        return text

    def request_stop(self) -> None:
        """Ask the loop to stop (from a signal handler); it then commands zero and returns."""
        self.stop_requested = True

    def spin_until_stopped(self) -> None:
        """Spin until SIGINT/SIGTERM (stop_requested) or the context is shut down."""
        if self.fast:
            self._spin_fast()
            return
        executor = SingleThreadedExecutor(context=self.context)
        executor.add_node(self)
        try:
            while not self.stop_requested and self.context.ok():
                executor.spin_once(timeout_sec=0.05)
        finally:
            executor.remove_node(self)


    def _spin_fast(self) -> None:
        """The dedicated loop: wait (GIL released) on the state subscription, take the bytes, decode,
        judge, step, publish; the stale check every state_timeout_s / 2. Parameters, ~/rearm,
        diagnostics and /clock spin in an executor thread and take the node lock to touch the law."""
        spinner = rt.ExecutorThread(self).start()
        self.tuning = rt.tune_process()
        waiter, lock, ring, counts = self._waiter, self._lock, self.node_path, self.counts
        clock = time.perf_counter_ns
        next_check_ns = 0
        try:
            while not self.stop_requested and self.context.ok():
                period_ns = int(max(self.state_timeout_s / 2.0, 0.005) * 1e9)
                waiter.wait(period_ns)
                raw = waiter.take()
                if raw is not None:
                    started = clock()
                    ticks = counts['ticks']
                    with lock:
                        self._on_raw_state(raw)
                    if counts['ticks'] != ticks:
                        ring.add(clock() - started)
                now_ns = time.monotonic_ns()
                if now_ns >= next_check_ns:
                    next_check_ns = now_ns + period_ns
                    with lock:
                        self._check_stale()
        finally:
            spinner.stop()

    def run(self) -> None:
        """Spin until stopped, then the safe stop: zero torque (acknowledged by the reader, up to 1 s),
        the results, the bag finalized (or its failure reported)."""
        self.spin_until_stopped()
        self.publish_zero()
        self.write_results()
        self.command_pub.wait_for_all_acked(Duration(seconds=1.0))
        self.get_logger().info('stopped: zero torque commanded')
        if self.log:
            try:
                self.log.close()
                self.get_logger().info(f'bag finalized ({self.log.dropped} messages dropped)')
            except Exception as err:    # the writer failed during the run (disk full, ...): already reported
                self.get_logger().error(f'bag not finalized: {err} ({self.log.dropped} messages dropped); '
                                        'sit-bag-repair recovers the complete chunks')

    def write_results(self) -> None:
        """results_path (if set): the node path timing (us) and counters, as JSON."""
        if not self._results_path:
            return
        values = self.node_path.values() / 1e3
        result = {'executor': 'fast' if self.fast else 'stock', 'tuning': self.tuning,
                  'node_path_us': percentile_summary(values) if values.size else None,
                  'counts': dict(self.counts)}
        Path(self._results_path).write_text(json.dumps(result, indent=1))


def main(args: list[str] | None = None) -> int:
    return rt.run_node(NODE_NAME, ControllerNode, args)


if __name__ == '__main__':
    sys.exit(main())
