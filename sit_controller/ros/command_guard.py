"""ROS 2 node `command_guard`: the robot's stop when the controller's commands stop.

On the real FR3 the JointGroupEffortController forwarder applies the last command it received for
ever, and libfranka's watchdog sees only its own network link: a controller that dies (SIGKILL, a
crash) or stalls (SIGSTOP, a swap storm, a debugger) leaves its last torque on the arm. This node
watches the command topic and, when no command the forwarder would apply has come for
command_timeout_s (wall clock) while the last one was not zero, stops the robot: it asks the
controller manager (`<controller_manager>/switch_controller`) to deactivate the forwarder
`controller_name`; franka_ros2 then writes zero and stops the robot, whose joint controllers hold
the arm (docs/safety.md; the bridge does the same). Only where no controller manager answers (no
service, a refusal, no answer within switch_timeout_s) it publishes a zero command on the topic
instead, and repeats it every command_timeout_s, ZERO_REPEATS times, unless a non-zero command comes
first (a safety stop is not a single sample: one zero lost on the way would leave the torque held);
that zero floats the arm in the robot's gravity compensation, and a payload the robot does not know
falls. Both are logged and counted in the diagnostics. After a stop the forwarder stays inactive
until someone activates it again (switch_controller --activate, or the controller's ~/rearm).

    sub  command_topic  std_msgs/Float64MultiArray (default /effort_controller/commands), raw bytes
    pub  command_topic  the same topic: a zero of joint_count efforts, only without a controller manager
    cli  <controller_manager>/switch_controller  controller_manager_msgs/srv/SwitchController
    pub  /diagnostics   diagnostic_msgs/DiagnosticArray every diagnostics_period_s

Which messages count as a command is what the forwarder does with them: finite and of joint_count
values (anything else it drops, and keeps holding the previous one). A zero command ends the watch
(a held zero is not the torque of a dead controller), so the guard's own zero, echoed back to it,
and a controller that answers with zeros while not armed start nothing. The guard is a second
publisher on the forwarder's topic by design: relaying the controller's commands through it would
add a hop to the 1 kHz loop and make it a second process the arm's torque depends on; it publishes
only when the controller has gone silent. It never publishes on its own stop (a running controller
would be overridden for a tick).
"""
from __future__ import annotations

import sys
import time
from collections import Counter

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray

from sit_controller.ros import node_main
from sit_controller.ros.loop import cdr, rt
from sit_controller.ros.parameters import declaration, live
from sit_controller.ros.parameters.tables import GUARD_PARAMETERS
from sit_controller.ros.robot_stop.forwarder_switch import ForwarderSwitch

NODE_NAME = 'command_guard'
QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)   # the forwarder's SystemDefaults
IDLE_WAIT_NS = 50_000_000          # wait while nothing non-zero is held (stop and diagnostics stay prompt)
ZERO_REPEATS = 10                  # zeros per loss of commands, command_timeout_s apart (idempotent: zero is held)


