"""ROS 2 controller node `sit_controller`: a thin rclpy adapter over core.law.SitController.

    sub  state_topic    sensor_msgs/JointState (default /franka/joint_states), matched by name
    pub  command_topic  std_msgs/Float64MultiArray efforts (Nm) in joint_names order, reliable
                        (default /effort_controller/commands: the ros2_control forwarder)
    pub  ~/telemetry    std_msgs/Float64MultiArray, one per tick (layout: sit_controller.ros.loop.telemetry)
    pub  ~/parameters   std_msgs/String, the law's parameters (params-file YAML), transient local: at
                        start and after each accepted change (ros.parameters.topic; the bag records it)
    pub  /diagnostics   diagnostic_msgs/DiagnosticArray every diagnostics_period_s (ros.controller_reports)
    srv  ~/rearm        std_srvs/Trigger: clear every latched fault, re-arm from the present state
    cli  <controller_manager>/switch_controller  the robot's stop at a latched fault and at shutdown, its
                                                 start at ~/rearm

The life cycle is ros.decisions.supervisor's state machine: the node feeds it the judged states
(ros.decisions.state_input), ticks, stale checks and service calls, and carries out the operations it returns;
states come in and commands go out through ros.loop.transport (fast or stock; an armed node's usual state
judged and ticked in one compiled call, ros.loop.good_path, before its STEP publishes it). An exception in a
tick commands zero first, is counted (`tick_exceptions`), logged and latched until ~/rearm. A latched fault
commands zero and stops the robot (ros.robot_stop.controller_stop: the forwarder deactivated, the robot holds
the arm whatever its payload; zero alone where no manager answers, and the log says so); so does a shutdown
(SIGINT, SIGTERM), after its zero; ~/rearm while not armed starts the robot and arms the law on the held
posture when the manager answers. Parameters: core.parameters.PARAMETERS plus
ros.parameters.tables.CONTROLLER_NODE_PARAMETERS, a set validated as a whole and applied at the next tick.
"""
from __future__ import annotations

import sys
import time
import traceback
from collections import Counter

from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from std_srvs.srv import Trigger

from sit_controller.core.config import ControllerConfig
from sit_controller.core.law import SitController
from sit_controller.core.param_spec import ConfigError
from sit_controller.core.parameters import PARAMETERS
from sit_controller.core.params_file import CONTROLLER_NODE_NAME as NODE_NAME
from sit_controller.ros import node_main
from sit_controller.ros.command_guard import NODE_NAME as GUARD
from sit_controller.ros.controller_reports import ControllerReports
from sit_controller.ros.decisions.arming import ArmingTracker
from sit_controller.ros.decisions.commanders import CommanderWatch
from sit_controller.ros.decisions.state_input import StateInput
from sit_controller.ros.decisions.state_verdicts import Action, Reporter
from sit_controller.ros.decisions.supervisor import Operation, Supervisor
from sit_controller.ros.loop import cdr
from sit_controller.ros.loop.transport import TRANSPORTS
from sit_controller.ros.parameters import declaration
from sit_controller.ros.parameters.tables import CONTROLLER_NODE_PARAMETERS
from sit_controller.ros.qos import CONTROLLER_QOS
from sit_controller.ros.robot_stop.controller_stop import RobotStop

COMMANDERS_CHECK_PERIOD_S = 0.5    # steady clock; a graph query, not per tick


