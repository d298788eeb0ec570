"""ROS 2 node `sim_bridge`: the MuJoCo FR3 (sim_bridge.plant.Fr3Plant) behind franka_ros2's topics.

    pub  state_topic    sensor_msgs/JointState (default /franka/joint_states): position, velocity,
                        effort = measured joint torque (applied + gravity compensation); stamp = sim time
    pub  /clock         rosgraph_msgs/Clock = sim time (run the controller with use_sim_time:=true)
    sub  command_topic  std_msgs/Float64MultiArray (default /effort_controller/commands), fr3_joint1..7
    pub  /diagnostics   diagnostic_msgs/DiagnosticArray every diagnostics_period_s
    pub  robot_state_topic  franka_msgs/FrankaRobotState (sim_bridge.robot_state): mode, errors, q, dq, tau_J
    action /action_server/error_recovery  franka_msgs/action/ErrorRecovery: leave a reflex (sim_bridge.recovery)
    srv  controller_manager/list_controllers, switch_controller: the forwarder (controller_manager_services)

Commands go through sim_bridge.forwarder.Forwarder (accept, drop, reject, hold, reflex stop, held ticks, drift), the
physics through Fr3Plant (gravity compensation, tau_max, 1000 Nm/s; a joint beyond its position-dependent speed
limit: joint_velocity_violation reflex); this node carries them to and from ROS. A stopped robot (the forwarder
inactive, or a reflex until the error recovery) holds the arm at its stop posture (Fr3Plant.set_holding).
`lockstep` publishes state k, waits up to lockstep_timeout_s (wall clock) for its answer, then steps: deterministic;
the initial state is re-published at ~100 Hz until the first command; a timeout steps with the held command (a miss:
WARN, from LOCKSTEP_MISSES_ERROR in a row ERROR and an error line). `realtime` steps at 1 kHz of wall clock; there
`on_command_loss: reflex_stop` stops the robot after comms_loss_ticks ticks without a command. Every parameter is
fixed while the node runs (live sets are refused).
"""
from __future__ import annotations

import sys
import threading
import time
from collections import Counter
from pathlib import Path

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from sim_bridge.bridge_diagnostics import LOCKSTEP_MISSES_ERROR, diagnostic_array, tick_stamp
from sim_bridge.controller_manager_services import ControllerManagerServices
from sim_bridge.forwarder import CommandVerdict, ControllerState, Forwarder, Tick, TickVerdict
from sim_bridge.loop_stats import LoopStatistics, wait_for_tick, write_results_json
from sim_bridge.params import BRIDGE_PARAMETERS, plant_from_parameters
from sim_bridge.recovery import ErrorRecoveryServer
from sim_bridge.robot_state import RobotStatePublisher
from sim_bridge.velocity_reflex import VelocityReflex
from sit_controller.contract.topics import CLOCK_TOPIC, DIAGNOSTICS_TOPIC
from sit_controller.models import JOINT_NAMES
from sit_controller.ros import node_main
from sit_controller.ros.loop import cdr, rt
from sit_controller.ros.parameters import declaration, live
from sit_controller.ros.qos import COMMAND_QOS, ROBOT_QOS

NODE_NAME = 'sim_bridge'
FIRST_COMMAND_REPUBLISH_NS = 10_000_000   # lockstep: re-publish the initial state at ~100 Hz until commanded
PEER_SETTLE_S = 1.0                # lockstep: wait this long after the peers matched here before state 0
POLL_NS = 10_000_000               # the loop's longest wait: matching and the end of the run are polled
SHUTDOWN_GRACE_S = 2.0             # at a stop: the services answer this long at most while commands are published


