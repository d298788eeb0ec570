"""ROS 2 controller node `sit_controller`: a thin rclpy adapter over core.law.SitController.

    sub  state_topic    sensor_msgs/JointState (default /franka/joint_states), matched by name
    pub  command_topic  std_msgs/Float64MultiArray efforts (Nm) in joint_names order, reliable
                        (default /effort_controller/commands: the ros2_control forwarder)
    pub  ~/telemetry    std_msgs/Float64MultiArray, one per tick (layout: sit_controller.ros.telemetry)
    pub  /diagnostics   diagnostic_msgs/DiagnosticArray every diagnostics_period_s (ros.diagnostics)
    srv  ~/rearm        std_srvs/Trigger: clear every latched fault, re-arm from the present state

The life cycle (waiting, armed, stale, stamp gap, fault latched, re-arm) is ros.supervisor's state
machine: the node feeds it the judged states (ros.state_input), the ticks, the stale checks and
the service calls, and carries out the operations it returns. How states arrive and commands leave
is the transport (ros.transport: the fast dedicated loop or rclpy's executor). Any exception in a
tick commands zero first, is counted (`tick_exceptions`), logged, and latched until ~/rearm.
Parameters: every core.config.PARAMETERS entry plus params.CONTROLLER_NODE_PARAMETERS; a set
is validated as a whole by SitController.apply_parameters and takes effect at the next tick.
"""
from __future__ import annotations

import json
import sys
import time
import traceback
from collections import Counter
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_srvs.srv import Trigger

from sit_controller.core.config import CONTROLLER_NODE_NAME as NODE_NAME
from sit_controller.core.config import PARAMETERS, SPECS, ConfigError, ControllerConfig
from sit_controller.core.law import SitController
from sit_controller.ros import cdr, diagnostics, params, rt, supervisor
from sit_controller.ros.node_bag import NodeBag
from sit_controller.ros.state_input import IGNORE, Reporter, StateInput
from sit_controller.ros.transport import TRANSPORTS
from sit_controller.stats import percentile_summary

