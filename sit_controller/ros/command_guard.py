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
would be overridden for a tick). The rules are ros.robot_stop.guard's (pure, unit-tested without ROS);
this node carries them out.
"""
from __future__ import annotations

import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray

from sit_controller.contract.topics import DIAGNOSTICS_TOPIC
from sit_controller.ros import diagnostics, node_main
from sit_controller.ros.loop import cdr, rt
from sit_controller.ros.parameters import declaration, live
from sit_controller.ros.parameters.tables import GUARD_PARAMETERS
from sit_controller.ros.qos import COMMAND_QOS
from sit_controller.ros.robot_stop.forwarder_switch import ForwarderSwitch
from sit_controller.ros.robot_stop.guard import GuardRules

NODE_NAME = 'command_guard'
IDLE_WAIT_NS = 50_000_000          # wait while nothing non-zero is held (stop and diagnostics stay prompt)


class CommandGuard(Node):
    """The guard's node: its rules are ros.robot_stop.guard's GuardRules (`rules`), which this node feeds
    with the topic's messages and the clock; `run()` is its loop, diagnostics spin in an executor thread."""

    def __init__(self, **node_kwargs):
        super().__init__(NODE_NAME, **node_kwargs)
        declaration.declare(self, GUARD_PARAMETERS)
        declaration.check_no_unknown_parameters(self)
        p = declaration.read(self, GUARD_PARAMETERS)
        specs = {spec.name: spec for spec in GUARD_PARAMETERS}
        self.add_on_set_parameters_callback(lambda parameters: live.refuse_live_changes(specs, parameters))
        self.topic = p['command_topic']
        self.timeout_ns = round(p['command_timeout_s'] * 1e9)
        self.switch = ForwarderSwitch(self, p['controller_manager'], p['controller_name'], p['switch_timeout_s'])
        self._zero = cdr.Float64ArrayEncoder(p['joint_count']).to_bytes()
        self.publisher = self.create_publisher(Float64MultiArray, self.topic, COMMAND_QOS)
        self.subscription = self.create_subscription(Float64MultiArray, self.topic, lambda msg: None, COMMAND_QOS,
                                                     raw=True, callback_group=rt.DedicatedGroup())
        self._waiter = rt.RawSubscriptionWaiter(self.subscription, self.context)
        self.rules = GuardRules(self.timeout_ns, p['joint_count'], self.topic, self.switch, self.get_logger(),
                                lambda: self.publisher.publish(self._zero), self._waiter.wake)
        self.stop_requested = False
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        self.create_timer(p['diagnostics_period_s'], self._publish_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"watching '{self.topic}': after {p['command_timeout_s'] * 1e3:.1f} ms without a "
                               f"command while a non-zero one is held, deactivate '{p['controller_name']}' through "
                               f"'{self.switch.service}' (zero where it does not answer)")

    def on_command(self, raw: bytes, now_ns: int) -> None:
        """One serialized message on the topic, decoded (None: unreadable) and handed to the rules."""
        self.rules.command(cdr.float64_array_or_none(raw), now_ns)

    def check(self, now_ns: int) -> None:
        """The rules' check at now_ns: the robot's stop past the deadline, zeros where no manager answers."""
        self.rules.check(now_ns)

    def run(self) -> None:
        """Watch the command topic until stopped: take commands, publish zeros when they stop (check())."""
        # the executor (diagnostics, parameter services) keeps the process's priority: lowered below the
        # machine's load, it is preempted while it holds the GIL and the watchdog loop waits for it
        # (priority inversion: a zero 2.3 s late under load, where the loop's own priority gives it 10 ms)
        spinner = rt.ExecutorThread(self, background=False).start()
        rt.tune_process()
        waiter, rules = self._waiter, self.rules
        try:
            while not self.stop_requested and self.context.ok():
                deadline = rules.deadline_ns
                waiter.wait(IDLE_WAIT_NS if deadline is None else max(deadline - time.monotonic_ns(), 0))
                while (raw := waiter.take()) is not None:
                    self.on_command(raw, time.monotonic_ns())
                rules.check(time.monotonic_ns())
        finally:
            spinner.stop()

    def request_stop(self) -> None:
        """Ask run() to return: set stop_requested and wake the wait."""
        self.stop_requested = True
        self._waiter.wake()

    def _publish_diagnostics(self) -> None:
        # the guard's writer also matches its own reader of the topic: the others are the forwarder(s)
        level, message, values = self.rules.status(
            time.monotonic_ns(), forwarders=max(self.publisher.get_subscription_count() - 1, 0),
            publishers=self.subscription.get_publisher_count(), manager_ready=self.switch.ready())
        status = diagnostics.status(f'{self.get_name()}: command watchdog', self.topic, level, message, values)
        self.diagnostics_pub.publish(diagnostics.array(status, self.get_clock().now().to_msg()))


def main(args: list[str] | None = None) -> int:
    """`python -m sit_controller.ros.command_guard [--ros-args ...]`: run the guard; returns the exit status."""
    return node_main.run_node(NODE_NAME, CommandGuard, args)


if __name__ == '__main__':
    sys.exit(main())