class BridgeNode(Node):
    """The bridge; `run()` is its loop (lockstep or realtime), services and timers spin inside it."""

    def __init__(self, **node_kwargs):
        super().__init__(NODE_NAME, **node_kwargs)
        declaration.declare(self, BRIDGE_PARAMETERS)
        declaration.check_no_unknown_parameters(self)   # a typo in a parameter file is refused, not ignored
        self.parameter_values = values = declaration.read(self, BRIDGE_PARAMETERS)
        self.plant = plant_from_parameters(values)
        self.mode = values['mode']
        self.dt_s = self.plant.dt_s
        self.max_ticks = round(values['duration_s'] / self.dt_s) if values['duration_s'] > 0 else None
        reflex_stop = self.mode == 'realtime' and values['on_command_loss'] == 'reflex_stop'
        self.forwarder = Forwarder(self.plant.position_rad, values['comms_loss_ticks'] if reflex_stop else None,
                                   active=values['controller_active_at_start'])
        self.counts = Counter()           # steps, lockstep_misses, overruns (the forwarder counts commands)
        self.stop_requested = False
        # the 1 kHz path: states and /clock published as CDR bytes, commands taken raw by run()'s loop
        joint_names = [values['arm_prefix'] + name for name in JOINT_NAMES]
        self._state, self.robot_state = cdr.JointStateEncoder(joint_names), RobotStatePublisher(self, values)
        self.velocity_reflex = VelocityReflex(self.forwarder, enabled=values['joint_velocity_reflex'])
        self._clock = cdr.ClockEncoder()
        self._clock_every = values['clock_every_ticks']
        self.state_pub = self.create_publisher(JointState, values['state_topic'], ROBOT_QOS)
        self.clock_pub = self.create_publisher(ClockMsg, CLOCK_TOPIC, 10)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        self.command_sub = self.create_subscription(Float64MultiArray, values['command_topic'], lambda msg: None,
                                                    COMMAND_QOS, raw=True, callback_group=rt.DedicatedGroup())
        self._waiter = rt.RawSubscriptionWaiter(self.command_sub, self.context)
        self._lock = threading.Lock()     # the forwarder: commands and stepping vs. error recovery
        self.recovery = ErrorRecoveryServer(self, self.forwarder, self._lock, values['arm_prefix'])
        self.controllers = ControllerManagerServices(self, self.forwarder, self._lock, values['controller_name'],
                                                     joint_names)
        specs = {spec.name: spec for spec in BRIDGE_PARAMETERS}
        self.add_on_set_parameters_callback(lambda parameters: live.refuse_live_changes(specs, parameters))
        self.create_timer(values['diagnostics_period_s'], self._publish_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.loop_stats = LoopStatistics()   # latency, periods, deadline misses (sim_bridge.loop_stats)
        self.tuning = {}
        self._started_wall = time.monotonic()
        self.get_logger().info(f"{self.mode} FR3 simulation: state on '{values['state_topic']}', commands on "
                               f"'{values['command_topic']}', duration_s={values['duration_s']}")

    # ---------------------------------------------------------------- commands
    def on_command(self, values: np.ndarray | None, now_ns: int) -> CommandVerdict:
        """Hand one command (taken at now_ns; None: unreadable) to the forwarder; log its verdict."""
        with self._lock:
            verdict = self.forwarder.command(values)
        if verdict is CommandVerdict.ACCEPTED:
            self.loop_stats.command_accepted(now_ns)
            return verdict
        logger = self.get_logger()
        if verdict is CommandVerdict.REJECTED_WRONG_SIZE:
            size = 'unreadable' if values is None else len(values)
            logger.error(f'command of size {size} rejected: expected {len(JOINT_NAMES)} efforts '
                         f'({JOINT_NAMES[0]}..{JOINT_NAMES[-1]}); controller {self.forwarder.state.value}',
                         throttle_duration_sec=1.0)
        elif verdict is CommandVerdict.DROPPED_NON_FINITE:
            logger.warning('non-finite command dropped (the last command is held)', throttle_duration_sec=1.0)
        return verdict

    def _take_commands(self) -> None:
        while (raw := self._waiter.take()) is not None:
            taken_ns = time.monotonic_ns()       # before the decode: where the floor's ping stamps its answers
            self.on_command(cdr.float64_array_or_none(raw), taken_ns)

    # ---------------------------------------------------------------- stepping
    def publish_state(self) -> None:
        """Publish the state y(k) = (q, dq, tau) stamped t_k (and /clock every clock_every ticks)."""
        t_s, q, dq, tau = self.plant.observe()
        sec, nanosec = tick_stamp(t_s, self.dt_s)
        state = self._state
        state.set_stamp(sec, nanosec)
        np.copyto(state.position, q)
        np.copyto(state.velocity, dq)
        np.copyto(state.effort, tau)
        now_ns = time.monotonic_ns()
        self.state_pub.publish(state.to_bytes())
        self.loop_stats.state_published(now_ns)
        self.robot_state.publish(self.counts['steps'], (sec, nanosec), t_s, q, dq, tau, self.forwarder)
        if self.counts['steps'] % self._clock_every == 0:
            self.clock_pub.publish(self._clock.encode(sec, nanosec))    # after the state: it is not awaited

    def step(self) -> Tick:
        """One plant step with the forwarder's torque; stopped, holding the arm, while the forwarder is
        inactive or a reflex has stopped the robot (until the error recovery)."""
        plant = self.plant
        with self._lock:
            forwarder = self.forwarder
            tick = forwarder.tick(plant.position_rad, plant.velocity_rad_s)
            plant.set_holding(forwarder.state is ControllerState.INACTIVE or forwarder.stopped)
            plant.step(tick.torque_nm)
            velocity_violation = self.velocity_reflex.check(plant.position_rad, plant.velocity_rad_s)
        self.counts['steps'] += 1
        if tick.verdict is TickVerdict.REFLEX:
            self.get_logger().error(f'communication_constraints_violation: {tick.missed_ticks} consecutive '
                                    f'ticks without a command; zero torque, call {self.recovery.action_name}')
        if velocity_violation:
            self.get_logger().error(f'{velocity_violation}; zero torque, call {self.recovery.action_name}')
        return tick

    @property
    def finished(self) -> bool:
        """Whether max_ticks (duration_s of ticks) have been stepped."""
        return self.max_ticks is not None and self.counts['steps'] >= self.max_ticks

    def run(self) -> None:
        """Step until stop_requested (SIGINT/SIGTERM) or the context ends; after duration_s keep
        serving services and diagnostics without stepping. The loop runs in this thread on its
        own wait set (commands); services and diagnostics spin in an executor thread."""
        (spinner := rt.ExecutorThread(self)).executor.add_node(self.recovery.node)
        spinner.start()
        self.tuning = rt.tune_process()
        try:
            if self.mode == 'lockstep':
                self._run_lockstep()
            else:
                self._run_realtime()
            self.write_results()
            while not self.stop_requested and self.context.ok():
                self._waiter.wait(50_000_000)
                self._take_commands()
            self._hold_at_shutdown()
        finally:
            spinner.stop()
        self.write_results()             # at exit too: a run stopped before duration_s has its figures

    def _hold_at_shutdown(self) -> None:
        """At a stop (SIGINT, SIGTERM): the robot's stop, as controller_manager deactivates its controllers at
        its own shutdown (zero, the arm held), then the services go on answering for up to SHUTDOWN_GRACE_S
        while a node still publishes commands: a controller stopped by the same Ctrl-C (a launch file's nodes
        all get it) finds its switch_controller answered."""
        with self._lock:
            active = self.forwarder.state is ControllerState.ACTIVE
            self.forwarder.deactivate()
        if active:
            name = self.controllers.controller_name
            self.get_logger().info(f"stopping: '{name}' deactivated, the robot holds the arm")
        deadline = time.monotonic() + SHUTDOWN_GRACE_S
        while self.command_sub.get_publisher_count() > 0 and time.monotonic() < deadline and self.context.ok():
            time.sleep(0.01)

    def request_stop(self) -> None:
        """Ask run() to return: set stop_requested and wake the command wait."""
        self.stop_requested = True
        self._waiter.wake()

    def _running(self) -> bool:
        return not self.stop_requested and self.context.ok() and not self.finished

    def _take_commands_until(self, condition, timeout_ns: int) -> None:
        """Take commands as they come (waking at least every POLL_NS) until condition() holds,
        timeout_ns has passed or the loop must end."""
        deadline = time.monotonic_ns() + timeout_ns
        while self._running() and not condition() and (remaining := deadline - time.monotonic_ns()) > 0:
            self._waiter.wait(min(remaining, POLL_NS))
            self._take_commands()

    def _run_lockstep(self) -> None:
        """Wait for the peers (PEER_SETTLE_S more for the peer's side of discovery and for recorders:
        else the answer to state 0 can be lost, and the re-published state 0 is never answered),
        re-publish the initial state until the first command, then step on each answer or timeout."""
        self._take_commands_until(lambda: self.state_pub.get_subscription_count() >= 1
                                  and self.command_sub.get_publisher_count() >= 1, timeout_ns=2**62)
        time.sleep(PEER_SETTLE_S)
        while self._running() and not self.forwarder.commanded:
            self.publish_state()
            self._take_commands_until(lambda: self.forwarder.commanded, FIRST_COMMAND_REPUBLISH_NS)
        timeout_ns = int(self.parameter_values['lockstep_timeout_s'] * 1e9)
        while self._running():
            self._take_commands_until(lambda: self.forwarder.new_command, timeout_ns)
            self._report_lockstep_answer(self.step())
            if not self.finished:
                self.publish_state()

    def _report_lockstep_answer(self, tick: Tick) -> None:
        """Count an unanswered state; an ERROR line once LOCKSTEP_MISSES_ERROR pile up (the controller
        is gone or stuck), an INFO line when answers resume after that."""
        if tick.verdict is TickVerdict.MISSED:
            self.counts['lockstep_misses'] += 1
            if tick.missed_ticks == LOCKSTEP_MISSES_ERROR:
                self.get_logger().error(
                    f'no command answered the last {tick.missed_ticks} states (controller gone?): stepping once '
                    f"every lockstep_timeout_s = {self.parameter_values['lockstep_timeout_s']} s with the held "
                    f'command {[round(v, 3) for v in tick.torque_nm.tolist()]} Nm')
        elif tick.verdict is TickVerdict.ANSWERED and tick.missed_ticks >= LOCKSTEP_MISSES_ERROR:
            self.get_logger().info(f'commands resumed after {tick.missed_ticks} unanswered states')

    def _run_realtime(self) -> None:
        dt_ns = round(self.dt_s * 1e9)
        next_tick = time.monotonic_ns()
        self.publish_state()
        waiter, take, stats = self._waiter, self._take_commands, self.loop_stats
        while self._running():
            next_tick += dt_ns
            wait_for_tick(waiter, take, next_tick)
            if time.monotonic_ns() - next_tick > 10 * dt_ns:   # fell behind: resynchronise, count it
                self.counts['overruns'] += 1
                next_tick = time.monotonic_ns()
            verdict = self.step().verdict
            if verdict is not TickVerdict.IDLE:                 # commands were expected on this tick
                stats.tick_closed(verdict is TickVerdict.ANSWERED)
            self.publish_state()

    # ---------------------------------------------------------------- results and diagnostics
    def loop_statistics(self) -> dict:
        """Latency (state publish -> first command after it), command rate and period, deadline
        misses (ticks whose state no command followed before the next tick): sim_bridge.loop_stats;
        and the run's counters, CPU time of this process, the process tuning."""
        return {'mode': self.mode, 'on_command_loss': self.parameter_values['on_command_loss'],
                **self.loop_stats.summary(), 'overruns': self.counts['overruns'],
                'lockstep_misses': self.counts['lockstep_misses'],
                'held_nonzero_ticks_max': self.forwarder.held_nonzero_ticks_max,
                'sim_time_s': self.plant.time_s, 'wall_time_s': time.monotonic() - self._started_wall,
                'cpu_time_s': time.process_time(), 'tuning': self.tuning}

    def write_results(self) -> None:
        """The loop statistics as JSON at results_path (if set)."""
        if path := self.parameter_values['results_path']:
            write_results_json(Path(path), self.loop_statistics())

    def _publish_diagnostics(self) -> None:
        self.diagnostics_pub.publish(diagnostic_array(self))


def main(args: list[str] | None = None) -> int:
    """`python -m sim_bridge.bridge_node [--ros-args ...]`: run the bridge node; returns the exit status."""
    return node_main.run_node(NODE_NAME, BridgeNode, args)


if __name__ == '__main__':
    sys.exit(main())