NODE_SPECS = {spec.name: spec for spec in params.CONTROLLER_NODE_PARAMETERS}
COMMAND_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)   # SystemDefaults-compatible
STATE_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)    # keep last 1: no stale queue
TELEMETRY_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
QOS = {'state': STATE_QOS, 'command': COMMAND_QOS, 'telemetry': TELEMETRY_QOS}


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
        prefixed = tuple(wiring['arm_prefix'] + name for name in config.joint_names)
        lim = config.limits
        self.reader = StateInput(prefixed, lim.q_min_rad, lim.q_max_rad, lim.dq_max_rad_s,
                                 max_gap_s=wiring['state_timeout_s'])   # all state judgement: state_input.py
        self._reporter = Reporter(period_s=1.0)                          # one log line per reason per second
        self.counts = Counter()           # invalid_<reason>, not_newer, ticks, zero_commands, ... + the supervisor's
        self.supervisor = supervisor.Supervisor(wiring['state_timeout_s'], self._log_line, self.counts,
                                                step_on_state=wiring['loop_mode'] == 'on_state')
        self.transport = TRANSPORTS[wiring['executor']](self, wiring['state_topic'], wiring['command_topic'],
                                                        len(config.joint_names), QOS)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._rate = diagnostics.LoopRate(time.monotonic())
        self._results_path = wiring['results_path']
        self.stop_requested = False
        self.bag = NodeBag(wiring, node_name=NODE_NAME, fully_qualified_name=self.get_fully_qualified_name(),
                           qos=QOS, clock_ns=self._now_ns, parameters=config.parameters, logger=self.get_logger(),
                           counts=self.counts, sim_time=self.get_parameter('use_sim_time').value)
        self.log = self.transport.log = self.bag.log

        locked = self.transport.locked
        self.transport.start(self._guarded(self._on_state), self._guarded(self._check_timeout),
                             lambda: self.supervisor.timeout_s / 2.0)
        self.create_service(Trigger, '~/rearm', locked(self._on_rearm))
        self.add_on_set_parameters_callback(locked(self._on_set_parameters))
        if wiring['loop_mode'] == 'timer':
            self.create_timer(config.control_period_s, locked(self._guarded(self._tick)))
        self.create_timer(wiring['diagnostics_period_s'], locked(self._publish_diagnostics),
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        state_topic = self.resolve_topic_name(wiring['state_topic'])
        self.get_logger().info(
            f"armed on the first valid state on '{state_topic}' (joints {prefixed[0]}..), commanding "
            f"'{self.resolve_topic_name(wiring['command_topic'])}', loop_mode={wiring['loop_mode']}, "
            f"executor={wiring['executor']}, state_timeout_s={wiring['state_timeout_s']}")

    def _log_line(self, level: str, line: str) -> None:
        logger = self.get_logger()         # one call site per severity (rclpy keys its loggers on the caller)
        if level == 'error':
            logger.error(line)
        elif level == 'warn':
            logger.warn(line)
        else:
            logger.info(line)

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def _rx_now_ns(self, t_s: float) -> int:
        """Reception time of a state on the node clock. Under sim time the /clock that goes with a
        state is handled by the executor (on the fast path: another thread) and can lag it; the state's
        own stamp is sim time too, so the later of the two is when it was received."""
        clock = self.get_clock()
        if clock.ros_time_is_active:
            return max(clock.now().nanoseconds, int(t_s * 1e9))
        return time.time_ns()

    # ---------------------------------------------------------------- loop
    def _guarded(self, handler):
        """handler; an exception in it commands zero first, is counted, logged and latched."""
        def run(*args):
            try:
                handler(*args)
            except Exception as err:       # the loop must outlive any bug or input
                self._on_exception(err)
        return run

    def _on_exception(self, err: Exception) -> None:
        first = self.counts['tick_exceptions'] == 0
        try:
            self._carry_out(self.supervisor.exception(f'{type(err).__name__}: {err}'))
        except Exception:                  # publishing itself fails: nothing more to send
            self.counts['zero_failures'] += 1
        detail = ''.join(traceback.format_exception(err)) if first else f'{type(err).__name__}: {err}'
        self.get_logger().error(f'exception in a tick: zero torque, fault latched until ~/rearm: {detail}',
                                throttle_duration_sec=1.0)

    def _on_state(self, message) -> None:
        """One received state: logged as received, decoded, judged, the supervisor's operations done."""
        if self.log:
            self.log.state(message)
        try:
            names, t_s, position, velocity = self.transport.contents(message)
        except cdr.CdrError as err:
            self.counts['invalid_malformed'] += 1
            self.get_logger().warn(f'state ignored (malformed): {err}', throttle_duration_sec=1.0)
            self._carry_out(self.supervisor.state(IGNORE, 'malformed', str(err), 0))
            return
        reader = self.reader
        verdict = reader.check(names, t_s, position, velocity)
        if verdict.reason is not None:
            self.counts[verdict.counter] += 1
            line = self._reporter.line(verdict, reader.detail, time.monotonic())
            if line:
                self._log_line('warn' if verdict.action == IGNORE else 'error', line)
        self._carry_out(self.supervisor.state(verdict.action, verdict.reason, reader.detail,
                                              self._rx_now_ns(reader.t_s)))

    def _tick(self) -> None:
        self._carry_out(self.supervisor.tick())

    def _check_timeout(self) -> None:
        self._carry_out(self.supervisor.timeout(self._now_ns()))

    def _carry_out(self, operations) -> bool:
        """The supervisor's operations, in order; False if an arming was refused."""
        controller, reader = self.controller, self.reader
        for op in operations:
            if op == supervisor.STEP:
                self._step()
            elif op == supervisor.ARM:
                try:
                    controller.arm(reader.t_s, reader.q, reader.dq)
                except ConfigError as err:
                    self.get_logger().error(f'cannot arm: {err}', throttle_duration_sec=1.0)
                    self._carry_out(self.supervisor.arm_failed())
                    return False
                self.supervisor.arm_done(reader.t_s)
            elif op == supervisor.DISARM:
                controller.disarm()
                self.publish_zero()
            elif op == supervisor.ZERO:
                self.publish_zero()
            elif op == supervisor.FORGET:
                reader.forget_time()
        return True

    def _step(self) -> None:
        controller, reader, counts = self.controller, self.reader, self.counts
        self.transport.publish_command(controller.step(reader.t_s, reader.q, reader.dq))
        counts['ticks'] += 1
        counts['saturated_ticks'] += controller.limiter.saturated_any
        counts['rate_limited_ticks'] += controller.limiter.rate_limited_any
        self.transport.publish_telemetry(controller, reader.t_s, reader.q, reader.dq)

    def publish_zero(self) -> None:
        """The safe command (the real arm floats, gravity compensated); logged and counted."""
        self.counts['zero_commands'] += 1
        self.transport.publish_zero()

    # ---------------------------------------------------------------- services and parameters
    def _on_rearm(self, request, response):
        operations, refusal = self.supervisor.rearm(self._now_ns(), self.reader.clear_fault)
        if refusal:
            response.success, response.message = False, refusal
            self.get_logger().warn(f'~/rearm refused: {refusal}')
            return response
        # re-armed without resetting the limiter: u stays continuous (zeta(0) = 0); the arming state is
        # answered again at t = 0 (its command is 0 + rate limit)
        response.success = self._carry_out(operations)
        response.message = (f're-armed at t = {self.reader.t_s:.6f} s' if response.success
                            else 'arming refused (see the log)')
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
                else:                                    # use_sim_time and anything outside the table
                    raise params.live_change_refusal(NODE_SPECS, name, parameter.value)
            if core:
                self.controller.apply_parameters(core)   # all or nothing
        except ConfigError as err:
            return SetParametersResult(successful=False, reason=str(err))
        if core and self.log:
            self.log.parameters(self.controller.config.parameters)
        if core or node:
            self.get_logger().info(f'parameters set: {sorted(core) + sorted(node)}')
        return SetParametersResult(successful=True)

    # ---------------------------------------------------------------- diagnostics and the safe stop
    def _publish_diagnostics(self) -> None:
        status = diagnostics.controller_status(
            self.get_name(), self.controller, self.reader, self.supervisor, self.counts,
            rate_hz=self._rate.rate_hz(self.counts['ticks'], time.monotonic()),
            age_s=self.supervisor.age_s(self._now_ns()), log=self.log, log_error=self.bag.error())
        self.diagnostics_pub.publish(diagnostics.array(status, self.get_clock().now().to_msg()))

    def request_stop(self) -> None:
        """Ask the loop to stop (from a signal handler); it then commands zero and returns."""
        self.stop_requested = True

    def run(self) -> None:
        """Spin until stopped, then the safe stop: zero torque (acknowledged by the reader, up to 1 s),
        the results, the bag finalized (or its failure reported)."""
        self.transport.spin(lambda: self.stop_requested)
        self.publish_zero()
        self.write_results()
        self.transport.command_pub.wait_for_all_acked(Duration(seconds=1.0))
        self.get_logger().info('stopped: zero torque commanded')
        self.bag.close()

    def write_results(self) -> None:
        """results_path (if set): the node path timing (us) and counters, as JSON."""
        if not self._results_path:
            return
        values = self.transport.node_path.values() / 1e3
        result = {'executor': self.transport.executor_name, 'tuning': self.transport.tuning,
                  'node_path_us': percentile_summary(values) if values.size else None,
                  'counts': dict(self.counts)}
        Path(self._results_path).write_text(json.dumps(result, indent=1))


def main(args: list[str] | None = None) -> int:
    return rt.run_node(NODE_NAME, ControllerNode, args)


if __name__ == '__main__':
    sys.exit(main())