class ControllerNode(Node):
    """The node, built from named parts: the law, the loop, the reports, the robot's stop; `run` to its safe stop."""

    def __init__(self, **node_kwargs):
        super().__init__(NODE_NAME, **node_kwargs)
        self._ros_time_active = self.get_clock().ros_time_is_active   # use_sim_time is read-only: read once
        config, wiring = self._read_parameters()
        self._build_law(config, wiring)
        self._build_loop(config, wiring)
        self._results_path, self.stop_requested = wiring['results_path'], False
        self.reports = ControllerReports(self, NODE_NAME, config, wiring, self.counts, self._now_ns)
        self.bag = self.transport.bag = self.reports.bag
        self.robot_stop = RobotStop(self, wiring['controller_manager'], wiring['controller_name'],
                                    wiring['switch_timeout_s'], self.counts,
                                    lambda: self._carry_out(self.supervisor.started()), self.transport.locked)
        self._connect(config, wiring)

    def _read_parameters(self):
        """(config, wiring): the law's set validated as a whole (ConfigError: the node refuses to start)."""
        declaration.declare(self, PARAMETERS)
        declaration.declare(self, CONTROLLER_NODE_PARAMETERS)
        declaration.check_no_unknown_parameters(self)   # a typo in a parameter file is refused, not ignored
        config = ControllerConfig.from_parameters(declaration.read(self, PARAMETERS))
        return config, declaration.read(self, CONTROLLER_NODE_PARAMETERS)

    def _build_law(self, config, wiring) -> None:
        """The state judgement, the law ticking on its held state (kernels loaded now), its arming rules."""
        self._joints = tuple(wiring['arm_prefix'] + name for name in config.joint_names)
        lim = config.limits
        self.state_input = StateInput(self._joints, lim.q_min_rad, lim.q_max_rad, lim.dq_max_rad_s,
                                      max_gap_s=wiring['state_timeout_s'])   # all state judgement: state_input.py
        self.controller = SitController(config, measured=self.state_input.held)   # it ticks on the held state
        self.controller.warm_up()
        self.arming = ArmingTracker(self.controller)   # which arming is a re-arming; what a disarm resets

    def _build_loop(self, config, wiring) -> None:
        """The life cycle (supervisor), the transport of states and commands, the compiled usual tick."""
        self._reporter = Reporter(period_s=1.0)                          # one log line per reason per second
        self.counts = Counter()           # invalid_<reason>, not_newer, ticks, zero_commands, ... + the supervisor's
        self.supervisor = Supervisor(wiring['state_timeout_s'], self.get_logger(), self.counts,
                                     step_on_state=wiring['loop_mode'] == 'on_state')
        self.transport = TRANSPORTS[wiring['executor']](self, wiring['state_topic'], wiring['command_topic'],
                                                        len(config.joint_names), CONTROLLER_QOS)
        self.transport.expect_states(config.control_period_s, wiring['spin_before_state_us'])
        self.good_path = self.transport.good_path(self.state_input, self.controller)   # None: two steps always

    def _connect(self, config, wiring) -> None:
        """The callbacks, under the transport's lock: states, the stale check, ~/rearm, live parameters,
        the timers (ticks in loop_mode timer, diagnostics, other commanders)."""
        locked = self.transport.locked
        self.transport.start(self._on_state,
                             self._guarded(lambda: self._carry_out(self.supervisor.timeout(self._now_ns()))),
                             lambda: self.supervisor.timeout_s / 2.0)
        self.create_service(Trigger, '~/rearm', locked(self._on_rearm))
        self.add_on_set_parameters_callback(
            locked(lambda changes: self.reports.parameters_set(self.controller, changes)))
        if wiring['loop_mode'] == 'timer':
            self.create_timer(config.control_period_s,
                              locked(self._guarded(lambda: self._carry_out(self.supervisor.tick()))))
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(wiring['diagnostics_period_s'], locked(self._publish_diagnostics), clock=steady)
        self._command_topic = self.resolve_topic_name(wiring['command_topic'])
        self._commanders = CommanderWatch(self.get_fully_qualified_name(), GUARD)
        self.create_timer(COMMANDERS_CHECK_PERIOD_S, locked(self._guarded(self._check_commanders)), clock=steady)
        topics = [self.resolve_topic_name(wiring[key]) for key in ('state_topic', 'command_topic')]
        self.get_logger().info(f"armed on the first valid state on '{topics[0]}' (joints {self._joints[0]}..), "
                               f"commanding '{topics[1]}', loop_mode={wiring['loop_mode']}, executor="
                               f"{wiring['executor']}, state_timeout_s={wiring['state_timeout_s']}")

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def _rx_now_ns(self, t_s: float) -> int:
        """Reception time of a state on the node clock; under sim time the later of it and the stamp (/clock lags)."""
        if self._ros_time_active:
            return max(self.get_clock().now().nanoseconds, int(t_s * 1e9))
        return time.time_ns()

    def _guarded(self, handler):
        """handler; an exception in it commands zero first, is counted, logged and latched."""
        def run(*args):
            try:
                handler(*args)
            except Exception as err:  # noqa: BLE001  (the loop must outlive any bug or input)
                self._on_exception(err)
        return run

    def _on_exception(self, err: Exception) -> None:
        first = self.counts['tick_exceptions'] == 0
        try:
            self._carry_out(self.supervisor.exception(f'{type(err).__name__}: {err}'))
        except Exception:  # noqa: BLE001  (publishing itself fails: nothing more can be sent)
            self.counts['zero_failures'] += 1
        detail = ''.join(traceback.format_exception(err)) if first else f'{type(err).__name__}: {err}'
        self.get_logger().error(f'exception in a tick: zero torque, fault latched until ~/rearm: {detail}',
                                throttle_duration_sec=1.0)

    def _on_state(self, message) -> None:
        """One received state: logged, judged, the supervisor's operations done (the usual one judged and
        ticked in one call, ros.loop.good_path, then its STEP). Guarded as by _guarded, inline."""
        try:
            if self.bag:
                self.bag.state(message)
            good_path = self.good_path
            if good_path is not None and self.supervisor.steps_every_state and good_path.tick(message):
                self._carry_out(self.supervisor.state(Action.STEP, None, '', self._rx_now_ns(self.state_input.t_s)),
                                stepped=True)
            else:
                self._judge_and_carry_out(message)
        except Exception as err:  # noqa: BLE001  (the loop must outlive any bug or input)
            self._on_exception(err)

    def _judge_and_carry_out(self, message) -> None:
        """The two-step path: the state judged (transport.judge), reported, the supervisor's operations done."""
        state_input = self.state_input
        try:
            verdict = self.transport.judge(message, state_input)
        except cdr.CdrError as err:
            self.counts['invalid_malformed'] += 1
            self.get_logger().warn(f'state ignored (malformed): {err}', throttle_duration_sec=1.0)
            self._carry_out(self.supervisor.state(Action.IGNORE, 'malformed', str(err), 0))
            return
        if verdict.reason is not None:
            self.counts[verdict.counter] += 1
            line = self._reporter.line(verdict, state_input.detail, time.monotonic())
            if line and verdict.action == Action.IGNORE:
                self.get_logger().warn(line)
            elif line:
                self.get_logger().error(line)
        self._carry_out(self.supervisor.state(verdict.action, verdict.reason, state_input.detail,
                                              self._rx_now_ns(state_input.t_s)))

    def _carry_out(self, operations, stepped: bool = False) -> bool:
        """The supervisor's operations, in order (stepped: a STEP's tick is done); False if an arming was refused."""
        state_input = self.state_input
        for op in operations:
            if op == Operation.STEP:
                self._step(stepped)
            elif op == Operation.ARM:
                try:
                    self.arming.arm(state_input.t_s, state_input.q, state_input.dq)
                except ConfigError as err:
                    self.get_logger().error(f'cannot arm: {err}', throttle_duration_sec=1.0)
                    self._carry_out(self.supervisor.arm_failed())
                    return False
                self.supervisor.arm_done(state_input.t_s)
            elif op == Operation.DISARM:
                self.arming.disarm()
                self.publish_zero()
            elif op == Operation.ZERO:
                self.publish_zero()
            elif op == Operation.FORGET:
                state_input.forget_time()
            elif op == Operation.REPORT:
                self._publish_diagnostics()
            elif op == Operation.STOP:
                self.robot_stop.stop()
            elif op == Operation.START:
                self.robot_stop.start()
        return True

    def _step(self, stepped: bool) -> None:
        """STEP: the law's tick on the held state (stepped: the good path ran it), its command and telemetry
        published, counted, the supervisor told of its breach."""
        controller, state_input, counts = self.controller, self.state_input, self.counts
        if stepped:
            self.transport.publish_command_buffer()
            controller.record_outputs(self.good_path.outputs)
        else:
            self.transport.publish_command(controller.tick(state_input.t_s))
        counts['ticks'] += 1
        counts['saturated_ticks'] += controller.limiter.saturated_any
        counts['rate_limited_ticks'] += controller.limiter.rate_limited_any
        self.transport.publish_telemetry(controller, state_input.t_s, state_input.q, state_input.dq)
        detail = f'|zeta| = {controller.zeta_norm:.4g}, omega = {controller.omega:.4g}' if controller.in_breach else ''
        self._carry_out(self.supervisor.stepped(controller.in_breach, state_input.t_s, detail))

    def publish_zero(self) -> None:
        """The safe command (the real arm floats, gravity compensated); logged and counted."""
        self.counts['zero_commands'] += 1
        self.transport.publish_zero()

    def _check_commanders(self) -> None:
        """Other publishers on the command topic (ros.decisions.commanders): no commanding while they last."""
        others = self._commanders.others(self.get_publishers_info_by_topic(self._command_topic), time.monotonic())
        self._carry_out(self.supervisor.commanders_seen(others))

    # ---------------------------------------------------------------- services and parameters
    def _on_rearm(self, request, response):
        operations, refusal = ((), "the robot's stop or start is not yet answered") if self.robot_stop.pending \
            else self.supervisor.rearm(self._now_ns(), self.state_input.clear_fault)
        if refusal:
            response.success, response.message = False, refusal
            self.get_logger().warn(f'~/rearm refused: {refusal}')
            return response
        self._carry_out(operations)    # armed: the limiter is not reset (u continuous), the next state steps at t = 0
        response.success = self.supervisor.starting or self.supervisor.armed
        response.message = (
            f"starting the robot ('{self.robot_stop.switch.controller_name}' activated); the law arms on the held "
            'state when the controller manager answers' if self.supervisor.starting else
            f're-armed at t = {self.state_input.t_s:.6f} s' if response.success else 'arming refused (see the log)')
        return response

    # ---------------------------------------------------------------- diagnostics and the safe stop
    def _publish_diagnostics(self) -> None:
        if self.robot_stop.pending:
            self.robot_stop.answered()         # past its deadline: reported as unanswered
        self.reports.publish_diagnostics(self.controller, self.state_input, self.supervisor, self.counts,
                                         age_s=self.supervisor.age_s(self._now_ns()),
                                         state_publishers=self.transport.state_publishers())

    def request_stop(self) -> None:
        """Ask the loop to stop (from a signal handler); it then commands zero and returns."""
        self.stop_requested = True

    def run(self) -> None:
        """Spin until stopped, then the safe stop: zero torque (acknowledged by the reader, up to 1 s), the
        robot stopped (the forwarder deactivated: ros.robot_stop.controller_stop), the results, the bag
        finalized (or its failure reported)."""
        self.transport.spin(lambda: self.stop_requested)
        self.publish_zero()
        self.transport.command_pub.wait_for_all_acked(Duration(seconds=1.0))
        self.get_logger().info('stopped: zero torque commanded')
        executor = SingleThreadedExecutor(context=self.context)
        executor.add_node(self)
        try:
            self.robot_stop.stop_at_shutdown(lambda timeout_s: executor.spin_once(timeout_sec=timeout_s))
        finally:
            executor.remove_node(self)
            self.transport.write_results(self._results_path, self.counts)
            self.reports.close()

def main(args: list[str] | None = None) -> int:
    """`python -m sit_controller.ros.controller_node [--ros-args ...]`: run the controller; its exit status."""
    return node_main.run_node(NODE_NAME, ControllerNode, args)


if __name__ == '__main__':
    sys.exit(main())