class CommandGuard(Node):
    """The guard; `run()` is its loop (module docstring), diagnostics spin in an executor thread."""

    def __init__(self, **node_kwargs):
        super().__init__(NODE_NAME, **node_kwargs)
        declaration.declare(self, GUARD_PARAMETERS)
        declaration.check_no_unknown_parameters(self)
        p = declaration.read(self, GUARD_PARAMETERS)
        specs = {spec.name: spec for spec in GUARD_PARAMETERS}
        self.add_on_set_parameters_callback(lambda parameters: live.refuse_live_changes(specs, parameters))
        self.topic = p['command_topic']
        self.timeout_ns = round(p['command_timeout_s'] * 1e9)
        self.joint_count = p['joint_count']
        self.controller_name = p['controller_name']
        self.switch = ForwarderSwitch(self, p['controller_manager'], self.controller_name, p['switch_timeout_s'])
        self._zero = cdr.Float64ArrayEncoder(self.joint_count).to_bytes()
        self.publisher = self.create_publisher(Float64MultiArray, self.topic, QOS)
        self.subscription = self.create_subscription(Float64MultiArray, self.topic, lambda msg: None, QOS, raw=True,
                                                     callback_group=rt.DedicatedGroup())
        self._waiter = rt.RawSubscriptionWaiter(self.subscription, self.context)
        self.deadline_ns: int | None = None    # set while a non-zero command is held, or zeros are still due
        self.zeros_due = 0                     # zeros still to publish for the present loss of commands
        self.last_command_ns = 0
        # commands (non-zero, applied), zero_commands_seen, ignored, controller_stops, zeros_commanded
        self.counts = Counter()
        self.stop_requested = False
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_timer(p['diagnostics_period_s'], self._publish_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"watching '{self.topic}': after {p['command_timeout_s'] * 1e3:.1f} ms without a "
                               f"command while a non-zero one is held, deactivate '{self.controller_name}' through "
                               f"'{self.switch.service}' (zero where it does not answer)")

    def on_command(self, raw: bytes, now_ns: int) -> None:
        """One message on the topic, judged as the forwarder judges it."""
        try:
            values = cdr.float64_array_data(raw)
        except cdr.CdrError:
            values = None
        if values is None or values.size != self.joint_count or not np.isfinite(values).all():
            self.counts['ignored'] += 1           # the forwarder drops it and holds the previous command
            return
        if values.any():
            self.last_command_ns = now_ns
            self.counts['commands'] += 1
            self.zeros_due = 0
            self.deadline_ns = now_ns + self.timeout_ns
        else:
            self.counts['zero_commands_seen'] += 1
            if not self.zeros_due:                # a zero is held (the guard's own echo does not end its repeats)
                self.last_command_ns = now_ns
                self.deadline_ns = None

    def check(self, now_ns: int) -> None:
        """Past the deadline: the robot's stop through the controller manager; zero where it does not
        answer, ZERO_REPEATS times command_timeout_s apart."""
        if self.switch.pending:
            self._finish_switch(now_ns)
            return
        if self.deadline_ns is None or now_ns < self.deadline_ns:
            return
        if not self.zeros_due:                    # the loss of commands starts now
            silence = f"no command on '{self.topic}' for {(now_ns - self.last_command_ns) * 1e-6:.1f} ms while a " \
                      'non-zero one was held'
            if self._request_stop(now_ns, silence):
                return
            self._start_zeros(f"{silence}; no controller manager answers at '{self.switch.service}'")
        self.publisher.publish(self._zero)
        self.zeros_due -= 1
        self.deadline_ns = now_ns + self.timeout_ns if self.zeros_due else None

    def _request_stop(self, now_ns: int, silence: str) -> bool:
        """Ask the controller manager to deactivate the forwarder; False if no service is there."""
        if not self.switch.request(False, now_ns, self._waiter.wake):
            return False
        self.deadline_ns = self.switch.deadline_ns
        self.get_logger().error(f"{silence}: stopping the robot (deactivating '{self.controller_name}' through "
                                f"'{self.switch.service}'; the forwarder holds the last command for ever)")
        return True

    def _finish_switch(self, now_ns: int) -> None:
        """The controller manager's answer: the robot stopped, or zero commanded (refused, no answer)."""
        outcome = self.switch.outcome(now_ns)
        if outcome is None:
            self.deadline_ns = self.switch.deadline_ns
            return
        if outcome.ok:
            self.deadline_ns = None
            self.counts['controller_stops'] += 1
            self.get_logger().error(f"robot stopped: '{self.controller_name}' deactivated{outcome.already}, the "
                                    "robot holds the arm; activate it again (switch_controller, or the controller's "
                                    '~/rearm) before commanding')
            return
        self._start_zeros(f'switch_controller refused: {outcome.message}' if outcome.answered else outcome.message)
        self.check(now_ns)

    def _start_zeros(self, reason: str) -> None:
        """The zero fallback: ZERO_REPEATS zeros from now, logged with the reason."""
        self.zeros_due = ZERO_REPEATS
        self.deadline_ns = 0
        self.counts['zeros_commanded'] += 1
        self.get_logger().error(f'{reason}: zero commanded (the arm floats in the robot\'s gravity compensation; '
                                'a payload it does not know falls)')

    def run(self) -> None:
        """Watch the command topic until stopped: take commands, publish zeros when they stop (check())."""
        # the executor (diagnostics, parameter services) keeps the process's priority: lowered below the
        # machine's load, it is preempted while it holds the GIL and the watchdog loop waits for it
        # (priority inversion: a zero 2.3 s late under load, where the loop's own priority gives it 10 ms)
        spinner = rt.ExecutorThread(self, background=False).start()
        rt.tune_process()
        waiter = self._waiter
        try:
            while not self.stop_requested and self.context.ok():
                deadline = self.deadline_ns
                waiter.wait(IDLE_WAIT_NS if deadline is None else max(deadline - time.monotonic_ns(), 0))
                while (raw := waiter.take()) is not None:
                    self.on_command(raw, time.monotonic_ns())
                self.check(time.monotonic_ns())
        finally:
            spinner.stop()

    def request_stop(self) -> None:
        """Ask run() to return: set stop_requested and wake the wait."""
        self.stop_requested = True
        self._waiter.wake()

    def _publish_diagnostics(self) -> None:
        status = DiagnosticStatus(name=f'{self.get_name()}: command watchdog', hardware_id=self.topic)
        age_s = (time.monotonic_ns() - self.last_command_ns) * 1e-9 if self.last_command_ns else float('inf')
        # the guard's writer also matches its own reader of the topic: the others are the forwarder(s)
        forwarders = max(self.publisher.get_subscription_count() - 1, 0)
        manager = self.switch.ready()
        values = {'watching': self.deadline_ns is not None, 'command_age_s': age_s,
                  'publishers': self.subscription.get_publisher_count(), 'forwarders_matched': forwarders,
                  'controller_manager_ready': manager, 'stop': 'switch_controller' if manager else 'zero command',
                  **{key: self.counts[key] for key in ('commands', 'zero_commands_seen', 'ignored', 'controller_stops',
                                                       'zeros_commanded')}}
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        stops, zeros = self.counts['controller_stops'], self.counts['zeros_commanded']
        status.level = DiagnosticStatus.WARN
        if (stops or zeros) and self.deadline_ns is None:
            status.message = (f"commands stopped {stops + zeros} time(s): robot stopped {stops} time(s) "
                              f"('{self.controller_name}' deactivated), zero commanded {zeros} time(s)")
        elif not forwarders:
            status.message = f"no subscriber of '{self.topic}' matched: a zero would reach no forwarder"
        elif not manager:
            status.message = (f"no controller manager answers at '{self.switch.service}': the stop would be a zero "
                              'command (the arm floats; a payload the robot does not know falls)')
        else:
            status.level = DiagnosticStatus.OK
            status.message = 'watching' if self.deadline_ns else 'no non-zero command held'
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self.diagnostics_pub.publish(array)


def main(args: list[str] | None = None) -> int:
    """`python -m sit_controller.ros.command_guard [--ros-args ...]`: run the guard; returns the exit status."""
    return node_main.run_node(NODE_NAME, CommandGuard, args)


if __name__ == '__main__':
    sys.exit(main())
